"""The skeleton every classical controller here shares.

:class:`GuidedController` validates observations (``check_obs`` in ``reset`` and ``act``),
keeps per-robot state arrays that ``reset(mask=...)`` re-initialises for the masked
robots only, feeds the range readings into the obstacle memory, and offers the shared
guidance pieces:

- :meth:`GuidedController.path_ahead` - the next corner decoded from the observation,
  remembered until its fillet has been flown;
- :meth:`GuidedController.los` - the line-of-sight aim direction toward a point
  ``aim_distance_m`` ahead on the (filleted) reference path, moved out when the robot is
  far off (approach angle <= ``max_approach_rad``), with an optional integral term on the
  perpendicular path error (integral LOS, frozen during avoidance) that removes the
  steady offset of a cross current;
- :meth:`GuidedController.disturbance_accel` - a one-step velocity observer of the
  acceleration the nominal model does not explain;
- :meth:`GuidedController.blocking` - the Fig. 4 tangent-cone test against the obstacle
  memory with the latched avoidance side, and the encounter mode (look / yield / clear)
  for new and moving obstacles.

Subclasses implement ``_resize_state(n)``, ``_reset_robots(mask, dec, scenarios)`` and
``_act(dec)``. A batch of another size than the last reset re-initialises every robot.
The controllers know only the observation, the nominal robot model
(``sur_gym.parameters``), the nominal sensor geometry and the control period; nothing
about the scenario (except ACO, which documents what it adds).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.avoidance import (
    CLEAR,
    CRUISE,
    LOOK,
    YIELD,
    Encounter,
    EncounterConfig,
    SideChooser,
    SideConfig,
    closed_sides,
    echo_centre,
    echo_turns,
    nearest_point,
    tangent_deflection,
)
from baselines.base import Policy
from baselines.common import (
    Decoded,
    angle_of,
    decode,
    reset_mask,
    sensor_geometry,
    unit,
)
from baselines.guidance import aim_point, path_ahead
from baselines.plane import PlaneModel
from baselines.sonar_memory import MemoryConfig, SonarMemory
from baselines.vertical import CHECK, PROBE, VerticalAvoidance, VerticalConfig
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.sensor import SensorConfig


@dataclasses.dataclass(frozen=True)
class GuidanceConfig:
    """Path guidance shared by the controllers (lengths m, speeds m/s, gains as named)."""

    aim_distance_m: float = 0.4  # LOS aim point this far ahead of the nearest path point
    fillet_radius_m: float = 0.3  # corners are rounded with this radius
    ilos_gain: float = 0.0  # 1/s: integral LOS, aim shift per m s of path error
    ilos_limit_m: float = 0.15  # anti-windup bound of the integral shift
    max_approach_rad: float = 0.6  # largest angle between the aim line and the path
    env_lookahead_m: float = 1.0  # the env's ``lookahead_m`` (what the observation uses)
    observer_tau_s: float = 0.5  # time constant of the disturbance observer


@dataclasses.dataclass(frozen=True)
class AvoidanceConfig:
    """Fig. 4 geometry: safety radius R_a and influence radius R_s of obstacle points."""

    r_a_m: float = 0.45  # hull radius 0.27 + 0.18 m margin (points are obstacle surfaces)
    r_s_m: float = 1.1  # avoidance is active for points nearer than this
    vertical_band_m: float = 0.45  # points this much above/below the hull centre are ignored
    memory: MemoryConfig = MemoryConfig()
    side: SideConfig = SideConfig()
    encounter: EncounterConfig = EncounterConfig()
    watch_moving: bool = True  # look at new obstacles and let moving ones pass
    react: bool = True  # turn away from sensed obstacles (False: the map planner's job)
    look_speed_mps: float = 0.08  # speed while a new obstacle is watched
    # the moving-obstacle law (eqs. 31-35, ``creep_speed``): the range R_o to hold from a
    # mover, its u_dMO and the bound of the resulting speed
    hold_range_m: float = 0.6
    mover_speed_mps: float = 0.06
    creep_speed_mps: float = 0.06
    # look up at static obstacles and climb over low ones (baselines.vertical); None: never
    vertical: VerticalConfig | None = None
    # hull centre depth every guided controller keeps below the surface (hull 0.27 m)
    min_depth_m: float = 0.29


class GuidedController(Policy):
    """Base of the SMC-APF, PID, FC and ACO policies (see the module docstring)."""

    def __init__(self, guidance: GuidanceConfig, avoidance: AvoidanceConfig,
                 sensor: SensorConfig | None = None, params: SURParams = DEFAULT_PARAMS,
                 dt_s: float = 0.1):
        sensor = sensor or SensorConfig()
        super().__init__(n_beams=sensor.n_beams)
        self.guidance = guidance
        self.avoidance = avoidance
        self.params = params
        self.plane = PlaneModel.from_params(params)
        self.dt = float(dt_s)
        self.sensor = sensor
        self.geometry = sensor_geometry(sensor)
        self.memory = SonarMemory(self.geometry, avoidance.memory, dt_s)
        self.sides = SideChooser(avoidance.side, dt_s)
        self.encounter = Encounter(avoidance.encounter, dt_s)
        self.vertical = (None if avoidance.vertical is None else VerticalAvoidance(
            self.geometry, avoidance.vertical, avoidance.min_depth_m, dt_s))
        self.n = 0
        self.ilos = np.zeros((0, 3))
        self._corner_state(0)
        self.a_dist = np.zeros((0, 3))
        self.v_prev = np.zeros((0, 3))
        self.e_x_prev = np.zeros((0, 3))
        self.surge_level = np.zeros(0)
        self.last_surge = np.zeros(0)

    # ----- episode management ------------------------------------------------------------
    def reset(self, obs: np.ndarray, infos: Sequence[dict[str, Any]] | None = None,
              scenarios: Sequence[Any] | None = None, mask: np.ndarray | None = None) -> None:
        arr = self.check_obs(obs)
        n = arr.shape[0]
        m = reset_mask(mask, n)
        if n != self.n:
            self._resize(n)
            m = np.ones(n, dtype=bool)
        dec = decode(self, arr, self.geometry["max_range"])
        self.memory.reset(m)
        self.sides.reset(m)
        self.encounter.reset(m)
        if self.vertical is not None:
            self.vertical.reset(m)
        self.ilos[m] = 0.0
        self.corner_kept[m] = False
        self.a_dist[m] = 0.0
        self.v_prev[m] = dec.vel_w[m]
        self.e_x_prev[m] = dec.rot[m, :, 0]
        self.surge_level[m] = 0.0
        self.last_surge[m] = 0.0
        self._reset_robots(m, dec, scenarios)

    def _resize(self, n: int) -> None:
        self.n = n
        self.memory.resize(n)
        self.sides.resize(n)
        self.encounter.resize(n)
        if self.vertical is not None:
            self.vertical.resize(n)
        self.ilos = np.zeros((n, 3))
        self._corner_state(n)
        self.a_dist = np.zeros((n, 3))
        self.v_prev = np.zeros((n, 3))
        self.e_x_prev = np.zeros((n, 3))
        self.surge_level = np.zeros(n)
        self.last_surge = np.zeros(n)
        self._resize_state(n)

    def _corner_state(self, n: int) -> None:
        self.corner_pos = np.zeros((n, 3))  # target-fixed frame
        self.corner_t1 = np.zeros((n, 3))
        self.corner_t2 = np.zeros((n, 3))
        self.corner_turn = np.zeros(n)
        self.corner_kept = np.zeros(n, dtype=bool)

    def act(self, obs: np.ndarray) -> np.ndarray:
        arr = self.check_obs(obs)
        if arr.shape[0] != self.n:
            self.reset(arr)  # first call without reset, or a new batch size
        dec = decode(self, arr, self.geometry["max_range"])
        if self.vertical is not None:  # echoes that may come from below are not stored
            self.memory.suppress_from_m = self.vertical.below_range(
                dec, self.memory.mount_w, self.memory.prev_range[:, 0])
        self.memory.update(dec)
        return self.remember_surge(self._act(dec))

    # ----- hooks -----------------------------------------------------------------------
    def _resize_state(self, n: int) -> None:
        """Allocate the subclass's per-robot arrays for ``n`` robots."""

    def _reset_robots(self, mask: np.ndarray, dec: Decoded, scenarios) -> None:
        """Initialise the subclass's state of the robots in ``mask``."""

    def _act(self, dec: Decoded) -> np.ndarray:
        raise NotImplementedError

    # ----- shared guidance ---------------------------------------------------------------
    def path_ahead(self, dec: Decoded) -> dict[str, np.ndarray]:
        """The path ahead (``baselines.guidance.path_ahead``) with a memory of the last
        corner: the observation shows a corner only while it lies within the lookahead
        window ahead of the nearest path point, but its fillet extends beyond it, and
        near the path end a corner cannot be decoded; the stored corner (target-fixed
        frame) is used until the robot has flown out of its fillet."""
        g = self.guidance
        ahead = path_ahead(dec.cross_w, dec.look_w, dec.tangent_w, dec.target_w,
                           g.env_lookahead_m)
        seen = ahead["corner"]
        self.corner_pos[seen] = dec.pos[seen] + ahead["corner_rel"][seen]
        self.corner_t1[seen] = ahead["t"][seen]
        self.corner_t2[seen] = ahead["t2"][seen]
        self.corner_turn[seen] = ahead["turn"][seen]
        self.corner_kept[seen] = True
        rel = self.corner_pos - dec.pos
        s_after = -np.einsum("ni,ni->n", rel, self.corner_t2)
        s_before = -np.einsum("ni,ni->n", rel, self.corner_t1)
        d_f = np.minimum(g.fillet_radius_m * np.tan(0.5 * self.corner_turn), 0.5)
        self.corner_kept &= s_after < d_f + g.aim_distance_m
        use = self.corner_kept & ~seen
        if use.any():
            u = use[:, None]
            ahead["corner"] = ahead["corner"] | use
            ahead["corner_rel"] = np.where(u, rel, ahead["corner_rel"])
            ahead["s0"] = np.where(use, np.where(s_after >= 0, s_after, np.minimum(s_before, 0)),
                                   ahead["s0"])
            ahead["t"] = np.where(u, self.corner_t1, ahead["t"])
            ahead["t2"] = np.where(u, self.corner_t2, ahead["t2"])
            ahead["turn"] = np.where(use, self.corner_turn, ahead["turn"])
            ahead["end"] = ahead["end"] & ~use
        return ahead

    def los(self, dec: Decoded, ahead: dict[str, np.ndarray] | None = None,
            integrate: bool = True) -> np.ndarray:
        """Unit aim direction [n, 3] (world) of integral LOS guidance on the reference path."""
        g = self.guidance
        ahead = self.path_ahead(dec) if ahead is None else ahead
        t = unit(dec.tangent_w)
        e_perp = dec.cross_w - np.einsum("ni,ni->n", dec.cross_w, t)[:, None] * t
        # far from the path the aim point moves out, so that the approach angle stays
        # below ``max_approach_rad`` (no overshoot when coming back after a detour)
        delta = np.maximum(g.aim_distance_m,
                           np.linalg.norm(e_perp, axis=1) / np.tan(g.max_approach_rad))
        aim = aim_point(dec.cross_w, ahead, delta, g.fillet_radius_m)
        if integrate:
            # frozen during an avoidance manoeuvre (the detour is not a path error)
            free = (self.sides.side == 0)[:, None]
            self.ilos = self.ilos + self.dt * e_perp * free
            norm = np.linalg.norm(self.ilos, axis=1, keepdims=True)
            limit = g.ilos_limit_m / max(g.ilos_gain, 1e-9)
            self.ilos *= np.minimum(1.0, limit / np.maximum(norm, 1e-12))
            # keep only the part perpendicular to the current tangent
            self.ilos -= np.einsum("ni,ni->n", self.ilos, t)[:, None] * t
        return unit(aim + g.ilos_gain * self.ilos)

    def disturbance_accel(self, dec: Decoded) -> np.ndarray:
        """Estimated disturbance acceleration [n, 3] (world, m/s^2) from a one-step
        velocity observer.

        The nominal translational model of the sphere, m v_dot = F e_x - X_u v - X_uu |v| v
        + m a_dist, with F the surge thrust of the robot's own last command after the
        actuator lag and e_x the surge axis, predicts this step's velocity over ground from
        the last one; the prediction error, divided by ``observer_tau_s``, corrects the
        estimate a_dist. It lumps the current (which drags the hull through the relative
        velocity), the disturbance force w_e and model errors."""
        g, pm = self.guidance, self.plane
        e_x = 0.5 * (dec.rot[:, :, 0] + self.e_x_prev)
        steps = 2
        h = self.dt / steps
        decay = np.exp(-h / self.params.thruster_time_constant_s)
        v = self.v_prev.copy()
        for _ in range(steps):
            self.surge_level = self.last_surge + (self.surge_level - self.last_surge) * decay
            force = pm.max_surge_n * self.surge_level
            speed = np.linalg.norm(v, axis=1, keepdims=True)
            acc = (force[:, None] * e_x - (pm.x_u + pm.x_uu * speed) * v) / pm.m11
            v = v + h * (acc + self.a_dist)
        self.a_dist += (dec.vel_w - v) / g.observer_tau_s
        self.v_prev = dec.vel_w.copy()
        self.e_x_prev = dec.rot[:, :, 0].copy()
        return self.a_dist.copy()

    def remember_surge(self, actions: np.ndarray) -> np.ndarray:
        """Record the surge command sent (for the drift model); returns ``actions``."""
        self.last_surge = np.clip(actions[:, 0], -1.0, 1.0)
        return actions

    def blocking(self, dec: Decoded, direction: np.ndarray, ahead: dict[str, np.ndarray]
                 ) -> dict[str, np.ndarray]:
        """Fig. 4 test of a desired direction against the obstacle memory.

        Returns ``course`` (the desired horizontal course, rad), ``side`` (-1/0/+1, 0 =
        no encounter), ``deflection`` (signed turn to clear every safety circle, rad),
        ``rel``/``valid`` (the memory relative to the robot), ``d_left``/``d_right``,
        ``nearest_idx``/``nearest_m``/``nearest_rel`` (the nearest point within the
        vertical band: index, distance, offset from the robot),
        ``mode`` (the encounter mode), ``slow_down`` (robots whose speed the avoidance
        lowers: a side is latched, unless the nearest point stands beyond the lane of a
        mover the robot is crossing, :meth:`Encounter.past_lane`), and
        ``creep``/``creep_speed``/``watch_dir``: robots
        that hold a heading (looking at a new echo, letting a mover pass, looking round
        before choosing a side, probing upwards) and the speed and direction they hold."""
        av = self.avoidance
        course = angle_of(direction)
        rel, valid = self.memory.relative(dec)
        d_left, d_right, block_idx = tangent_deflection(course, rel, valid & av.react,
                                                        av.r_a_m, av.r_s_m, av.vertical_band_m)
        before = self.encounter.mode.copy()
        if self.avoidance.watch_moving:
            mode = self.encounter.update(self.memory, dec, direction, dec.ranges_m[:, 0])
        else:
            mode = np.zeros(dec.n, dtype=int)  # always cruise
        # a mover that has passed ends the encounter: the side is chosen afresh
        self.sides.reset((mode == CLEAR) & (before != CLEAR))
        nearest_idx, nearest_m = nearest_point(rel, valid, av.vertical_band_m)
        # the side rules look at the point that blocks the course (a post ahead), not at
        # a nearer wall beside the robot, whose far side is always "closed" by the post
        block_idx = np.where(block_idx >= 0, block_idx, nearest_idx)

        def offset(idx: np.ndarray) -> np.ndarray:  # point idx[i] of robot i, from it
            return rel[np.arange(dec.n), idx] if rel.shape[1] else np.zeros((dec.n, 3))

        nearest_rel = offset(nearest_idx)
        sc = self.sides.cfg
        # what the side rules read as the blocking obstacle, and the points that may close
        # its sides (with echo_centre: the other echoes' only)
        others = valid & av.react
        if sc.echo_centre:
            near_rel, same = echo_centre(rel, valid, self.memory.group, block_idx,
                                         av.vertical_band_m)
            others &= ~same
        else:
            near_rel = offset(block_idx)
        closed = closed_sides(rel, others, near_rel, course, sc.own_width_m,
                              2.0 * av.r_a_m, sc.gap_window_m, av.vertical_band_m)
        view = None
        # only a robot that something blocks and that has no side yet may choose afresh
        fresh = ((d_left > 0) | (d_right > 0)) & (self.sides.side == 0)
        if sc.whole_echo and rel.shape[1] and fresh.any():
            view = (d_left.copy(), d_right.copy())
            view[0][fresh], view[1][fresh] = echo_turns(
                course[fresh], rel[fresh], (valid & av.react)[fresh], self.memory.group[fresh],
                block_idx[fresh], av.r_a_m, av.r_s_m, self.geometry["max_range"] + av.r_a_m,
                av.vertical_band_m)
        # never scan in a mover's lane; a look ends first
        side = self.sides.choose(d_left, d_right, closed,
                                 self._path_side(near_rel, dec),
                                 self._away_side(direction, near_rel, dec.ranges_m[:, 0]),
                                 dec.psi, (mode == CRUISE) & ~self.encounter.hurry,
                                 (mode == LOOK) | (mode == YIELD),
                                 (dec.ranges_m[:, 0] >= sc.open_echo_m)
                                 & (dec.ranges_m[:, 0] < self.geometry["max_range"] - 1e-3),
                                 view, self._drift_side(dec))
        scanning = self.sides.scanning
        holding = (mode == YIELD) | (mode == LOOK) | scanning
        scan_psi = self.sides.scan_heading()
        scan_dir = np.stack([np.cos(scan_psi), np.sin(scan_psi), np.zeros(dec.n)], axis=1)
        watch_dir = np.where(scanning[:, None], scan_dir, self.encounter.watch_dir)
        if self.vertical is not None:
            vmode = self.vertical.update(dec, self.memory, direction, mode == CRUISE,
                                         nearest_m, av.r_s_m,
                                         look_ended=(before == LOOK) & (mode == CRUISE))
            probing = ((vmode == PROBE) | (vmode == CHECK)) & ~scanning
            holding = holding | probing
            watch_dir = np.where(probing[:, None], self.vertical.probe_direction(), watch_dir)
        deflection = np.where(holding | (mode == CLEAR), 0.0,
                              np.where(side > 0, d_left, np.where(side < 0, -d_right, 0.0)))
        creep = holding | (mode == CLEAR)
        slow_down = (side != 0) & ~self.encounter.past_lane(dec.pos + nearest_rel, direction)
        return {"course": course, "side": side, "deflection": deflection, "rel": rel,
                "valid": valid, "d_left": d_left, "d_right": d_right, "mode": mode,
                "slow_down": slow_down,
                "nearest_idx": nearest_idx, "nearest_m": nearest_m,
                "nearest_rel": nearest_rel, "creep": creep,
                "creep_speed": np.where(scanning, 0.0, self.creep_speed(dec, mode)),
                "watch_dir": np.where(creep[:, None], watch_dir, direction)}

    def _drift_side(self, dec: Decoded) -> np.ndarray:
        """[n] +1 / -1: the estimated disturbance (the last step's ``a_dist``; zero for a
        controller that does not estimate it) pushes the robot to port / starboard of its
        heading by at least the side rules' ``drift_side_mps2``; 0: less."""
        lateral = -np.sin(dec.psi) * self.a_dist[:, 0] + np.cos(dec.psi) * self.a_dist[:, 1]
        thr = self.sides.cfg.drift_side_mps2
        return np.where(np.abs(lateral) >= thr, np.sign(lateral), 0.0)

    def _path_side(self, near_rel: np.ndarray, dec: Decoded) -> np.ndarray:
        """Side rule 3 (+1 port, -1 starboard, 0 none): the side of the blocking point on
        which the target lies (if ``target_side_rad`` or more off its bearing), else the
        side on which the path ahead (the lookahead point) passes (``path_side_rad``)."""
        cfg = self.sides.cfg

        def side_of(vec: np.ndarray, threshold: float) -> np.ndarray:
            cross = near_rel[:, 0] * vec[:, 1] - near_rel[:, 1] * vec[:, 0]
            dot = near_rel[:, 0] * vec[:, 0] + near_rel[:, 1] * vec[:, 1]
            angle = np.arctan2(cross, dot)
            return np.where(np.abs(angle) >= threshold, np.sign(angle), 0.0)

        target = side_of(dec.target_w, cfg.target_side_rad)
        return np.where(target != 0, target, side_of(dec.look_w, cfg.path_side_rad))

    def _away_side(self, direction: np.ndarray, near_rel: np.ndarray,
                   reading_m: np.ndarray) -> np.ndarray:
        """Side rule 5: away from the blocking point's side of the course; an exact tie
        (a point dead ahead on a noise-free run) is broken by the sensor's noise, the
        parity of the quantised reading, a fair coin that no layout can lean on."""
        cross = direction[:, 0] * near_rel[:, 1] - direction[:, 1] * near_rel[:, 0]
        quantum = max(self.sensor.resolution_m, 1e-4)
        coin = np.where(np.round(reading_m / quantum) % 2 == 0, 1.0, -1.0)
        return np.where(cross != 0, -np.sign(cross), coin)

    def creep_speed(self, dec: Decoded, mode: np.ndarray) -> np.ndarray:
        """Speed (m/s, negative: backing off) while holding the heading: the look speed
        while a new echo is watched; while a mover is let pass, the moving-obstacle law
        of eqs. (31)-(35) along the line of sight: the range D to the watched echo is to
        converge to ``hold_range_m`` (= R_o) at the rate of eq. (35),
        dD/dt = -(u_dMO / D) (D - R_o), so the robot's own speed along the line of sight
        is the obstacle's (``Encounter.rate``, eq. 34's u_MO cos(beta - theta_OB)) plus
        (u_dMO / D) (D - R_o), within [-``creep_speed_mps``, ``creep_speed_mps``]."""
        av = self.avoidance
        watched = np.where(mode == YIELD, self.encounter.r_last, np.inf)
        dist = np.minimum(watched, self.geometry["max_range"])
        law = self.encounter.rate + av.mover_speed_mps / dist * (dist - av.hold_range_m)
        creep = np.where(mode == YIELD, np.clip(law, -av.creep_speed_mps, av.creep_speed_mps),
                         av.creep_speed_mps)  # CLEAR: the mover has left the beam
        return np.where(mode == LOOK, av.look_speed_mps, creep)
