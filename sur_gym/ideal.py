"""The ideal avoidance trajectory of a scenario, and the smallest maximum error a hull can reach.

One file on purpose (over 500 lines): one geometric construction (the shortest path that
keeps a clearance, and the cross-section bound that shares its obstacle geometry).

The paper measures its controllers against an "ideal trajectory", the reference path
deformed to go around the obstacles (Sect. 6, Fig. 18b). Declared here, per robot:

    the shortest path through the reference waypoints, in order, on which the hull centre
    keeps :data:`IDEAL_CLEARANCE_M` (hull radius + :data:`IDEAL_MARGIN_M`) from the surface
    of every *static* obstacle and the hull radius from the pool walls, the floor and the
    water surface.

- **Waypoints.** The path passes through every reference waypoint. The start and the
  target always keep the clearance (validation keeps them ``OBSTACLE_CLEARANCE_M`` =
  :data:`IDEAL_MARGIN_M` clear); a waypoint between them that does not is moved to the
  nearest point that does (pushed out along the obstacle's normal), so that the ideal path
  keeps the reference's shape (the procedural generator puts obstacles on corners).
  Between two waypoints (a *leg*) the path is the straight reference if that keeps the
  clearance, otherwise the shortest detour.
- **Detour classes.** A leg blocked by obstacles can be passed on several sides. Each
  blocking obstacle is tried on 8 sides (left, right, over, under and the diagonals, in the
  plane across the leg); sides that need a push more than :data:`SIDE_COST_RATIO` times the
  cheapest are dropped. Each side combination gives one locally shortest path; other
  obstacles are passed on whichever side the path meets them.
- **Ties.** A post centred on the path has two mirror-image shortest detours, a sphere
  centred on it a whole ring of them. Every detour no longer than the shortest by
  :data:`TIE_FRACTION` of the shortest one's extra length (or 1 mm) is ideal too, and the
  distance to the ideal trajectory is the distance to the nearest of them
  (:meth:`IdealPath.distance_m`), so a controller is not penalised for the side it picks.
  The ring around a sphere is represented by 8 of its members (45 degrees apart).
- **Movers** (and, for a multi-robot scenario, the other robots) are ignored: the ideal
  path is a property of the layout; a robot that swerves for a mover counts that swerve
  as error, over the whole episode.

Construction, per leg. Blocking obstacles are found exactly (the clearance along a
segment is convex, minimised by golden section). Each candidate starts as the reference
pushed out of the blocking obstacles on its sides and relaxes to the discrete shortest
path: the energy ``sum |p[i+1] - p[i]|^2`` over the vertices, whose constrained minimisers
are shortest paths traced at constant speed, minimised by accelerated projected gradient
(FISTA with adaptive restart; projection = push each vertex out to the clearance along the
obstacle's outward normal and clip to the box), coarse to fine (vertex spacing 8 cm to
1 cm, doubling the vertices). Candidates that stay infeasible are dropped, duplicates
(1 cm apart everywhere) merged. The result is simplified (collinear vertices dropped,
0.1 mm tolerance).

Accuracy (checked in the tests against tangent-arc-tangent paths around a post, over a
mound and around a sphere): the length to about 0.02 mm, every vertex at the clearance or
beyond it within 1e-6 m, chords inside it by at most 0.1 mm (the simplification
tolerance). If some leg has no detour that keeps the clearance (a layout with no
passage), the ideal path is incomplete: a warning, and its distances are NaN.

:func:`min_max_error_m` is what no hull can beat: a lower bound on ``max_error_m`` (the
largest distance from the reference) of any collision-free run, from cross-sections. A run
whose error stays below eps passes every plane across the reference through a free point
(hull radius clear of the static obstacles, inside the bounds) within eps of the
reference point it crosses, as long as that plane cuts the eps-tube around the reference
cleanly; so eps is at least the largest, over the planes that do, of the distance from the
reference point to the nearest free point in the plane. For an obstacle on a straight
stretch of the path this is exact: a post of radius a centred on the path needs hull
radius + a (Table 3's post: 0.32 m), one offset by d needs hull radius + a - d.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
import weakref
from typing import Any

import numba
import numpy as np

from sur_gym.obstacles import (
    KIND_SPHERE,
    O_HALF_HEIGHT,
    O_KIND,
    O_Q,
    O_RADIUS,
    OBSTACLE_FIELDS,
    pack_obstacle,
    surface_distance,
)
from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.path import distance_to_polyline
from sur_gym.scenarios.geometry import polyline_length_m
from sur_gym.scenarios.schema import OBSTACLE_CLEARANCE_M

#: Margin beyond the hull radius that the ideal path keeps from static obstacles: the
#: clearance validation guarantees at every start and target, so both ends always keep it.
IDEAL_MARGIN_M = OBSTACLE_CLEARANCE_M
#: Hull-centre to obstacle-surface distance on the ideal path.
IDEAL_CLEARANCE_M = HULL_RADIUS_M + IDEAL_MARGIN_M
#: A detour this fraction of the shortest one's extra length (or 1 mm) longer is a tie.
TIE_FRACTION = 0.1
TIE_FLOOR_M = 1e-3
#: A side needing a push more than this times the cheapest side's is not tried.
SIDE_COST_RATIO = 1.3
#: At most this many side combinations per leg (fewer sides per obstacle beyond it).
MAX_CANDIDATES = 64

_SIDES = 8  # directions around the leg, 45 degrees apart
_COARSE_SPACING_M = 0.08  # well below the smallest clearance radius: no chord jumps a body
_RELAXED_SPACING_M = 0.02
_FINE_SPACING_M = 0.01
_SIMPLIFY_TOLERANCE_M = 1e-4
_SAME_PATH_M = 0.01
_FEASIBLE_SLACK_M = 1e-6
_PUSH_EXTRA_M = 0.01  # initial guesses start this far outside the clearance
_SEARCH_TOLERANCE_M = 1e-10  # golden-section and bisection brackets
_SECTION_DIRECTIONS = 720  # the min over directions overestimates by < 4e-6 m at 0.4 m
_SECTION_SPACING_M = 0.02
_SECTION_REFINEMENTS = 20  # golden-section steps: 0.618^20 ~ 7e-5 of 4 cm


# ----------------------------------------------------------------------------------------
# static obstacles (rows of the obstacle table, the env's own geometry) and the bounds
# ----------------------------------------------------------------------------------------
def static_rows(obstacles) -> np.ndarray:
    """The static obstacles as rows of the obstacle table [M, OBSTACLE_FIELDS]."""
    rows = [pack_obstacle(ob) for ob in obstacles if not ob.is_moving]
    return np.array(rows, dtype=float).reshape(-1, OBSTACLE_FIELDS)


def centre_box(bounds) -> tuple[np.ndarray, np.ndarray]:
    """Where the hull centre may be: the pool shrunk by the hull radius, or open water
    below z = -hull radius."""
    r = HULL_RADIUS_M
    if bounds.type == "pool":
        return np.asarray(bounds.min_m, float) + r, np.asarray(bounds.max_m, float) - r
    return np.array([-np.inf, -np.inf, -np.inf]), np.array([np.inf, np.inf, -r])


@numba.njit(cache=True, inline="always")
def _distance(row, px, py, pz):
    return surface_distance(px, py, pz, int(row[O_KIND]), row[O_Q], row[O_Q + 1],
                            row[O_Q + 2], row[O_RADIUS], row[O_HALF_HEIGHT])


@numba.njit(cache=True)
def clearances(points, rows):
    """Surface distance (m, negative inside) of every point [P, 3] to every row [P, M]."""
    out = np.empty((points.shape[0], rows.shape[0]))
    for i in range(points.shape[0]):
        for j in range(rows.shape[0]):
            out[i, j] = _distance(rows[j], points[i, 0], points[i, 1], points[i, 2])
    return out


@numba.njit(cache=True)
def _outward_normal(row, px, py, pz, out):
    """The unit direction in which ``_distance`` grows fastest: moving a point outside
    the obstacle by delta along it adds exactly delta (the obstacle is convex)."""
    vx, vy, vz = px - row[O_Q], py - row[O_Q + 1], pz - row[O_Q + 2]
    if int(row[O_KIND]) == KIND_SPHERE:
        norm = math.sqrt(vx * vx + vy * vy + vz * vz)
        if norm < 1e-12:
            vx, vy, vz, norm = 1.0, 0.0, 0.0, 1.0
        out[0], out[1], out[2] = vx / norm, vy / norm, vz / norm
        return
    radial = math.hypot(vx, vy)
    ux, uy = (vx / radial, vy / radial) if radial > 1e-12 else (1.0, 0.0)
    uz = -1.0 if vz < 0.0 else 1.0
    dr = radial - row[O_RADIUS]
    dz = abs(vz) - row[O_HALF_HEIGHT]
    if dr > 0.0 or dz > 0.0:
        pr, pz_ = max(dr, 0.0), max(dz, 0.0)
        norm = math.hypot(pr, pz_)
        out[0], out[1], out[2] = pr * ux / norm, pr * uy / norm, pz_ * uz / norm
    elif dr > dz:
        out[0], out[1], out[2] = ux, uy, 0.0
    else:
        out[0], out[1], out[2] = 0.0, 0.0, uz


@numba.njit(cache=True)
def push_out(points, rows, clearance_m, lo, hi, passes):
    """In place: every point [P, 3] pushed out to ``clearance_m`` from each row it is
    too close to, along that row's normal, then clipped into the box; ``passes`` times
    (a point close to two obstacles settles over the passes)."""
    normal = np.empty(3)
    for i in range(points.shape[0]):
        for _ in range(passes):
            for j in range(rows.shape[0]):
                d = _distance(rows[j], points[i, 0], points[i, 1], points[i, 2])
                if d < clearance_m:
                    _outward_normal(rows[j], points[i, 0], points[i, 1], points[i, 2], normal)
                    for a in range(3):
                        points[i, a] += (clearance_m - d) * normal[a]
            for a in range(3):
                points[i, a] = min(max(points[i, a], lo[a]), hi[a])


# ----------------------------------------------------------------------------------------
# searches along lines (the clearance margin is convex along a line: one close interval)
# ----------------------------------------------------------------------------------------
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


@numba.njit(cache=True, inline="always")
def _margin(row, o, u, t, clearance_m):
    return _distance(row, o[0] + t * u[0], o[1] + t * u[1], o[2] + t * u[2]) - clearance_m


@numba.njit(cache=True)
def _interval(row, o, u, length, clearance_m, out):
    """out = (smallest margin on [0, length], t_in, t_out): golden section for the
    minimum, bisection for the two crossings (NaN crossings if the margin stays >= 0)."""
    a, b = 0.0, length
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = _margin(row, o, u, c, clearance_m), _margin(row, o, u, d, clearance_m)
    while b - a > _SEARCH_TOLERANCE_M:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = _margin(row, o, u, c, clearance_m)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = _margin(row, o, u, d, clearance_m)
    t_min = 0.5 * (a + b)
    f_min = _margin(row, o, u, t_min, clearance_m)
    f_start, f_end = _margin(row, o, u, 0.0, clearance_m), _margin(row, o, u, length, clearance_m)
    if f_start < f_min:
        t_min, f_min = 0.0, f_start
    if f_end < f_min:
        t_min, f_min = length, f_end
    out[0], out[1], out[2] = f_min, np.nan, np.nan
    if f_min >= 0.0:
        return
    ends = (0.0, length)
    for side in range(2):
        inside, outside = t_min, ends[side]
        if _margin(row, o, u, outside, clearance_m) < 0.0:
            out[1 + side] = outside
            continue
        while abs(outside - inside) > _SEARCH_TOLERANCE_M:
            m = 0.5 * (inside + outside)
            if _margin(row, o, u, m, clearance_m) < 0.0:
                inside = m
            else:
                outside = m
        out[1 + side] = outside


@numba.njit(cache=True)
def _intervals(origin, direction, length, rows, clearance_m, out):
    for k in range(origin.shape[0]):
        for j in range(rows.shape[0]):
            _interval(rows[j], origin[k], direction[k], length[k], clearance_m, out[k, j])


def line_intervals(rows: np.ndarray, origin, direction, length, clearance_m: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the lines ``origin + t direction`` [K, 3], 0 <= t <= length [K], come closer
    than ``clearance_m`` to each obstacle row: the smallest margin (distance - clearance)
    [K, M] and the interval (t_in, t_out) [K, M] where it is negative (NaN where the
    line keeps the clearance)."""
    origin = np.ascontiguousarray(np.atleast_2d(origin), dtype=float)
    direction = np.ascontiguousarray(np.atleast_2d(direction), dtype=float)
    length = np.broadcast_to(np.asarray(length, float), (len(origin),)).copy()
    out = np.empty((len(origin), len(rows), 3))
    _intervals(origin, direction, length, rows, clearance_m, out)
    return out[..., 0], out[..., 1], out[..., 2]


def box_exit(origin: np.ndarray, direction: np.ndarray, lo: np.ndarray, hi: np.ndarray
             ) -> np.ndarray:
    """How far the rays ``origin + t direction`` (origins inside the box) stay in it [K]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_hi = np.where(direction > 0, (hi - origin) / direction, np.inf)
        t_lo = np.where(direction < 0, (lo - origin) / direction, np.inf)
    return np.minimum(t_hi, t_lo).min(axis=-1)


def first_free(rows: np.ndarray, origin: np.ndarray, direction: np.ndarray,
               clearance_m: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance along each ray [K] to its first point ``clearance_m`` clear of every row
    and inside the box; inf where the ray leaves the box first."""
    # nothing is to be found beyond the farthest obstacle
    extent = rows[:, O_RADIUS] + rows[:, O_HALF_HEIGHT] + clearance_m + 1.0
    reach = (np.linalg.norm(origin[:, None] - rows[:, O_Q:O_Q + 3], axis=-1) + extent).max(1)
    _, t_in, t_out = line_intervals(rows, origin, direction, reach, clearance_m)
    t = np.zeros(len(origin))
    for _ in range(len(rows)):  # step over chains of overlapping obstacles
        inside = (t_in <= t[:, None]) & (t[:, None] < t_out)
        t = np.where(inside, t_out, t[:, None]).max(axis=1)
    return np.where(t <= box_exit(origin, direction, lo, hi) + 1e-12, t, np.inf)


def cross_directions(tangent: np.ndarray, n: int) -> np.ndarray:
    """``n`` unit directions [K, n, 3] around each tangent [K, 3] (in the plane across it),
    starting at the horizontal left and turning toward up."""
    t = tangent / np.linalg.norm(tangent, axis=-1, keepdims=True)
    up = np.array([0.0, 0.0, 1.0])
    left = np.cross(up, t)
    norm = np.linalg.norm(left, axis=-1, keepdims=True)
    left = np.where(norm > 1e-9, left / np.where(norm > 1e-9, norm, 1.0), [0.0, 1.0, 0.0])
    over = np.cross(t, left)
    angle = 2.0 * np.pi * np.arange(n) / n
    return (np.cos(angle)[None, :, None] * left[:, None, :]
            + np.sin(angle)[None, :, None] * over[:, None, :])


# ----------------------------------------------------------------------------------------
# the shortest path of a detour class: accelerated projected gradient, coarse to fine
# ----------------------------------------------------------------------------------------
def _project(paths: np.ndarray, rows: np.ndarray, clearance_m: float, lo, hi,
             passes: int = 3) -> np.ndarray:
    """``paths`` [C, N, 3] with every interior vertex pushed out to the clearance."""
    out = paths.copy()
    inner = np.ascontiguousarray(out[:, 1:-1]).reshape(-1, 3)
    push_out(inner, rows, clearance_m, lo, hi, passes)
    out[:, 1:-1] = inner.reshape(len(out), -1, 3)
    return out


def _energy(paths: np.ndarray) -> np.ndarray:
    return (np.diff(paths, axis=1) ** 2).sum(axis=(1, 2))


def _relax(paths: np.ndarray, rows: np.ndarray, clearance_m: float, lo, hi, max_iter: int,
           tol_m: float) -> np.ndarray:
    """Discrete shortest paths [C, N, 3] (ends fixed) near ``paths``: FISTA on the
    energy (Lipschitz constant 4) with a per-candidate restart when it rises."""
    x = _project(paths, rows, clearance_m, lo, hi)
    x_prev = x.copy()
    energy = _energy(x)
    momentum_age = np.zeros(len(x))
    for _ in range(max_iter):
        beta = (momentum_age / (momentum_age + 3.0))[:, None, None]
        y = x + beta * (x - x_prev)
        z = y.copy()
        z[:, 1:-1] = 0.25 * (y[:, :-2] + 2.0 * y[:, 1:-1] + y[:, 2:])
        x_new = _project(z, rows, clearance_m, lo, hi, passes=1)
        new_energy = _energy(x_new)
        rose = new_energy > energy
        momentum_age = np.where(rose, 0.0, momentum_age + 1.0)
        step = np.abs(x_new - x).max()
        x_prev = np.where(rose[:, None, None], x_new, x)
        x, energy = x_new, new_energy
        if step < tol_m:
            break
    return _project(x, rows, clearance_m, lo, hi)


def _refine(paths: np.ndarray) -> np.ndarray:
    """Twice the resolution: a vertex between every two."""
    c, n, _ = paths.shape
    out = np.empty((c, 2 * n - 1, 3))
    out[:, 0::2] = paths
    out[:, 1::2] = 0.5 * (paths[:, :-1] + paths[:, 1:])
    return out


def shortest_paths(initial: np.ndarray, rows: np.ndarray, clearance_m: float, lo, hi
                   ) -> np.ndarray:
    """Relax initial guesses [C, N, 3] (vertex spacing about 8 cm) to shortest paths at
    about 1 cm spacing."""
    x = _relax(initial, rows, clearance_m, lo, hi, max_iter=20000, tol_m=1e-7)
    spacing = np.linalg.norm(np.diff(x, axis=1), axis=-1).max()
    while spacing > 1.5 * _RELAXED_SPACING_M:
        x = _relax(_refine(x), rows, clearance_m, lo, hi, max_iter=20000, tol_m=1e-7)
        spacing *= 0.5
    while spacing > 1.5 * _FINE_SPACING_M:
        x = _project(_refine(x), rows, clearance_m, lo, hi)
        spacing *= 0.5
    return x


# ----------------------------------------------------------------------------------------
# legs, candidates and the ideal path
# ----------------------------------------------------------------------------------------
def _simplify(polyline: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Douglas-Peucker: the vertices needed to stay within ``tolerance_m`` of the line."""
    keep = np.zeros(len(polyline), bool)
    keep[[0, -1]] = True
    stack = [(0, len(polyline) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        dist = distance_to_polyline(polyline[i + 1:j], polyline[[i, j]])
        k = i + 1 + int(np.argmax(dist))
        if dist[k - i - 1] > tolerance_m:
            keep[k] = True
            stack += [(i, k), (k, j)]
    return polyline[keep]


def _segment_margins(path: np.ndarray, rows: np.ndarray, clearance_m: float) -> np.ndarray:
    """The smallest clearance margin of every segment of ``path`` to every row [S, M]."""
    a, b = path[:-1], path[1:]
    length = np.linalg.norm(b - a, axis=1)
    return line_intervals(rows, a, (b - a) / length[:, None], length, clearance_m)[0]


def _keeps_clearance(path: np.ndarray, rows: np.ndarray, clearance_m: float, lo, hi,
                     slack_m: float) -> bool:
    """Every segment clear of every row (exactly, within ``slack_m``) and in the box."""
    if np.any(path < lo - 1e-9) or np.any(path > hi + 1e-9):
        return False
    return not len(rows) or bool(_segment_margins(path, rows, clearance_m).min() >= -slack_m)


def _side_options(points: np.ndarray, dirs: np.ndarray, row: np.ndarray, clearance_m: float,
                  lo, hi) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """For one blocking obstacle row: the points [N, 3] inside its clearance, the push
    [inside, sides] that takes each out along each side direction ``dirs`` [N, sides, 3],
    and the sides worth trying, cheapest first (the largest push is a side's cost)."""
    dist = clearances(points, row)[:, 0]
    inside = np.flatnonzero(dist < clearance_m)
    if not inside.size:  # the leg only grazes the obstacle between two samples
        inside = np.array([int(np.argmin(dist))])
    sides = dirs.shape[1]
    push = first_free(row, np.repeat(points[inside], sides, axis=0),
                      dirs[inside].reshape(-1, 3), clearance_m + _PUSH_EXTRA_M, lo, hi)
    push = push.reshape(len(inside), sides)
    cost = push.max(axis=0)
    order = [int(k) for k in np.argsort(cost) if np.isfinite(cost[k])]
    order = [k for k in order if cost[k] <= SIDE_COST_RATIO * cost[order[0]]]
    return inside, np.where(np.isfinite(push), push, 0.0), order


def _leg_detours(start: np.ndarray, end: np.ndarray, rows: np.ndarray, clearance_m: float,
                 lo, hi) -> list[np.ndarray]:
    """The ideal paths from waypoint ``start`` to ``end``, shortest first: the straight
    leg if it keeps the clearance, else every tied shortest detour (none if no detour
    keeps it)."""
    leg = np.stack([start, end])
    if _keeps_clearance(leg, rows, clearance_m, lo, hi, slack_m=0.0):
        return [leg]
    blocking = np.flatnonzero(_segment_margins(leg, rows, clearance_m)[0] < 0)
    length = float(np.linalg.norm(end - start))
    n = int(math.ceil(length / _COARSE_SPACING_M)) + 1
    points = start + np.linspace(0.0, 1.0, n)[:, None] * (end - start)
    dirs = cross_directions(np.broadcast_to((end - start) / length, points.shape), _SIDES)
    options = [_side_options(points, dirs, rows[[j]], clearance_m, lo, hi) for j in blocking]
    sides_each = max(1, int(MAX_CANDIDATES ** (1.0 / len(options))))
    guesses = []
    for sides in itertools.product(*[order[:sides_each] for _, _, order in options]):
        guess = points.copy()
        for (inside, push, _), k in zip(options, sides, strict=True):
            guess[inside] += push[:, k, None] * dirs[inside, k]
        guesses.append(np.clip(guess, lo, hi))
    if not guesses:
        return []
    relaxed = shortest_paths(np.stack(guesses), rows, clearance_m, lo, hi)
    lengths = np.linalg.norm(np.diff(relaxed, axis=1), axis=-1).sum(axis=1)
    distinct: list[int] = []
    for c in np.argsort(lengths):
        if all(np.abs(relaxed[c] - relaxed[k]).max() >= _SAME_PATH_M for k in distinct):
            distinct.append(int(c))
    feasible = [(lengths[c], path) for c in distinct
                for path in [_simplify(relaxed[c], _SIMPLIFY_TOLERANCE_M)]
                if _keeps_clearance(path, rows, clearance_m, lo, hi,
                                    slack_m=_SIMPLIFY_TOLERANCE_M + _FEASIBLE_SLACK_M)]
    if not feasible:
        return []
    best = feasible[0][0]
    tie = max(TIE_FLOOR_M, TIE_FRACTION * (best - length))
    return [path for ln, path in feasible if ln <= best + tie]


@dataclasses.dataclass(frozen=True)
class IdealPath:
    """A robot's ideal trajectory: ``path_m`` [N, 3] the shortest, start to target;
    ``alternatives_m`` the tied detours of single legs (each from one waypoint to the
    next); ``waypoints_m`` [W, 3] the reference waypoints it passes through, each moved
    to the nearest point that keeps the clearance where it does not. ``complete`` is
    false if some leg has no detour that keeps the clearance (every distance is NaN)."""

    path_m: np.ndarray
    alternatives_m: tuple[np.ndarray, ...]
    waypoints_m: np.ndarray
    clearance_m: float
    complete: bool = True

    @property
    def length_m(self) -> float:
        return polyline_length_m(self.path_m)

    @property
    def pieces(self) -> tuple[np.ndarray, ...]:
        return (self.path_m, *self.alternatives_m)

    def distance_m(self, points: Any) -> np.ndarray:
        """Distance (m) of points [T, 3] from the nearest ideal path [T]."""
        points = np.asarray(points, float).reshape(-1, 3)
        if not self.complete:
            return np.full(len(points), np.nan)
        out = np.empty(len(points))
        for start in range(0, len(points), 512):  # bounds the [T, segments, 3] temporaries
            chunk = points[start:start + 512]
            out[start:start + 512] = np.min(
                [distance_to_polyline(chunk, piece) for piece in self.pieces], axis=0)
        return out


def admissible_point(point: np.ndarray, rows: np.ndarray, clearance_m: float, lo, hi
                     ) -> np.ndarray:
    """The nearest point to ``point`` that keeps the clearance (pushed out along the
    normals of the rows it is too close to, and into the box)."""
    moved = np.array([point], dtype=float)
    push_out(moved, rows, clearance_m, lo, hi, 8)
    return moved[0]


def path_around(waypoints: np.ndarray, rows: np.ndarray, clearance_m: float,
                box: tuple[np.ndarray, np.ndarray], label: str = "the path") -> IdealPath:
    """The construction of the module docstring for any map: the shortest path through
    ``waypoints`` [W, 3] that keeps ``clearance_m`` from obstacle table ``rows`` and the
    hull centre inside ``box`` (lower and upper corner); ``label`` names it in a warning.
    A planner (``baselines.oracle``) calls it with a map of its own."""
    lo, hi = box
    via = np.array(waypoints, dtype=float)
    for k in range(1, len(via) - 1):
        via[k] = admissible_point(via[k], rows, clearance_m, lo, hi)
    path, alternatives, complete = [via[:1]], [], True
    for k, (a, b) in enumerate(zip(via[:-1], via[1:])):
        detours = _leg_detours(a, b, rows, clearance_m, lo, hi)
        if not detours:
            warnings.warn(f"{label}: no path from waypoint {k} to {k + 1} keeps "
                          f"{clearance_m:g} m from the static obstacles; its ideal-trajectory "
                          f"errors are NaN", stacklevel=3)
            complete = False
            detours = [np.stack([a, b])]
        path.append(detours[0][1:])
        alternatives += detours[1:]
    return IdealPath(np.concatenate(path), tuple(alternatives), via, clearance_m, complete)


def compute_ideal_path(scenario, robot: int = 0, clearance_m: float = IDEAL_CLEARANCE_M
                       ) -> IdealPath:
    """The ideal trajectory of robot ``robot`` of ``scenario`` (see the module docstring);
    :func:`ideal_path` caches it."""
    return path_around(scenario.path_array(robot), static_rows(scenario.obstacles),
                       clearance_m, centre_box(scenario.bounds),
                       f"scenario {scenario.name!r}, robot {robot}")


_CACHE: dict[tuple[int, int], tuple[weakref.ref, IdealPath]] = {}
#: by content too: a scenario loaded again (another evaluation job in the same worker
#: process) finds its ideal path without the construction (about 0.15 s a layout)
_BY_CONTENT: dict[tuple[str, int], IdealPath] = {}
_BY_CONTENT_SIZE = 512


def ideal_path(scenario, robot: int = 0) -> IdealPath:
    """:func:`compute_ideal_path` with the default clearance, computed once per scenario
    and robot: per object (a weak reference: the entry goes with the scenario), and per
    content (the last :data:`_BY_CONTENT_SIZE` scenarios)."""
    key = (id(scenario), robot)
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is scenario:
        return hit[1]
    content = (scenario.model_dump_json(), robot)
    value = _BY_CONTENT.get(content)
    if value is None:
        value = compute_ideal_path(scenario, robot)
        if len(_BY_CONTENT) >= _BY_CONTENT_SIZE:
            _BY_CONTENT.pop(next(iter(_BY_CONTENT)))
        _BY_CONTENT[content] = value
    _CACHE[key] = (weakref.ref(scenario, lambda _, key=key: _CACHE.pop(key, None)), value)
    return value


# ----------------------------------------------------------------------------------------
# the smallest maximum error any collision-free run can reach
# ----------------------------------------------------------------------------------------
def _section_depth(rows: np.ndarray, centres: np.ndarray, tangent: np.ndarray,
                   clearance_m: float, lo, hi, directions: int) -> np.ndarray:
    """Distance from each centre [S, 3] to the nearest free point of the plane across
    ``tangent`` through it [S] (inf if none)."""
    dirs = cross_directions(np.broadcast_to(tangent, centres.shape), directions)
    origin = np.repeat(centres, directions, axis=0)
    free = first_free(rows, origin, dirs.reshape(-1, 3), clearance_m, lo, hi)
    return free.reshape(len(centres), directions).min(axis=1)


def _clean_cut(centres: np.ndarray, depth: np.ndarray, leg: int, tangent: np.ndarray,
               reference: np.ndarray, start: np.ndarray, target: np.ndarray,
               target_radius_m: float) -> np.ndarray:
    """Whether the disk of radius ``depth`` across leg ``leg`` at each centre cuts the
    tube of that radius around the reference cleanly: no other leg within twice the
    radius (then the disk is a whole cross-section of the tube) and the start and the
    target ball not in it. A plane with no free point at all counts where it has the start
    and the target ball on either side: every run crosses it."""
    ahead = (centres - start) @ tangent
    behind = (target - centres) @ tangent
    apart = (ahead > 0) & (behind > target_radius_m)
    ok = np.linalg.norm(centres - start, axis=1) > depth
    ok &= np.linalg.norm(centres - target, axis=1) > depth + target_radius_m
    for j in range(len(reference) - 1):
        if j != leg:
            ok &= distance_to_polyline(centres, reference[j:j + 2]) > 2.0 * depth
    return np.where(np.isinf(depth), apart, ok)


def _leg_depth(rows: np.ndarray, leg: int, clearance_m: float, lo, hi, cut: dict) -> float:
    """The largest clean cross-section depth along leg ``leg`` of the reference."""
    a, b = cut["reference"][leg], cut["reference"][leg + 1]
    length = float(np.linalg.norm(b - a))
    tangent = (b - a) / length
    _, t_in, t_out = line_intervals(rows, a, tangent, np.array([length]), clearance_m)
    spans = [(s0, s1) for s0, s1 in zip(t_in[0], t_out[0]) if np.isfinite(s0)]
    if not spans:
        return 0.0
    s = np.unique(np.concatenate([np.linspace(s0, s1, int((s1 - s0) / _SECTION_SPACING_M) + 2)
                                  for s0, s1 in spans]))

    def depth_at(s_values: np.ndarray, directions: int) -> np.ndarray:
        centres = a + s_values[:, None] * tangent
        depth = _section_depth(rows, centres, tangent, clearance_m, lo, hi, directions)
        return np.where(_clean_cut(centres, depth, leg, tangent, **cut), depth, 0.0)

    # coarse samples find the deepest section, a golden-section search refines it
    depth = depth_at(s, _SECTION_DIRECTIONS // 4)
    i = int(np.argmax(depth))
    if not depth[i] > 0.0:
        return 0.0
    left, right = s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)]
    for _ in range(_SECTION_REFINEMENTS):
        m1, m2 = right - _GOLDEN * (right - left), left + _GOLDEN * (right - left)
        d1, d2 = depth_at(np.array([m1, m2]), _SECTION_DIRECTIONS)
        left, right = (left, m2) if d1 >= d2 else (m1, right)
    return float(depth_at(np.array([s[i], 0.5 * (left + right)]), _SECTION_DIRECTIONS).max())


def min_max_error_m(scenario, robot: int = 0, clearance_m: float = HULL_RADIUS_M) -> float:
    """A lower bound (m) on ``max_error_m`` of any run of robot ``robot`` that keeps
    ``clearance_m`` (default: the hull, i.e. no collision) from the static obstacles and
    stays inside the bounds: the largest clean cross-section depth of the static
    obstacles on the reference path (module docstring); 0 if none is on it, inf if a
    plane that every run crosses has no free point (a layout no run can pass)."""
    rows = static_rows(scenario.obstacles)
    if not len(rows):
        return 0.0
    lo, hi = centre_box(scenario.bounds)
    reference = scenario.path_array(robot)
    cut = dict(reference=reference, start=scenario.robot_start(robot),
               target=scenario.target(robot), target_radius_m=scenario.target_radius_m)
    return max(_leg_depth(rows, k, clearance_m, lo, hi, cut)
               for k in range(len(reference) - 1))
