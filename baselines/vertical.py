"""Vertical-plane avoidance with the single forward beam: look up, then climb over.

The paper's SMC-APF avoids S1 of its case study 2 in the vertical plane and prefers the
vertical manoeuvre when the vertical distance to clear is the smaller one (Sect. 4.2.2).
A forward range beam cannot tell directly whether an echo ahead comes from a tall post or
from the top edge of a low block under the path: both read "something at d". What it can
tell is whether the echo survives a *look up*: with the nose pitched up by theta, the
cone's lower edge rises to the elevation theta - half_angle, so the top edge of a block
whose top lies ``dz`` below the sensor at horizontal distance ``x`` leaves the cone once
theta - half_angle > -atan(dz / x), while a post that reaches above the beam stays in it.

Per robot (:class:`VerticalAvoidance`):

- ``OFF -> PROBE``: an echo on the route ahead (within ``corridor_m`` of the desired
  direction) between ``min_range_m`` and ``max_range_m``: far enough to climb before
  reaching it at the robot's largest climb angle, while the encounter logic is cruising
  (not looking at a new echo or letting a mover pass), in about level flight, with room
  to climb below the surface limit and no stored obstacle point within the influence
  radius R_s (the probe holds the heading). The robot holds its heading, creeps, and
  pitches the nose up to ``probe_pitch_rad``. After a probe that
  found a tall obstacle, the next one waits ``cooldown_s``.
- ``PROBE -> CHECK -> OVER``: the watched echo has gone for ``lost_samples`` readings
  in a row (dropouts are single readings) with the heading held. The robot levels the
  nose again (*looks back*); if the echo returns where a static obstacle would be (the
  first range minus the distance crept), the top edge was below the cone's lower edge
  at the first lost reading, which bounds its height: ``z_top <= z_mount + d sin(theta
  - half)``. (A mover that left the beam does not come back: ``CHECK -> OFF``.) The
  robot's target height is that bound plus the hull radius and
  ``clearance_m``; the obstacle points stored ahead of it (up to the echo range, across
  the cone) are dropped, since they were put at beam height, and echoes that can come
  from below the climbed robot are not stored while it is over the obstacle.
- ``PROBE -> OFF``: the echo stays in the beam at the probe pitch (a tall obstacle,
  avoided in the horizontal plane as before), or ``probe_timeout_s`` passes.
- ``OVER -> OFF``: the robot is ``pass_margin_m`` (horizontally) from the farthest echo
  point that can have come from below (at first the probed edge) and has had no such
  echo for ``quiet_s``; the path guidance then takes it back down. The beam cannot see how far a
  flat top extends under the robot, so the margin is a stated assumption about obstacle
  size (about 1.3 m across).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sur_gym.parameters import HULL_RADIUS_M

OFF, PROBE, CHECK, OVER = 0, 1, 2, 3


@dataclasses.dataclass(frozen=True)
class VerticalConfig:
    """Look-up probe and climb-over settings (m, s, rad)."""

    probe_pitch_rad: float = float(np.radians(22.0))  # nose up while probing
    min_range_m: float = 1.2  # an echo nearer than this is too close to climb over
    max_range_m: float = 2.0  # ... and one farther than this not probed yet
    corridor_m: float = 0.75  # the echo point lies this close to the desired course line
    level_rad: float = float(np.radians(10.0))  # probe only from about level flight ...
    level_path: float = 0.25  # ... along a path that climbs or dives less than this share
    min_room_m: float = 0.3  # climb room (depth minus the surface limit) needed
    # a probe straight after a look that found the echo static may start as near as this,
    # with stored points within R_s as long as none lies nearer than the echo itself
    # (less jump_m); None: never. Why: an obstacle first seen within about R_s plus the
    # look's creep (e.g. from the start) is otherwise never probed, because the look ends
    # nearer than min_range_m and R_s to it. 0.8 chosen on the dev set (docs/baselines.md)
    after_look_range_m: float | None = 0.8
    lost_samples: int = 3  # readings in a row without the watched echo: it is below
    jump_m: float = 0.3  # a reading this different from the watched one is another echo
    probe_timeout_s: float = 6.0
    check_timeout_s: float = 3.0  # the echo must come back this soon after levelling
    heading_tolerance_rad: float = float(np.radians(6.0))  # readings count while held
    forget_beyond_m: float = 0.5  # on climbing, points ahead up to the echo + this ...
    forget_margin_rad: float = 0.3  # ... and within the cone + this are dropped
    cooldown_s: float = 15.0  # no new probe this long after one found a tall obstacle
    clearance_m: float = 0.1  # hull bottom this far above the bound on the top
    climb_gain: float = 2.0  # 1/m: climb share of the speed per m below the target height
    max_climb: float = 0.45  # largest climb share of the desired direction
    slow_band_m: float = 0.25  # horizontal speed falls while this far below the target
    # ... but not while a current pushes the robot along its course at least this hard
    # (the controller's estimated disturbance acceleration, m/s^2; None: always slow): the
    # hull climbs only by thrusting along its pitched nose, and slowing down in a
    # following current leaves it no thrust to climb with (it drifts into the edge while
    # barely rising). 0.01 is the drag of a current of about 0.045 m/s on the still hull
    follow_push_mps2: float | None = 0.01
    # an echo lost over the obstacle is stored at the cone's trailing edge from the last
    # reading; True: that reading, not the current one (which has no echo), decides
    # whether it may have come from below (False: the echo of the top edge was stored as
    # a post at beam height, which the robot then swerved round, or circled, over the top)
    edge_from_last: bool = True
    # leave after passing the last echo point from below by this much: the beam cannot see
    # how far a flat top extends under the robot, so this covers obstacles up to about
    # 1.3 m across plus the hull radius
    pass_margin_m: float = 1.8
    quiet_s: float = 1.0  # ... with no echo from below for this long
    over_timeout_s: float = 40.0


def _level_nose(dec) -> np.ndarray:
    """Unit horizontal direction [n, 2] of the surge axis (world x, y)."""
    nose = dec.rot[:, :2, 0]
    return nose / np.maximum(np.linalg.norm(nose, axis=1, keepdims=True), 1e-9)


class VerticalAvoidance:
    """Per-robot look-up probe and climb-over state (see the module docstring)."""

    def __init__(self, geometry: dict, config: VerticalConfig, min_depth_m: float,
                 dt_s: float = 0.1):
        """``min_depth_m``: the controller's surface limit for the hull centre (m)."""
        self.cfg = config
        self.half = float(geometry["half_angle"])
        self.max_range = float(geometry["max_range"])
        self.min_depth = float(min_depth_m)
        self.dt = float(dt_s)
        self.resize(0)

    def resize(self, n: int) -> None:
        self.mode = np.zeros(n, dtype=int)
        self.t_mode = np.zeros(n)
        self.r_watch = np.full(n, np.inf)
        self.lost = np.zeros(n, dtype=int)
        self.lost_bound = np.full(n, np.nan)  # z bound of the top at the first lost reading
        self.z_target = np.full(n, np.nan)  # hull-centre height to fly over at (m)
        self.far_point = np.zeros((n, 2))  # farthest echo point seen from above (x, y)
        self.quiet = np.zeros(n)
        self.z_top = np.full(n, np.nan)
        self.cooldown = np.zeros(n)
        self.heading = np.tile(np.array([1.0, 0.0]), (n, 1))  # level nose held while probing
        self.start_pos = np.zeros((n, 2))
        self.edge = np.zeros((n, 2))  # the probed edge (x, y) of the obstacle below

    def reset(self, mask: np.ndarray) -> None:
        self.mode[mask] = OFF
        self.t_mode[mask] = 0.0
        self.lost[mask] = 0
        self.quiet[mask] = 0.0
        self.cooldown[mask] = 0.0
        for arr in (self.lost_bound, self.z_target, self.z_top):
            arr[mask] = np.nan
        self.r_watch[mask] = np.inf

    def below_range(self, dec, mount_w: np.ndarray,
                    last_m: np.ndarray | None = None) -> np.ndarray:
        """[n] readings at least this long may come from the obstacle below a robot that
        is over one (inf otherwise): the cone's lower edge reaches the top height there,
        and the echo lies horizontally within ``pass_margin_m`` of the probed edge (echoes
        from elsewhere are other obstacles). ``last_m`` [n]: the previous step's readings,
        for the echo the map stores at the cone's trailing edge when it is lost this step:
        with ``edge_from_last`` that reading lying near the edge counts too."""
        pitch_down = dec.theta  # positive nose down lowers the cone's lower edge
        drop = np.sin(np.clip(self.half + pitch_down, 0.05, np.pi / 2))
        height = dec.pos[:, 2] - self.z_top
        out = np.maximum(height, 0.0) / drop
        nose = _level_nose(dec)
        readings = [dec.ranges_m[:, 0]]
        if self.cfg.edge_from_last and last_m is not None:
            readings.append(last_m)
        near = np.zeros(len(out), dtype=bool)
        for reading in readings:
            point = mount_w[:, :2] + (reading * np.cos(self.half))[:, None] * nose
            near |= np.linalg.norm(point - self.edge, axis=1) < self.cfg.pass_margin_m
        return np.where((self.mode == OVER) & near, out, np.inf)

    def update(self, dec, memory, direction: np.ndarray, cruising: np.ndarray,
               nearest_m: np.ndarray, free_m: float,
               look_ended: np.ndarray | None = None) -> np.ndarray:
        """Advance one step after the encounter update; returns the mode [n].
        ``direction`` [n, 3]: the desired (path) direction; ``cruising``: the encounter
        logic is neither looking nor yielding; ``nearest_m`` [n]: distance to the nearest
        stored obstacle point. A probe holds the heading, so it starts only with no stored
        point nearer than ``free_m`` and is abandoned when one comes that near.
        ``look_ended`` [n]: the encounter's look at a new echo ended this step, static
        (see ``after_look_range_m``)."""
        cfg, dt = self.cfg, self.dt
        reading = dec.ranges_m[:, 0]
        echo = reading < self.max_range - 1e-3
        self.t_mode += dt
        self.cooldown = np.maximum(self.cooldown - dt, 0.0)
        room = dec.depth - self.min_depth
        rel = memory.echo_point - dec.pos
        along = np.einsum("ni,ni->n", rel, direction)
        off = np.linalg.norm(rel - along[:, None] * direction, axis=1)
        on_route = echo & (along > 0) & (off < cfg.corridor_m)
        level = (np.abs(dec.theta) < cfg.level_rad) & (np.abs(direction[:, 2]) < cfg.level_path)
        free = nearest_m > free_m
        min_range = np.full(len(reading), cfg.min_range_m)
        if cfg.after_look_range_m is not None and look_ended is not None:
            free = free | (look_ended & (nearest_m > reading - cfg.jump_m))
            min_range = np.where(look_ended, cfg.after_look_range_m, min_range)
        start = ((self.mode == OFF) & on_route & cruising & level & free & (self.cooldown <= 0)
                 & (reading > min_range) & (reading < cfg.max_range_m)
                 & (room > cfg.min_room_m))
        self.mode = np.where(start, PROBE, self.mode)
        self.t_mode = np.where(start, 0.0, self.t_mode)
        self.r_watch = np.where(start, reading, self.r_watch)
        self.lost = np.where(start, 0, self.lost)
        self.lost_bound = np.where(start, np.nan, self.lost_bound)
        nose = _level_nose(dec)
        self.heading = np.where(start[:, None], nose, self.heading)
        self.start_pos = np.where(start[:, None], dec.pos[:, :2], self.start_pos)
        # probe: follow the watched echo while the heading is held; count readings without it
        probing = self.mode == PROBE
        held = np.einsum("ni,ni->n", nose, self.heading) > np.cos(cfg.heading_tolerance_rad)
        watched = echo & (np.abs(reading - self.r_watch) < cfg.jump_m)
        self.r_watch = np.where(probing & watched, reading, self.r_watch)
        first_lost = probing & held & ~watched & (self.lost == 0)
        # the top edge is below the cone's lower edge at the last watched range
        mount_z = memory.mount_w[:, 2]
        nose_up = -dec.theta
        bound = mount_z + np.minimum(self.r_watch, self.max_range) * np.sin(nose_up - self.half)
        self.lost_bound = np.where(first_lost, bound, self.lost_bound)
        self.lost = np.where(probing, np.where(watched | ~held, 0, self.lost + 1), self.lost)
        gone = probing & (self.lost >= cfg.lost_samples)
        stays = probing & watched & (nose_up > cfg.probe_pitch_rad - np.radians(3.0))
        tall = stays & (self.t_mode > 1.0)  # held the probe pitch and still sees it
        # look back: level again, a static low obstacle must echo where it was
        self.mode = np.where(gone, CHECK, self.mode)
        self.t_mode = np.where(gone, 0.0, self.t_mode)
        checking = self.mode == CHECK
        moved = np.linalg.norm(dec.pos[:, :2] - self.start_pos, axis=1)
        expect = self.r_watch - moved
        over = (checking & echo & held & (np.abs(reading - expect) < cfg.jump_m)
                & (nose_up < np.radians(8.0)))
        failed = (((probing | checking) & ~free & (nearest_m < self.r_watch - cfg.jump_m))
                  | (probing & (self.t_mode > cfg.probe_timeout_s))
                  | (checking & (self.t_mode > cfg.check_timeout_s)))
        self.mode = np.where(tall | failed, OFF, self.mode)
        self.cooldown = np.where(tall | failed, cfg.cooldown_s, self.cooldown)
        if over.any():  # the points stored at beam height for it are wrong: drop them
            memory.forget_ahead(over, self.r_watch + cfg.forget_beyond_m,
                                self.half + cfg.forget_margin_rad)
            self.z_top = np.where(over, self.lost_bound, self.z_top)
            self.z_target = np.where(over, self.lost_bound + HULL_RADIUS_M + cfg.clearance_m,
                                     self.z_target)
            # until an echo from above says more, the obstacle ends at the probed edge
            edge = memory.mount_w[:, :2] + np.minimum(self.r_watch, self.max_range)[:, None] \
                * nose
            self.far_point = np.where(over[:, None], edge, self.far_point)
            self.edge = np.where(over[:, None], edge, self.edge)
            self.quiet = np.where(over, 0.0, self.quiet)
            self.mode = np.where(over, OVER, self.mode)
            self.t_mode = np.where(over, 0.0, self.t_mode)
        # over: remember the farthest echo that can come from below; leave once past it
        above = self.mode == OVER
        from_below = above & echo & (reading >= self.below_range(dec, memory.mount_w) - 0.05)
        if from_below.any():
            point = memory.mount_w[:, :2] + reading[:, None] * np.cos(self.half) * nose
            self.far_point = np.where(from_below[:, None], point, self.far_point)
        self.quiet = np.where(from_below, 0.0, self.quiet + dt)
        past = np.linalg.norm(dec.pos[:, :2] - self.far_point, axis=1)
        done = above & (((past > cfg.pass_margin_m) & (self.quiet > cfg.quiet_s))
                        | (self.t_mode > cfg.over_timeout_s))
        self.mode = np.where(done, OFF, self.mode)
        return self.mode.copy()

    def probe_direction(self) -> np.ndarray:
        """Aim [n, 3] for robots that probe (nose up by the probe angle) or check (level),
        on the heading held since the probe began."""
        up = np.where(self.mode == PROBE, np.tan(self.cfg.probe_pitch_rad), 0.0)
        return np.concatenate([self.heading, up[:, None]], axis=1)

    def climb(self, direction: np.ndarray, dec, push_mps2: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """The desired direction with the climb to the target height of robots that are
        over an obstacle, and a horizontal speed factor [n] (slow while still low, unless
        ``push_mps2`` [n], the disturbance acceleration along the course, reaches
        ``follow_push_mps2``)."""
        cfg = self.cfg
        above = self.mode == OVER
        gap = np.where(above, self.z_target - dec.pos[:, 2], 0.0)
        out = direction.copy()
        horiz = np.hypot(out[:, 0], out[:, 1])
        want = np.clip(cfg.climb_gain * gap, -cfg.max_climb, cfg.max_climb) * np.maximum(horiz,
                                                                                        0.3)
        # below the target height climb as wanted; above it descend no faster than wanted
        out[:, 2] = np.where(above & (gap > 0), want,
                             np.where(above, np.maximum(want, out[:, 2]), out[:, 2]))
        slow = np.where(above, np.clip(1.0 - gap / cfg.slow_band_m, 0.6, 1.0), 1.0)
        if cfg.follow_push_mps2 is not None and push_mps2 is not None:
            slow = np.where(push_mps2 >= cfg.follow_push_mps2, 1.0, slow)
        return out, slow
