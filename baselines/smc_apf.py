"""SMC-APF: Lyapunov (LOS) guidance + sliding-mode heading/pitch control + APF avoidance.

The paper's method (Sects. 2-3, eqs. 14-38), batched over robots. One control step:

1. Guidance (eqs. 14-17). The along/cross/vertical errors of eq. (14) are what the
   observation's path vectors encode; the virtual angle beta_d points the desired
   velocity at an aim point ``aim_distance_m`` ahead on the (corner-filleted) path, so
   that V1 = l^2 / 2 about that moving point decreases (eq. 17): ``v_d = u_d dir``.
2. Obstacle avoidance (Fig. 4, eqs. 31-37). Obstacle points come from the range beam
   (``baselines.sonar_memory.SonarMemory``). A point is *active* when its horizontal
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

from baselines.avoidance import YIELD, EncounterConfig, SideConfig, apf_repulsion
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
from baselines.sonar_memory import MemoryConfig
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


#: SMC-APF's side rules: a latched side is switched only when it needs 2 rad more turn
#: than the other (tuned on the dev set, docs/baselines.md; the shared default 1.2 let the
#: robot switch back and forth where the path passes a post on its narrow side), and a
#: fresh choice weighs the blocking echo's whole arc (chosen on the dev set's currents,
#: twelfth session: a robot drifted off the arc's centre chose on its near end); the look
#: round turns first to the side the current pushes it to, else away from the blocking
#: echo (the shared defaults since the nineteenth session; SMC-APF's since the eighteenth)
SIDES = SideConfig(switch_rad=2.0, whole_echo=True)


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
    # eq. (37)'s gamma (m^5/s^2: the repulsion is an acceleration) and its bound; 0.005
    # (tuned on the dev set) gives 0.27 m/s^2 at R_a = 0.45 m and 1.0 m/s^2 at 0.34 m
    apf_gain: float = 0.005
    apf_max_accel_mps2: float = 1.0
    hold_depth_band_m: float = 0.08  # a held heading corrects a depth error beyond this
    hold_depth_gain: float = 2.0  # 1/m: climb share of the held direction per m of error
    hold_depth_speed_mps: float = 0.04  # ... creeping at least this fast
    # while a mover is let pass, turn the held heading back towards the place the wait
    # began once the current has drifted the robot this far across it (the hull thrusts
    # only along its heading: held across a current, it drifts, e.g. into a pool wall;
    # 0: never). Tuned on the dev set (docs/baselines.md)
    hold_drift_band_m: float = 0.1
    hold_drift_gain: float = 4.0  # 1/m: weight of the way back per m of drift beyond it
    surface_climb_gain: float = 5.0  # 1/m: climb share allowed per m of depth margin
    guidance: GuidanceConfig = GuidanceConfig()
    # lane_depth_m 0.5 (tenth session) and cross_drift_share 0.6 (sixteenth): chosen on the
    # dev set (docs/baselines.md)
    avoidance: AvoidanceConfig = AvoidanceConfig(
        side=SIDES, encounter=EncounterConfig(lane_depth_m=0.5, cross_drift_share=0.6),
        vertical=VerticalConfig())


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
        self.shares_sum = np.zeros(2)  # APF, guidance: see avoidance_shares

    def _resize_state(self, n: int) -> None:
        self.hold_anchor = np.zeros((n, 3))  # where each robot's wait for a mover began
        self.psi_ref.resize(n)
        self.theta_ref.resize(n)

    def _reset_robots(self, mask, dec, scenarios) -> None:
        self.psi_ref.reset(mask, dec.psi)
        self.theta_ref.reset(mask, dec.theta)

    def guidance_direction(self, dec: Decoded) -> tuple[np.ndarray, np.ndarray, dict, dict]:
        """Desired world directions [n, 3]: with the Fig. 4 tangent rule and the climb over
        a low obstacle, and the LOS direction alone; the avoidance diagnostics and the
        decoded path ahead."""
        cfg = self.cfg
        ahead = self.path_ahead(dec)
        los = self.los(dec, ahead)
        block = self.blocking(dec, los, ahead)
        course = block["course"] + block["deflection"]
        horiz = np.hypot(los[:, 0], los[:, 1])
        direction = np.stack([horiz * np.cos(course), horiz * np.sin(course), los[:, 2]],
                             axis=1)
        block["climb_speed"] = np.ones(dec.n)
        if self.vertical is not None:  # over a low obstacle: climb to its clearance height
            # the disturbance estimate of the last step, along the course
            push = np.einsum("ni,ni->n", self.a_dist[:, :2], unit(direction[:, :2]))
            direction, block["climb_speed"] = self.vertical.climb(unit(direction), dec, push)
        direction = surface_guard(direction, dec.depth, self.avoidance.min_depth_m,
                                  cfg.surface_climb_gain)
        return unit(direction), los, block, ahead

    def hold_direction(self, dec: Decoded, block: dict) -> np.ndarray:
        """The held heading (a look, a mover let pass, a scan) with the depth kept: a
        level hold pitches to correct a depth error beyond ``hold_depth_band_m`` (else
        the current and w_e drift it, e.g. into the surface, during a long wait)."""
        cfg = self.cfg
        watch = block["watch_dir"].copy()
        e_z = dec.cross_w[:, 2]  # the path's height above the robot
        level = np.abs(watch[:, 2]) < 1e-9
        correct = level & (np.abs(e_z) > cfg.hold_depth_band_m)
        watch[:, 2] = np.where(correct, np.clip(cfg.hold_depth_gain * e_z, -0.5, 0.5),
                               watch[:, 2])
        # while a mover is let pass (a wait of up to max_yield_s; a look or a scan needs
        # its heading and lasts a few seconds), keep the place the wait began: once the
        # robot has drifted more than hold_drift_band_m across the held heading from it,
        # turn the heading towards it, so that the thrust along the heading can stem the
        # drift. The place, not the path: the wait may begin beside the path, in a swerve
        yielding = block["mode"] == YIELD
        began = yielding & (self.encounter.t_yield == 0.0)  # the wait's first step
        self.hold_anchor = np.where(began[:, None], dec.pos, self.hold_anchor)
        if cfg.hold_drift_band_m > 0 and yielding.any():
            w_h = watch[:, :2]
            size = np.linalg.norm(w_h, axis=1, keepdims=True)
            along = unit(w_h)
            back_h = (self.hold_anchor - dec.pos)[:, :2]
            across = back_h - np.einsum("ni,ni->n", back_h, along)[:, None] * along
            drift = np.linalg.norm(across, axis=1)
            turn = yielding & (drift > cfg.hold_drift_band_m)
            weight = cfg.hold_drift_gain * (drift - cfg.hold_drift_band_m)
            turned = unit(along + weight[:, None] * unit(across))
            watch[:, :2] = np.where(turn[:, None], turned * size, w_h)
        return surface_guard(unit(watch), dec.depth, self.avoidance.min_depth_m,
                             cfg.surface_climb_gain)

    def _act(self, dec: Decoded) -> np.ndarray:
        cfg = self.cfg
        direction, los, block, ahead = self.guidance_direction(dec)
        # desired velocity (LOS speed u_d along beta_d) -> required thrust vector
        av, g = self.avoidance, self.guidance
        cruise = corner_speed(ahead, cfg.cruise_speed_mps, g.fillet_radius_m,
                              cfg.corner_rate_radps, cfg.min_speed_mps)
        near = np.clip((block["nearest_m"] - av.r_a_m) / (av.r_s_m - av.r_a_m), 0.0, 1.0)
        speed = cruise * np.where(block["slow_down"], 0.5 + 0.5 * near, 1.0) \
            * block["climb_speed"]
        hold = block["creep"]
        hold_dir = self.hold_direction(dec, block)
        # a held heading that must correct the depth creeps at least this fast
        creep = np.where(np.abs(hold_dir[:, 2]) > 1e-9,
                         np.maximum(block["creep_speed"], cfg.hold_depth_speed_mps),
                         block["creep_speed"])
        v_des = np.where(hold[:, None], creep[:, None] * hold_dir, speed[:, None] * direction)
        a_dist = self.disturbance_accel(dec)
        pm = self.plane
        v = dec.vel_w
        v_norm = np.linalg.norm(v, axis=1, keepdims=True)
        acc_ff = cfg.fillet_feedforward * fillet_acceleration(ahead, speed, g.fillet_radius_m)
        # eq. (38): the repulsion of eq. (37) from the nearest point is a term of the
        # control input, an acceleration beside the velocity loop's
        a_rep = apf_repulsion(block["nearest_rel"], block["nearest_m"], cfg.apf_gain, av.r_s_m,
                              cfg.apf_max_accel_mps2)
        a_guide = cfg.velocity_gain * (v_des - v)
        force = (pm.m11 * (a_guide + acc_ff - cfg.drift_compensation * a_dist + a_rep)
                 + (pm.x_u + pm.x_uu * v_norm) * v)
        self._record_shares(a_rep, cfg.velocity_gain * (v_des - cruise[:, None] * los))
        # the surge axis along +-force, whichever is nearer the desired direction (a
        # braking force is produced by reversed propellers, not by turning round)
        ahead_sign = np.where(np.einsum("ni,ni->n", force, direction) < 0, -1.0, 1.0)
        # while looking at a new obstacle or letting a mover pass, the heading is held
        aim = np.where(hold[:, None], hold_dir, force * ahead_sign[:, None])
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

    def _record_shares(self, a_rep: np.ndarray, a_avoid: np.ndarray) -> None:
        """Accumulate |a_rep| (the APF's acceleration) and |a_avoid| (the velocity loop's
        acceleration from the avoidance's change of the desired velocity: the tangent
        rule, the moving-obstacle law and the other holds, climbs) over robots and steps,
        for :meth:`avoidance_shares`."""
        self.shares_sum += [np.linalg.norm(a_rep, axis=1).sum(),
                            np.linalg.norm(a_avoid, axis=1).sum()]

    def avoidance_shares(self) -> dict[str, float]:
        """The shares of the avoidance in the acceleration it asks for, summed over every
        robot and step since the policy was made: eq. (37)'s repulsion (``apf``) and the
        change of the desired velocity (``guidance``)."""
        total = max(float(self.shares_sum.sum()), 1e-12)
        return {"apf": float(self.shares_sum[0] / total),
                "guidance": float(self.shares_sum[1] / total)}


#: The paper's method alone (``smc-apf-paper``): the switches of our additions off - no
#: sonar map (the obstacle is what the current reading shows), no look round before
#: choosing a side, no vertical probe-and-climb. docs/baselines.md lists what remains.
PAPER_ONLY = SMCAPFConfig(hold_drift_band_m=0.0, avoidance=AvoidanceConfig(
    memory=MemoryConfig(persistent=False),
    side=dataclasses.replace(SIDES, scan_rad=0.0, whole_echo=False), vertical=None))


class SMCAPFPaperPolicy(SMCAPFPolicy):
    """SMC-APF with the paper's equations alone (see :data:`PAPER_ONLY`)."""

    name = "smc-apf-paper"

    def __init__(self, config: SMCAPFConfig = PAPER_ONLY, sensor: SensorConfig | None = None,
                 params: SURParams = DEFAULT_PARAMS, dt_s: float = 0.1):
        super().__init__(config, sensor, params, dt_s)


register_policy("smc-apf", SMCAPFPolicy)
register_policy("smc-apf-paper", SMCAPFPaperPolicy)
