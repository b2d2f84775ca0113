"""PID: cascaded proportional-integral-derivative control (the paper's comparison [26]).

Loops, batched over robots, no model of the robot beyond the actuator ranges:

- guidance: line of sight to the aim point ``aim_distance_m`` ahead on the path (shared
  with SMC-APF, including the corner fillets and the integral LOS term that removes the
  offset of a cross current); its course is the heading reference ``psi_d``;
- heading: ``yaw = Kp e + Ki int(e) - Kd r`` with ``e = wrap(psi_d - psi)``;
- depth -> pitch: ``theta_d = theta_path - Kz e_z - Kzi int(e_z)`` where ``e_z`` is the
  height of the nearest path point above the robot and ``theta_path`` the slope of the
  aim line (nose down positive); then ``pitch = Kt (theta_d - theta) + Kti int(...) -
  Kq q`` (the derivative on q damps the pendulum-like pitch; the integral carries the
  restoring moment);
- surge: ``surge = u_ff + Kp_u (u_d - u) + Ki_u int(...)`` with ``u_ff`` the command
  that holds the cruise speed (a constant).

Obstacles: the sonar memory and the Fig. 4 tangent rule of ``baselines.avoidance``
turn the heading reference to pass a sensed obstacle at the safety radius, and the speed
drops near it; no repulsion field and no moving-obstacle logic (those belong to SMC-APF).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.avoidance import SideConfig
from baselines.base import register_policy
from baselines.common import Decoded, angle_of, elevation_of, wrap
from baselines.controller import AvoidanceConfig, GuidanceConfig, GuidedController
from baselines.guidance import mix_commands, surface_guard
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.sensor import SensorConfig


@dataclasses.dataclass(frozen=True)
class PIDGains:
    """Gains (commands are normalised to [-1, 1]; angles in rad, depths in m)."""

    heading_kp: float = 1.0  # per rad
    heading_ki: float = 0.02  # per rad s
    heading_kd: float = 1.5  # per rad/s
    depth_kp: float = 1.0  # rad of pitch per m
    depth_ki: float = 0.1  # rad per m s
    pitch_kp: float = 2.0  # per rad
    pitch_ki: float = 0.8  # per rad s
    pitch_kd: float = 2.0  # per rad/s
    surge_kp: float = 2.0  # per m/s
    surge_ki: float = 0.5  # per m
    heading_integral_limit: float = 0.1  # anti-windup bounds of the integral terms'
    integral_limit: float = 0.5  # contributions (heading; depth, pitch, surge)


@dataclasses.dataclass(frozen=True)
class PIDConfig:
    gains: PIDGains = PIDGains()
    cruise_speed_mps: float = 0.2
    min_speed_mps: float = 0.08
    max_pitch_rad: float = float(np.radians(25.0))
    surface_climb_gain: float = 5.0
    guidance: GuidanceConfig = GuidanceConfig(ilos_gain=0.25, aim_distance_m=0.6,
                                              max_approach_rad=0.35)
    # r_a_m and tie_rad tuned on the dev set (eval/tune_baselines.py)
    avoidance: AvoidanceConfig = AvoidanceConfig(watch_moving=False, r_a_m=0.5,
                                                 side=SideConfig(tie_rad=1.0))


class PIDPolicy(GuidedController):
    """Cascaded PID path following with a tangent-rule detour around sensed obstacles."""

    name = "pid"
    version = "1"

    def __init__(self, config: PIDConfig = PIDConfig(), sensor: SensorConfig | None = None,
                 params: SURParams = DEFAULT_PARAMS, dt_s: float = 0.1):
        super().__init__(config.guidance, config.avoidance, sensor, params, dt_s)
        self.cfg = config
        self.u_ff = float(self.plane.cruise_command(np.array(config.cruise_speed_mps)))

    def _resize_state(self, n: int) -> None:
        # integrals: heading, depth, pitch, surge
        self.integrals = np.zeros((n, 4))

    def _reset_robots(self, mask, dec, scenarios) -> None:
        self.integrals[mask] = 0.0

    def _integrate(self, k: int, error: np.ndarray, gain: float) -> np.ndarray:
        """Integral term k (anti-windup: its contribution is bounded)."""
        g = self.cfg.gains
        lim = (g.heading_integral_limit if k == 0 else g.integral_limit) / max(gain, 1e-9)
        self.integrals[:, k] = np.clip(self.integrals[:, k] + self.dt * error, -lim, lim)
        return gain * self.integrals[:, k]

    def heading_reference(self, dec: Decoded) -> tuple[np.ndarray, np.ndarray, dict]:
        """Desired heading and pitch-path angle (rad) and the avoidance diagnostics."""
        ahead = self.path_ahead(dec)
        direction = self.los(dec, ahead)
        block = self.blocking(dec, direction, ahead)
        # a held heading (looking round before choosing a side) overrides the course
        psi_d = np.where(block["creep"], angle_of(block["watch_dir"]),
                         block["course"] + block["deflection"])
        theta_path = -elevation_of(direction)
        return psi_d, theta_path, block

    def _act(self, dec: Decoded) -> np.ndarray:
        cfg, g = self.cfg, self.cfg.gains
        psi_d, theta_path, block = self.heading_reference(dec)
        # heading PID
        e_psi = wrap(psi_d - dec.psi)
        yaw = g.heading_kp * e_psi + self._integrate(0, e_psi, g.heading_ki) \
            - g.heading_kd * dec.omega_b[:, 2]
        # depth -> pitch cascade (e_z > 0: the path is above the robot)
        e_z = dec.cross_w[:, 2]
        theta_d = theta_path - g.depth_kp * e_z - self._integrate(1, e_z, g.depth_ki)
        # near the surface the climb is limited like for every controller
        up = np.stack([np.cos(psi_d), np.sin(psi_d), -np.tan(theta_d)], axis=1)
        theta_d = -elevation_of(surface_guard(up, dec.depth, self.avoidance.min_depth_m,
                                              cfg.surface_climb_gain))
        theta_d = np.clip(theta_d, -cfg.max_pitch_rad, cfg.max_pitch_rad)
        e_theta = theta_d - dec.theta
        pitch = g.pitch_kp * e_theta + self._integrate(2, e_theta, g.pitch_ki) \
            - g.pitch_kd * dec.omega_b[:, 1]
        # surge PI around the cruise command
        av = self.avoidance
        speed = np.full(dec.n, cfg.cruise_speed_mps)
        near = np.clip((self._nearest(block) - av.r_a_m) / (av.r_s_m - av.r_a_m), 0.0, 1.0)
        speed *= np.where(block["slow_down"], 0.5 + 0.5 * near, 1.0)
        speed *= np.clip(np.cos(e_psi), 0.3, 1.0)
        speed = np.where(block["creep"], block["creep_speed"],
                         np.maximum(speed, cfg.min_speed_mps))
        e_u = speed - dec.vel_b[:, 0]
        surge = self.u_ff * speed / cfg.cruise_speed_mps + g.surge_kp * e_u \
            + self._integrate(3, e_u, g.surge_ki)
        return mix_commands(surge, yaw, pitch)

    @staticmethod
    def _nearest(block: dict) -> np.ndarray:
        d = np.where(block["valid"], np.linalg.norm(block["rel"], axis=2), np.inf)
        return d.min(axis=1) if d.shape[1] else np.full(d.shape[0], np.inf)


register_policy("pid", PIDPolicy)
