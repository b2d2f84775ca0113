"""The scenario schema ``sur-scenario/1`` (pydantic v2 models).

One file on purpose (over 500 lines): one file format, whose models refer to each other.

A scenario is pure data: the world bounds (a pool box or open water), one or more robots
with their reference paths, static and moving obstacles, disturbances, and the episode
limits. ``docs/scenarios.md`` documents every field. Conventions: world frame x, y
horizontal, z up, water surface at z = 0 (depth = -z); SI units, named in each field.

All models are frozen and reject unknown keys. Cross-field rules (clearances, overlaps,
unique names) are checked by :class:`Scenario`'s model validator, which reports every
problem at once, each prefixed with the path of the offending field.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

import numpy as np
import yaml
from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, model_validator
from pydantic_core import PydanticCustomError

from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.scenarios.errors import PREFORMATTED_ERROR_TYPE

SCHEMA_ID = "sur-scenario/1"
#: Minimum hull-surface-to-obstacle-surface distance at every start and target.
OBSTACLE_CLEARANCE_M = 0.05
#: Consecutive waypoints closer than this are treated as duplicates.
MIN_WAYPOINT_SPACING_M = 0.01
#: Extra spacing (beyond touching hulls) between the starts of different robots.
ROBOT_START_SPACING_M = 0.1

# Physical ranges of every number a scenario sets (docs/scenarios.md, docs/robustness.md):
# wide enough for any pool or patch of sea the robot works in, narrow enough that a typo
# (a current of 1e10 m/s, a time limit of 1e300 s) is an error, not a result.
MAX_EXTENT_M = 10_000.0  # |coordinate| of any point: bounds, paths, obstacles
MAX_OBSTACLE_SIZE_M = 1_000.0  # radius and height
MAX_SPEED_MPS = 5.0  # obstacle motions (the robot cruises at about 0.2 m/s)
MAX_CURRENT_MPS = 3.0  # mean and std of the current (the strongest ocean currents)
MAX_FORCE_N = 50.0  # disturbance force bound (the robot's thrust is 5 N)
MAX_ACCELERATION_RADPS2 = 10.0  # the uncertain terms g_r, g_q
MAX_TIME_S = 3_600.0  # time limit; a stationary policy must end
MAX_CORRELATION_TIME_S = 86_400.0
MAX_ANGLE_RAD = 4 * math.pi  # headings and directions (two turns either way)
MAX_RADIUS_M = 100.0  # target and activation radii
MAX_WAYPOINTS = 10_000
MAX_OBSTACLES = 1_000
MAX_ROBOTS = 64

#: A finite float (NaN and +-inf rejected); ints are accepted, strings and bools are not.
Float = Annotated[float, Strict(), AllowInfNan(False)]
PositiveFloat = Annotated[Float, Field(gt=0)]
NonNegativeFloat = Annotated[Float, Field(ge=0)]
Coordinate = Annotated[Float, Field(ge=-MAX_EXTENT_M, le=MAX_EXTENT_M)]
Vec3 = tuple[Coordinate, Coordinate, Coordinate]
Angle = Annotated[Float, Field(ge=-MAX_ANGLE_RAD, le=MAX_ANGLE_RAD)]
Speed = Annotated[Float, Field(gt=0, le=MAX_SPEED_MPS)]
Size = Annotated[Float, Field(gt=0, le=MAX_OBSTACLE_SIZE_M)]
CorrelationTime = Annotated[Float, Field(gt=0, le=MAX_CORRELATION_TIME_S)]
Radius = Annotated[Float, Field(gt=0, le=MAX_RADIUS_M)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _fmt_point(p: Any) -> str:
    return "(" + ", ".join(f"{float(v):.3g}" for v in p) + ")"


# ----------------------------------------------------------------------------------------
# obstacle motions
# ----------------------------------------------------------------------------------------
class StaticMotion(_Model):
    """The obstacle does not move."""

    type: Literal["static"] = "static"

    def position(self, q: np.ndarray, t: float) -> np.ndarray:
        return np.array(q, dtype=float)

    def velocity(self, q: np.ndarray, t: float) -> np.ndarray:
        return np.zeros(3)


def _segment(q: np.ndarray, to_m: Vec3) -> tuple[np.ndarray, float]:
    d = np.asarray(to_m, dtype=float) - q
    length = float(np.linalg.norm(d))
    return (d / length if length > 0 else np.zeros(3)), length


class LinearMotion(_Model):
    """Paper eq. (12): from the initial centre Q straight to ``to_m`` (R) at constant
    speed, then it stays at R."""

    type: Literal["linear"] = "linear"
    to_m: Vec3
    speed_mps: Speed

    def position(self, q: np.ndarray, t: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        direction, length = _segment(q, self.to_m)
        return q + direction * min(self.speed_mps * max(t, 0.0), length)

    def velocity(self, q: np.ndarray, t: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        direction, length = _segment(q, self.to_m)
        moving = self.speed_mps * max(t, 0.0) < length
        return direction * self.speed_mps if moving else np.zeros(3)


class ShuttleMotion(_Model):
    """Back and forth between the initial centre Q and ``to_m`` (R) at constant speed
    (a triangle wave: Q at t = 0, R at t = |QR| / speed, Q again at twice that)."""

    type: Literal["shuttle"] = "shuttle"
    to_m: Vec3
    speed_mps: Speed

    def _phase(self, q: np.ndarray, t: float) -> tuple[np.ndarray, float, float]:
        direction, length = _segment(q, self.to_m)
        if length == 0.0:
            return direction, 0.0, 1.0
        s = math.fmod(self.speed_mps * max(t, 0.0), 2.0 * length)
        return (direction, s, 1.0) if s <= length else (direction, 2.0 * length - s, -1.0)

    def position(self, q: np.ndarray, t: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        direction, s, _ = self._phase(q, t)
        return q + direction * s

    def velocity(self, q: np.ndarray, t: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        direction, _, sign = self._phase(q, t)
        return direction * self.speed_mps * sign


class CircleMotion(_Model):
    """Counter-clockwise (seen from above) horizontal circle about ``orbit_center_m``
    through the initial centre; radius = horizontal distance, z stays constant."""

    type: Literal["circle"] = "circle"
    orbit_center_m: Vec3
    period_s: Annotated[Float, Field(gt=0, le=MAX_CORRELATION_TIME_S)]

    def _geometry(self, q: np.ndarray) -> tuple[float, float]:
        c = self.orbit_center_m
        return math.hypot(q[0] - c[0], q[1] - c[1]), math.atan2(q[1] - c[1], q[0] - c[0])

    def orbit_radius_m(self, q: np.ndarray) -> float:
        return self._geometry(np.asarray(q, dtype=float))[0]

    def position(self, q: np.ndarray, t: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        rho, a0 = self._geometry(q)
        a = a0 + 2.0 * math.pi * t / self.period_s
        c = self.orbit_center_m
        return np.array([c[0] + rho * math.cos(a), c[1] + rho * math.sin(a), q[2]])

    def velocity(self, q: np.ndarray, t: float) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        rho, a0 = self._geometry(q)
        omega = 2.0 * math.pi / self.period_s
        a = a0 + omega * t
        return np.array([-rho * omega * math.sin(a), rho * omega * math.cos(a), 0.0])


Motion = Annotated[
    Union[StaticMotion, LinearMotion, ShuttleMotion, CircleMotion],  # noqa: UP007
    Field(discriminator="type"),
]


# ----------------------------------------------------------------------------------------
# obstacles
# ----------------------------------------------------------------------------------------
class _ObstacleBase(_Model):
    name: str = Field(min_length=1)
    center_m: Vec3
    radius_m: Size
    motion: Motion = StaticMotion()

    @property
    def is_moving(self) -> bool:
        return not isinstance(self.motion, StaticMotion)

    def center_at(self, t: float) -> np.ndarray:
        """Centre position at time ``t`` (s) under the obstacle's motion."""
        return self.motion.position(np.asarray(self.center_m, dtype=float), t)

    def velocity_at(self, t: float) -> np.ndarray:
        return self.motion.velocity(np.asarray(self.center_m, dtype=float), t)

    def centre_waypoints(self) -> list[np.ndarray]:
        """Points whose bounding box contains every centre the motion ever reaches."""
        q = np.asarray(self.center_m, dtype=float)
        m = self.motion
        if isinstance(m, (LinearMotion, ShuttleMotion)):
            return [q, np.asarray(m.to_m, dtype=float)]
        if isinstance(m, CircleMotion):
            rho = m.orbit_radius_m(q)
            c = np.asarray(m.orbit_center_m, dtype=float)
            return [
                np.array([c[0] + dx, c[1] + dy, q[2]])
                for dx, dy in ((rho, 0), (-rho, 0), (0, rho), (0, -rho))
            ]
        return [q]

    def surface_distance(self, point: Any, t: float = 0.0) -> float:
        """Signed distance (m) from ``point`` to the obstacle's surface at time ``t``
        (negative inside)."""
        raise NotImplementedError


class SphereObstacle(_ObstacleBase):
    type: Literal["sphere"] = "sphere"

    def surface_distance(self, point: Any, t: float = 0.0) -> float:
        d = np.asarray(point, dtype=float) - self.center_at(t)
        return float(np.linalg.norm(d)) - self.radius_m


class CylinderObstacle(_ObstacleBase):
    """Vertical cylinder: axis through ``center_m``, spans center z +- height_m / 2."""

    type: Literal["cylinder"] = "cylinder"
    height_m: Size

    def surface_distance(self, point: Any, t: float = 0.0) -> float:
        p = np.asarray(point, dtype=float)
        c = self.center_at(t)
        radial = math.hypot(p[0] - c[0], p[1] - c[1]) - self.radius_m
        axial = abs(p[2] - c[2]) - 0.5 * self.height_m
        if radial <= 0.0 and axial <= 0.0:
            return max(radial, axial)
        return math.hypot(max(radial, 0.0), max(axial, 0.0))


Obstacle = Annotated[Union[SphereObstacle, CylinderObstacle], Field(discriminator="type")]  # noqa: UP007


# ----------------------------------------------------------------------------------------
# bounds
# ----------------------------------------------------------------------------------------
class PoolBounds(_Model):
    """Axis-aligned box; walls at min/max x and y, floor at min z, ``max_m`` z is
    usually the surface (0)."""

    type: Literal["pool"] = "pool"
    min_m: Vec3
    max_m: Vec3

    @model_validator(mode="after")
    def _ordered(self) -> PoolBounds:
        bad = [
            f"{ax}: {lo:g} >= {hi:g}"
            for ax, lo, hi in zip("xyz", self.min_m, self.max_m, strict=True)
            if lo >= hi
        ]
        if bad:
            raise PydanticCustomError(
                "pool_bounds",
                "min_m must be below max_m on every axis ({detail})",
                {"detail": "; ".join(bad)},
            )
        if self.max_m[2] > 0.0:
            raise PydanticCustomError(
                "pool_bounds",
                "max_m z = {z} is above the water surface z = 0",
                {"z": self.max_m[2]},
            )
        return self

    @property
    def size_m(self) -> np.ndarray:
        return np.asarray(self.max_m, dtype=float) - np.asarray(self.min_m, dtype=float)


class OpenWater(_Model):
    """No walls and no floor; only the surface z = 0 bounds the water."""

    type: Literal["open_water"] = "open_water"


Bounds = Annotated[Union[PoolBounds, OpenWater], Field(discriminator="type")]  # noqa: UP007


# ----------------------------------------------------------------------------------------
# robots and disturbances
# ----------------------------------------------------------------------------------------
class RobotSpec(_Model):
    name: str = Field(default="sur0", min_length=1)
    path_m: list[Vec3] = Field(min_length=2, max_length=MAX_WAYPOINTS)
    start_m: Vec3 | None = None
    heading_rad: Angle | None = None


class CurrentSpec(_Model):
    """First-order Gauss-Markov current around the mean speed and direction."""

    speed_mps: Annotated[Float, Field(ge=0, le=MAX_CURRENT_MPS)] = 0.0
    direction_rad: Angle = 0.0
    speed_std_mps: Annotated[Float, Field(ge=0, le=MAX_CURRENT_MPS)] = 0.0
    direction_std_rad: Annotated[Float, Field(ge=0, le=MAX_ANGLE_RAD)] = 0.0
    correlation_time_s: CorrelationTime = 20.0


class ForceNoiseSpec(_Model):
    """Bounded external disturbance force w_e (eq. 3)."""

    max_n: Annotated[Float, Field(ge=0, le=MAX_FORCE_N)] = 0.0
    correlation_time_s: CorrelationTime = 1.0


class UncertaintySpec(_Model):
    drag_scale: Annotated[Float, Field(ge=0, le=0.5)] = 0.0
    added_mass_scale: Annotated[Float, Field(ge=0, le=0.5)] = 0.0
    g_r_max: Annotated[Float, Field(ge=0, le=MAX_ACCELERATION_RADPS2)] = 0.0
    g_q_max: Annotated[Float, Field(ge=0, le=MAX_ACCELERATION_RADPS2)] = 0.0


class DisturbanceSpec(_Model):
    current: CurrentSpec = CurrentSpec()
    force_noise: ForceNoiseSpec = ForceNoiseSpec()
    uncertainty: UncertaintySpec = UncertaintySpec()


# ----------------------------------------------------------------------------------------
# the scenario
# ----------------------------------------------------------------------------------------
class Scenario(_Model):
    schema_: Literal["sur-scenario/1"] = Field(default=SCHEMA_ID, alias="schema")
    name: str = Field(min_length=1)
    description: str = ""
    paper_ref: str = ""
    bounds: Bounds
    robots: list[RobotSpec] = Field(min_length=1, max_length=MAX_ROBOTS)
    obstacles: list[Obstacle] = Field(default=[], max_length=MAX_OBSTACLES)
    disturbance: DisturbanceSpec = DisturbanceSpec()
    target_radius_m: Radius = 0.15
    time_limit_s: Annotated[Float, Field(gt=0, le=MAX_TIME_S)]
    activation_radius_m: Radius = 0.8

    model_config = ConfigDict(extra="forbid", frozen=True)

    # ----- convenience -------------------------------------------------------------
    @property
    def n_robots(self) -> int:
        return len(self.robots)

    def robot_start(self, i: int = 0) -> np.ndarray:
        r = self.robots[i]
        return np.asarray(r.start_m if r.start_m is not None else r.path_m[0], dtype=float)

    def robot_heading(self, i: int = 0) -> float:
        """Initial yaw: given, or the horizontal direction of the first segment that
        moves horizontally (0 if the whole path is vertical)."""
        r = self.robots[i]
        if r.heading_rad is not None:
            return float(r.heading_rad)
        path = self.path_array(i)
        for a, b in zip(path[:-1], path[1:], strict=True):
            dx, dy = b[0] - a[0], b[1] - a[1]
            if math.hypot(dx, dy) > 1e-9:
                return math.atan2(dy, dx)
        return 0.0

    def target(self, i: int = 0) -> np.ndarray:
        return np.asarray(self.robots[i].path_m[-1], dtype=float)

    def path_array(self, i: int = 0) -> np.ndarray:
        """Waypoints of robot ``i`` as an (n, 3) array."""
        return np.asarray(self.robots[i].path_m, dtype=float)

    def path_length_m(self, i: int = 0) -> float:
        path = self.path_array(i)
        return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict; ``Scenario.model_validate(s.to_dict()) == s``."""
        return self.model_dump(mode="json", by_alias=True)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)

    # ----- cross-field validation ----------------------------------------------------
    @model_validator(mode="after")
    def _check(self) -> Scenario:
        problems = scenario_problems(self)
        if problems:
            raise PydanticCustomError(
                PREFORMATTED_ERROR_TYPE, "{detail}", {"detail": "\n".join(problems)}
            )
        return self


def _bounds_problem(bounds: PoolBounds | OpenWater, p: Vec3) -> str | None:
    """Why the hull centred at ``p`` does not fit inside ``bounds`` (None if it does)."""
    R = HULL_RADIUS_M
    if isinstance(bounds, OpenWater):
        if p[2] > -R:
            where = "above the surface" if p[2] > 0 else "too close to the surface"
            return f"is {where}: needs {R:g} m hull clearance below the surface z = 0 (z <= {-R:g})"
        return None
    names = {
        ("x", 0): "x min",
        ("x", 1): "x max",
        ("y", 0): "y min",
        ("y", 1): "y max",
        ("z", 0): "the floor z min",
        ("z", 1): "the surface z max",
    }
    for k, ax in enumerate("xyz"):
        lo, hi = bounds.min_m[k], bounds.max_m[k]
        for side, wall, clearance in ((0, lo, p[k] - lo), (1, hi, hi - p[k])):
            if clearance < R - 1e-9:
                where = "outside the pool" if clearance < 0 else "too close to the pool boundary"
                return (
                    f"is {where}: needs {R:g} m hull clearance from {names[(ax, side)]} "
                    f"{wall:g} (has {clearance:.3g} m)"
                )
    return None


def _start_field(s: Scenario, i: int) -> str:
    return f"robots[{i}].start_m" if s.robots[i].start_m is not None else f"robots[{i}].path_m[0]"


def scenario_problems(s: Scenario) -> list[str]:
    """Every cross-field rule violation of ``s``, each starting with its field path."""
    problems: list[str] = []
    R = HULL_RADIUS_M

    # points of every robot: start, waypoints
    for i, robot in enumerate(s.robots):
        if robot.start_m is not None:
            why = _bounds_problem(s.bounds, robot.start_m)
            if why:
                problems.append(f"robots[{i}].start_m: start {_fmt_point(robot.start_m)} {why}")
        for j, wp in enumerate(robot.path_m):
            why = _bounds_problem(s.bounds, wp)
            if why:
                problems.append(f"robots[{i}].path_m[{j}]: waypoint {_fmt_point(wp)} {why}")
        for j in range(1, len(robot.path_m)):
            gap = math.dist(robot.path_m[j - 1], robot.path_m[j])
            if gap < MIN_WAYPOINT_SPACING_M:
                problems.append(
                    f"robots[{i}].path_m[{j}]: waypoint {_fmt_point(robot.path_m[j])} repeats "
                    f"the previous one ({gap:.3g} m apart, need >= {MIN_WAYPOINT_SPACING_M:g} m)"
                )

    # unique names
    for field, items in (("robots", s.robots), ("obstacles", s.obstacles)):
        seen: dict[str, int] = {}
        for k, item in enumerate(items):
            if item.name in seen:
                problems.append(
                    f"{field}[{k}].name: duplicate name '{item.name}' "
                    f"(also {field}[{seen[item.name]}])"
                )
            else:
                seen[item.name] = k

    # robot starts apart from each other
    min_sep = 2 * R + ROBOT_START_SPACING_M
    for a in range(len(s.robots)):
        for b in range(a + 1, len(s.robots)):
            d = float(np.linalg.norm(s.robot_start(a) - s.robot_start(b)))
            if d < min_sep:
                problems.append(
                    f"{_start_field(s, b)}: start is {d:.3g} m from the start of "
                    f"robots[{a}] (need >= {min_sep:g} m)"
                )

    # obstacles: inside the water, clear of starts and targets
    for k, ob in enumerate(s.obstacles):
        loc = f"obstacles[{k}]"
        if isinstance(ob.motion, CircleMotion):
            speed = 2 * math.pi * ob.motion.orbit_radius_m(ob.center_m) / ob.motion.period_s
            if speed > MAX_SPEED_MPS:
                problems.append(f"{loc}.motion.period_s: '{ob.name}' orbits at {speed:.3g} m/s, "
                                f"more than {MAX_SPEED_MPS:g} m/s (make period_s longer)")
        for c in ob.centre_waypoints():
            bad = None
            if isinstance(s.bounds, PoolBounds):
                lo, hi = s.bounds.min_m, s.bounds.max_m
                if any(c[a] < lo[a] - 1e-9 or c[a] > hi[a] + 1e-9 for a in range(3)):
                    bad = "outside the pool box"
            elif c[2] > 1e-9:
                bad = "above the water surface z = 0"
            if bad:
                what = "centre" if np.allclose(c, ob.center_m) else "motion reaches centre"
                field = "center_m" if what == "centre" else "motion"
                problems.append(f"{loc}.{field}: '{ob.name}' {what} {_fmt_point(c)} is {bad}")
                break
        checks: list[tuple[str, str, np.ndarray]] = []
        for i in range(len(s.robots)):
            checks.append((_start_field(s, i), "start", s.robot_start(i)))
            checks.append(
                (f"robots[{i}].path_m[{len(s.robots[i].path_m) - 1}]", "target", s.target(i))
            )
        for field, what, p in checks:
            times = [0.0]
            if isinstance(ob.motion, LinearMotion) and what == "target":
                times.append(math.inf)  # a linear mover parks at R for good
            for t in times:
                if math.isinf(t):
                    tt = 1e9
                    when = "at its final position"
                else:
                    tt = t
                    when = "at t = 0" if ob.is_moving else ""
                gap = ob.surface_distance(p, tt) - R
                if gap < OBSTACLE_CLEARANCE_M:
                    problems.append(
                        f"{loc}: obstacle '{ob.name}' {when + ' ' if when else ''}overlaps the "
                        f"robot {what} ({field} = {_fmt_point(p)}): hull clearance {gap:.3g} m, "
                        f"need >= {OBSTACLE_CLEARANCE_M:g} m"
                    )
    return problems
