"""Per-episode metrics (the paper's Table 3 and more), defined once for every report.

A :class:`Trajectory` is what an episode leaves behind: the robot's positions (the start
included), the commands, and per-step flags read from the env's ``info``. Every report,
table and leaderboard calls :func:`episode_metrics` on it, and every figure of the error
over time calls :func:`error_series`; nothing else computes a metric. How each metric is
labelled, scaled and aggregated in reports is :data:`METRIC_SPECS`.

Definitions (units in the names):
- ``success``: the target was reached without a collision before the time limit.
- ``path_coverage``: the share of the reference path's free stretches that the hull
  centre came within the scenario's activation radius R_s of. A path point is free when
  every obstacle's surface stays at least R_s from it throughout the episode (movers
  sampled every :data:`OBSTACLE_TIME_STEP_S`): no obstacle gives a reason to leave it by
  more than R_s (Fig. 4: avoidance acts inside R_s). The path is sampled every
  :data:`PATH_SPACING_M`. NaN where no point is free.
- ``on_path``: ``success`` with ``path_coverage`` at least :data:`ON_PATH_MIN_COVERAGE`
  (``success`` alone where no path point is free). ``success`` does not ask whether the
  path was followed, and a policy can exploit that: the shipped PPO agent swims straight
  to the target of ``pool_tracking`` (a U-shaped 6.09 m path whose target lies 1.4 m from
  the start: length 198 cm, success 100 %, coverage 0.35) and of ``case1_tracking``
  (coverage 0.14), where SMC-APF covers the whole free path. A maximum-error threshold
  cannot tell the two apart: SMC-APF's return to the path after an avoidance takes it
  0.3-1.6 m off on ``case2_static`` and ``case3_moving`` while no obstacle is active.
- ``reached``: the target was reached (hull centre within the scenario's
  ``target_radius_m``, 0.15 m by default); a collision ends the episode first, so
  ``reached`` implies no collision in SUR-Obstacles-v0.
- ``path_length_m``: distance travelled until the episode ended (Table 3 "Length"); with
  ``success`` this is the distance travelled to reach the target.
- ``time_s``: simulated time until the episode ended (Table 3 "Time"); with ``success``
  this is the time to reach the target.
- ``max_error_m``: largest distance from the reference path, exact distance to the
  polyline (Table 3 "Maximum error"); ``max_tracking_error_m`` the same over the steps
  with no obstacle within its activation radius (the paper's "< 0.05 m without
  obstacles"; NaN if an obstacle was active at every step); ``rms_error_m`` the root mean
  square distance over all recorded states.
- ``max_ideal_error_m`` and ``rms_ideal_error_m``: the same against the scenario's ideal
  avoidance trajectory (:mod:`sur_gym.ideal`: the shortest path through the waypoints
  that keeps hull radius + 5 cm from every static obstacle; the nearest one where several
  tie), over the whole episode (a swerve for a mover counts); NaN for a trajectory
  started from something that is not a :class:`~sur_gym.scenarios.Scenario` (no
  obstacles known). ``max_ideal_error_m`` is what the paper's Table 3 "Maximum error"
  measures (its Fig. 18b: the error "compared to the ideal trajectory");
  ``max_error_m`` of a run without a collision can never drop below
  :func:`sur_gym.ideal.min_max_error_m` (0.32 m on ``table3``).
- ``collisions``: number of collision events (0 or 1: a collision ends the episode).
- ``min_clearance_m``: smallest hull-surface to obstacle/wall/floor/surface distance
  (negative: the hull penetrated, i.e. a collision).
- ``control_effort``: mean over steps of the mean squared command (0..1).
- ``chattering``: mean over steps of the mean absolute command change (0..2), the
  smoothness measure (sliding-mode chattering shows up here).
- ``final_distance_m``: distance from the hull centre to the target at the end.

The error series holds one value per recorded state (the start included), so a
trajectory of T steps has T + 1 errors.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numba
import numpy as np

from sur_gym.ideal import IdealPath, ideal_path
from sur_gym.obstacles import (
    MOTION_STATIC,
    O_HALF_HEIGHT,
    O_KIND,
    O_MOTION,
    O_RADIUS,
    OBSTACLE_FIELDS,
    obstacle_center,
    pack_obstacle,
    surface_distance,
)
from sur_gym.path import distance_to_polyline
from sur_gym.scenarios import Scenario

#: path_coverage: the path is sampled every PATH_SPACING_M, moving obstacles every
#: OBSTACLE_TIME_STEP_S of the episode (they move at most a few tenths of a metre in that
#: time, against an activation radius of 0.8-1 m)
PATH_SPACING_M = 0.05
OBSTACLE_TIME_STEP_S = 1.0
#: the share of the free path an ``on_path`` episode covers at least. Measured on dev
#: seeds (90000-90004 on the paper scenarios, dev layouts 500000-500039 of each procedural
#: level): SMC-APF's successes cover 0.83-1.0 of it, PPO's straight swims to the target of
#: the paper scenarios 0.12-0.48
ON_PATH_MIN_COVERAGE = 0.8


@dataclasses.dataclass(frozen=True)
class MetricSpec:
    """How one metric is typed, labelled and aggregated in results and reports.

    ``kind`` is the Python type of the per-episode value (``float`` metrics may be NaN);
    ``better`` is ``"higher"``, ``"lower"`` or ``""`` (no order); ``over`` is ``"all"``
    (aggregated over every episode) or ``"success"`` (over successful episodes only: the
    three Table 3 metrics, length, time and maximum error, describe runs that reach the
    target, and a run that crashes early is neither short nor accurate); reports show
    ``value * report_scale`` in ``report_unit``.
    """

    name: str
    kind: type
    label: str
    unit: str
    better: str
    over: str = "all"
    report_scale: float = 1.0
    report_unit: str = ""
    description: str = ""


METRIC_SPECS: dict[str, MetricSpec] = {s.name: s for s in (
    MetricSpec("success", bool, "Success", "", "higher",
               description="target reached without a collision before the time limit"),
    MetricSpec("on_path", bool, "On path", "", "higher",
               description=f"success covering at least {ON_PATH_MIN_COVERAGE:g} of the "
                           f"path's free stretches (path_coverage)"),
    MetricSpec("path_coverage", float, "Path coverage", "", "higher", "success",
               description="share of the path's free stretches (R_s from every obstacle) "
                           "passed within R_s"),
    MetricSpec("reached", bool, "Reached", "", "higher",
               description="target reached (within target_radius_m)"),
    MetricSpec("collisions", int, "Collisions", "", "lower",
               description="collision events (0 or 1, a collision ends the episode)"),
    MetricSpec("path_length_m", float, "Length", "m", "lower", "success", 100.0, "cm",
               "distance travelled until the end (Table 3 Length)"),
    MetricSpec("time_s", float, "Time", "s", "lower", "success", 1.0, "s",
               "simulated time until the end (Table 3 Time)"),
    MetricSpec("max_error_m", float, "Max error", "m", "lower", "success", 100.0, "cm",
               "largest distance from the reference path (Table 3 Maximum error)"),
    MetricSpec("max_tracking_error_m", float, "Max tracking error", "m", "lower", "all",
               100.0, "cm", "largest path distance while no obstacle is active"),
    MetricSpec("rms_error_m", float, "RMS error", "m", "lower", "all", 100.0, "cm",
               "root mean square path distance"),
    MetricSpec("max_ideal_error_m", float, "Max ideal error", "m", "lower", "success", 100.0,
               "cm", "largest distance from the ideal avoidance trajectory"),
    MetricSpec("rms_ideal_error_m", float, "RMS ideal error", "m", "lower", "all", 100.0,
               "cm", "root mean square distance from the ideal avoidance trajectory"),
    MetricSpec("min_clearance_m", float, "Min clearance", "m", "higher", "all", 100.0, "cm",
               "smallest hull-surface clearance to obstacles and boundaries"),
    MetricSpec("control_effort", float, "Control effort", "", "lower", "all", 1.0, "",
               "mean squared command, 0..1"),
    MetricSpec("chattering", float, "Chattering", "", "lower", "all", 1.0, "",
               "mean absolute command change per step, 0..2"),
    MetricSpec("final_distance_m", float, "Final distance", "m", "lower", "all", 100.0, "cm",
               "distance to the target at the end"),
)}

METRIC_NAMES = tuple(METRIC_SPECS)
#: the flags aggregated as a rate with its interval (``<name>_rate``, ``<name>_ci95``)
#: instead of a :class:`eval.results.MetricSummary`
RATE_METRICS = ("success", "on_path")


def aggregate_keys(name: str) -> tuple[str, ...]:
    """The keys of metric ``name`` in an aggregate (:data:`eval.results.Aggregate`):
    ``<name>_rate`` and ``<name>_ci95`` for a rate, else ``name``."""
    return (f"{name}_rate", f"{name}_ci95") if name in RATE_METRICS else (name,)


@dataclasses.dataclass
class Trajectory:
    waypoints_m: np.ndarray  # [W, 3] reference path
    time_s: list[float] = dataclasses.field(default_factory=list)  # [T + 1], from 0
    position_m: list[np.ndarray] = dataclasses.field(default_factory=list)  # [T + 1, 3]
    command: list[np.ndarray] = dataclasses.field(default_factory=list)  # [T, 3]
    obstacle_active: list[bool] = dataclasses.field(default_factory=list)  # [T + 1]
    min_clearance_m: list[float] = dataclasses.field(default_factory=list)  # [T + 1]
    collision: bool = False
    reached: bool = False
    target_m: np.ndarray | None = None
    ideal: IdealPath | None = None  # the scenario's ideal trajectory (None: unknown)
    # the scenario's obstacles as sur_gym.obstacles rows [O, fields] and its activation
    # radius R_s (m), for path_coverage (None: unknown, every path point counts as free)
    obstacles: np.ndarray | None = None
    activation_radius_m: float | None = None

    @classmethod
    def start(cls, scenario, info: dict[str, Any], robot: int = 0) -> Trajectory:
        traj = cls(**cls._reference(scenario, robot))
        traj._add(info)
        return traj

    @classmethod
    def from_arrays(cls, scenario, robot: int = 0, **recorded: Any) -> Trajectory:
        """A whole episode at once (a batched recorder's arrays): ``time_s``,
        ``position_m``, ``command``, ``obstacle_active``, ``min_clearance_m`` (the fields'
        lengths as :meth:`record` builds them), ``collision``, ``reached``."""
        return cls(**cls._reference(scenario, robot), **recorded)

    @staticmethod
    def _reference(scenario, robot: int) -> dict[str, Any]:
        known = isinstance(scenario, Scenario)
        return {"waypoints_m": np.asarray(scenario.robots[robot].path_m, dtype=float),
                "target_m": np.asarray(scenario.robots[robot].path_m[-1], dtype=float),
                "ideal": ideal_path(scenario, robot) if known else None,
                "obstacles": (np.array([pack_obstacle(o) for o in scenario.obstacles]
                                       ).reshape(-1, OBSTACLE_FIELDS) if known else None),
                "activation_radius_m": float(scenario.activation_radius_m) if known else None}

    def _add(self, info: dict[str, Any]) -> None:
        self.time_s.append(float(info["time_s"]))
        self.position_m.append(np.array(info["position"], dtype=float))
        self.obstacle_active.append(bool(info["obstacle_active"]))
        self.min_clearance_m.append(float(info["min_clearance_m"]))

    def record(self, command: np.ndarray, info: dict[str, Any]) -> None:
        """Add one step: the command sent and the info the env returned."""
        self.command.append(np.clip(np.asarray(command, dtype=float), -1.0, 1.0))
        self._add(info)
        self.collision = self.collision or bool(info["collision"])
        self.reached = self.reached or bool(info["reached"])

    def arrays(self) -> dict[str, np.ndarray]:
        return {"time_s": np.asarray(self.time_s), "position_m": np.asarray(self.position_m),
                "command": np.asarray(self.command).reshape(-1, 3)}


def error_series(traj: Trajectory) -> np.ndarray:
    """Distance (m) from the reference polyline of every recorded state [T + 1]."""
    return distance_to_polyline(np.asarray(traj.position_m, dtype=float), traj.waypoints_m)


def ideal_error_series(traj: Trajectory) -> np.ndarray:
    """Distance (m) from the ideal trajectory of every recorded state [T + 1] (NaN if the
    trajectory has none)."""
    positions = np.asarray(traj.position_m, dtype=float)
    if traj.ideal is None:
        return np.full(len(positions), np.nan)
    return traj.ideal.distance_m(positions)


def path_points(waypoints_m: np.ndarray, spacing_m: float = PATH_SPACING_M) -> np.ndarray:
    """Points [P, 3] along the polyline, at most ``spacing_m`` apart, both ends included."""
    wps = np.asarray(waypoints_m, dtype=float)
    parts = [a + (b - a) * np.linspace(0.0, 1.0, max(int(np.ceil(np.linalg.norm(b - a)
                                                                 / spacing_m)), 1),
                                       endpoint=False)[:, None]
             for a, b in zip(wps[:-1], wps[1:], strict=True)]
    return np.concatenate([*parts, wps[-1:]])


@numba.njit(cache=True)
def _clear_of_obstacles(points, rows, times, radius_m, free):
    """``free[i]`` stays True while every obstacle's surface is at least ``radius_m`` from
    point i at every time of ``times`` (a static obstacle: at its one position)."""
    centre = np.zeros(3)
    for k in range(rows.shape[0]):
        n_times = 1 if int(rows[k, O_MOTION]) == MOTION_STATIC else times.shape[0]
        for j in range(n_times):
            obstacle_center(rows[k], times[j], centre)
            for i in range(points.shape[0]):
                if free[i] and surface_distance(
                        points[i, 0], points[i, 1], points[i, 2], int(rows[k, O_KIND]),
                        centre[0], centre[1], centre[2], rows[k, O_RADIUS],
                        rows[k, O_HALF_HEIGHT]) < radius_m:
                    free[i] = False


def path_coverage(traj: Trajectory) -> float:
    """``path_coverage`` of the module docstring: the share of the free path points that
    the hull centre passed within R_s of (NaN where none is free; with no obstacle list
    known every point is free, and without R_s the schema's default is the tolerance)."""
    points = path_points(traj.waypoints_m)
    radius = (traj.activation_radius_m if traj.activation_radius_m is not None
              else Scenario.model_fields["activation_radius_m"].default)
    free = np.ones(len(points), dtype=bool)
    if traj.obstacles is not None and len(traj.obstacles):
        times = np.asarray(traj.time_s, dtype=float)
        # the recorded times about OBSTACLE_TIME_STEP_S apart, and the last
        picks = np.unique(np.searchsorted(times, np.arange(0.0, times[-1],
                                                           OBSTACLE_TIME_STEP_S)))
        _clear_of_obstacles(points, np.ascontiguousarray(traj.obstacles, dtype=float),
                            np.append(times[picks], times[-1]), float(radius), free)
    if not free.any():
        return math.nan
    pos = np.asarray(traj.position_m, dtype=float)
    track = pos if len(pos) > 1 else np.repeat(pos, 2, axis=0)  # a polyline of >= 1 segment
    return float(np.mean(distance_to_polyline(points[free], track) <= radius))


def episode_metrics(traj: Trajectory) -> dict[str, float | bool | int]:
    """Every metric of :data:`METRIC_SPECS` for one episode (see the module docstring)."""
    pos = np.asarray(traj.position_m, dtype=float)
    cmd = np.asarray(traj.command, dtype=float).reshape(-1, 3)
    err = error_series(traj)
    ideal_err = ideal_error_series(traj)
    free = ~np.asarray(traj.obstacle_active, dtype=bool)
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    final_distance = (float(np.linalg.norm(pos[-1] - traj.target_m))
                      if traj.target_m is not None else math.nan)
    success = bool(traj.reached and not traj.collision)
    coverage = path_coverage(traj)
    return {
        "success": success,
        # NaN: no path point is free of obstacles, nothing to hold the robot to
        "on_path": success and (math.isnan(coverage) or coverage >= ON_PATH_MIN_COVERAGE),
        "path_coverage": coverage,
        "reached": bool(traj.reached),
        "collisions": int(traj.collision),
        "path_length_m": float(steps.sum()),
        "time_s": float(traj.time_s[-1]),
        "max_error_m": float(err.max()),
        "max_tracking_error_m": float(err[free].max()) if free.any() else math.nan,
        "rms_error_m": float(np.sqrt(np.mean(err**2))),
        "max_ideal_error_m": float(ideal_err.max()),
        "rms_ideal_error_m": float(np.sqrt(np.mean(ideal_err**2))),
        "min_clearance_m": float(np.min(traj.min_clearance_m)),
        "control_effort": float(np.mean(cmd**2)) if len(cmd) else 0.0,
        "chattering": float(np.mean(np.abs(np.diff(cmd, axis=0)))) if len(cmd) > 1 else 0.0,
        "final_distance_m": final_distance,
    }
