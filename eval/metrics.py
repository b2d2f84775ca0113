"""Per-episode metrics (the paper's Table 3 and more), defined once for every report.

A :class:`Trajectory` is what an episode leaves behind: the robot's positions (the start
included), the commands, and per-step flags read from the env's ``info``. Every report,
table and leaderboard calls :func:`episode_metrics` on it, and every figure of the error
over time calls :func:`error_series`; nothing else computes a metric. How each metric is
labelled, scaled and aggregated in reports is :data:`METRIC_SPECS`.

Definitions (units in the names):
- ``success``: the target was reached without a collision before the time limit.
- ``on_path``: ``success``, and the robot stayed within :data:`ON_PATH_TOLERANCE_M`
  (0.5 m) of the reference path wherever no obstacle was active, i.e. ``success and
  max_tracking_error_m <= ON_PATH_TOLERANCE_M`` (``success`` alone where an obstacle was
  active at every step). ``success`` does not ask whether the path was followed, and a
  policy can exploit that: the shipped PPO agent swims straight to the target of
  ``pool_tracking`` (a U-shaped 6.09 m path whose target lies 1.4 m from the start:
  length 198 cm, maximum tracking error 70 cm, success 100 %) and wanders up to 3.4 m
  off the obstacle-free path of ``case1_tracking``, while SMC-APF's maximum tracking
  error there is 4 cm.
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

import numpy as np

from sur_gym.ideal import IdealPath, ideal_path
from sur_gym.path import distance_to_polyline
from sur_gym.reward import PATH_ERROR_SCALE_M
from sur_gym.scenarios import Scenario

#: how far from the reference path (m), wherever no obstacle is active, an ``on_path``
#: episode may go: the distance at which SUR-Obstacles-v1's reward already counts a robot
#: as wholly off the path (its path-error rate saturates), about one hull diameter
#: (0.54 m); one number for both, not a second one
ON_PATH_TOLERANCE_M = PATH_ERROR_SCALE_M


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
               description=f"success, within {ON_PATH_TOLERANCE_M:g} m of the path "
                           f"wherever no obstacle is active"),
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
        return {"waypoints_m": np.asarray(scenario.robots[robot].path_m, dtype=float),
                "target_m": np.asarray(scenario.robots[robot].path_m[-1], dtype=float),
                "ideal": (ideal_path(scenario, robot) if isinstance(scenario, Scenario)
                          else None)}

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
    tracking = float(err[free].max()) if free.any() else math.nan
    return {
        "success": success,
        # NaN (an obstacle active throughout): no obstacle-free step to hold to the path
        "on_path": success and (math.isnan(tracking) or tracking <= ON_PATH_TOLERANCE_M),
        "reached": bool(traj.reached),
        "collisions": int(traj.collision),
        "path_length_m": float(steps.sum()),
        "time_s": float(traj.time_s[-1]),
        "max_error_m": float(err.max()),
        "max_tracking_error_m": tracking,
        "rms_error_m": float(np.sqrt(np.mean(err**2))),
        "max_ideal_error_m": float(ideal_err.max()),
        "rms_ideal_error_m": float(np.sqrt(np.mean(ideal_err**2))),
        "min_clearance_m": float(np.min(traj.min_clearance_m)),
        "control_effort": float(np.mean(cmd**2)) if len(cmd) else 0.0,
        "chattering": float(np.mean(np.abs(np.diff(cmd, axis=0)))) if len(cmd) > 1 else 0.0,
        "final_distance_m": final_distance,
    }
