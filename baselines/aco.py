"""ACO: ant-colony path planning on a 3-D grid + PID tracking (the paper's comparison [1]).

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

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.base import register_policy
from baselines.common import Decoded, reset_mask
from baselines.controller import AvoidanceConfig, GuidedController
from baselines.pid import PIDConfig, PIDPolicy
from sur_gym.parameters import DEFAULT_PARAMS, HULL_RADIUS_M, SURParams
from sur_gym.sensor import SensorConfig

_NEIGHBOURS = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                        if (i, j, k) != (0, 0, 0)])


@dataclasses.dataclass(frozen=True)
class ACOConfig:
    """Planner settings (lengths m, times s) and the tracker."""

    cell_m: float = 0.1
    max_cells: int = 40000
    margin_m: float = 0.15  # hull clearance kept from the known obstacles ...
    bounds_margin_m: float = 0.02  # ... and from walls, floor and surface
    open_margin_m: float = 2.0  # open water: grid margin around the reference path
    ants: int = 24
    iterations: int = 30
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

    def clearance(self, p: np.ndarray) -> np.ndarray:
        """Distance (m) from points [..., 3] to the nearest known surface."""
        return np.minimum(self.bounds_clearance(p), self.obstacle_clearance(p))

    def bounds_clearance(self, p: np.ndarray) -> np.ndarray:
        """Distance (m) to the nearest wall, floor or the surface."""
        d = np.full(p.shape[:-1], np.inf)
        for k in range(3):
            if math.isfinite(self.lo[k]):
                d = np.minimum(d, p[..., k] - self.lo[k])
            if math.isfinite(self.hi[k]):
                d = np.minimum(d, self.hi[k] - p[..., k])
        return d

    def obstacle_clearance(self, p: np.ndarray) -> np.ndarray:
        """Distance (m) to the nearest known obstacle surface."""
        d = np.full(p.shape[:-1], np.inf)
        for c, r in self.spheres:
            d = np.minimum(d, np.linalg.norm(p - c, axis=-1) - r)
        for c, r, hh in self.cylinders:
            dr = np.hypot(p[..., 0] - c[0], p[..., 1] - c[1]) - r
            dz = np.abs(p[..., 2] - c[2]) - hh
            inside = (dr <= 0) & (dz <= 0)
            d = np.minimum(d, np.where(inside, np.maximum(dr, dz),
                                       np.hypot(np.maximum(dr, 0), np.maximum(dz, 0))))
        return d


# ----------------------------------------------------------------------------------------
# the planner
# ----------------------------------------------------------------------------------------
def _project(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of points [P, 3] to a polyline and the arc length of their nearest
    polyline point."""
    a, b = path[:-1], path[1:]
    ab = b - a
    l2 = np.maximum((ab * ab).sum(1), 1e-12)
    cum = np.concatenate([[0.0], np.cumsum(np.sqrt(l2))])
    best = np.full(points.shape[0], np.inf)
    arc = np.zeros(points.shape[0])
    for k in range(len(a)):
        s = np.clip(((points - a[k]) @ ab[k]) / l2[k], 0.0, 1.0)
        d = np.linalg.norm(points - (a[k] + s[:, None] * ab[k]), axis=1)
        better = d < best
        best = np.where(better, d, best)
        arc = np.where(better, cum[k] + s * np.sqrt(l2[k]), arc)
    return best, arc


def _dist_to_polyline(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    return _project(points, path)[0]


class Grid:
    """Occupancy grid of a static map around a reference path."""

    def __init__(self, smap: StaticMap, path: np.ndarray, cfg: ACOConfig):
        margin = cfg.open_margin_m
        lo = np.where(np.isfinite(smap.lo), smap.lo, path.min(axis=0) - margin)
        hi = np.where(np.isfinite(smap.hi), smap.hi, path.max(axis=0) + margin)
        hi[2] = min(hi[2], 0.0) if np.isfinite(smap.hi[2]) else hi[2]
        size = hi - lo
        cell = max(cfg.cell_m, float(np.prod(size) / cfg.max_cells) ** (1.0 / 3.0))
        self.cell = cell
        self.lo = lo
        self.shape = tuple(int(max(1, math.floor(s / cell))) for s in size)
        idx = np.indices(self.shape).reshape(3, -1).T
        self.centres = lo + (idx + 0.5) * cell
        self.smap = smap
        self.margin = cfg.margin_m
        self.bounds_margin = cfg.bounds_margin_m
        self.free = self._free(self.centres)
        self.path_dist, arc = _project(self.centres, path)
        # arc length still to go along the reference path, from each cell
        self.to_go = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) - arc
        # neighbour table [C, 26] (-1: outside or blocked)
        nb = idx[:, None, :] + _NEIGHBOURS[None]
        inside = np.all((nb >= 0) & (nb < np.array(self.shape)), axis=2)
        flat = np.ravel_multi_index(np.clip(nb, 0, np.array(self.shape) - 1).transpose(2, 0, 1),
                                    self.shape)
        ok = inside & self.free[flat]
        self.neigh = np.where(ok, flat, -1)
        self.step_len = np.linalg.norm(_NEIGHBOURS, axis=1) * cell

    def cell_of(self, p: np.ndarray) -> int:
        """The free cell nearest to point p."""
        d = np.linalg.norm(self.centres - p, axis=1) + np.where(self.free, 0.0, 1e6)
        return int(np.argmin(d))

    def _free(self, pts: np.ndarray) -> np.ndarray:
        """Hull centred at the points clear of the known map by the margins."""
        return ((self.smap.obstacle_clearance(pts) - HULL_RADIUS_M >= self.margin - 1e-6)
                & (self.smap.bounds_clearance(pts) - HULL_RADIUS_M >= self.bounds_margin - 1e-6))

    def line_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        n = int(np.ceil(np.linalg.norm(b - a) / (0.5 * self.cell))) + 1
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        return bool(np.all(self._free(pts)))


def plan_aco(grid: Grid, start: np.ndarray, goal: np.ndarray, ref: np.ndarray,
             cfg: ACOConfig, rng: np.random.Generator) -> np.ndarray | None:
    """Ant-colony path from ``start`` to ``goal`` (world points) near the reference path
    ``ref``; waypoints [W, 3] or None if no ant arrived."""
    s, g = grid.cell_of(start), grid.cell_of(goal)
    c = grid.centres
    n_cells = c.shape[0]
    h = (grid.to_go + cfg.heuristic_path_weight * grid.path_dist) / grid.cell
    tau = np.ones(n_cells)
    max_steps = int(cfg.max_steps_factor * (np.linalg.norm(c[g] - c[s]) / grid.cell + 10))
    best_cells, best_cost = None, np.inf
    a = cfg.ants
    for _ in range(cfg.iterations):
        pos = np.full(a, s)
        visited = np.zeros((a, n_cells), dtype=bool)
        visited[:, s] = True
        trail = [pos.copy()]
        alive = np.ones(a, dtype=bool)
        arrived = np.zeros(a, dtype=bool)
        length = np.zeros(a)
        for _step in range(max_steps):
            nb = grid.neigh[pos]  # [A, 26]
            ok = (nb >= 0) & alive[:, None] & ~arrived[:, None]
            ok &= ~visited[np.arange(a)[:, None], np.maximum(nb, 0)]
            # heuristic: exp(-beta x (the increase of h in cells)) rewards each step's
            # progress along the reference path
            gain = h[pos][:, None] - h[np.maximum(nb, 0)]
            w = np.where(ok, tau[np.maximum(nb, 0)] ** cfg.alpha
                         * np.exp(cfg.beta * np.clip(gain, -5.0, 5.0)), 0.0)
            total = w.sum(axis=1)
            stuck = alive & ~arrived & (total <= 0)
            alive &= ~stuck
            moving = alive & ~arrived
            if not moving.any():
                break
            u = rng.random(a) * np.where(total > 0, total, 1.0)
            choice = np.argmax(np.cumsum(w, axis=1) >= u[:, None], axis=1)
            new = np.where(moving, nb[np.arange(a), choice], pos)
            length += np.where(moving, grid.step_len[choice], 0.0)
            pos = new
            visited[np.arange(a)[moving], pos[moving]] = True
            trail.append(pos.copy())
            arrived |= moving & (pos == g)
        cells = np.stack(trail, axis=1)  # [A, T]
        tau *= 1.0 - cfg.evaporation
        for k in np.flatnonzero(arrived):
            path_k = cells[k][: np.argmax(cells[k] == g) + 1]
            cost = length[k] * (1.0 + cfg.path_weight * grid.path_dist[path_k].mean())
            tau[path_k] += 1.0 / cost
            if cost < best_cost:
                best_cost, best_cells = cost, path_k
        if best_cells is not None:
            tau[best_cells] += 1.0 / best_cost  # elitist ant
        tau = np.clip(tau, cfg.tau_min, cfg.tau_max)
    if best_cells is None:
        return None
    pts = [np.asarray(start, float)] + [c[k] for k in best_cells[1:-1]] + [np.asarray(goal, float)]
    return _shortcut(grid, np.array(pts), ref)


def _shortcut(grid: Grid, pts: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Greedy line-of-sight shortening of a cell path (keeps the endpoints): a chord
    replaces the cells it skips if it is free and strays from the reference path no
    farther than its two ends (plus one cell), so that corners of the reference path are
    kept and only the grid's staircase is removed."""
    dist = _dist_to_polyline(pts, ref)
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1:
            chord = pts[i] + np.linspace(0, 1, 8)[:, None] * (pts[j] - pts[i])
            near = _dist_to_polyline(chord, ref).max() <= max(dist[i], dist[j]) + grid.cell
            if near and grid.line_free(pts[i], pts[j]):
                break
            j -= 1
        out.append(pts[j])
        i = j
    return np.array(out)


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
        arr = self.check_obs(obs)
        n = arr.shape[0]
        if scenarios is None or len(scenarios) != n:
            raise ValueError(f"{self.name}: reset needs the scenario of each of the {n} robots "
                             "(the planner reads their static maps)")
        m = reset_mask(mask, n) if n == self.n else np.ones(n, dtype=bool)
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
            self.maps[i].cylinders.append((point, cfg.unknown_radius_m, 1.0))
            self.grids[i] = Grid(self.maps[i], self.refs[i], cfg)
            self.replans[i] += 1
            self.last_plan[i] = self.clock[i]
            self._plan(i, dec.pos[i] + self.targets[i])


register_policy("aco", ACOPolicy)
