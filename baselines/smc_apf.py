"""SMC-APF: Lyapunov (LOS) guidance + sliding-mode heading/pitch control + APF avoidance.

The paper's method (Sects. 2-3, eqs. 14-38), batched over robots. One control step:

1. Guidance (eqs. 14-17). The along/cross/vertical errors of eq. (14) are what the
   observation's path vectors encode; the virtual angle beta_d points the desired
   velocity at an aim point ``aim_distance_m`` ahead on the (corner-filleted) path, so
   that V1 = l^2 / 2 about that moving point decreases (eq. 17): ``v_d = u_d dir``.
2. Obstacle avoidance (Fig. 4, eqs. 31-37). Obstacle points come from the range beam
   (``baselines.avoidance.SonarMemory``). A point is *active* when its horizontal
   distance D < R_s; if the desired course passes inside its safety circle R_a the course
   is turned onto the tangent of that circle (on the latched side), so that the robot
   converges to the band R_a <= R <= R_s; the repulsion of eq. (37) from the nearest
   point is added to the guidance vector ("the synthetic force of the repulsion and the
   attraction"). A new echo is first looked at (``baselines.avoidance.Encounter``): an
   obstacle that moves is let pass, a static one is avoided.
3. Kinetic layer (the "C_input" of eq. 38). A sphere's velocity is not its heading: the
   thrust is aimed, with the nominal translational model, where it produces the desired
   velocity: ``F = m11 (K_v (v_d - v) + a_fillet - a_dist) + (X_u + X_uu |v|) v``, where
   ``a_dist`` is a disturbance observer's estimate of what the model does not explain
   (current, disturbance force w_e, model error) and ``a_fillet`` the centripetal
   acceleration of the corner fillet. The heading and pitch that point the surge axis
   along +-F are the references psi_d, theta_d of the next stage; the surge command is
   the component of F along the surge axis (negative: braking).
4. Sliding-mode control (eqs. 18-30) of yaw and pitch on psi_d, theta_d passed through a
   second-order command filter (which also gives their first and second derivatives):
   z1 = psi - psi_d, z2 = z1_dot + k2 z1, S = k3 z1 + z2, and the desired angular
   acceleration ``psi_ddot = psi_d_ddot - (k2 + k3) z1_dot - h1 (S + eps1 tanh(S /
   boundary))`` (eq. 26 with the continuous tanh in place of sgn, eq. 38); the same for
   theta. The accelerations become normalised commands through the nominal plane models
   (``baselines.plane``: damping and the restoring moment B BG sin(theta) compensated).
   With V3 = z1^2 / 2 + S^2 / 2, V3_dot <= -z^T Q z - h1 eps1 |S| (eqs. 27-29), Q of
   eq. (28) with c1 = k3; :func:`q_matrix` and :func:`gains_positive_definite` check it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.avoidance import apf_repulsion
from baselines.base import register_policy
from baselines.common import Decoded, unit, wrap
from baselines.controller import AvoidanceConfig, GuidanceConfig, GuidedController
from baselines.guidance import (
    AngleCommandFilter,
    corner_speed,
    course_to_attitude,
    fillet_acceleration,
    mix_commands,
    surface_guard,
)
from baselines.vertical import VerticalConfig
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.sensor import SensorConfig


@dataclasses.dataclass(frozen=True)
class SlidingGains:
    """Gains of one sliding-mode channel, eqs. (18)-(26); all > 0 (units 1/s except
    ``eps1`` and ``boundary``, rad/s)."""

    k2: float
    k3: float
    h1: float
    eps1: float
    boundary: float  # width of the tanh boundary layer replacing sgn(S)


def q_matrix(g: SlidingGains) -> np.ndarray:
    """Eq. (28) with c1 = k3 (the coefficient of z1 in S = k3 z1 + z2)."""
    off = g.h1 * g.k3 - 0.5
    return np.array([[g.k2 + g.h1 * g.k3**2, off], [off, g.h1]])


def gains_positive_definite(g: SlidingGains) -> bool:
    """The stability condition of eqs. (28)-(30): Q positive definite, i.e. all gains
    positive, Q11 = k2 + h1 k3^2 > 0 and |Q| = h1 (k2 + k3) - 1/4 > 0."""
    if min(g.k2, g.k3, g.h1, g.eps1, g.boundary) <= 0:
        return False
    det = g.h1 * (g.k2 + g.k3) - 0.25
    return bool(q_matrix(g)[0, 0] > 0 and det > 0
                and np.all(np.linalg.eigvalsh(q_matrix(g)) > 0))


def sliding_acceleration(z1: np.ndarray, z1_dot: np.ndarray, ref_ddot: np.ndarray,
                         g: SlidingGains) -> tuple[np.ndarray, np.ndarray]:
    """Desired angular acceleration (rad/s^2) of eq. (26) and the sliding variable S."""
    c = g.k2 + g.k3
    s = c * z1 + z1_dot  # S = k3 z1 + z2, z2 = z1_dot + k2 z1
    accel = ref_ddot - c * z1_dot - g.h1 * (s + g.eps1 * np.tanh(s / g.boundary))
    return accel, s


@dataclasses.dataclass(frozen=True)
class SMCAPFConfig:
    """All SMC-APF parameters (documented in docs/baselines.md)."""

    heading: SlidingGains = SlidingGains(k2=0.6, k3=0.6, h1=3.0, eps1=0.05, boundary=0.1)
    pitch: SlidingGains = SlidingGains(k2=0.8, k3=0.8, h1=3.0, eps1=0.05, boundary=0.1)
    reference_omega_radps: float = 2.5  # command filter natural frequency
    reference_rate_radps: float = 0.8  # command filter rate limit
    cruise_speed_mps: float = 0.24
    min_speed_mps: float = 0.08
    corner_rate_radps: float = 0.8  # fillets are flown at most at this turn rate
    velocity_gain: float = 2.0  # 1/s, desired-velocity loop (thrust vector)
    drift_compensation: float = 1.0  # 0..1: share of the estimated disturbance compensated
    fillet_feedforward: float = 1.0  # 0..1: centripetal feedforward on corner fillets
    max_pitch_rad: float = float(np.radians(25.0))
    apf_gain: float = 0.005  # gamma of eq. (37), m^4 (guidance vector units)
    apf_max: float = 1.0  # bound of the repulsion vector
    surface_climb_gain: float = 5.0  # 1/m: climb share allowed per m of depth margin
    guidance: GuidanceConfig = GuidanceConfig()
    avoidance: AvoidanceConfig = AvoidanceConfig(vertical=VerticalConfig())


class SMCAPFPolicy(GuidedController):
    """The paper's SMC-APF controller (see the module docstring)."""

    name = "smc-apf"
    version = "1"

    def __init__(self, config: SMCAPFConfig = SMCAPFConfig(), sensor: SensorConfig | None = None,
                 params: SURParams = DEFAULT_PARAMS, dt_s: float = 0.1):
        super().__init__(config.guidance, config.avoidance, sensor, params, dt_s)
        self.cfg = config
        self.psi_ref = AngleCommandFilter(config.reference_omega_radps, dt_s,
                                          config.reference_rate_radps)
        self.theta_ref = AngleCommandFilter(config.reference_omega_radps, dt_s,
                                            config.reference_rate_radps)

    def _resize_state(self, n: int) -> None:
        self.psi_ref.resize(n)
        self.theta_ref.resize(n)

    def _reset_robots(self, mask, dec, scenarios) -> None:
        self.psi_ref.reset(mask, dec.psi)
        self.theta_ref.reset(mask, dec.theta)

    def guidance_direction(self, dec: Decoded) -> tuple[np.ndarray, dict, dict]:
        """Desired world direction [n, 3] (LOS + tangent rule + eq. 37), the avoidance
        diagnostics and the decoded path ahead."""
        cfg, av = self.cfg, self.avoidance
        ahead = self.path_ahead(dec)
        direction = self.los(dec, ahead)
        block = self.blocking(dec, direction, ahead)
        course = block["course"] + block["deflection"]
        horiz = np.hypot(direction[:, 0], direction[:, 1])
        direction = np.stack([horiz * np.cos(course), horiz * np.sin(course),
                              direction[:, 2]], axis=1)
        dist = block["nearest_m"]
        rel_near = block["rel"][np.arange(dec.n), block["nearest_idx"]]
        active = (block["side"] != 0) & ~block["creep"]
        rep = apf_repulsion(rel_near, dist, cfg.apf_gain, av.r_s_m, cfg.apf_max)
        direction = unit(direction + np.where(active[:, None], rep, 0.0))
        block["climb_speed"] = np.ones(dec.n)
        if self.vertical is not None:  # over a low obstacle: climb to its clearance height
            direction, block["climb_speed"] = self.vertical.climb(unit(direction), dec)
        direction = surface_guard(direction, dec.depth, self.avoidance.min_depth_m,
                                  cfg.surface_climb_gain)
        return unit(direction), block, ahead

    def _act(self, dec: Decoded) -> np.ndarray:
        cfg = self.cfg
        direction, block, ahead = self.guidance_direction(dec)
        # desired velocity (LOS speed u_d along beta_d) -> required thrust vector
        av, g = self.avoidance, self.guidance
        speed = corner_speed(ahead, cfg.cruise_speed_mps, g.fillet_radius_m,
                             cfg.corner_rate_radps, cfg.min_speed_mps)
        near = np.clip((block["nearest_m"] - av.r_a_m) / (av.r_s_m - av.r_a_m), 0.0, 1.0)
        speed *= np.where(block["side"] != 0, 0.5 + 0.5 * near, 1.0) * block["climb_speed"]
        speed = np.where(block["creep"], block["creep_speed"], speed)
        a_dist = self.disturbance_accel(dec)
        pm = self.plane
        v = dec.vel_w
        v_norm = np.linalg.norm(v, axis=1, keepdims=True)
        v_des = speed[:, None] * direction
        acc_ff = cfg.fillet_feedforward * fillet_acceleration(ahead, speed, g.fillet_radius_m)
        force = (pm.m11 * (cfg.velocity_gain * (v_des - v) + acc_ff
                           - cfg.drift_compensation * a_dist)
                 + (pm.x_u + pm.x_uu * v_norm) * v)
        # the surge axis along +-force, whichever is nearer the desired direction (a
        # braking force is produced by reversed propellers, not by turning round)
        ahead_sign = np.where(np.einsum("ni,ni->n", force, direction) < 0, -1.0, 1.0)
        # while looking at a new obstacle or letting a mover pass, the heading is held
        aim = np.where(block["creep"][:, None], block["watch_dir"], force * ahead_sign[:, None])
        psi_d, theta_d = course_to_attitude(aim, cfg.max_pitch_rad)
        psi_f, psi_fd, psi_fdd = self.psi_ref.step(psi_d)
        th_f, th_fd, th_fdd = self.theta_ref.step(theta_d)
        # heading channel, eqs. (18)-(26)
        z1 = wrap(dec.psi - psi_f)
        z1_dot = dec.psi_rate - psi_fd
        r_dot, _ = sliding_acceleration(z1, z1_dot, psi_fdd, cfg.heading)
        u, v = dec.vel_b[:, 0], dec.vel_b[:, 1]
        yaw = self.plane.yaw_command(r_dot, dec.omega_b[:, 2], u, v)
        # pitch channel, same law on theta
        e1 = dec.theta - th_f
        e1_dot = dec.theta_rate - th_fd
        q_dot, _ = sliding_acceleration(e1, e1_dot, th_fdd, cfg.pitch)
        pitch = self.plane.pitch_command(q_dot, dec.omega_b[:, 1], dec.theta)
        # surge: the required thrust along the surge axis (negative = braking)
        thrust = np.einsum("ni,ni->n", force, dec.rot[:, :, 0])
        surge = thrust / pm.max_surge_n
        return mix_commands(surge, yaw, pitch)


register_policy("smc-apf", SMCAPFPolicy)
