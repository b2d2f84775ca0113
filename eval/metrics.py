"""Per-episode metrics (the paper's Table 3 and more), defined once for every report.

A :class:`Trajectory` is what an episode leaves behind: the robot's positions (the start
included), the commands, and per-step flags read from the env's ``info``. Every report,
table and leaderboard calls :func:`episode_metrics` on it; nothing else computes a metric.

Definitions (units in the names):
- ``success``: the target was reached without a collision before the time limit.
- ``path_length_m``: distance travelled until the episode ended (Table 3 "Length").
- ``time_s``: simulated time until the episode ended (Table 3 "Time"); with ``success``
  this is the time to reach the target.
- ``max_error_m``: largest distance from the reference path, exact distance to the
  polyline (Table 3 "Maximum error"); ``max_tracking_error_m`` the same over the steps
  with no obstacle within its activation radius (the paper's "< 0.05 m without
  obstacles"); ``rms_error_m`` the root mean square distance.
- ``collisions``: number of collision events (0 or 1: a collision ends the episode).
- ``min_clearance_m``: smallest hull-surface to obstacle/wall/surface distance.
- ``control_effort``: mean over steps of the mean squared command (0..1).
- ``chattering``: mean over steps of the mean absolute command change (0..2), the
  smoothness measure (sliding-mode chattering shows up here).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from sur_gym.path import distance_to_polyline

METRIC_NAMES = ("success", "reached", "collisions", "path_length_m", "time_s", "max_error_m",
                "max_tracking_error_m", "rms_error_m", "min_clearance_m", "control_effort",
                "chattering", "final_distance_m")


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

    @classmethod
    def start(cls, scenario, info: dict[str, Any], robot: int = 0) -> Trajectory:
        traj = cls(waypoints_m=np.asarray(scenario.robots[robot].path_m, dtype=float),
                   target_m=np.asarray(scenario.robots[robot].path_m[-1], dtype=float))
        traj._add(info)
        return traj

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


def episode_metrics(traj: Trajectory) -> dict[str, float | bool | int]:
    pos = np.asarray(traj.position_m, dtype=float)
    cmd = np.asarray(traj.command, dtype=float).reshape(-1, 3)
    err = distance_to_polyline(pos, traj.waypoints_m)
    free = ~np.asarray(traj.obstacle_active, dtype=bool)
    steps = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    final_distance = (float(np.linalg.norm(pos[-1] - traj.target_m))
                      if traj.target_m is not None else math.nan)
    return {
        "success": bool(traj.reached and not traj.collision),
        "reached": bool(traj.reached),
        "collisions": int(traj.collision),
        "path_length_m": float(steps.sum()),
        "time_s": float(traj.time_s[-1]),
        "max_error_m": float(err.max()),
        "max_tracking_error_m": float(err[free].max()) if free.any() else math.nan,
        "rms_error_m": float(np.sqrt(np.mean(err**2))),
        "min_clearance_m": float(np.min(traj.min_clearance_m)),
        "control_effort": float(np.mean(cmd**2)) if len(cmd) else 0.0,
        "chattering": float(np.mean(np.abs(np.diff(cmd, axis=0)))) if len(cmd) > 1 else 0.0,
        "final_distance_m": final_distance,
    }
