"""ACO: ant-colony path planning on a 3-D grid + PID tracking (the paper's comparison [1]).

One file on purpose (over 500 lines): the planner's numba kernels and the policy that
replans with them are one method.

What it may know, beyond the observation: at ``reset`` the planner receives each robot's
scenario and reads its *static* map only - the pool bounds (or, in open water, the
surface), the static obstacles and the robot's reference path and target. Moving
obstacles, disturbances and the other robots are not used. During the episode it learns
obstacles that are not on its map from the range beam and replans.

Planning (per robot, at reset and when replanning):
1. Grid: a box around the workspace (the pool, or the reference path's bounding box
   plus ``open_margin_m`` in open water, below the surface), cells of ``cell_m`` or
   larger so that there are at most ``max_cells``.
2. Occupancy: a cell is free when a hull centred there keeps ``margin_m`` of clearance
   from every known obstacle and ``bounds_margin_m`` from the walls, floor and surface
   (the map inflated by the hull radius + margin; reference paths may run as close as
   5 cm under the surface).
3. Ant colony: ``ants`` ants walk from the start cell over the 26-neighbourhood without
   revisiting cells; the next cell is drawn with probability ~ tau^alpha eta^beta with
   ``eta = exp(h(here) - h(next))``, ``h = (arc length still to go along the reference
   path + heuristic_path_weight * distance from it) / cell``, so that each step of
   progress along the reference path is favoured. The ants that arrive
   deposit ``1 / cost`` (cost = length x (1 + path_weight x mean path distance)) on their
   cells, the best-so-far ant deposits again (elitism), and the pheromone evaporates by
   ``evaporation`` per iteration (bounded to [tau_min, tau_max]).
4. The best ant's cells are shortened by line-of-sight checks on the occupancy grid; a
   chord may not stray farther from the reference path than its two ends (plus a cell),
   so the reference path's corners are kept.

Tracking: the planned waypoints replace the reference path in the observation's path
vectors (nearest point, tangent, lookahead point, computed for the planned polyline),
and the PID controller (``baselines.pid``, without its reactive detour) follows them.

Replanning: an echo (nearer than the target) whose point lies farther than
``unknown_m`` (or the cone's half-width at that range, if larger) from every known
surface marks an unknown obstacle: a vertical post of ``unknown_radius_m`` is added to the
robot's map at the echo point, and the path is replanned from the robot's position, at
most every ``replan_interval_s``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numba
import numpy as np

from baselines.base import register_policy
from baselines.common import Decoded, scenario_reset
from baselines.controller import AvoidanceConfig, GuidedController
from baselines.pid import PIDConfig, PIDPolicy
from sur_gym.parameters import DEFAULT_PARAMS, HULL_RADIUS_M, SURParams
from sur_gym.sensor import SensorConfig


@dataclasses.dataclass(frozen=True)
class ACOConfig:
    """Planner settings (lengths m, times s) and the tracker."""

    cell_m: float = 0.1
    max_cells: int = 25000
    depth_margin_m: float = 1.0  # the grid spans the path's depths +- this
    margin_m: float = 0.15  # hull clearance kept from the known obstacles ...
    bounds_margin_m: float = 0.02  # ... and from walls, floor and surface
    open_margin_m: float = 2.0  # open water: grid margin around the reference path
    ants: int = 24
    iterations: int = 30
    patience: int = 6  # ... fewer if this many in a row found no better path
    alpha: float = 1.0
    beta: float = 2.0
    evaporation: float = 0.2
    path_weight: float = 10.0  # 1/m: weight of the reference-path distance in the cost ...
    heuristic_path_weight: float = 2.0  # ... and in the ants' heuristic
    tau_min: float = 0.05
    tau_max: float = 5.0
    max_steps_factor: float = 4.0  # an ant gives up after this x (straight cells) steps
    seed: int = 0  # the colony's random stream (with the replan count)
    unknown_m: float = 0.25
    unknown_radius_m: float = 0.12
    replan_interval_s: float = 3.0
    tracker: PIDConfig = PIDConfig(avoidance=AvoidanceConfig(watch_moving=False, react=False))


# ----------------------------------------------------------------------------------------
# the static map
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass
class StaticMap:
    """Known obstacles (world frame): spheres and vertical cylinders, and the bounds."""

    lo: np.ndarray  # box lower corner (walls/floor; -inf where open)
    hi: np.ndarray  # box upper corner (the surface z = 0 at least)
    spheres: list[tuple[np.ndarray, float]]
    cylinders: list[tuple[np.ndarray, float, float]]  # centre, radius, half height

    @classmethod
    def from_scenario(cls, scenario) -> StaticMap:
        if scenario.bounds.type == "pool":
            lo = np.asarray(scenario.bounds.min_m, float)
            hi = np.asarray(scenario.bounds.max_m, float)
        else:
            lo, hi = np.full(3, -np.inf), np.array([np.inf, np.inf, 0.0])
        spheres, cylinders = [], []
        for ob in scenario.obstacles:
            if ob.is_moving:
                continue  # not part of the static map
            c = np.asarray(ob.center_m, float)
            if ob.type == "sphere":
                spheres.append((c, float(ob.radius_m)))
            else:
                cylinders.append((c, float(ob.radius_m), 0.5 * float(ob.height_m)))
        return cls(lo, hi, spheres, cylinders)

    def __post_init__(self):
        # the obstacles as arrays for the kernels: spheres [S, 4] (centre, radius),
        # cylinders [C, 5] (centre, radius, half height)
        self._packed = (
            np.array([[*c, r] for c, r in self.spheres], dtype=float).reshape(-1, 4),
            np.array([[*c, r, hh] for c, r, hh in self.cylinders], dtype=float).reshape(-1, 5))

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        return self._packed

    def clearance(self, p: np.ndarray) -> np.ndarray:
        """Distance (m) from points [..., 3] to the nearest known surface."""
        pts = np.ascontiguousarray(np.asarray(p, dtype=float).reshape(-1, 3))
        sph, cyl = self._packed
        out = np.empty(pts.shape[0])
        for k in range(pts.shape[0]):
            out[k] = min(_bounds_clearance(pts[k], self.lo, self.hi),
                         _obstacle_clearance(pts[k], sph, cyl))
        return out.reshape(np.shape(p)[:-1])


@numba.njit(cache=True)
def _bounds_clearance(p, lo, hi) -> float:
    """Distance (m) to the nearest wall, floor or the surface (inf: open)."""
    d = np.inf
    for k in range(3):
        if np.isfinite(lo[k]):
            d = min(d, p[k] - lo[k])
        if np.isfinite(hi[k]):
            d = min(d, hi[k] - p[k])
    return d


@numba.njit(cache=True)
def _obstacle_clearance(p, sph, cyl) -> float:
    """Distance (m) to the nearest known obstacle surface (negative inside)."""
    d = np.inf
    for k in range(sph.shape[0]):
        d = min(d, np.sqrt((p[0] - sph[k, 0]) ** 2 + (p[1] - sph[k, 1]) ** 2
                           + (p[2] - sph[k, 2]) ** 2) - sph[k, 3])
    for k in range(cyl.shape[0]):
        dr = np.hypot(p[0] - cyl[k, 0], p[1] - cyl[k, 1]) - cyl[k, 3]
        dz = abs(p[2] - cyl[k, 2]) - cyl[k, 4]
        if dr <= 0 and dz <= 0:
            d = min(d, max(dr, dz))
        else:
            d = min(d, np.hypot(max(dr, 0.0), max(dz, 0.0)))
    return d


@numba.njit(cache=True)
def _point_free(p, lo, hi, sph, cyl, margin, bounds_margin) -> bool:
    """A hull centred at p is clear of the known map by the margins."""
    return (_obstacle_clearance(p, sph, cyl) - HULL_RADIUS_M >= margin - 1e-6
            and _bounds_clearance(p, lo, hi) - HULL_RADIUS_M >= bounds_margin - 1e-6)


@numba.njit(cache=True)
def _project(p, path, cum):
    """Distance from point p to the polyline and the arc length of its nearest point."""
    best2, arc = np.inf, 0.0
    for k in range(path.shape[0] - 1):
        ax, ay, az = path[k, 0], path[k, 1], path[k, 2]
        bx, by, bz = path[k + 1, 0] - ax, path[k + 1, 1] - ay, path[k + 1, 2] - az
        l2 = max(bx * bx + by * by + bz * bz, 1e-12)
        s = min(max(((p[0] - ax) * bx + (p[1] - ay) * by + (p[2] - az) * bz) / l2, 0.0), 1.0)
        d2 = (p[0] - ax - s * bx) ** 2 + (p[1] - ay - s * by) ** 2 + (p[2] - az - s * bz) ** 2
        if d2 < best2:
            best2, arc = d2, cum[k] + s * np.sqrt(l2)
    return np.sqrt(best2), arc


@numba.njit(cache=True)
def _grid_cells(lo, cell, shape, path, cum, map_lo, map_hi, sph, cyl, margin, bounds_margin,
                free, path_dist, arc):
    """Occupancy and the projection on the reference path of every cell centre."""
    p = np.empty(3)
    for i in range(shape[0]):
        for j in range(shape[1]):
            for k in range(shape[2]):
                c = (i * shape[1] + j) * shape[2] + k
                p[0] = lo[0] + (i + 0.5) * cell
                p[1] = lo[1] + (j + 0.5) * cell
                p[2] = lo[2] + (k + 0.5) * cell
                free[c] = _point_free(p, map_lo, map_hi, sph, cyl, margin, bounds_margin)
                path_dist[c], arc[c] = _project(p, path, cum)


def _cumulative(path: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])


class Grid:
    """Occupancy grid of a static map around a reference path."""

    def __init__(self, smap: StaticMap, path: np.ndarray, cfg: ACOConfig):
        margin = cfg.open_margin_m
        lo = np.where(np.isfinite(smap.lo), smap.lo, path.min(axis=0) - margin)
        hi = np.where(np.isfinite(smap.hi), smap.hi, path.max(axis=0) + margin)
        hi[2] = min(hi[2], 0.0) if np.isfinite(smap.hi[2]) else hi[2]
        # vertically the path's depths +- depth_margin_m are enough (a deep pool's lower
        # water would only coarsen the cells)
        lo[2] = max(lo[2], path[:, 2].min() - cfg.depth_margin_m)
        hi[2] = min(hi[2], path[:, 2].max() + cfg.depth_margin_m)
        size = hi - lo
        cell = max(cfg.cell_m, float(np.prod(size) / cfg.max_cells) ** (1.0 / 3.0))
        self.cell = cell
        self.lo = lo
        self.shape = tuple(int(max(1, math.floor(s / cell))) for s in size)
        self.smap = smap
        self.sph, self.cyl = smap.packed()
        self.margin = cfg.margin_m
        self.bounds_margin = cfg.bounds_margin_m
        self.path = np.ascontiguousarray(path, dtype=float)
        self.cum = _cumulative(self.path)
        n = int(np.prod(self.shape))
        self.free = np.zeros(n, dtype=bool)
        self.path_dist = np.zeros(n)
        arc = np.zeros(n)
        _grid_cells(lo, cell, np.array(self.shape, dtype=np.int64), self.path, self.cum,
                    smap.lo, smap.hi, self.sph, self.cyl, self.margin, self.bounds_margin,
                    self.free, self.path_dist, arc)
        # arc length still to go along the reference path, from each cell
        self.to_go = self.cum[-1] - arc
        # the ants' heuristic (cells), which a post added to the map does not change
        self.h = (self.to_go + cfg.heuristic_path_weight * self.path_dist) / cell

    def with_post(self, centre: np.ndarray, radius_m: float, height_m: float) -> Grid:
        """A copy of the grid (sharing everything but the occupancy) with a vertical
        post added to its map: the cells it blocks are no longer free."""
        out = copy.copy(self)
        out.smap = dataclasses.replace(self.smap, cylinders=[*self.smap.cylinders,
                                                            (centre, radius_m, height_m / 2)])
        out.sph, out.cyl = out.smap.packed()
        out.free = self.free.copy()
        _block_post(out.free, self.lo, self.cell, np.array(self.shape, dtype=np.int64),
                    np.asarray(centre, dtype=float), radius_m, height_m / 2, self.margin)
        return out

    def centre(self, c: int) -> np.ndarray:
        i, j, k = np.unravel_index(c, self.shape)
        return self.lo + (np.array([i, j, k]) + 0.5) * self.cell

    def cell_of(self, p: np.ndarray) -> int:
        """The free cell nearest to point p."""
        return int(_nearest_free_cell(np.asarray(p, dtype=float), self.lo, self.cell,
                                      np.array(self.shape, dtype=np.int64), self.free))

    def line_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        return bool(_line_free(np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                               0.5 * self.cell, self.smap.lo, self.smap.hi, self.sph,
                               self.cyl, self.margin, self.bounds_margin))


@numba.njit(cache=True)
def _nearest_free_cell(p, lo, cell, shape, free) -> int:
    best, best_d = 0, np.inf
    for c in range(free.shape[0]):
        i = c // (shape[1] * shape[2])
        j = (c // shape[2]) % shape[1]
        k = c % shape[2]
        d = np.sqrt((lo[0] + (i + 0.5) * cell - p[0]) ** 2 + (lo[1] + (j + 0.5) * cell - p[1]) ** 2
                    + (lo[2] + (k + 0.5) * cell - p[2]) ** 2) + (0.0 if free[c] else 1e6)
        if d < best_d:
            best, best_d = c, d
    return best


@numba.njit(cache=True)
def _line_free(a, b, step, lo, hi, sph, cyl, margin, bounds_margin) -> bool:
    """Every point of the segment ab (sampled at ``step``) is free."""
    length = np.sqrt(((b - a) ** 2).sum())
    n = int(np.ceil(length / step)) + 1
    for m in range(n):
        t = m / (n - 1) if n > 1 else 0.0
        if not _point_free(a + t * (b - a), lo, hi, sph, cyl, margin, bounds_margin):
            return False
    return True


@numba.njit(cache=True)
def _block_post(free, lo, cell, shape, centre, radius, half_height, margin):
    """Cells whose hull would come nearer than ``margin`` to the post become blocked."""
    p = np.empty(3)
    for c in range(free.shape[0]):
        if not free[c]:
            continue
        p[0] = lo[0] + (c // (shape[1] * shape[2]) + 0.5) * cell
        p[1] = lo[1] + ((c // shape[2]) % shape[1] + 0.5) * cell
        p[2] = lo[2] + (c % shape[2] + 0.5) * cell
        dr = np.hypot(p[0] - centre[0], p[1] - centre[1]) - radius
        dz = abs(p[2] - centre[2]) - half_height
        gap = max(dr, dz) if dr <= 0 and dz <= 0 else np.hypot(max(dr, 0.0), max(dz, 0.0))
        if gap - HULL_RADIUS_M < margin - 1e-6:  # the rule of _point_free
            free[c] = False


@numba.njit(cache=True)
def _colony(free, h, path_dist, shape, cell, start, goal, ants, iterations, patience, alpha,
            beta, evaporation, path_weight, tau_min, tau_max, max_steps, rng):
    """The ant colony of the module docstring: the next cell is drawn with probability
    ~ tau^alpha exp(beta x the decrease of h, in cells, clipped to +-5), which favours each
    step of progress along the reference path; the best ant's cells (empty: none
    arrived). The colony stops early when ``patience`` iterations in a row have not
    improved on the best path (it has converged)."""
    n_cells = free.shape[0]
    # exp(beta (h_here - h_next)) = e[here] / e[next]: one exp per cell, not per step
    e = np.exp(beta * (h - 0.5 * (h.min() + h.max())))
    eta_lo, eta_hi = np.exp(-5.0 * beta), np.exp(5.0 * beta)
    tau = np.ones(n_cells)
    visited = np.zeros(n_cells, dtype=np.bool_)
    trails = np.empty((ants, max_steps + 1), dtype=np.int64)
    lengths = np.zeros(ants)
    counts = np.zeros(ants, dtype=np.int64)
    arrived = np.zeros(ants, dtype=np.bool_)
    cand = np.empty(26, dtype=np.int64)
    cand_len = np.empty(26)
    weight = np.empty(26)
    best = np.empty(0, dtype=np.int64)
    best_cost = np.inf
    sy, sz = shape[1] * shape[2], shape[2]
    stale = 0
    for _ in range(iterations):
        improved = False
        for a in range(ants):
            pos = start
            trails[a, 0] = pos
            counts[a] = 1
            lengths[a] = 0.0
            arrived[a] = False
            visited[pos] = True
            for _step in range(max_steps):
                i, j, k = pos // sy, (pos // sz) % shape[1], pos % sz
                m, total = 0, 0.0
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        for dk in range(-1, 2):
                            ii, jj, kk = i + di, j + dj, k + dk
                            if not (0 <= ii < shape[0] and 0 <= jj < shape[1]
                                    and 0 <= kk < shape[2]):
                                continue
                            nb = ii * sy + jj * sz + kk
                            if nb == pos or not free[nb] or visited[nb]:
                                continue
                            eta = min(max(e[pos] / e[nb], eta_lo), eta_hi)
                            w = (tau[nb] if alpha == 1.0 else tau[nb] ** alpha) * eta
                            cand[m] = nb
                            cand_len[m] = cell * np.sqrt(di * di + dj * dj + dk * dk)
                            weight[m] = w
                            total += w
                            m += 1
                if m == 0 or total <= 0.0:
                    break  # stuck
                u = rng.random() * total
                choice, acc = m - 1, 0.0
                for q in range(m):
                    acc += weight[q]
                    if acc >= u:
                        choice = q
                        break
                pos = cand[choice]
                lengths[a] += cand_len[choice]
                visited[pos] = True
                trails[a, counts[a]] = pos
                counts[a] += 1
                if pos == goal:
                    arrived[a] = True
                    break
            for q in range(counts[a]):  # clear this ant's visits
                visited[trails[a, q]] = False
        for c in range(n_cells):
            tau[c] *= 1.0 - evaporation
        for a in range(ants):
            if not arrived[a]:
                continue
            mean_dist = 0.0
            for q in range(counts[a]):
                mean_dist += path_dist[trails[a, q]]
            mean_dist /= counts[a]
            cost = lengths[a] * (1.0 + path_weight * mean_dist)
            for q in range(counts[a]):
                tau[trails[a, q]] += 1.0 / cost
            if cost < best_cost:
                best_cost = cost
                best = trails[a, :counts[a]].copy()
                improved = True
        stale = 0 if improved else stale + 1
        if best.shape[0] and stale >= patience:
            break
        for q in range(best.shape[0]):  # the elitist ant
            tau[best[q]] += 1.0 / best_cost
        for c in range(n_cells):
            tau[c] = min(max(tau[c], tau_min), tau_max)
    return best


def plan_aco(grid: Grid, start: np.ndarray, goal: np.ndarray, ref: np.ndarray,
             cfg: ACOConfig, rng: np.random.Generator) -> np.ndarray | None:
    """Ant-colony path from ``start`` to ``goal`` (world points) near the reference path
    ``ref``; waypoints [W, 3] or None if no ant arrived. ``rng`` seeds the colony."""
    s, g = grid.cell_of(start), grid.cell_of(goal)
    straight = np.linalg.norm(grid.centre(g) - grid.centre(s)) / grid.cell
    cells = _colony(grid.free, grid.h, grid.path_dist, np.array(grid.shape, dtype=np.int64),
                    grid.cell, s, g, cfg.ants, cfg.iterations, cfg.patience, float(cfg.alpha),
                    cfg.beta,
                    cfg.evaporation, cfg.path_weight, cfg.tau_min, cfg.tau_max,
                    int(cfg.max_steps_factor * (straight + 10)), rng)
    if cells.shape[0] == 0:
        return None
    pts = np.array([np.asarray(start, float)] + [grid.centre(c) for c in cells[1:-1]]
                   + [np.asarray(goal, float)])
    ref = np.ascontiguousarray(ref, dtype=float)
    keep = _shortcut(pts, ref, _cumulative(ref), grid.cell, grid.smap.lo, grid.smap.hi,
                     grid.sph, grid.cyl, grid.margin, grid.bounds_margin)
    return pts[keep]


@numba.njit(cache=True)
def _shortcut(pts, ref, cum, cell, lo, hi, sph, cyl, margin, bounds_margin):
    """Indices of a greedy line-of-sight shortening of a cell path (keeps the endpoints):
    a chord replaces the cells it skips if it is free and strays from the reference path
    no farther than its two ends (plus one cell), so that corners of the reference path
    are kept and only the grid's staircase is removed."""
    n = pts.shape[0]
    dist = np.empty(n)
    for q in range(n):
        dist[q] = _project(pts[q], ref, cum)[0]
    out = [0]
    i = 0
    while i < n - 1:
        j = n - 1
        while j > i + 1:
            near = True
            for m in range(8):
                chord = pts[i] + (m / 7.0) * (pts[j] - pts[i])
                if _project(chord, ref, cum)[0] > max(dist[i], dist[j]) + cell:
                    near = False
                    break
            if near and _line_free(pts[i], pts[j], 0.5 * cell, lo, hi, sph, cyl, margin,
                                   bounds_margin):
                break
            j -= 1
        out.append(j)
        i = j
    return np.array(out, dtype=np.int64)


# ----------------------------------------------------------------------------------------
# path vectors of a planned polyline (what the tracker sees instead of the reference)
# ----------------------------------------------------------------------------------------
def polyline_vectors(paths: np.ndarray, counts: np.ndarray, pos: np.ndarray, seg: np.ndarray,
                     lookahead_m: float) -> tuple[np.ndarray, ...]:
    """For padded polylines [n, W, 3] (target-fixed frame) with ``counts`` [n] points and
    a forward-only segment index ``seg`` [n]: robot -> nearest point, unit tangent and
    robot -> point ``lookahead_m`` further along (all [n, 3]) and the new ``seg``."""
    n, w, _ = paths.shape
    a, b = paths[:, :-1], paths[:, 1:]
    ab = b - a
    l2 = np.maximum((ab * ab).sum(2), 1e-12)
    s = np.clip(np.einsum("nki,nki->nk", pos[:, None] - a, ab) / l2, 0.0, 1.0)
    close = a + s[..., None] * ab
    d = np.linalg.norm(close - pos[:, None], axis=2)
    k = np.arange(w - 1)[None]
    valid = (k < counts[:, None] - 1) & (k >= seg[:, None]) & (k <= seg[:, None] + 3)
    d = np.where(valid, d, np.inf)
    best = np.argmin(d, axis=1)
    rows = np.arange(n)
    nearest = close[rows, best]
    seg_len = np.sqrt(l2)
    tangent = ab[rows, best] / seg_len[rows, best, None]
    cum = np.concatenate([np.zeros((n, 1)), np.cumsum(np.where(k < counts[:, None] - 1,
                                                                seg_len, 0.0), axis=1)], axis=1)
    s_near = cum[rows, best] + s[rows, best] * seg_len[rows, best]
    s_look = np.minimum(s_near + lookahead_m, cum[rows, counts - 1])
    j = np.clip((cum[:, 1:] < s_look[:, None]).sum(axis=1), 0, w - 2)
    j = np.minimum(j, counts - 2)
    f = np.clip((s_look - cum[rows, j]) / np.maximum(seg_len[rows, j], 1e-12), 0.0, 1.0)
    look = a[rows, j] + f[:, None] * ab[rows, j]
    return nearest - pos, tangent, look - pos, best


# ----------------------------------------------------------------------------------------
# the policy
# ----------------------------------------------------------------------------------------
class ACOPolicy(GuidedController):
    """Ant-colony planner on the static map + PID tracking of the planned path."""

    name = "aco"
    needs_scenarios = True
    privileged = True  # it plans on the scenario's true static map
    version = "1"

    def __init__(self, config: ACOConfig = ACOConfig(), sensor: SensorConfig | None = None,
                 params: SURParams = DEFAULT_PARAMS, dt_s: float = 0.1):
        tr = config.tracker
        super().__init__(tr.guidance, tr.avoidance, sensor, params, dt_s)
        self.cfg = config
        self.tracker = PIDPolicy(tr, sensor, params, dt_s)
        self.maps: list[StaticMap | None] = []
        self.grids: list[Grid | None] = []
        self.targets = np.zeros((0, 3))
        self.refs: list[np.ndarray] = []
        self.plans = np.zeros((0, 2, 3))
        self.counts = np.zeros(0, dtype=int)
        self.seg = np.zeros(0, dtype=int)
        self.clock = np.zeros(0)
        self.last_plan = np.zeros(0)
        self.replans = np.zeros(0, dtype=int)
        self._cache: dict = {}

    # ----- episode management ------------------------------------------------------------
    def reset(self, obs: np.ndarray, infos: Sequence[dict[str, Any]] | None = None,
              scenarios: Sequence[Any] | None = None, mask: np.ndarray | None = None) -> None:
        arr, m = scenario_reset(self, obs, scenarios, mask, self.n,
                                "the planner reads their static maps")
        super().reset(arr, infos, scenarios, m)
        self.tracker.reset(arr, infos, scenarios, m)

    def _resize_state(self, n: int) -> None:
        self.maps = [None] * n
        self.grids = [None] * n
        self.refs = [np.zeros((2, 3))] * n
        self.targets = np.zeros((n, 3))
        self.plans = np.zeros((n, 2, 3))
        self.counts = np.full(n, 2)
        self.seg = np.zeros(n, dtype=int)
        self.clock = np.zeros(n)
        self.last_plan = np.zeros(n)
        self.replans = np.zeros(n, dtype=int)

    def _reset_robots(self, mask, dec: Decoded, scenarios) -> None:
        for i in np.flatnonzero(mask):
            scen = scenarios[i]
            j = self._robot_index(scen, dec, i)
            ref = scen.path_array(j)
            self.refs[i] = ref
            self.targets[i] = ref[-1]
            self.maps[i] = StaticMap.from_scenario(scen)
            self.clock[i] = 0.0
            self.last_plan[i] = 0.0
            self.replans[i] = 0
            # identical planning problems (same static map, path and start) share one
            # grid and one colony run: the plan is a function of the problem and the seed
            start = self.targets[i] + dec.pos[i]
            key = (scen.model_dump_json(), j, tuple(np.round(start, 3)))
            if key not in self._cache:
                self.grids[i] = Grid(self.maps[i], ref, self.cfg)
                self._plan(i, start)
                if len(self._cache) >= 64:
                    self._cache.pop(next(iter(self._cache)))
                self._cache[key] = (self.grids[i], self.plans[i, : self.counts[i]].copy())
            grid, plan = self._cache[key]
            self.grids[i] = grid
            self._store_plan(i, plan)

    @staticmethod
    def _robot_index(scen, dec: Decoded, i: int) -> int:
        """Which of the scenario's robots this one is: the one whose target is where the
        observation says the target is (relative to the start)."""
        if scen.n_robots == 1:
            return 0
        here = [np.asarray(scen.robot_start(j)) - scen.target(j) for j in range(scen.n_robots)]
        return int(np.argmin([np.linalg.norm(h - dec.pos[i]) for h in here]))

    def _plan(self, i: int, start_world: np.ndarray) -> None:
        rng = np.random.default_rng([self.cfg.seed, int(self.replans[i])])
        pts = plan_aco(self.grids[i], start_world, self.targets[i], self.refs[i], self.cfg,
                       rng)
        if pts is None:  # no way found on the map: follow the reference path
            pts = self.refs[i]
        self._store_plan(i, pts - self.targets[i])

    def _store_plan(self, i: int, rel: np.ndarray) -> None:
        """Set robot i's planned polyline (target-fixed frame)."""
        w = len(rel)
        if w > self.plans.shape[1]:
            grown = np.repeat(self.plans[:, -1:, :], w, axis=1)
            grown[:, : self.plans.shape[1]] = self.plans
            self.plans = grown
        self.plans[i] = rel[-1]
        self.plans[i, :w] = rel
        self.counts[i] = w
        self.seg[i] = 0

    # ----- acting ----------------------------------------------------------------------
    def _act(self, dec: Decoded) -> np.ndarray:
        self._replan_if_needed(dec)
        self.clock += self.dt
        cross, tangent, look, self.seg = polyline_vectors(
            self.plans, self.counts, dec.pos, self.seg, self.guidance.env_lookahead_m)
        tracked = dataclasses.replace(dec, cross_w=cross, tangent_w=tangent, look_w=look)
        return self.tracker._act(tracked)

    def _replan_if_needed(self, dec: Decoded) -> None:
        cfg, geo = self.cfg, self.geometry
        reading = dec.ranges_m[:, 0]
        mount = dec.pos + np.einsum("nij,j->ni", dec.rot, geo["mount_b"])
        beam = dec.rot[:, :, 0]
        target_dist = np.linalg.norm(dec.target_w - (mount - dec.pos), axis=1)
        echo = (reading < geo["max_range"] - 1e-3) & (reading < target_dist)
        due = echo & (self.clock - self.last_plan >= cfg.replan_interval_s)
        for i in np.flatnonzero(due):
            point = mount[i] + reading[i] * beam[i] + self.targets[i]  # world frame
            gap = float(self.maps[i].clearance(point[None])[0])
            tol = max(cfg.unknown_m, reading[i] * math.tan(geo["half_angle"]))
            if gap <= tol:
                continue  # explained by the map
            # a vertical post 2 m tall at the echo point; the plan is redone only if the
            # post stands in the way of what is left of it
            self.grids[i] = self.grids[i].with_post(point, cfg.unknown_radius_m, 2.0)
            self.maps[i] = self.grids[i].smap
            self.last_plan[i] = self.clock[i]
            left = self.plans[i, self.seg[i]:self.counts[i]] + self.targets[i]
            reach = cfg.unknown_radius_m + HULL_RADIUS_M + cfg.margin_m
            if _horizontal_distance(point, left) < reach:
                self.replans[i] += 1
                self._plan(i, dec.pos[i] + self.targets[i])


def _horizontal_distance(point: np.ndarray, polyline: np.ndarray) -> float:
    """Horizontal distance (m) from a point to a polyline [W, 3] (a single point: to it)."""
    if len(polyline) < 2:
        return float(np.hypot(*(point[:2] - polyline[0, :2]))) if len(polyline) else np.inf
    a, b = polyline[:-1, :2], polyline[1:, :2]
    ab = b - a
    t = np.clip(((point[:2] - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0.0, 1.0)
    return float(np.hypot(*(a + t[:, None] * ab - point[:2]).T).min())


register_policy("aco", ACOPolicy)
