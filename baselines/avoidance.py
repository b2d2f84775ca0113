"""Shared obstacle perception and avoidance geometry for the reactive controllers.

The robot has one forward ultrasonic beam: a reading ``d`` says "the nearest echo inside
the 45 degree cone is ``d`` away" (and, without an echo, "nothing inside the cone up to the
maximum range"); it does not say *where* in the cone. :class:`SonarMemory` keeps a
per-robot point map in the target-fixed world frame (``baselines.common``) built the way
sonar occupancy maps are:

- *insert*: an echo adds points on the arc of radius ``d`` across the cone (in the
  horizontal plane of the beam), merged with nearby points already stored;
- *carve*: points inside the cone that are clearly nearer than the reading are removed
  (the beam saw through them). The carving range is the smaller of this and the previous
  reading, so a single dropout (which reads as "no echo") does not erase the map, and
  points within the blind zone are never carved;
- *forget*: points expire ``ttl_s`` after they were last confirmed (moving obstacles).

Echoes farther than the final target are ignored (a pool wall behind the target is not
in the way).

Geometry of avoidance (paper Fig. 4): an obstacle point at horizontal distance ``D``
influences the robot when ``D < R_s``; the robot must keep ``D >= R_a`` (the safety band
``R_a <= R <= R_s``). :func:`tangent_deflection` turns a desired course until no point
within ``R_s`` lies inside the cone of tangents to its safety circle of radius ``R_a``
(for ``D <= R_a`` the course is turned to at least the perpendicular), once towards port
(left, +) and once towards starboard. :class:`SideChooser` picks and latches the side,
and :func:`apf_repulsion` is the paper's repulsive field, eq. (37).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from baselines.common import Decoded, angle_of, wrap


@dataclasses.dataclass(frozen=True)
class MemoryConfig:
    """Sonar point-map settings (lengths m, times s, angles rad)."""

    capacity: int = 64  # points per robot
    ttl_s: float = 8.0  # a point is forgotten this long after it was last confirmed
    arc_points: int = 5  # points per echo across the cone
    merge_m: float = 0.08  # a new point this close to a stored one refreshes it instead
    carve_margin_rad: float = 0.06  # only points this far inside the cone edge are carved
    carve_tolerance_m: float = 0.12  # ... and only if nearer than the reading by this much
    beyond_target_m: float = 0.05  # echoes this much farther than the target are ignored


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
        self.prev_range = np.zeros((0, nb))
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
        self.prev_range = np.full((n, self.nb), self.geo["max_range"])
        self.clock = np.zeros(n)

    def reset(self, mask: np.ndarray) -> None:
        self.valid[mask] = False
        self.stamp[mask] = 0.0
        self.prev_range[mask] = self.geo["max_range"]
        self.clock[mask] = 0.0

    def update(self, dec: Decoded) -> None:
        """Fold one observation into the map, then advance the per-robot clock."""
        cfg, geo = self.cfg, self.geo
        n = dec.n
        mount_w = dec.pos + np.einsum("nij,j->ni", dec.rot, geo["mount_b"])
        target_dist = np.linalg.norm(dec.target_w - (mount_w - dec.pos), axis=1)
        max_r, min_r = geo["max_range"], geo["min_range"]
        cos_carve = np.cos(geo["half_angle"] - cfg.carve_margin_rad)
        self.valid &= (self.clock[:, None] - self.stamp) < cfg.ttl_s
        rows = np.arange(n)
        for b in range(self.nb):
            beam_w = np.einsum("nij,j->ni", dec.rot, geo["dirs_b"][b])
            reading = dec.ranges_m[:, b]
            echo = reading < max_r - 1e-3
            # carve the points the beam saw through
            d_carve = np.minimum(reading, self.prev_range[:, b])
            rel = self.pts - mount_w[:, None, :]
            dist = np.linalg.norm(rel, axis=2)
            cosang = np.einsum("nki,ni->nk", rel, beam_w) / np.maximum(dist, 1e-9)
            seen_through = ((cosang > cos_carve) & (dist > min_r + 0.05)
                            & (dist < d_carve[:, None] - cfg.carve_tolerance_m))
            self.valid &= ~seen_through
            self.prev_range[:, b] = reading
            # insert the arc of the echo
            use = echo & (reading < target_dist + cfg.beyond_target_m)
            if not use.any():
                continue
            heading = np.arctan2(beam_w[:, 1], beam_w[:, 0])
            horiz = np.hypot(beam_w[:, 0], beam_w[:, 1])
            for ang in self.arc:
                h = heading + ang
                direction = np.stack([horiz * np.cos(h), horiz * np.sin(h), beam_w[:, 2]], 1)
                p = mount_w + reading[:, None] * direction
                gap = np.linalg.norm(self.pts - p[:, None, :], axis=2)
                gap = np.where(self.valid, gap, np.inf)
                nearest = np.argmin(gap, axis=1)
                merge = use & (gap[rows, nearest] < cfg.merge_m)
                self.stamp[rows[merge], nearest[merge]] = self.clock[merge]
                new = use & ~merge
                if new.any():
                    key = np.where(self.valid, self.stamp, -np.inf)
                    slot = np.argmin(key, axis=1)
                    r = rows[new]
                    self.pts[r, slot[new]] = p[new]
                    self.stamp[r, slot[new]] = self.clock[new]
                    self.valid[r, slot[new]] = True
        self.clock += self.dt

    def relative(self, dec: Decoded) -> tuple[np.ndarray, np.ndarray]:
        """Robot -> point vectors [n, K, 3] (world axes) and the validity mask [n, K]."""
        return self.pts - dec.pos[:, None, :], self.valid.copy()


def nearest_point(rel: np.ndarray, valid: np.ndarray, vertical_band_m: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Index [n] and 3-D distance [n] (inf if none) of the nearest valid point whose
    height differs from the robot's by less than ``vertical_band_m``."""
    dist = np.linalg.norm(rel, axis=2)
    ok = valid & (np.abs(rel[..., 2]) < vertical_band_m)
    dist = np.where(ok, dist, np.inf)
    idx = np.argmin(dist, axis=1) if dist.shape[1] else np.zeros(dist.shape[0], int)
    return idx, dist[np.arange(dist.shape[0]), idx] if dist.shape[1] else \
        np.full(dist.shape[0], np.inf)


def tangent_deflection(course: np.ndarray, rel: np.ndarray, valid: np.ndarray, r_a: float,
                       r_s: float, vertical_band_m: float, iterations: int = 4
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Smallest turns (rad, >= 0) to port and to starboard that take ``course`` [n] (rad)
    out of every tangent cone of the points within ``r_s`` (Fig. 4). Iterated, because
    turning away from one point can turn into another."""
    d_h = np.hypot(rel[..., 0], rel[..., 1])
    ok = valid & (d_h < r_s) & (np.abs(rel[..., 2]) < vertical_band_m) & (d_h > 1e-6)
    alpha = angle_of(rel)
    half = np.arcsin(np.clip(r_a / np.maximum(d_h, 1e-6), 0.0, 1.0))
    out = []
    for side in (1.0, -1.0):
        total = np.zeros(course.shape[0])
        for _ in range(iterations):
            rel_ang = wrap(alpha - (course + side * total)[:, None])
            block = ok & (np.abs(rel_ang) < half)
            need = np.where(block, half + side * rel_ang, 0.0).max(axis=1, initial=0.0)
            if not (need > 1e-9).any():
                break
            total = total + need + np.where(need > 0, 1e-3, 0.0)
        out.append(np.minimum(total, np.pi))
    return out[0], out[1]


@dataclasses.dataclass(frozen=True)
class SideConfig:
    """How the avoidance side is chosen (angles rad, times s)."""

    tie_rad: float = 0.25  # deflections closer than this count as a tie
    switch_rad: float = 1.2  # switch the latched side if it needs this much more turn
    hold_s: float = 3.0  # keep the side this long after the last blocking point
    room_radius_m: float = 2.5  # remembered points within this radius count as "no room"
    default_side: float = 1.0  # +1 port (left), -1 starboard: the last tie-break


class SideChooser:
    """Chooses the avoidance side per robot and latches it for the encounter.

    Rule, in order: the side that needs the smaller turn; on a tie, the side towards
    which the path ahead bends; then the side with fewer remembered obstacle points
    (more room); then ``default_side``. The choice is kept while points block and for
    ``hold_s`` after, unless the latched side becomes much more costly than the other."""

    def __init__(self, config: SideConfig = SideConfig(), dt_s: float = 0.1):
        self.cfg = config
        self.dt = float(dt_s)
        self.side = np.zeros(0)
        self.hold = np.zeros(0)

    def resize(self, n: int) -> None:
        if self.side.shape[0] != n:
            self.side, self.hold = np.zeros(n), np.zeros(n)

    def reset(self, mask: np.ndarray) -> None:
        self.side[mask] = 0.0
        self.hold[mask] = 0.0

    def choose(self, d_left: np.ndarray, d_right: np.ndarray, course: np.ndarray,
               path_bend: np.ndarray, rel: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """Side [n] in {-1, 0, +1}: 0 = nothing blocks and no encounter is latched.
        ``path_bend`` [n]: signed turn of the path ahead (rad, + = to port)."""
        cfg = self.cfg
        blocking = (d_left > 0) | (d_right > 0)
        # fresh choice
        diff = d_right - d_left  # > 0: port is cheaper
        near = valid & (np.linalg.norm(rel, axis=2) < cfg.room_radius_m)
        lateral = np.sin(wrap(angle_of(rel) - course[:, None]))
        room = (np.where(near & (lateral < 0), 1, 0).sum(1)
                - np.where(near & (lateral > 0), 1, 0).sum(1))  # > 0: more points starboard
        fresh = np.where(np.abs(diff) > cfg.tie_rad, np.sign(diff),
                         np.where(np.abs(path_bend) > 0.05, np.sign(path_bend),
                                  np.where(room != 0, np.sign(room), cfg.default_side)))
        new = blocking & (self.side == 0)
        self.side = np.where(new, fresh, self.side)
        # switch when the latched side has become much worse
        cost_latched = np.where(self.side > 0, d_left, d_right)
        cost_other = np.where(self.side > 0, d_right, d_left)
        switch = blocking & (self.side != 0) & (cost_latched > cost_other + cfg.switch_rad)
        self.side = np.where(switch, -self.side, self.side)
        # release after the hold time
        self.hold = np.where(blocking, cfg.hold_s, self.hold - self.dt)
        self.side = np.where(self.hold <= 0, 0.0, self.side)
        return self.side.copy()


def apf_repulsion(rel_nearest: np.ndarray, dist: np.ndarray, gain: float, r_s: float,
                  max_norm: float) -> np.ndarray:
    """Eq. (37): f = -gamma (p - p_o) (D^2 - R_s^2) / D^6 for D < R_s (else 0), with
    ``rel_nearest`` = p_o - p [n, 3] of the nearest point; limited to ``max_norm``.

    (Eq. 37 is the negative gradient of gamma (R_s^2 / (4 D^4) - 1 / (2 D^2)), not of the
    potential printed as eq. 36; we implement eq. 37.)"""
    d = np.maximum(dist, 1e-3)
    mag = np.where(dist < r_s, gain * (r_s**2 - d**2) / d**6, 0.0)
    f = -rel_nearest * mag[:, None]
    norm = np.linalg.norm(f, axis=1, keepdims=True)
    return f * np.minimum(1.0, max_norm / np.maximum(norm, 1e-12))
