"""Seeded procedural scenarios at three levels of difficulty.

``generate_procedural(level, seed_or_rng)`` draws a reference path, static and moving
obstacles on it, and the disturbances, only from the given seed or generator, so the
same seed always gives the same scenario. The level table (also in docs/scenarios.md):

==================  ==================  ======================  =========================
quantity            easy                medium                  hard
==================  ==================  ======================  =========================
world               pool 8 x 6 x 3 m    pool 10 x 7 x 3 m; open  pool 14 x 10 x 3 m; open
                                        water 25 %              water 25 %
path                1-2 segments, level 2-4 segments, 3-D, at   4-6 segments, zig-zag
                    (straight or one    least one dive (slope   (alternating 40-90 deg
                    30-90 deg bend)     0.12-0.25)              turns), dive/climb
                                                                alternating (0.1-0.25)
path length         4-6 m               about 7-12 m            about 11-20 m
static obstacles    1-2: spheres,       2-4: + low wide mounds  4-7: + overhangs from the
                    full-depth pillars  (go over)               surface (go under)
moving obstacles    0                   1 (linear or shuttle)   2-3 (linear, shuttle,
                                                                circle)
mover speed         -                   0.05-0.10 m/s           0.05-0.15 m/s
current (mean)      0                   0-0.05 m/s              0.03-0.10 m/s
force noise w_e     0                   0                       0.1-0.5 N
uncertainty         0                   0                       drag, added mass 5-20 %;
                                                                g_r, g_q 0.02-0.1 rad/s^2
==================  ==================  ======================  =========================

Counts are drawn uniformly from their ranges first; the layout is then redrawn until
they fit. Every static obstacle sits where a hull following the reference path exactly
would hit it, and every mover's trajectory crosses the path (a linear mover is timed to
reach the crossing about when a robot at 0.2 m/s does). Nothing comes within hull +
0.3 m (horizontally) of a start or a target, ever. Feasibility is kept by a
conservative rule: treating every static obstacle, and every linear mover at its final
position, as a full-height pillar of its radius, any two of them are at least hull
diameter + 0.3 m apart (surface to surface, horizontally) and, in a pool, at least as
far from every wall, so a free lateral passage around each one always exists. Movers'
trajectories stay inside the box and at least 0.1 m clear of the static obstacles and
of each other. The time limit is path length / 0.1 m/s + 30 s. Each candidate is
validated; every placement step retries a bounded number of times.

``generate_procedural_multi(level, seed_or_rng, n_robots)`` draws multi-robot layouts
(several SURs whose paths cross near one point, plus static obstacles and movers away
from it); its table and rules are in docs/multi.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.scenarios.schema import Scenario

PROCEDURAL_LEVELS: tuple[str, ...] = ("easy", "medium", "hard")

R_HULL = HULL_RADIUS_M
#: Free gap kept between obstacle footprints and from the walls: hull diameter + 0.3 m.
PASSAGE_GAP_M = 2.0 * R_HULL + 0.3
#: Horizontal margin between any obstacle surface and a start or target hull surface.
END_CLEARANCE_M = 0.3
#: Nominal robot speed used to time the moving obstacles' crossings.
NOMINAL_SPEED_MPS = 0.2
#: Time limit = path length / this + TIME_LIMIT_EXTRA_S.
TIME_LIMIT_SPEED_MPS = 0.1
TIME_LIMIT_EXTRA_S = 30.0
MAX_SLOPE = 0.25  # rise / run; below the robot's ~0.27 (15 degrees)
_MAX_LAYOUT_ATTEMPTS = 200
_MAX_PATH_ATTEMPTS = 200
_MAX_OBSTACLE_ATTEMPTS = 30
_MAX_SEGMENT_ATTEMPTS = 12
_MAX_ITEM_ATTEMPTS = 8
_PATH_SEPARATION_M = 1.5  # non-adjacent path segments: no ambiguous closest point


@dataclasses.dataclass(frozen=True)
class LevelSpec:
    box_m: tuple[float, float, float]
    open_water_prob: float
    n_segments: tuple[int, int]
    segment_length_m: tuple[float, float]
    n_static: tuple[int, int]
    static_kinds: tuple[str, ...]
    n_moving: tuple[int, int]
    moving_kinds: tuple[str, ...]
    mover_speed_mps: tuple[float, float]
    current_mps: tuple[float, float]
    force_noise_n: tuple[float, float]
    uncertainty_scale: tuple[float, float]
    g_max: tuple[float, float]


LEVELS: dict[str, LevelSpec] = {
    "easy": LevelSpec(
        box_m=(8.0, 6.0, 3.0),
        open_water_prob=0.0,
        n_segments=(1, 2),
        segment_length_m=(2.0, 3.0),
        n_static=(1, 2),
        static_kinds=("sphere", "pillar"),
        n_moving=(0, 0),
        moving_kinds=(),
        mover_speed_mps=(0.0, 0.0),
        current_mps=(0.0, 0.0),
        force_noise_n=(0.0, 0.0),
        uncertainty_scale=(0.0, 0.0),
        g_max=(0.0, 0.0),
    ),
    "medium": LevelSpec(
        box_m=(10.0, 7.0, 3.0),
        open_water_prob=0.25,
        n_segments=(2, 4),
        segment_length_m=(2.2, 3.2),
        n_static=(2, 4),
        static_kinds=("sphere", "pillar", "mound"),
        n_moving=(1, 1),
        moving_kinds=("linear", "shuttle"),
        mover_speed_mps=(0.05, 0.10),
        current_mps=(0.0, 0.05),
        force_noise_n=(0.0, 0.0),
        uncertainty_scale=(0.0, 0.0),
        g_max=(0.0, 0.0),
    ),
    "hard": LevelSpec(
        box_m=(14.0, 10.0, 3.0),
        open_water_prob=0.25,
        n_segments=(4, 6),
        segment_length_m=(2.5, 3.5),
        n_static=(4, 7),
        static_kinds=("sphere", "pillar", "mound", "overhang"),
        n_moving=(2, 3),
        moving_kinds=("linear", "shuttle", "circle"),
        mover_speed_mps=(0.05, 0.15),
        current_mps=(0.03, 0.10),
        force_noise_n=(0.1, 0.5),
        uncertainty_scale=(0.05, 0.2),
        g_max=(0.02, 0.1),
    ),
}

# vertical band of the reference path (box depth 3 m): room above and below to avoid
_Z_PATH = (-2.2, -0.6)
_XY_MARGIN_M = 1.0  # waypoints this far from the walls


class _Reject(Exception):
    """This layout attempt failed; draw another."""


# ----------------------------------------------------------------------------------------
# 2-D geometry (horizontal plane)
# ----------------------------------------------------------------------------------------
def _xy(p: np.ndarray) -> tuple[float, float]:
    return float(p[0]), float(p[1])


def _pt_seg(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = 0.0 if dd == 0.0 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / dd))
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


def _cross(o: Sequence[float], u: Sequence[float], v: Sequence[float]) -> float:
    return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])


def _seg_seg(
    a: Sequence[float], b: Sequence[float], c: Sequence[float], d: Sequence[float]
) -> float:
    """Distance between segments ab and cd (a point is a segment with a == b)."""
    if _cross(c, d, a) * _cross(c, d, b) < 0 and _cross(a, b, c) * _cross(a, b, d) < 0:
        return 0.0
    return min(
        _pt_seg(a[0], a[1], c[0], c[1], d[0], d[1]),
        _pt_seg(b[0], b[1], c[0], c[1], d[0], d[1]),
        _pt_seg(c[0], c[1], a[0], a[1], b[0], b[1]),
        _pt_seg(d[0], d[1], a[0], a[1], b[0], b[1]),
    )


def _segment_dist(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    return _seg_seg(_xy(a), _xy(b), _xy(c), _xy(d))


def _seg_ring(a: Sequence[float], b: Sequence[float], ring: tuple[float, float, float]) -> float:
    """Distance between segment ab and the circle ring = (cx, cy, rho)."""
    cx, cy, rho = ring
    near = _pt_seg(cx, cy, a[0], a[1], b[0], b[1])
    far = max(math.hypot(a[0] - cx, a[1] - cy), math.hypot(b[0] - cx, b[1] - cy))
    if near <= rho <= far:
        return 0.0
    return near - rho if rho < near else rho - far


def _ring_ring(p: tuple[float, float, float], q: tuple[float, float, float]) -> float:
    d = math.hypot(p[0] - q[0], p[1] - q[1])
    if d >= p[2] + q[2]:
        return d - p[2] - q[2]
    return max(abs(p[2] - q[2]) - d, 0.0)


def _ray_to_box(p: np.ndarray, n: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Distance from ``p`` (inside the 2-D box) along unit ``n`` to the box boundary."""
    best = math.inf
    for k in range(2):
        if n[k] > 1e-12:
            best = min(best, (hi[k] - p[k]) / n[k])
        elif n[k] < -1e-12:
            best = min(best, (lo[k] - p[k]) / n[k])
    return best


# ----------------------------------------------------------------------------------------
# layout pieces
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass
class _Footprint:
    """Horizontal extent of an obstacle: a disc of ``radius`` swept along the segment
    a->b (a point if a == b) or, for a circling mover, along the circle ``ring``."""

    a: tuple[float, float]
    b: tuple[float, float]
    radius: float
    parked: bool  # static obstacle or a linear mover's final position
    ring: tuple[float, float, float] | None = None  # (cx, cy, rho)

    @classmethod
    def point(cls, p: np.ndarray, radius: float, parked: bool) -> _Footprint:
        return cls(_xy(p), _xy(p), radius, parked)

    def extent(self) -> tuple[float, float, float, float]:
        """Bounding box (x0, y0, x1, y1) of the swept centre line."""
        if self.ring is not None:
            cx, cy, rho = self.ring
            return cx - rho, cy - rho, cx + rho, cy + rho
        a, b = self.a, self.b
        return min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1])

    def distance(self, other: _Footprint) -> float:
        """Horizontal distance between the swept centre lines."""
        if self.ring is not None and other.ring is not None:
            return _ring_ring(self.ring, other.ring)
        if self.ring is not None:
            return _seg_ring(other.a, other.b, self.ring)
        if other.ring is not None:
            return _seg_ring(self.a, self.b, other.ring)
        return _seg_seg(self.a, self.b, other.a, other.b)


def _clear_of_walls_and_placed(fp: _Footprint, lo, hi, open_water: bool,
                               placed: list[_Footprint]) -> bool:
    """The feasibility rule both generators share: a parked footprint keeps a passage
    (PASSAGE_GAP_M) to the pool walls and to other parked ones, anything else 5 cm to
    the walls and 0.1 m to other footprints."""
    wall_gap = PASSAGE_GAP_M if (fp.parked and not open_water) else 0.05
    x0, y0, x1, y1 = fp.extent()
    m = fp.radius + wall_gap
    if x0 - m < lo[0] or y0 - m < lo[1] or x1 + m > hi[0] or y1 + m > hi[1]:
        return False
    for other in placed:
        gap = PASSAGE_GAP_M if (fp.parked and other.parked) else 0.1
        if fp.distance(other) - fp.radius - other.radius < gap:
            return False
    return True


@dataclasses.dataclass
class _Item:
    """An obstacle to place: drawn parameters and its half-width along the path."""

    moving: bool
    kind: str
    radius: float
    half_width: float
    extra: dict[str, float]


_END_MARGIN_M = 0.9  # arc length kept free at both ends (plus the obstacle's half-width)
#: Path turn styles: the level's own (table above) or every bend the same way.
TURN_STYLES: tuple[str, ...] = ("level", "one-way")
_ONE_WAY_TURN_RAD = (math.radians(50), math.radians(110))


class _Layout:
    def __init__(self, level: str, spec: LevelSpec, rng: np.random.Generator,
                 turns: str = "level"):
        self.level, self.spec, self.rng, self.turns = level, spec, rng, turns
        sx, sy, sz = spec.box_m
        self.lo = np.array([0.0, 0.0, -sz])
        self.hi = np.array([sx, sy, 0.0])
        self.open_water = bool(rng.random() < spec.open_water_prob)
        self.path = np.zeros((0, 3))
        self.footprints: list[_Footprint] = []
        self.obstacles: list[dict[str, Any]] = []

    # ----- path -------------------------------------------------------------------------
    def draw_path(self, min_length: float) -> None:
        """Grow the path segment by segment; each segment retries its turn and length a
        few times to stay inside the working region, in the depth band and away from
        the earlier (non-adjacent) segments."""
        rng, spec = self.rng, self.spec
        mean_seg = 0.5 * sum(spec.segment_length_m) * (2.0 if spec.n_segments[0] == 1 else 1.0)
        n_lo = min(max(spec.n_segments[0], math.ceil(min_length / mean_seg)), spec.n_segments[1])
        lo, hi = self.lo[:2] + _XY_MARGIN_M, self.hi[:2] - _XY_MARGIN_M
        for _ in range(_MAX_PATH_ATTEMPTS):
            n = int(rng.integers(n_lo, spec.n_segments[1] + 1))
            start = np.array(
                [rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), rng.uniform(*_Z_PATH)]
            )
            centre = 0.5 * (self.lo + self.hi)
            heading = math.atan2(centre[1] - start[1], centre[0] - start[0])
            heading += rng.uniform(-0.6, 0.6)
            slopes, dive = self._slopes(n)
            points = [start]
            turn_sign = 1.0 if rng.random() < 0.5 else -1.0
            one_way = self.turns == "one-way"
            for k in range(n):
                if self.level == "hard" and k > 0 and not one_way:
                    turn_sign = -turn_sign  # zig-zag: alternate the turns
                for tries in range(_MAX_SEGMENT_ATTEMPTS):
                    turn = 0.0
                    if k > 0:
                        if one_way:
                            # every bend the same way: the path bends back (U-turns,
                            # spirals), so the target can lie beside or behind the start;
                            # no folding the other way (a failed path is drawn again)
                            turn = turn_sign * rng.uniform(*_ONE_WAY_TURN_RAD)
                        elif self.level == "hard":
                            # alternate; fold the other way if the region forces it
                            sign = turn_sign if tries < _MAX_SEGMENT_ATTEMPTS // 2 else -turn_sign
                            turn = sign * rng.uniform(math.radians(40), math.radians(90))
                        elif self.level == "easy":
                            turn = turn_sign * rng.uniform(math.radians(30), math.radians(90))
                            turn *= 1.0 if tries < _MAX_SEGMENT_ATTEMPTS // 2 else -1.0
                        else:
                            sign = 1.0 if rng.random() < 0.5 else -1.0
                            turn = sign * rng.uniform(math.radians(15), math.radians(75))
                    elif tries > 0:
                        turn = rng.uniform(-math.pi, math.pi)  # first segment: new heading
                    run = rng.uniform(*spec.segment_length_m) * (2.0 if n == 1 else 1.0)
                    slope = slopes[k]
                    z = points[-1][2] + slope * run
                    if not _Z_PATH[0] <= z <= _Z_PATH[1]:
                        if k == dive:
                            continue  # the one required dive stays a dive
                        slope = -slope  # dive instead of climb (or back), same steepness
                        z = points[-1][2] + slope * run
                    h = heading + turn
                    q = points[-1] + np.array([run * math.cos(h), run * math.sin(h), slope * run])
                    if self._segment_ok(points, q, lo, hi):
                        heading = h
                        points.append(q)
                        break
                else:
                    break
            if len(points) == n + 1:
                path = np.array(points)
                length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
                span = float(np.linalg.norm(path[-1, :2] - path[0, :2]))
                if length >= min_length and span >= 2.0:
                    self.path = path
                    return
        raise _Reject("path")

    @staticmethod
    def _segment_ok(
        points: list[np.ndarray], q: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> bool:
        if np.any(q[:2] < lo) or np.any(q[:2] > hi):
            return False
        if not _Z_PATH[0] - 1e-9 <= q[2] <= _Z_PATH[1] + 1e-9:
            return False
        a = points[-1][:2]
        for i in range(len(points) - 2):  # non-adjacent segments well apart
            if _segment_dist(points[i][:2], points[i + 1][:2], a, q[:2]) < _PATH_SEPARATION_M:
                return False
        return True

    def _slopes(self, n: int) -> tuple[list[float], int]:
        """Slope (rise / run) of each segment and the index of the required dive."""
        rng = self.rng
        if self.level == "easy":
            return [0.0] * n, -1
        if self.level == "medium":
            slopes = []
            for _ in range(n):
                u = rng.random()
                slopes.append(0.0 if u < 0.4 else rng.uniform(-0.2, 0.2))
            dive = int(rng.integers(0, n))
            slopes[dive] = -rng.uniform(0.12, MAX_SLOPE)
            return slopes, dive
        sign = 1.0 if rng.random() < 0.5 else -1.0
        slopes = []
        for _ in range(n):
            slopes.append(sign * rng.uniform(0.1, MAX_SLOPE))
            sign = -sign
        return slopes, -1

    def path_point(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """Point at arc length ``s`` and the unit horizontal tangent there."""
        seg = np.diff(self.path, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        k = 0
        while k < len(lengths) - 1 and s > lengths[k]:
            s -= lengths[k]
            k += 1
        frac = min(max(s / lengths[k], 0.0), 1.0)
        tangent = seg[k, :2] / np.linalg.norm(seg[k, :2])
        return self.path[k] + frac * seg[k], tangent

    @property
    def path_length(self) -> float:
        return float(np.linalg.norm(np.diff(self.path, axis=0), axis=1).sum())

    # ----- constraints ------------------------------------------------------------------
    def _clear_of_ends(self, fp: _Footprint) -> bool:
        for p in (self.path[0], self.path[-1]):
            end = _Footprint.point(p, 0.0, parked=False)
            if fp.distance(end) - fp.radius < R_HULL + END_CLEARANCE_M:
                return False
        return True

    def _accept(self, fps: list[_Footprint]) -> bool:
        """Whether the footprints of one new obstacle fit with the placed ones."""
        for fp in fps:
            if not self._clear_of_ends(fp):
                return False
            if not _clear_of_walls_and_placed(fp, self.lo, self.hi, self.open_water,
                                              self.footprints):
                return False
        return True

    # ----- obstacles --------------------------------------------------------------------
    def _draw_item(self, moving: bool) -> _Item:
        rng, spec = self.rng, self.spec
        if not moving:
            kind = spec.static_kinds[int(rng.integers(0, len(spec.static_kinds)))]
            lo, hi = {
                "sphere": (0.15, 0.4),
                "pillar": (0.05, 0.3),
                "mound": (0.4, 0.7),
                "overhang": (0.3, 0.6),
            }[kind]
            r = rng.uniform(lo, hi)
            return _Item(False, kind, r, r + 0.5 * PASSAGE_GAP_M, {})
        kind = spec.moving_kinds[int(rng.integers(0, len(spec.moving_kinds)))]
        extra: dict[str, float] = {"speed": rng.uniform(*spec.mover_speed_mps)}
        if self.level == "hard" and rng.random() < 0.3:
            r = rng.uniform(0.1, 0.25)
            extra["height"] = rng.uniform(0.4, 0.8)
        else:
            r = rng.uniform(0.15, 0.3)
        if kind == "circle":
            extra["rho"] = rng.uniform(0.8, 1.3)
            return _Item(True, kind, r, extra["rho"] + r + 0.15, extra)
        return _Item(True, kind, r, r + 0.35, extra)

    def place_obstacles(self, n_static: int, n_moving: int) -> None:
        """Place the obstacles in a random order along the path, each one after the
        previous with a random share of the spare arc length; an obstacle that does not
        fit retries its position a few times before the whole placement starts over."""
        rng = self.rng
        length = self.path_length
        order = rng.permutation(np.array([False] * n_static + [True] * n_moving, dtype=bool))
        for _ in range(_MAX_OBSTACLE_ATTEMPTS):
            self.footprints, self.obstacles = [], []
            items = [self._draw_item(bool(m)) for m in order]
            cursor = _END_MARGIN_M
            counts = {True: 0, False: 0}
            for k, item in enumerate(items):
                spare = (
                    length - _END_MARGIN_M - cursor - sum(2.0 * it.half_width for it in items[k:])
                )
                if spare < 0.0:
                    break
                counts[item.moving] += 1
                name = f"{'D' if item.moving else 'S'}{counts[item.moving]}"
                share = 2.0 * spare / (len(items) - k + 1)
                for _try in range(_MAX_ITEM_ATTEMPTS):
                    s = cursor + rng.uniform(0.0, min(share, spare)) + item.half_width
                    build = self._build_mover if item.moving else self._build_static
                    built = build(item, s, name)
                    if built is not None and self._accept(built[1]):
                        self.obstacles.append(built[0])
                        self.footprints.extend(built[1])
                        cursor = s + item.half_width
                        break
                else:
                    break
            else:
                return
        raise _Reject("obstacles")

    def _build_static(
        self, item: _Item, s: float, name: str
    ) -> tuple[dict[str, Any], list[_Footprint]] | None:
        rng = self.rng
        floor, top = self.lo[2], 0.0
        p, tangent = self.path_point(s)
        normal = np.array([-tangent[1], tangent[0]])
        r, kind = item.radius, item.kind
        if kind == "mound" and p[2] + 0.1 > -(PASSAGE_GAP_M + 0.05):
            kind, r = "sphere", min(r, 0.4)  # no room above the path to go over
        if kind == "overhang" and p[2] - 0.1 - floor < PASSAGE_GAP_M + 0.05:
            kind, r = "sphere", min(r, 0.4)  # no room below the path to go under
        if kind == "sphere":
            lateral = rng.uniform(-0.5, 0.5) * (r + R_HULL)
            vertical = rng.uniform(-0.4, 0.4) * (r + R_HULL)
            c = np.array([*(p[:2] + lateral * normal), p[2] + vertical])
            if c[2] - r < floor or c[2] + r > top:
                return None
            ob: dict[str, Any] = {"type": "sphere", "name": name, "center_m": c, "radius_m": r}
        elif kind == "pillar":
            lateral = rng.uniform(-0.6, 0.6) * (r + R_HULL)
            c = np.array([*(p[:2] + lateral * normal), 0.5 * (floor + top)])
            ob = {
                "type": "cylinder",
                "name": name,
                "center_m": c,
                "radius_m": r,
                "height_m": top - floor,
            }
        elif kind == "mound":  # rises from the floor to around the path: go over it
            top_z = p[2] + rng.uniform(-0.1, 0.1)
            lateral = rng.uniform(-0.4, 0.4) * r
            c = np.array([*(p[:2] + lateral * normal), 0.5 * (floor + top_z)])
            ob = {
                "type": "cylinder",
                "name": name,
                "center_m": c,
                "radius_m": r,
                "height_m": top_z - floor,
            }
        else:  # overhang from the surface down to around the path: go under it
            bottom = p[2] + rng.uniform(-0.1, 0.1)
            lateral = rng.uniform(-0.4, 0.4) * r
            c = np.array([*(p[:2] + lateral * normal), 0.5 * bottom])
            ob = {
                "type": "cylinder",
                "name": name,
                "center_m": c,
                "radius_m": r,
                "height_m": -bottom,
            }
        return ob, [_Footprint.point(c, r, parked=True)]

    def _build_mover(
        self, item: _Item, s: float, name: str
    ) -> tuple[dict[str, Any], list[_Footprint]] | None:
        rng = self.rng
        p, tangent = self.path_point(s)
        r, speed = item.radius, item.extra["speed"]
        z = p[2] + rng.uniform(-0.1, 0.1)
        half = 0.5 * item.extra["height"] if "height" in item.extra else r
        if z - half < self.lo[2] + 0.05 or z + half > -0.05:
            return None
        angle = math.atan2(tangent[1], tangent[0]) + math.pi / 2 + rng.uniform(-0.5, 0.5)
        n = np.array([math.cos(angle), math.sin(angle)])
        # room on each side of the path point before the (working-region) walls
        room_pos = _ray_to_box(p[:2], n, self.lo[:2], self.hi[:2]) - r - 0.05
        room_neg = _ray_to_box(p[:2], -n, self.lo[:2], self.hi[:2]) - r - 0.05
        if room_neg > room_pos:  # R on the roomier side
            n, room_pos, room_neg = -n, room_neg, room_pos
        t_arrive = s / NOMINAL_SPEED_MPS
        fps: list[_Footprint]
        if item.kind == "linear":
            room_r = room_pos - PASSAGE_GAP_M  # parked at R: keep a passage to the wall
            if room_r < 1.5 or room_neg < 1.0:
                return None
            d_r = rng.uniform(1.5, min(room_r, 3.0))
            d_q = rng.uniform(1.0, min(room_neg, 4.0))
            # time the crossing of the path to the robot's nominal arrival there
            speed = float(
                np.clip(d_q / (t_arrive * rng.uniform(0.8, 1.2)), *self.spec.mover_speed_mps)
            )
            q2, r2 = p[:2] - d_q * n, p[:2] + d_r * n
            motion: dict[str, Any] = {
                "type": "linear",
                "to_m": np.array([*r2, z]),
                "speed_mps": speed,
            }
            fps = [
                _Footprint(_xy(q2), _xy(r2), r, parked=False),
                _Footprint.point(r2, r, parked=True),
            ]
        elif item.kind == "shuttle":
            amp = r + R_HULL + 0.3  # the far ends leave the path free for the robot
            if min(room_pos, room_neg) < amp:
                return None
            q2 = p[:2] - rng.uniform(amp, min(room_neg, 2.0) + 1e-9) * n
            r2 = p[:2] + rng.uniform(amp, min(room_pos, 2.0) + 1e-9) * n
            motion = {"type": "shuttle", "to_m": np.array([*r2, z]), "speed_mps": speed}
            fps = [_Footprint(_xy(q2), _xy(r2), r, parked=False)]
        else:  # circle whose orbit crosses the path around the path point
            rho = item.extra["rho"]
            c2 = p[:2] + rng.uniform(0.3, 0.7) * rho * n
            a0 = rng.uniform(-math.pi, math.pi)
            q2 = c2 + rho * np.array([math.cos(a0), math.sin(a0)])
            motion = {
                "type": "circle",
                "orbit_center_m": np.array([*c2, z]),
                "period_s": 2.0 * math.pi * rho / speed,
            }
            ring = (float(c2[0]), float(c2[1]), float(rho))
            fps = [_Footprint(_xy(q2), _xy(q2), r, parked=False, ring=ring)]
        shape: dict[str, Any] = {"type": "sphere", "radius_m": r}
        if "height" in item.extra:
            shape = {"type": "cylinder", "radius_m": r, "height_m": item.extra["height"]}
        ob = {**shape, "name": name, "center_m": np.array([*q2, z]), "motion": motion}
        return ob, fps


def _min_path_length(n_static: int, n_moving: int) -> float:
    """A path length that leaves room for the obstacles along it (typical sizes)."""
    return 2.0 * _END_MARGIN_M + n_static * (0.6 + PASSAGE_GAP_M) + n_moving * 1.3


def _round(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _round(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return [_round(float(v)) for v in x]
    if isinstance(x, (list, tuple)):
        return [_round(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return round(float(x), 3) + 0.0  # +0.0: no negative zeros
    return x


def _disturbance(spec: LevelSpec, rng: np.random.Generator) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if spec.current_mps[1] > 0:
        speed = rng.uniform(*spec.current_mps)
        out["current"] = {
            "speed_mps": speed,
            "direction_rad": rng.uniform(-math.pi, math.pi),
            "speed_std_mps": (0.3 if spec.force_noise_n[1] > 0 else 0.2) * speed,
            "direction_std_rad": rng.uniform(0.0, 0.3),
            "correlation_time_s": rng.uniform(10.0, 30.0),
        }
    if spec.force_noise_n[1] > 0:
        out["force_noise"] = {
            "max_n": rng.uniform(*spec.force_noise_n),
            "correlation_time_s": rng.uniform(0.5, 2.0),
        }
    if spec.uncertainty_scale[1] > 0:
        out["uncertainty"] = {
            "drag_scale": rng.uniform(*spec.uncertainty_scale),
            "added_mass_scale": rng.uniform(*spec.uncertainty_scale),
            "g_r_max": rng.uniform(*spec.g_max),
            "g_q_max": rng.uniform(*spec.g_max),
        }
    return out


def _as_rng(seed_or_rng: Any) -> tuple[np.random.Generator, int | None]:
    if isinstance(seed_or_rng, np.random.Generator):
        return seed_or_rng, None
    if isinstance(seed_or_rng, bool) or not isinstance(seed_or_rng, (int, np.integer)):
        raise TypeError(
            f"seed_or_rng must be a non-negative int or a numpy Generator, "
            f"got {type(seed_or_rng).__name__}"
        )
    if seed_or_rng < 0:
        raise ValueError(f"seed must be non-negative, got {seed_or_rng}")
    return np.random.default_rng(int(seed_or_rng)), int(seed_or_rng)


def generate_procedural(level: str, seed_or_rng: int | np.random.Generator,
                        turns: str = "level") -> Scenario:
    """A valid scenario of difficulty ``level`` drawn from a seed or from a Generator.

    With an int seed the result is deterministic and named ``procedural-<level>@<seed>``
    (which :func:`sur_gym.scenarios.load_scenario` accepts); with a Generator, only that
    generator is used and the name is ``procedural-<level>``.

    ``turns="one-way"`` (a training-distribution option; the named ``@<seed>`` layouts
    always use the level's turns) makes every bend of the path turn the same way by
    50-110 deg, so paths bend back on themselves as the paper's pool path does; the
    result is named ``procedural-<level>+one-way``.
    """
    if turns not in TURN_STYLES:
        from sur_gym.scenarios import ScenarioError

        raise ScenarioError(f"unknown turn style {turns!r}: use one of {', '.join(TURN_STYLES)}")
    if level not in LEVELS:
        from sur_gym.scenarios import ScenarioError

        raise ScenarioError(
            f"unknown procedural level '{level}': use one of {', '.join(PROCEDURAL_LEVELS)}"
        )
    spec = LEVELS[level]
    rng, seed = _as_rng(seed_or_rng)
    name = f"procedural-{level}" + (f"@{seed}" if seed is not None else "")
    if turns != "level":
        name += f"+{turns}"
    n_static = int(rng.integers(spec.n_static[0], spec.n_static[1] + 1))
    n_moving = int(rng.integers(spec.n_moving[0], spec.n_moving[1] + 1))
    for _ in range(_MAX_LAYOUT_ATTEMPTS):
        layout = _Layout(level, spec, rng, turns)
        try:
            layout.draw_path(_min_path_length(n_static, n_moving))
            layout.place_obstacles(n_static, n_moving)
        except _Reject:
            continue
        length = layout.path_length
        bounds: dict[str, Any] = (
            {"type": "open_water"}
            if layout.open_water
            else {"type": "pool", "min_m": layout.lo, "max_m": layout.hi}
        )
        data = _round(
            {
                "name": name,
                "description": (
                    f"Procedurally generated, level '{level}': {len(layout.path) - 1}"
                    f"-segment path of {length:.1f} m, {n_static} static and "
                    f"{n_moving} moving obstacles."
                ),
                "paper_ref": "procedural (sur_gym.scenarios.procedural); not from the paper",
                "bounds": bounds,
                "robots": [{"name": "sur0", "path_m": [list(p) for p in layout.path]}],
                "obstacles": layout.obstacles,
                "disturbance": _disturbance(spec, rng),
                "time_limit_s": math.ceil(length / TIME_LIMIT_SPEED_MPS + TIME_LIMIT_EXTRA_S),
            }
        )
        data["time_limit_s"] = float(data["time_limit_s"])
        try:
            return Scenario.model_validate(data)
        except ValueError:  # rounding pushed something over a limit: draw again
            continue
    raise RuntimeError(
        f"procedural generator could not build a '{level}' layout in "
        f"{_MAX_LAYOUT_ATTEMPTS} attempts (this is a bug)"
    )


# ----------------------------------------------------------------------------------------
# multi-robot layouts
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class MultiLevelSpec:
    """A multi-robot level; disturbances, open-water share and mover speeds come from
    the single-robot level of the same name (:data:`LEVELS`)."""

    box_m: tuple[float, float, float]
    n_robots: int  # default robot count of the level
    path_length_m: tuple[float, float]
    depth_spread_m: float  # per-robot depth offsets in +- this around a shared depth
    bend_prob: float  # chance that a path gets one bend before the crossing
    n_static: tuple[int, int]
    n_moving: tuple[int, int]


MULTI_LEVELS: dict[str, MultiLevelSpec] = {
    "easy": MultiLevelSpec((8.0, 8.0, 3.0), 2, (5.0, 6.0), 0.0, 0.0, (0, 1), (0, 0)),
    "medium": MultiLevelSpec((10.0, 10.0, 3.0), 3, (6.0, 7.5), 0.2, 0.3, (1, 2), (0, 1)),
    "hard": MultiLevelSpec((12.0, 12.0, 3.0), 4, (7.0, 9.0), 0.3, 0.6, (2, 4), (1, 1)),
}
MAX_MULTI_ROBOTS = 8
#: A robot that arrived parks at its target: it keeps this much more than touching
#: hulls (3-D) from every other robot's reference path (past that robot's first
#: ``MULTI_DEPARTURE_M`` of path, which it has left long before anyone arrives).
MULTI_PARK_MARGIN_M = 0.3
MULTI_DEPARTURE_M = 1.2
#: Starts (and targets) of different robots are at least this far apart.
MULTI_END_SPACING_M = 2.0 * R_HULL + 0.5
#: Path length needed per robot (beyond the level's range) so that the ends spread out.
MULTI_LENGTH_PER_ROBOT_M = 1.0
#: Radius around the common crossing point kept free of static obstacles and movers.
MULTI_CONFLICT_RADIUS_M = 1.2


def _subpath(path: np.ndarray, s0: float) -> np.ndarray:
    """The polyline from arc length ``s0`` on (the whole path if s0 <= 0)."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    acc = 0.0
    for k, length in enumerate(seg):
        if acc + length > s0:
            frac = max(0.0, (s0 - acc) / length)
            return np.vstack([path[k] + frac * (path[k + 1] - path[k]), path[k + 1:]])
        acc += length
    return path[-1:].repeat(2, axis=0)


def multi_robot_problems(s: Scenario) -> list[str]:
    """Rules a multi-robot scenario should meet beyond the schema (which already keeps
    the starts apart): robots that arrive park at their targets, so the targets are
    apart from each other and off the other robots' reference paths (past their first
    ``MULTI_DEPARTURE_M``). Empty for a one-robot scenario."""
    from sur_gym.path import distance_to_polyline
    from sur_gym.scenarios.schema import ROBOT_START_SPACING_M

    problems: list[str] = []
    n = len(s.robots)
    need_apart = 2.0 * R_HULL + ROBOT_START_SPACING_M
    need_off = 2.0 * R_HULL + MULTI_PARK_MARGIN_M
    targets = [s.target(i) for i in range(n)]
    for a in range(n):
        for b in range(a + 1, n):
            d = float(np.linalg.norm(targets[a] - targets[b]))
            if d < need_apart:
                problems.append(f"robots[{b}]: target is {d:.3g} m from the target of "
                                f"robots[{a}] (need >= {need_apart:g} m)")
    for k in range(n):
        for j in range(n):
            if j == k:
                continue
            rest = _subpath(s.path_array(j), MULTI_DEPARTURE_M)
            d = float(distance_to_polyline(targets[k][None], rest)[0])
            if d < need_off:
                problems.append(
                    f"robots[{k}]: target is {d:.3g} m from the path of robots[{j}] (need "
                    f">= {need_off:g} m past its first {MULTI_DEPARTURE_M:g} m: a robot "
                    f"that arrived would block it)")
    return problems


class _MultiLayout:
    """One attempt at a multi-robot layout (raises _Reject when it does not fit)."""

    def __init__(self, level: str, n: int, rng: np.random.Generator):
        self.level, self.n, self.rng = level, n, rng
        self.spec, self.base = MULTI_LEVELS[level], LEVELS[level]
        # more robots need longer paths (their 2n ends spread around the crossing) and
        # a larger box; the level's own count fits its table values
        lo, hi = self.spec.path_length_m
        extra = max(0.0, MULTI_LENGTH_PER_ROBOT_M * n - lo)
        self.lengths = (lo + extra, hi + extra)
        sx, sy, sz = self.spec.box_m
        if extra > 0.0:
            side = self.lengths[1] + 2.0 * _XY_MARGIN_M + 1.0
            sx, sy = max(sx, side), max(sy, side)
        self.lo = np.array([0.0, 0.0, -sz])
        self.hi = np.array([sx, sy, 0.0])
        self.open_water = bool(rng.random() < self.base.open_water_prob)
        self.paths: list[np.ndarray] = []
        self.obstacles: list[dict[str, Any]] = []
        self.footprints: list[_Footprint] = []

    def draw_paths(self) -> None:
        rng, spec, n = self.rng, self.spec, self.n
        lengths = rng.uniform(*self.lengths, size=n)
        room = 0.5 * (self.hi[:2] - self.lo[:2]) - _XY_MARGIN_M - 0.6 * lengths.max()
        jitter = np.maximum(room, 0.0)
        c = 0.5 * (self.lo[:2] + self.hi[:2]) + rng.uniform(-1.0, 1.0, size=2) * jitter
        self.centre = c
        z0 = rng.uniform(_Z_PATH[0] + spec.depth_spread_m + 0.2,
                         _Z_PATH[1] - spec.depth_spread_m - 0.2)
        theta0 = rng.uniform(0.0, math.pi)
        self.paths = []
        for k in range(n):
            theta = theta0 + math.pi * k / n + rng.uniform(-0.3, 0.3) * math.pi / n
            u = np.array([math.cos(theta), math.sin(theta)])
            if rng.random() < 0.5:
                u = -u
            perp = np.array([-u[1], u[0]])
            length = float(lengths[k])
            shift = rng.uniform(-0.1, 0.1) * length  # staggers the arrivals at the crossing
            mid = c + rng.uniform(-0.3, 0.3) * perp  # lines miss the centre by up to 0.3 m
            z = z0 + rng.uniform(-spec.depth_spread_m, spec.depth_spread_m)
            start = np.array([*(mid - (0.5 * length + shift) * u), z])
            target = np.array([*(mid + (0.5 * length - shift) * u), z])
            points = [start]
            if rng.random() < spec.bend_prob:
                frac = rng.uniform(0.2, 0.3)
                side = 1.0 if rng.random() < 0.5 else -1.0
                bend_xy = start[:2] + frac * length * u + side * rng.uniform(0.4, 0.9) * perp
                dz = rng.uniform(-0.2, 0.2) * frac * length if self.level == "hard" else 0.0
                points.append(np.array([*bend_xy, z + dz]))
            points.append(target)
            path = np.array(points)
            lo, hi = self.lo[:2] + _XY_MARGIN_M, self.hi[:2] - _XY_MARGIN_M
            if np.any(path[:, :2] < lo) or np.any(path[:, :2] > hi):
                raise _Reject("path outside the working region")
            if np.any(path[:, 2] < _Z_PATH[0]) or np.any(path[:, 2] > _Z_PATH[1]):
                raise _Reject("path outside the depth band")
            self.paths.append(path)
        ends = [p[0] for p in self.paths] + [p[-1] for p in self.paths]
        for a in range(len(ends)):
            for b in range(a + 1, len(ends)):
                if b == a + n:  # a robot's own start and target
                    continue
                if np.linalg.norm(ends[a] - ends[b]) < MULTI_END_SPACING_M:
                    raise _Reject("starts or targets too close")

    def _ends(self) -> list[np.ndarray]:
        return [p[0] for p in self.paths] + [p[-1] for p in self.paths]

    def _fits(self, fp: _Footprint, parked_gap: float) -> bool:
        """Clear of starts, targets, the conflict zone, the walls and placed footprints."""
        for k, p in enumerate(self._ends()):
            gap = END_CLEARANCE_M if k < self.n else parked_gap  # targets: parked robots
            if fp.distance(_Footprint.point(p, 0.0, parked=False)) - fp.radius < R_HULL + gap:
                return False
        zone = _Footprint.point(np.array([*self.centre, 0.0]), 0.0, parked=False)
        if fp.distance(zone) - fp.radius < MULTI_CONFLICT_RADIUS_M:
            return False
        return _clear_of_walls_and_placed(fp, self.lo, self.hi, self.open_water,
                                          self.footprints)

    def _path_point(self, k: int, lo_margin: float) -> tuple[np.ndarray, np.ndarray] | None:
        """A random point of path ``k`` at least ``lo_margin`` from its ends and outside
        the conflict zone, with the horizontal tangent there."""
        path = self.paths[k]
        seg = np.diff(path, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        total = float(lengths.sum())
        if total < 2 * lo_margin:
            return None
        s = self.rng.uniform(lo_margin, total - lo_margin)
        j = 0
        while j < len(lengths) - 1 and s > lengths[j]:
            s -= lengths[j]
            j += 1
        p = path[j] + min(s / lengths[j], 1.0) * seg[j]
        if np.linalg.norm(p[:2] - self.centre) < MULTI_CONFLICT_RADIUS_M + 0.4:
            return None
        return p, seg[j, :2] / np.linalg.norm(seg[j, :2])

    def place_static(self, count: int) -> None:
        rng = self.rng
        floor = self.lo[2]
        for i in range(count):
            for _ in range(_MAX_OBSTACLE_ATTEMPTS):
                hit = self._path_point(int(rng.integers(self.n)), 1.2)
                if hit is None:
                    continue
                p, tangent = hit
                normal = np.array([-tangent[1], tangent[0]])
                name = f"S{i + 1}"
                if rng.random() < 0.5:
                    r = rng.uniform(0.15, 0.35)
                    c = np.array([*(p[:2] + rng.uniform(-0.5, 0.5) * (r + R_HULL) * normal),
                                  p[2] + rng.uniform(-0.4, 0.4) * (r + R_HULL)])
                    if c[2] - r < floor or c[2] + r > 0.0:
                        continue
                    ob: dict[str, Any] = {"type": "sphere", "name": name, "center_m": c,
                                          "radius_m": r}
                else:
                    r = rng.uniform(0.05, 0.25)
                    c = np.array([*(p[:2] + rng.uniform(-0.6, 0.6) * (r + R_HULL) * normal),
                                  0.5 * floor])
                    ob = {"type": "cylinder", "name": name, "center_m": c, "radius_m": r,
                          "height_m": -floor}
                fp = _Footprint.point(c, r, parked=True)
                if self._fits(fp, PASSAGE_GAP_M):
                    self.obstacles.append(ob)
                    self.footprints.append(fp)
                    break
            else:
                raise _Reject("static obstacle")

    def place_movers(self, count: int) -> None:
        rng = self.rng
        for i in range(count):
            for _ in range(_MAX_OBSTACLE_ATTEMPTS):
                hit = self._path_point(int(rng.integers(self.n)), 1.5)
                if hit is None:
                    continue
                p, tangent = hit
                r = rng.uniform(0.15, 0.3)
                z = p[2] + rng.uniform(-0.1, 0.1)
                if z - r < self.lo[2] + 0.05 or z + r > -0.05:
                    continue
                angle = math.atan2(tangent[1], tangent[0]) + math.pi / 2 + rng.uniform(-0.4, 0.4)
                nrm = np.array([math.cos(angle), math.sin(angle)])
                amp_min = r + R_HULL + 0.3  # the far ends leave the path free
                q = p[:2] - rng.uniform(amp_min, 1.8) * nrm
                to = p[:2] + rng.uniform(amp_min, 1.8) * nrm
                fp = _Footprint(_xy(q), _xy(to), r, parked=False)
                if not self._fits(fp, END_CLEARANCE_M):
                    continue
                speed = rng.uniform(*self.base.mover_speed_mps)
                self.obstacles.append({
                    "type": "sphere", "name": f"D{i + 1}", "center_m": np.array([*q, z]),
                    "radius_m": r,
                    "motion": {"type": "shuttle", "to_m": np.array([*to, z]), "speed_mps": speed},
                })
                self.footprints.append(fp)
                break
            else:
                raise _Reject("moving obstacle")


def generate_procedural_multi(level: str, seed_or_rng: int | np.random.Generator,
                              n_robots: int | None = None) -> Scenario:
    """A valid multi-robot scenario of difficulty ``level``: ``n_robots`` (default: 2, 3
    and 4 for easy, medium and hard; at most :data:`MAX_MULTI_ROBOTS`) SURs whose
    reference paths all cross near one point, plus static obstacles (and, at medium and
    hard, a shuttling mover) away from that point. See docs/multi.md for the rules.

    With an int seed the result is deterministic and named
    ``procedural-multi-<level>@<seed>`` (``procedural-multi<n>-<level>@<seed>`` for a
    robot count other than the level's default), which
    :func:`sur_gym.scenarios.load_scenario` accepts.
    """
    if level not in MULTI_LEVELS:
        from sur_gym.scenarios import ScenarioError

        raise ScenarioError(
            f"unknown procedural level '{level}': use one of {', '.join(PROCEDURAL_LEVELS)}"
        )
    spec = MULTI_LEVELS[level]
    n = spec.n_robots if n_robots is None else n_robots
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not (
            2 <= n <= MAX_MULTI_ROBOTS):
        raise ValueError(f"n_robots must be an int in [2, {MAX_MULTI_ROBOTS}], got {n!r}")
    n = int(n)
    rng, seed = _as_rng(seed_or_rng)
    count = "" if n == spec.n_robots else str(n)
    name = f"procedural-multi{count}-{level}" + (f"@{seed}" if seed is not None else "")
    n_static = int(rng.integers(spec.n_static[0], spec.n_static[1] + 1))
    n_moving = int(rng.integers(spec.n_moving[0], spec.n_moving[1] + 1))
    for _ in range(_MAX_LAYOUT_ATTEMPTS):
        layout = _MultiLayout(level, n, rng)
        try:
            layout.draw_paths()
            layout.place_static(n_static)
            layout.place_movers(n_moving)
        except _Reject:
            continue
        lengths = [float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
                   for p in layout.paths]
        bounds: dict[str, Any] = (
            {"type": "open_water"}
            if layout.open_water
            else {"type": "pool", "min_m": layout.lo, "max_m": layout.hi}
        )
        data = _round({
            "name": name,
            "description": (
                f"Procedurally generated multi-robot layout, level '{level}': {n} SURs "
                f"whose paths ({min(lengths):.1f}-{max(lengths):.1f} m) cross near "
                f"({layout.centre[0]:.1f}, {layout.centre[1]:.1f}), {n_static} static and "
                f"{n_moving} moving obstacles."
            ),
            "paper_ref": "procedural (sur_gym.scenarios.procedural); not from the paper",
            "bounds": bounds,
            "robots": [{"name": f"sur{k}", "path_m": [list(p) for p in path]}
                       for k, path in enumerate(layout.paths)],
            "obstacles": layout.obstacles,
            "disturbance": _disturbance(layout.base, rng),
        })
        data["time_limit_s"] = float(
            math.ceil(max(lengths) / TIME_LIMIT_SPEED_MPS + TIME_LIMIT_EXTRA_S))
        try:
            scenario = Scenario.model_validate(data)
        except ValueError:  # rounding pushed something over a limit: draw again
            continue
        if multi_robot_problems(scenario):
            continue
        return scenario
    raise RuntimeError(
        f"procedural generator could not build a multi-robot '{level}' layout with {n} "
        f"robots in {_MAX_LAYOUT_ATTEMPTS} attempts"
    )
