"""The sonar point map of the reactive controllers (:mod:`baselines.avoidance` is their
avoidance geometry).

The robot has one forward ultrasonic beam: a reading ``d`` says "the nearest echo inside
the 45 degree cone is ``d`` away" (and, without an echo, "nothing inside the cone up to the
maximum range"); it does not say *where* in the cone. :class:`SonarMemory` keeps a
per-robot point map in the target-fixed world frame (``baselines.common``) built the way
sonar occupancy maps are:

- *insert*: an echo adds points on the arc of radius ``d`` across the cone (in the
  horizontal plane of the beam), merged with nearby points already stored - unless
  stored points inside the cone at that range already explain it, in which case they are
  only confirmed (a static obstacle lies in the intersection of the cones that saw it,
  so the arc does not grow while the robot turns with the obstacle in view);
- *carve*: points inside the cone that are clearly nearer than the reading are removed
  (the beam saw through them) unless the next reading confirms them, so a single
  dropout (which reads as "no echo") does not erase the map; points within the blind
  zone are never carved;
- *edge events*: an echo that disappears while the beam turns came from an obstacle
  that has just left the cone at its trailing edge; a point is stored there;
- *forget*: points expire ``ttl_s`` after they were last confirmed (moving obstacles).

Echoes farther than the final target are ignored (a pool wall behind the target is not
in the way).
"""

from __future__ import annotations

import dataclasses

import numba
import numpy as np

from baselines.common import Decoded, wrap

# settings vector of the memory kernel (one array keeps numba's call overhead small)
(_HALF, _MIN_R, _MAX_R, _TTL, _KEEP, _MERGE, _CARVE_MARGIN, _CARVE_TOL, _BEYOND,
 _EXPLAIN_MARGIN, _EXPLAIN_TOL, _LOST_JUMP, _LOST_TURN, _DT, _MOMENTARY,
 _DROP_UNSUPPORTED) = range(16)
_MAX_GROUPS = 8  # echo groups that can explain one reading


@numba.njit(cache=True, inline="always")
def wrap_scalar_rad(a: float) -> float:
    """An angle wrapped to [-pi, pi) (a scalar, for the numba kernels)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@numba.njit(cache=True)
def _insert_point(pts, stamp, valid, pending, group, i, px, py, pz, clock, merge_m, gid):
    """Store one point for robot i: merge with a stored point nearer than ``merge_m``,
    else take a free slot or the oldest one."""
    k_near, gap_near = -1, np.inf
    for k in range(pts.shape[1]):
        if valid[i, k]:
            g = np.sqrt((pts[i, k, 0] - px) ** 2 + (pts[i, k, 1] - py) ** 2
                        + (pts[i, k, 2] - pz) ** 2)
            if g < gap_near:
                k_near, gap_near = k, g
    if k_near >= 0 and gap_near < merge_m:
        stamp[i, k_near] = clock
        pending[i, k_near] = False
        return
    slot, oldest = 0, np.inf
    for k in range(pts.shape[1]):
        age = stamp[i, k] if valid[i, k] else -np.inf
        if age < oldest:
            slot, oldest = k, age
    pts[i, slot, 0], pts[i, slot, 1], pts[i, slot, 2] = px, py, pz
    group[i, slot] = gid
    stamp[i, slot] = clock
    valid[i, slot] = True
    pending[i, slot] = False


@numba.njit(cache=True)
def _memory_update(pts, stamp, valid, pending, group, next_group, prev_range, prev_az,
                   clock, pos, rot, target_w, ranges, suppress_from, mount_b, dirs_b, arc,
                   s, fresh, echo0, echo_point, mount_out, beam_horiz, level_echo_point):
    """:meth:`SonarMemory.update` for every robot (see the class docstring)."""
    n, cap = valid.shape
    half, max_r, min_r = s[_HALF], s[_MAX_R], s[_MIN_R]
    cos_carve = np.cos(half - s[_CARVE_MARGIN])
    cos_explain = np.cos(half + s[_EXPLAIN_MARGIN])
    explains = np.zeros(cap, dtype=np.bool_)
    through = np.zeros(cap, dtype=np.bool_)
    inside = np.zeros(cap, dtype=np.bool_)
    groups = np.zeros(_MAX_GROUPS, dtype=np.int64)
    for i in range(n):
        mount = np.empty(3)
        for a in range(3):
            mount[a] = pos[i, a] + rot[i, a, 0] * mount_b[0] + rot[i, a, 1] * mount_b[1] \
                + rot[i, a, 2] * mount_b[2]
        target_dist = np.sqrt((target_w[i, 0] - mount[0] + pos[i, 0]) ** 2
                              + (target_w[i, 1] - mount[1] + pos[i, 1]) ** 2
                              + (target_w[i, 2] - mount[2] + pos[i, 2]) ** 2)
        now = clock[i]
        # points near the robot do not age: an obstacle being passed is not forgotten
        for k in range(cap):
            if valid[i, k]:
                if np.hypot(pts[i, k, 0] - pos[i, 0], pts[i, k, 1] - pos[i, 1]) < s[_KEEP]:
                    stamp[i, k] = max(stamp[i, k], now - s[_TTL] + 1.0)
                if now - stamp[i, k] >= s[_TTL]:
                    valid[i, k] = False
        for b in range(dirs_b.shape[0]):
            bw = np.empty(3)
            for a in range(3):
                bw[a] = rot[i, a, 0] * dirs_b[b, 0] + rot[i, a, 1] * dirs_b[b, 1] \
                    + rot[i, a, 2] * dirs_b[b, 2]
            az = np.arctan2(bw[1], bw[0])
            horiz = np.hypot(bw[0], bw[1])
            reading = ranges[i, b]
            echo = reading < max_r - 1e-3
            use = echo and reading < target_dist + s[_BEYOND] and reading < suppress_from[i]
            explained = False
            for k in range(cap):
                explains[k] = False
                through[k] = False
                inside[k] = False
                if not valid[i, k]:
                    continue
                rx = pts[i, k, 0] - mount[0]
                ry = pts[i, k, 1] - mount[1]
                rz = pts[i, k, 2] - mount[2]
                dist = np.sqrt(rx * rx + ry * ry + rz * rz)
                cosang = (rx * bw[0] + ry * bw[1] + rz * bw[2]) / max(dist, 1e-9)
                inside[k] = cosang > cos_explain
                # echoes that stored points explain (inside the cone at that range)
                explains[k] = (use and cosang > cos_explain
                               and abs(dist - reading) < s[_EXPLAIN_TOL])
                # carving: a point seen through is dropped unless the next reading
                # confirms it (one dropout reads as "no echo" and must not erase the map)
                through[k] = (cosang > cos_carve and dist > min_r + 0.05
                              and dist < reading - s[_CARVE_TOL])
            n_groups = 0
            for k in range(cap):
                if pending[i, k] and not explains[k]:
                    valid[i, k] = False
                pending[i, k] = through[k] and valid[i, k]
                if explains[k]:
                    stamp[i, k] = now
                    explained = True
                    known = False
                    for j in range(n_groups):
                        known = known or groups[j] == group[i, k]
                    if not known and n_groups < _MAX_GROUPS:
                        groups[n_groups] = group[i, k]
                        n_groups += 1
            # the obstacle that echoed lies inside this cone: the other points of the
            # echoes that explain it, outside the cone, were possible places it is not at
            if s[_DROP_UNSUPPORTED] > 0:
                for k in range(cap):
                    if valid[i, k] and not inside[k]:
                        for j in range(n_groups):
                            if group[i, k] == groups[j]:
                                valid[i, k] = False
            # edge event: an echo lost while the beam turns was at the trailing cone edge
            last = prev_range[i, b]
            turn = wrap_scalar_rad(az - prev_az[i, b])
            if (last < min(max_r - 1e-3, target_dist + s[_BEYOND])
                    and (not echo or reading > last + s[_LOST_JUMP])
                    and abs(turn) > s[_LOST_TURN] and last < suppress_from[i]):
                h = az - np.sign(turn) * (half + s[_CARVE_MARGIN])
                next_group[i] += 1
                _insert_point(pts, stamp, valid, pending, group, i,
                              mount[0] + last * horiz * np.cos(h),
                              mount[1] + last * horiz * np.sin(h),
                              mount[2] + last * bw[2], now, s[_MERGE], next_group[i])
            prev_range[i, b] = reading
            prev_az[i, b] = az
            use = use and not explained
            if b == 0:
                fresh[i] = use
                echo0[i] = echo and reading < target_dist + s[_BEYOND]
                beam_horiz[i] = horiz
                for a in range(3):
                    echo_point[i, a] = mount[a] + reading * bw[a]
                    mount_out[i, a] = mount[a]
                level_echo_point[i, 0] = mount[0] + reading * horiz * np.cos(az)
                level_echo_point[i, 1] = mount[1] + reading * horiz * np.sin(az)
                level_echo_point[i, 2] = mount[2]
            if use:  # a new echo: the arc across the cone, one group
                next_group[i] += 1
                for ang in arc:
                    h = az + ang
                    _insert_point(pts, stamp, valid, pending, group, i,
                                  mount[0] + reading * horiz * np.cos(h),
                                  mount[1] + reading * horiz * np.sin(h),
                                  mount[2] + reading * bw[2], now, s[_MERGE], next_group[i])
        if s[_MOMENTARY] > 0:  # no map: only the points of this reading are kept
            for k in range(cap):
                valid[i, k] = valid[i, k] and stamp[i, k] >= now
        clock[i] = now + s[_DT]


@dataclasses.dataclass(frozen=True)
class MemoryConfig:
    """Sonar point-map settings (lengths m, times s, angles rad)."""

    capacity: int = 64  # points per robot
    ttl_s: float = 15.0  # a point is forgotten this long after it was last confirmed ...
    keep_radius_m: float = 1.3  # ... unless it lies this near the robot (horizontally)
    arc_points: int = 5  # points per echo across the cone
    merge_m: float = 0.08  # a new point this close to a stored one refreshes it instead
    carve_margin_rad: float = 0.03  # only points this far inside the cone edge are carved
    carve_tolerance_m: float = 0.12  # ... and only if nearer than the reading by this much
    beyond_target_m: float = 0.05  # echoes this much farther than the target are ignored
    explain_margin_rad: float = 0.05  # a stored point this far outside the cone edge ...
    explain_tolerance_m: float = 0.06  # ... and at the reading +- this explains an echo
    lost_jump_m: float = 0.3  # an echo lost or farther by this much ...
    lost_turn_rad: float = 0.01  # ... while the beam turned by this much: an edge event
    # False: no map, only the current reading's points (what the beam shows right now)
    persistent: bool = True
    # an echo explained by stored points inside the cone drops the points of the same
    # echoes that lie outside it (the intersection of cones: where the obstacle is not)
    drop_unsupported: bool = True


class SonarMemory:
    """Per-robot obstacle point map from the range beam(s); arrays [n, capacity, ...]."""

    def __init__(self, geometry: dict, config: MemoryConfig = MemoryConfig(), dt_s: float = 0.1):
        self.geo = geometry
        self.cfg = config
        self.dt = float(dt_s)
        nb = geometry["dirs_b"].shape[0]
        self.nb = nb
        k = config.capacity
        self.pts = np.zeros((0, k, 3))
        self.stamp = np.zeros((0, k))
        self.valid = np.zeros((0, k), dtype=bool)
        self.pending = np.zeros((0, k), dtype=bool)
        self.group = np.zeros((0, k), dtype=np.int64)
        self.next_group = np.zeros(0, dtype=np.int64)
        self.prev_range = np.zeros((0, nb))
        self.prev_az = np.zeros((0, nb))
        self.clock = np.zeros(0)
        half = geometry["half_angle"]
        self.arc = np.linspace(-half, half, config.arc_points) if config.arc_points > 1 \
            else np.zeros(1)

    def resize(self, n: int) -> None:
        if self.clock.shape[0] == n:
            return
        k = self.cfg.capacity
        self.pts = np.zeros((n, k, 3))
        self.stamp = np.zeros((n, k))
        self.valid = np.zeros((n, k), dtype=bool)
        self.pending = np.zeros((n, k), dtype=bool)
        self.group = np.zeros((n, k), dtype=np.int64)  # the echo that stored each point
        self.next_group = np.zeros(n, dtype=np.int64)
        self.prev_range = np.full((n, self.nb), self.geo["max_range"])
        self.prev_az = np.zeros((n, self.nb))
        self.clock = np.zeros(n)
        self.echo = np.zeros(n, dtype=bool)
        self.echo_point = np.zeros((n, 3))
        self.mount_w = np.zeros((n, 3))
        self.fresh = np.zeros(n, dtype=bool)
        self.level_echo_point = np.zeros((n, 3))
        self.beam_horiz = np.ones(n)
        # readings at least this long are not stored (set by the controller: echoes that
        # may come from an obstacle the robot is climbing over; inf = store everything)
        self.suppress_from_m = np.full(n, np.inf)

    def reset(self, mask: np.ndarray) -> None:
        self.valid[mask] = False
        self.pending[mask] = False
        self.stamp[mask] = 0.0
        self.prev_range[mask] = self.geo["max_range"]
        self.prev_az[mask] = np.nan
        self.clock[mask] = 0.0

    def update(self, dec: Decoded) -> None:
        """Fold one observation into the map, then advance the per-robot clock."""
        cfg, geo = self.cfg, self.geo
        settings = np.array([
            geo["half_angle"], geo["min_range"], geo["max_range"], cfg.ttl_s,
            cfg.keep_radius_m, cfg.merge_m, cfg.carve_margin_rad, cfg.carve_tolerance_m,
            cfg.beyond_target_m, cfg.explain_margin_rad, cfg.explain_tolerance_m,
            cfg.lost_jump_m, cfg.lost_turn_rad, self.dt, float(not cfg.persistent),
            float(cfg.drop_unsupported)])
        _memory_update(self.pts, self.stamp, self.valid, self.pending, self.group,
                       self.next_group, self.prev_range, self.prev_az, self.clock, dec.pos,
                       dec.rot, dec.target_w,
                       np.ascontiguousarray(dec.ranges_m), self.suppress_from_m,
                       np.asarray(geo["mount_b"], dtype=float),
                       np.ascontiguousarray(geo["dirs_b"], dtype=float), self.arc, settings,
                       self.fresh, self.echo, self.echo_point, self.mount_w, self.beam_horiz,
                       self.level_echo_point)

    def forget_since(self, mask: np.ndarray, since: np.ndarray) -> None:
        """Drop the points of the robots in ``mask`` last confirmed at or after ``since``
        [n] (their own clock): the echoes of an obstacle found to be moving."""
        self.valid &= ~(mask[:, None] & (self.stamp >= since[:, None] - 1e-9))

    def forget_ahead(self, mask: np.ndarray, max_dist_m: np.ndarray, half_angle_rad: float,
                     ) -> None:
        """Drop the points of the robots in ``mask`` that lie ahead of the last sensor
        position, horizontally nearer than ``max_dist_m`` [n] and within
        ``half_angle_rad`` of the last beam azimuth."""
        rel = self.pts[..., :2] - self.mount_w[:, None, :2]
        dist = np.hypot(rel[..., 0], rel[..., 1])
        bearing = wrap(np.arctan2(rel[..., 1], rel[..., 0]) - self.prev_az[:, :1])
        ahead = (dist < max_dist_m[:, None]) & (np.abs(bearing) < half_angle_rad)
        self.valid &= ~(mask[:, None] & ahead)

    def relative(self, dec: Decoded) -> tuple[np.ndarray, np.ndarray]:
        """Robot -> point vectors [n, K, 3] (world axes) and the validity mask [n, K]."""
        return self.pts - dec.pos[:, None, :], self.valid.copy()
