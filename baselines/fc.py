"""FC: fuzzy control (Mamdani) of the SUR (the paper's comparison [2]).

Three rule bases, evaluated for the whole batch with ``baselines.fuzzy``:

1. Guidance (inputs: signed path error ``e_y``, obstacle range ``d`` and obstacle bearing
   ``x``; output: heading correction ``dpsi`` relative to the path direction).
   - path rules (while the obstacle is far): left of the path -> turn right, and so on;
     a 5-term path error gives a fuzzy line-of-sight law;
   - obstacle rules: the range is Near/Medium/Far (``near_m``, ``far_m``) of the nearest
     remembered point within ``field_of_regard_rad`` of the heading; its bearing is taken
     relative to the heading and mirrored by the chosen side ``s`` (+1 port,
     from the shared side rule), ``x = s * bearing``: Against (the obstacle lies towards
     ``s``), Center, or Clear (it lies on the other side already). Near & Center/Against
     -> turn hard towards ``s``; Near & Clear -> turn a little towards ``s``; Medium ->
     about half of that; the output is multiplied by ``s``.
2. Heading: a 5 x 5 fuzzy PD on the heading error and the yaw rate -> yaw command.
3. Pitch: the same fuzzy PD on the pitch error and the pitch rate -> pitch command; the
   pitch reference is the path slope plus a fuzzy depth correction (a 5-term rule on
   the depth error).
The speed follows a 3-rule base on the obstacle range (Far -> cruise, Medium -> 70 %,
Near -> 40 %) through a crisp surge feed-forward and a P term.

What it may know: the observation only (the obstacle memory of the shared sonar layer is
built from the range readings).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.avoidance import SideConfig
from baselines.base import register_policy
from baselines.common import Decoded, angle_of, elevation_of, unit, wrap
from baselines.controller import AvoidanceConfig, GuidanceConfig, GuidedController
from baselines.fuzzy import MamdaniSystem, Term, five_terms
from baselines.guidance import aim_point, mix_commands, surface_guard
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.sensor import SensorConfig

INF = np.inf
_PD_TABLE = (  # rows: error NB..PB, columns: rate NB..PB -> command
    ("PB", "PB", "PB", "PS", "Z"),
    ("PB", "PS", "PS", "Z", "NS"),
    ("PS", "PS", "Z", "NS", "NS"),
    ("PS", "Z", "NS", "NS", "NB"),
    ("Z", "NS", "NB", "NB", "NB"),
)


def _pd_system(error_span: float, rate_span: float) -> MamdaniSystem:
    """Fuzzy PD: ``error`` = reference - value, ``rate`` = measured rate; output in
    [-1, 1]. (Error positive and rate zero -> push positive.)"""
    names = ("NB", "NS", "Z", "PS", "PB")
    # output positive when the error is positive; the table is written with the error
    # rows from NB to PB, so flip its sign convention here
    rules = []
    for i, e in enumerate(names):
        for j, r in enumerate(names):
            out = _PD_TABLE[4 - i][j]
            rules.append((e, r, out))
    return MamdaniSystem({"error": five_terms(error_span), "rate": five_terms(rate_span)},
                         five_terms(1.0), rules, (-1.0, 1.0))


@dataclasses.dataclass(frozen=True)
class FCConfig:
    """Universes (scaling) of the fuzzy inputs and the crisp parts (m, rad, s)."""

    path_error_span_m: float = 0.4  # e_y reaches "big" here
    heading_span_rad: float = 0.6
    yaw_rate_span_radps: float = 0.6
    pitch_span_rad: float = 0.3
    pitch_rate_span_radps: float = 0.4
    depth_span_m: float = 0.3
    max_correction_rad: float = 1.2  # output universe of dpsi
    near_m: float = 0.6  # obstacle range terms: Near peaks here, ...
    far_m: float = 1.8  # ... Far from here (Medium in between)
    field_of_regard_rad: float = float(np.radians(100.0))  # points behind this are passed
    max_depth_pitch_rad: float = 0.3  # output universe of the depth correction
    cruise_speed_mps: float = 0.2
    surge_kp: float = 2.0
    max_pitch_rad: float = float(np.radians(25.0))
    surface_climb_gain: float = 5.0
    guidance: GuidanceConfig = GuidanceConfig(aim_distance_m=0.6)
    # the fuzzy heading PD turns slowly: the look round gets 8 s per sweep (tuned on the
    # dev set with tie_rad, eval/tune_baselines.py)
    avoidance: AvoidanceConfig = AvoidanceConfig(
        watch_moving=False, side=SideConfig(tie_rad=1.0, scan_sweep_s=8.0))


class FCPolicy(GuidedController):
    """Mamdani fuzzy path following and obstacle avoidance (see the module docstring)."""

    name = "fc"
    version = "1"

    def __init__(self, config: FCConfig = FCConfig(), sensor: SensorConfig | None = None,
                 params: SURParams = DEFAULT_PARAMS, dt_s: float = 0.1):
        super().__init__(config.guidance, config.avoidance, sensor, params, dt_s)
        self.cfg = config
        c = config
        e = c.path_error_span_m
        ra, rs = c.near_m, c.far_m
        self.guide = MamdaniSystem(
            inputs={
                "ey": five_terms(e, ("RB", "RS", "Z", "LS", "LB")),  # + = robot left of path
                "d": [Term("Near", -INF, ra, 0.5 * (ra + rs)), Term("Medium", ra,
                      0.5 * (ra + rs), rs), Term("Far", 0.5 * (ra + rs), rs, INF)],
                "x": [Term("Clear", -INF, -0.8, -0.1), Term("Center", -0.5, 0.0, 0.5),
                      Term("Against", 0.1, 0.8, INF)],
            },
            output=five_terms(c.max_correction_rad),
            rules=[
                # path following while the obstacle is far
                ("RB", "Far", "Against", "PB"), ("RB", "Far", "Center", "PB"),
                ("RB", "Far", "Clear", "PB"),
                ("RS", "Far", "Against", "PS"), ("RS", "Far", "Center", "PS"),
                ("RS", "Far", "Clear", "PS"),
                ("Z", "Far", "Against", "Z"), ("Z", "Far", "Center", "Z"),
                ("Z", "Far", "Clear", "Z"),
                ("LS", "Far", "Against", "NS"), ("LS", "Far", "Center", "NS"),
                ("LS", "Far", "Clear", "NS"),
                ("LB", "Far", "Against", "NB"), ("LB", "Far", "Center", "NB"),
                ("LB", "Far", "Clear", "NB"),
            ] + [
                # obstacle avoidance (output in the frame mirrored by the side s)
                (ey, d, x, out) for ey in ("RB", "RS", "Z", "LS", "LB")
                for d, x, out in (("Near", "Center", "PB"), ("Near", "Against", "PB"),
                                  ("Near", "Clear", "PS"), ("Medium", "Center", "PS"),
                                  ("Medium", "Against", "PS"), ("Medium", "Clear", "Z"))
            ],
            universe=(-c.max_correction_rad, c.max_correction_rad))
        self.heading_pd = _pd_system(c.heading_span_rad, c.yaw_rate_span_radps)
        self.pitch_pd = _pd_system(c.pitch_span_rad, c.pitch_rate_span_radps)
        self.depth = MamdaniSystem(
            {"ez": five_terms(c.depth_span_m, ("DB", "DS", "Z", "US", "UB"))},  # + = path above
            five_terms(c.max_depth_pitch_rad),
            [("DB", "PB"), ("DS", "PS"), ("Z", "Z"), ("US", "NS"), ("UB", "NB")],
            (-c.max_depth_pitch_rad, c.max_depth_pitch_rad))
        self.speed = MamdaniSystem(
            {"d": self.guide.inputs["d"]},
            [Term("Slow", -INF, 0.4, 0.7), Term("Mid", 0.4, 0.7, 1.0),
             Term("Fast", 0.7, 1.0, INF)],
            [("Near", "Slow"), ("Medium", "Mid"), ("Far", "Fast")], (0.3, 1.0))
        self.u_ff = float(self.plane.cruise_command(np.array(config.cruise_speed_mps)))

    def _act(self, dec: Decoded) -> np.ndarray:
        cfg = self.cfg
        ahead = self.path_ahead(dec)
        los = self.los(dec, ahead, integrate=False)
        block = self.blocking(dec, los, ahead)  # the shared side choice and memory
        # path direction (the filleted path through the aim point) and signed path error
        aim = aim_point(dec.cross_w, ahead, self.guidance.aim_distance_m,
                        self.guidance.fillet_radius_m)
        path_dir = unit(aim - dec.cross_w)
        chi_path = angle_of(path_dir)
        e_vec = -dec.cross_w  # nearest path point -> robot
        e_y = -np.sin(chi_path) * e_vec[:, 0] + np.cos(chi_path) * e_vec[:, 1]
        # nearest remembered obstacle point: range and bearing (mirrored by the side)
        rel, valid = block["rel"], block["valid"]
        band = np.abs(rel[..., 2]) < self.avoidance.vertical_band_m
        front = np.abs(wrap(angle_of(rel) - dec.psi[:, None])) < cfg.field_of_regard_rad
        d_h = np.where(valid & band & front, np.hypot(rel[..., 0], rel[..., 1]), INF)
        k = np.argmin(d_h, axis=1)
        rows = np.arange(dec.n)
        d_near = d_h[rows, k]
        # the bearing is taken from the path direction, the frame of the output dpsi (from
        # the heading, a point already turned away from would read "Clear" while the path
        # still runs into it)
        bearing = wrap(angle_of(rel[rows, k]) - chi_path)
        # no side latched yet (the point is near but not blocking): turn away from it
        side = np.where(block["side"] != 0, block["side"],
                        self._away_side(path_dir, rel[rows, k], dec.ranges_m[:, 0]))
        x = side * bearing  # > 0: the obstacle is on the side we want to pass it by
        d_in = np.minimum(d_near, 10.0)
        dpsi = self.guide.evaluate(ey=e_y, d=d_in, x=x)
        obstacle = d_near < cfg.far_m
        dpsi = np.where(obstacle, side * dpsi, dpsi)
        # a held heading (looking round before choosing a side) overrides the course
        psi_d = np.where(block["creep"], angle_of(block["watch_dir"]), chi_path + dpsi)
        yaw = self.heading_pd.evaluate(error=wrap(psi_d - dec.psi), rate=dec.omega_b[:, 2])
        # pitch: path slope + fuzzy depth correction, fuzzy PD
        theta_path = -elevation_of(path_dir)
        theta_d = theta_path + self.depth.evaluate(ez=dec.cross_w[:, 2])
        up = np.stack([np.cos(psi_d), np.sin(psi_d), -np.tan(theta_d)], axis=1)
        theta_d = -elevation_of(surface_guard(up, dec.depth, self.avoidance.min_depth_m,
                                              cfg.surface_climb_gain))
        theta_d = np.clip(theta_d, -cfg.max_pitch_rad, cfg.max_pitch_rad)
        pitch = self.pitch_pd.evaluate(error=theta_d - dec.theta, rate=dec.omega_b[:, 1])
        # speed
        factor = self.speed.evaluate(d=d_in)
        speed = cfg.cruise_speed_mps * factor * np.clip(np.cos(wrap(psi_d - dec.psi)), 0.3, 1.0)
        speed = np.where(block["creep"], block["creep_speed"], speed)
        surge = self.u_ff * speed / cfg.cruise_speed_mps + cfg.surge_kp * (speed - dec.vel_b[:, 0])
        return mix_commands(surge, yaw, pitch)


register_policy("fc", FCPolicy)
