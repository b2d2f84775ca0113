"""Avoidance geometry for the reactive controllers; their sonar point map is
:mod:`baselines.sonar_memory`.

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
from typing import Literal

import numba
import numpy as np

from baselines.common import Decoded, wrap
from baselines.sonar_memory import SonarMemory, wrap_scalar_rad


def nearest_point(rel: np.ndarray, valid: np.ndarray, vertical_band_m: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Index [n] and 3-D distance [n] (inf if none) of the nearest valid point whose
    height differs from the robot's by less than ``vertical_band_m``."""
    n = rel.shape[0]
    idx, dist = np.zeros(n, dtype=np.int64), np.full(n, np.inf)
    _nearest_point(rel, valid, float(vertical_band_m), idx, dist)
    return idx, dist


@numba.njit(cache=True)
def _nearest_point(rel, valid, band, idx, dist):
    for i in range(rel.shape[0]):
        for k in range(rel.shape[1]):
            if valid[i, k] and abs(rel[i, k, 2]) < band:
                d = np.sqrt(rel[i, k, 0] ** 2 + rel[i, k, 1] ** 2 + rel[i, k, 2] ** 2)
                if d < dist[i]:
                    idx[i], dist[i] = k, d


def tangent_deflection(course: np.ndarray, rel: np.ndarray, valid: np.ndarray, r_a: float,
                       r_s: float, vertical_band_m: float, iterations: int = 4
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smallest turns (rad, >= 0) to port and to starboard that take ``course`` [n] (rad)
    out of every tangent cone of the points within ``r_s`` (Fig. 4), iterated because
    turning away from one point can turn into another; and the blocking point: the index
    [n] of the nearest point whose cone holds ``course`` (-1 where none does), the
    obstacle in the way rather than a wall beside the robot."""
    n = course.shape[0]
    d_left, d_right = np.zeros(n), np.zeros(n)
    blocking = np.full(n, -1, dtype=np.int64)
    _tangent_deflection(np.ascontiguousarray(course, dtype=float), rel, valid, float(r_a),
                        float(r_s), float(vertical_band_m), int(iterations), d_left, d_right,
                        blocking)
    return d_left, d_right, blocking


@numba.njit(cache=True)
def _tangent_deflection(course, rel, valid, r_a, r_s, band, iterations, d_left, d_right,
                        blocking):
    n, cap = valid.shape
    alpha = np.empty(cap)
    half = np.empty(cap)
    ok = np.zeros(cap, dtype=np.bool_)
    for i in range(n):
        best = np.inf
        for k in range(cap):
            d_h = np.hypot(rel[i, k, 0], rel[i, k, 1])
            ok[k] = valid[i, k] and d_h < r_s and abs(rel[i, k, 2]) < band and d_h > 1e-6
            if ok[k]:
                alpha[k] = np.arctan2(rel[i, k, 1], rel[i, k, 0])
                half[k] = np.arcsin(min(r_a / d_h, 1.0))
                if abs(wrap_scalar_rad(alpha[k] - course[i])) < half[k] and d_h < best:
                    best, blocking[i] = d_h, k
        for side in (1.0, -1.0):
            total = 0.0
            for _ in range(iterations):
                need = 0.0
                for k in range(cap):
                    if ok[k]:
                        rel_ang = wrap_scalar_rad(alpha[k] - (course[i] + side * total))
                        if abs(rel_ang) < half[k]:
                            need = max(need, half[k] + side * rel_ang)
                if need <= 1e-9:
                    break
                total += need + 1e-3
            if side > 0:
                d_left[i] = min(total, np.pi)
            else:
                d_right[i] = min(total, np.pi)


def echo_turns(course: np.ndarray, rel: np.ndarray, valid: np.ndarray, group: np.ndarray,
               block_idx: np.ndarray, r_a: float, r_s: float, reach_m: float,
               vertical_band_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The turns to port and starboard (:func:`tangent_deflection`) that clear the points
    within ``r_s`` and every point stored from the same echo as the blocking point
    ``block_idx`` [n] (``group`` [n, K]: the echo each point came from), out to
    ``reach_m``. Why: an echo is stored as an arc across the beam's cone; a robot off the
    arc's centre (drifted by a cross current) brings one end of it inside ``r_s`` first,
    and the turns from that end alone read as a clear smaller turn away from it, towards
    the arc's other half, before the rest of the arc counts."""
    rows = np.arange(rel.shape[0])
    echo = group == group[rows, np.maximum(block_idx, 0)][:, None]
    near = np.hypot(rel[..., 0], rel[..., 1]) < r_s
    d_left, d_right, _ = tangent_deflection(course, rel, valid & (near | echo), r_a, reach_m,
                                            vertical_band_m)
    return d_left, d_right


def echo_centre(rel: np.ndarray, valid: np.ndarray, group: np.ndarray, idx: np.ndarray,
                vertical_band_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The centre [n, 3] (mean offset from the robot) of the stored points of the echo
    that stored point ``idx`` [n] (``group`` [n, K]: the echo of each point), within the
    vertical band, and those points [n, K] (bool). An echo is stored as an arc across the
    beam's cone, symmetric about the beam: its centre is where the echo most likely came
    from, and unlike one of its points it does not pick a side of the beam."""
    n = rel.shape[0]
    centre, same = np.zeros((n, 3)), np.zeros(rel.shape[:2], dtype=bool)
    if rel.shape[1]:
        _echo_centre(rel, valid, group, np.ascontiguousarray(idx, dtype=np.int64),
                     float(vertical_band_m), centre, same)
    return centre, same


@numba.njit(cache=True)
def _echo_centre(rel, valid, group, idx, band, centre, same):
    for i in range(rel.shape[0]):
        g, count = group[i, idx[i]], 0
        for k in range(rel.shape[1]):
            if valid[i, k] and group[i, k] == g and abs(rel[i, k, 2]) < band:
                same[i, k] = True
                count += 1
                for a in range(3):
                    centre[i, a] += rel[i, k, a]
        for a in range(3):
            centre[i, a] = centre[i, a] / count if count else rel[i, idx[i], a]


def closed_sides(rel: np.ndarray, valid: np.ndarray, ref_rel: np.ndarray,
                 course: np.ndarray, own_width_m: float, passage_m: float, window_m: float,
                 vertical_band_m: float) -> np.ndarray:
    """[n, 2] bool: is the port (0) / starboard (1) side of the obstacle at ``ref_rel``
    [n, 3] (from the robot; the controllers pass the blocking point of
    :func:`tangent_deflection`, or its echo's centre) closed?
    A side is closed when another point lies on it, laterally (across the course)
    between ``own_width_m`` and ``passage_m`` from that point and within ``window_m``
    of it along the course (walls, a second obstacle)."""
    out = np.zeros((rel.shape[0], 2), dtype=bool)
    if rel.shape[1]:
        _closed_sides(rel, valid, np.ascontiguousarray(ref_rel, dtype=float),
                      np.ascontiguousarray(course, dtype=float),
                      float(own_width_m), float(passage_m), float(window_m),
                      float(vertical_band_m), out)
    return out


@numba.njit(cache=True)
def _closed_sides(rel, valid, ref, course, own, passage, window, band, out):
    for i in range(rel.shape[0]):
        c, s = np.cos(course[i]), np.sin(course[i])
        nx, ny = ref[i, 0], ref[i, 1]
        for k in range(rel.shape[1]):
            if not valid[i, k] or abs(rel[i, k, 2]) >= band:
                continue
            ox, oy = rel[i, k, 0] - nx, rel[i, k, 1] - ny
            lateral = -ox * s + oy * c  # + port
            if abs(ox * c + oy * s) < window and own < abs(lateral) < passage:
                out[i, 0 if lateral > 0 else 1] = True


SCAN_ORDERS = ("port", "away", "drift")  # SideConfig.scan_first's values


@dataclasses.dataclass(frozen=True)
class SideConfig:
    """How the avoidance side is chosen (angles rad, times s). There is no default side:
    every choice comes from what the map and the path show."""

    tie_rad: float = 0.6  # deflections closer than this count as a tie (before a scan)
    # a fresh choice compares the turns that clear the points within R_s and the whole arc
    # of the blocking point's echo (:func:`echo_turns`); False: within R_s only
    whole_echo: bool = False
    scanned_tie_rad: float = 0.3  # ... and after one (the scan has looked at both sides)
    switch_rad: float = 1.2  # switch the latched side if it needs this much more turn
    hold_s: float = 3.0  # keep the side this long after the last blocking point
    target_side_rad: float = 0.3  # the target lies this far to one side of the point ...
    path_side_rad: float = 0.1  # ... or the path ahead passes this far to one side
    # a side is closed when a point on it lies laterally between ``own_width_m`` and
    # 2 R_a from the obstacle point (the robot keeps R_a from both), within
    # ``gap_window_m`` along the course; nearer points are the obstacle itself
    own_width_m: float = 0.35
    gap_window_m: float = 1.2
    # a sweep that sees an echo at least this far out shows room on its side; one that
    # sees none does not (a wall nearer than the blind zone does not echo either)
    open_echo_m: float = 0.8
    no_room_rad: float = 0.5 * np.pi  # the extra cost of a side where the sweep saw none
    # look around before choosing when the map does not show which side is free: yaw
    # this far to one side, then to the other (``scan_first``; 0: never); walls echo
    # only near normal incidence (22.5 deg cone), so seeing a wall beside the path needs
    # about 70 deg
    scan_rad: float = 1.4
    scan_tolerance_rad: float = 0.15  # a sweep ends this near its heading ...
    # which way the look round turns first: "port" (always, the order until the eighteenth
    # session, and PID's and FC's until the nineteenth: a side preference, since success
    # then depends on the mirror image); "away": away from the blocking point (rule 5's
    # side, a coin on an exact tie); "drift": to the side the estimated disturbance pushes
    # the robot towards, if it pushes across the heading by ``drift_side_mps2`` or more
    # (the side it will drift into while it looks), else "away" (a controller without a
    # disturbance estimate: always "away")
    scan_first: Literal["port", "away", "drift"] = "drift"
    drift_side_mps2: float = 0.005  # about the drag of a 0.03 m/s current on the hull
    scan_sweep_s: float = 4.0  # ... or after this long
    # the side rules (the closed sides, the target side, away) see the blocking obstacle
    # as the centre of its echo's stored arc, and the closed sides only other echoes'
    # points; False: as the stored point nearest the robot, which on a head-on first echo
    # (an arc symmetric about the course) was one end of the arc picked by storage order,
    # the starboard end: "away" and the target side then said port, on the mirror image
    # too (until the nineteenth session)
    echo_centre: bool = True

    def __post_init__(self):
        if self.scan_first not in SCAN_ORDERS:
            raise ValueError(f"scan_first must be one of {SCAN_ORDERS}, got "
                             f"{self.scan_first!r}")


SCAN_NONE, SCAN_FIRST, SCAN_SECOND = 0, 1, 2  # the sweeps of a look round


class SideChooser:
    """Chooses the avoidance side per robot and latches it for the encounter.

    Rule, in order (no default side):

    1. *free space*: the side that needs clearly the smaller turn (``tie_rad``); after a
       look round (rule 2) also: a side that the map shows closed (a point on it, a wall
       or another obstacle, leaves less than 2 R_a between it and the obstacle) is not
       taken while the other is open, and a side where the sweep saw room (an echo at
       ``open_echo_m`` or farther) is preferred to one where it saw nothing;
    2. *look around*: if the map does not decide and the robot may scan (it is not looking
       at a new echo), it holds its position and yaws ``scan_rad`` to one side and then to
       the other (which first: ``scan_first``), so that the beam maps what lies beside it,
       then applies rule 1 with the smaller tie ``scanned_tie_rad``; once per encounter;
    3. *target side*: the side of the obstacle point on which the target lies, if it lies
       ``target_side_rad`` or more off the point's bearing, else the side on which the
       path ahead (the observation's lookahead point) passes (``path_side_rad``);
    4. *smaller turn*: the side that needs the smaller turn, however small the difference;
    5. away from the bearing of the blocking point (an exact tie of 1-4).

    The choice is kept while points block and for ``hold_s`` after, unless the latched
    side becomes much more costly than the other (``switch_rad``)."""

    def __init__(self, config: SideConfig = SideConfig(), dt_s: float = 0.1):
        self.cfg = config
        self.dt = float(dt_s)
        self._allocate(0)

    def resize(self, n: int) -> None:
        if self.side.shape[0] != n:
            self._allocate(n)

    def _allocate(self, n: int) -> None:
        self.side, self.hold = np.zeros(n), np.zeros(n)
        self.scan_phase = np.zeros(n, dtype=np.int64)
        self.scan_t = np.zeros(n)
        self.scan_psi0 = np.zeros(n)
        self.scanned = np.zeros(n, dtype=bool)
        self.room = np.zeros((n, 2), dtype=bool)  # the scan saw room to port, starboard
        self.first_sweep = np.ones(n)  # +1: the first sweep turns to port, -1: starboard

    def reset(self, mask: np.ndarray) -> None:
        self.side[mask] = 0.0
        self.hold[mask] = 0.0
        self.scan_phase[mask] = SCAN_NONE
        self.scan_t[mask] = 0.0
        self.scanned[mask] = False

    @property
    def scanning(self) -> np.ndarray:
        return self.scan_phase != SCAN_NONE

    def scan_heading(self) -> np.ndarray:
        """Heading (rad) each scanning robot turns to."""
        a = self.cfg.scan_rad
        return wrap(self.scan_psi0 + self._sweep_sign() * a)

    def _sweep_sign(self) -> np.ndarray:
        """+1 while the sweep turns to port, -1 to starboard (0: not scanning)."""
        return np.where(self.scan_phase == SCAN_FIRST, self.first_sweep,
                        np.where(self.scan_phase == SCAN_SECOND, -self.first_sweep, 0.0))

    def choose(self, d_left: np.ndarray, d_right: np.ndarray, closed: np.ndarray,
               path_side: np.ndarray, away_side: np.ndarray, psi: np.ndarray,
               may_scan: np.ndarray, wait: np.ndarray, far_echo: np.ndarray,
               view: tuple[np.ndarray, np.ndarray] | None = None,
               drift_side: np.ndarray | None = None) -> np.ndarray:
        """Side [n] in {-1, 0, +1} (+1 port): 0 = nothing blocks, no encounter is latched,
        or the robot is still looking round. ``closed`` [n, 2]: port, starboard closed
        (:func:`closed_sides`); ``path_side`` [n] in {-1, 0, +1}: rule 3's side (0: the
        path does not say); ``away_side``: rule 5's; ``psi``: the headings; ``may_scan``:
        robots that may start a scan now; ``wait``: robots that may not, but hold their
        heading anyway (looking at a new echo) and choose later; the others choose now;
        ``far_echo``: the reading is an echo at ``open_echo_m`` or farther (room);
        ``view``: the turns to port and starboard a fresh choice compares
        (``whole_echo``: :func:`echo_turns`; default ``d_left``, ``d_right``);
        ``drift_side`` [n] in {-1, 0, +1}: the side the disturbance pushes the robot to
        (``scan_first`` "drift"; None: none known)."""
        cfg = self.cfg
        blocking = (d_left > 0) | (d_right > 0)
        # a sweep ends at its heading or on time; the scan ends after the second sweep
        self.scan_t += self.dt
        scanning = self.scanning
        # room: the sweep saw a far echo once the beam had turned well to its side
        turned = wrap(psi - self.scan_psi0) / (0.6 * cfg.scan_rad if cfg.scan_rad else 1.0)
        sweep = self._sweep_sign()
        for k, sign in enumerate((1.0, -1.0)):
            self.room[:, k] |= (sweep == sign) & (sign * turned > 1.0) & far_echo
        reached = np.abs(wrap(psi - self.scan_heading())) < cfg.scan_tolerance_rad
        swept = scanning & (reached | (self.scan_t >= cfg.scan_sweep_s))
        self.scan_phase = np.where(swept, self.scan_phase + 1, self.scan_phase)
        self.scan_t = np.where(swept, 0.0, self.scan_t)
        done = swept & (self.scan_phase > SCAN_SECOND)
        self.scan_phase = np.where(done | (scanning & ~blocking), SCAN_NONE, self.scan_phase)
        self.scanned |= done
        # > 0: port is cheaper; after a scan (which carves one echo's arc of possible
        # positions down to the obstacle) a closed side costs a full turn more, one where
        # the sweep saw no room half a turn
        closed = closed & self.scanned[:, None]
        no_room = self.scanned[:, None] & ~self.room
        cost = closed * np.pi + no_room * cfg.no_room_rad
        view_left, view_right = (d_left, d_right) if view is None else view
        diff = (view_right + cost[:, 1]) - (view_left + cost[:, 0])
        # a fresh choice, or a scan first
        undecided = blocking & (self.side == 0) & ~self.scanning
        tie = np.where(self.scanned, cfg.scanned_tie_rad, cfg.tie_rad)
        clear = np.abs(diff) > tie
        scan = undecided & ~clear & ~self.scanned & (cfg.scan_rad > 0) & (may_scan | wait)
        start = scan & may_scan
        self.scan_phase = np.where(start, SCAN_FIRST, self.scan_phase)
        if cfg.scan_first == "port":
            first = np.ones_like(away_side)
        elif cfg.scan_first == "drift" and drift_side is not None:
            first = np.where(drift_side != 0, drift_side, away_side)
        else:
            first = away_side
        self.first_sweep = np.where(start, first, self.first_sweep)
        self.scan_t = np.where(start, 0.0, self.scan_t)
        self.scan_psi0 = np.where(start, psi, self.scan_psi0)
        self.room[start] = False
        fresh = np.where(clear, np.sign(diff),
                         np.where(path_side != 0, path_side,
                                  np.where(diff != 0, np.sign(diff), away_side)))
        new = undecided & ~scan
        self.side = np.where(new, fresh, self.side)
        # switch when the latched side has become much worse
        cost_latched = np.where(self.side > 0, d_left, d_right)
        cost_other = np.where(self.side > 0, d_right, d_left)
        switch = blocking & (self.side != 0) & (cost_latched > cost_other + cfg.switch_rad)
        self.side = np.where(switch, -self.side, self.side)
        # release after the hold time; the next encounter may look round again
        self.hold = np.where(blocking | self.scanning, cfg.hold_s, self.hold - self.dt)
        released = self.hold <= 0
        self.side = np.where(released, 0.0, self.side)
        self.scanned &= ~released
        return self.side.copy()


def apf_repulsion(rel_nearest: np.ndarray, dist: np.ndarray, gain: float, r_s: float,
                  max_norm: float) -> np.ndarray:
    """Eq. (37): f = -gamma (p - p_o) (D^2 - R_s^2) / D^6 for D < R_s (else 0), with
    ``rel_nearest`` = p_o - p [n, 3] of the nearest point; limited to ``max_norm``.

    (Eq. 37 is the negative gradient of gamma (R_s^2 / (4 D^4) - 1 / (2 D^2)), not of the
    potential printed as eq. 36; we implement eq. 37.)"""
    d = np.clip(dist, 1e-3, r_s)
    mag = np.where(dist < r_s, gain * (r_s**2 - d**2) / d**6, 0.0)
    f = -rel_nearest * mag[:, None]
    norm = np.linalg.norm(f, axis=1, keepdims=True)
    return f * np.minimum(1.0, max_norm / np.maximum(norm, 1e-12))


CRUISE, LOOK, YIELD, CLEAR = 0, 1, 2, 3


@dataclasses.dataclass(frozen=True)
class EncounterConfig:
    """Telling moving from static obstacles with the single beam (m, s, m/s)."""

    range_m: float = 2.0  # new echoes nearer than this on the route are looked at ...
    corridor_m: float = 0.75  # ... if the echo point lies this close to the aim line
    near_m: float = 0.6  # ... and not nearer than this (then it is avoided at once)
    look_s: float = 2.5  # how long a new obstacle is looked at
    min_samples: int = 12  # steady readings needed for a verdict
    steady_rate_radps: float = 0.08  # a reading counts if the yaw rate is below this ...
    steady_speed_mps: float = 0.11  # ... and the speed too (the look slows the robot)
    approach_mps: float = 0.015  # residual range rate below -this: it moves toward us ...
    recede_mps: float = 0.02  # ... above this: it moves away (static: 0 <= r <~ 0.01)
    jump_m: float = 0.3  # a reading this different from the last is another object
    left_time_s: float = 1.0  # no echo of it for this long: it has left the beam
    clear_wait_s: float = 2.0  # creep this long after it has left, then cruise
    max_yield_s: float = 20.0  # then go on (and avoid it as if static)
    parked_mps: float = 0.004  # two windows with |residual| below this: it has stopped
    # after a mover has passed, cross its lane without stopping to look at new echoes
    # until this far past the point where it was seen (or for at most hurry_s)
    lane_pass_m: float = 1.2
    level_look: bool = True  # hold the depth while looking (else keep the path's climb)
    hurry_s: float = 15.0
    # ... and meanwhile not slow down for an obstacle point at least this far past that
    # point along the route: it stands beyond the lane, and lingering in the lane while
    # turning round it is what the shuttle's return punishes; a point nearer the place
    # is the thing let pass (a static obstacle misread as moving; 0: always slow down)
    lane_depth_m: float = 0.0
    # the look's "receding" threshold is raised by this share of the robot's own mean
    # ground speed across the watched heading: the prediction puts the echo on the beam's
    # axis, and an echo from off the axis (up to the cone's half-angle h, sin h = 0.38)
    # closes at up to sin(h) times that speed less, more while a post leaves the cone's
    # edge (the nearest point inside the cone then recedes); a robot drifting in a current
    # read a static post as moving away, waited, drifted further and lost it
    # (case2_static's S3 in a current). 0: not raised
    cross_drift_share: float = 0.0


class Encounter:
    """Per-robot handling of new obstacles for the single forward beam.

    cruise -> look: a new echo (not explained by the stored points) on the route. For
    ``look_s`` the robot slows down and holds its heading (no swerve yet, the beam stays
    on the obstacle) and fits a line to the residual ``range - predicted range``, where
    the prediction is the range of the first echo point seen from the sensor's new
    position (treated as a vertical structure: horizontal distance over the cosine of the
    beam's elevation). A static obstacle gives a slope of about zero (off the axis the
    prediction overstates the closing by at most speed x (1 - cos 22.5 deg), i.e. the
    slope is >= 0 and below about 0.01 m/s at the look speed); a slope below
    ``-approach_mps`` means the obstacle itself closes in, one above ``recede_mps`` that
    it moves away.
    look -> cruise (static): it is avoided with the tangent rule and the repulsion.
    look -> yield (moving): the robot holds its heading and creeps, stopping as the echo
    comes near, and lets it pass; the deflection is suspended. yield -> cruise: two
    windows of readings show it has stopped (a linear mover parks at its end), or after
    ``max_yield_s``; it is then avoided as a static obstacle. yield -> clear: the echo
    has gone (the mover has crossed the beam): the points stored since the look began are
    forgotten and the robot creeps on for ``clear_wait_s``, then cruises; until it is
    ``lane_pass_m`` past the point where the mover was seen it does not stop to look at
    new echoes (a shuttle comes back: its lane is no place to linger)."""

    def __init__(self, config: EncounterConfig = EncounterConfig(), dt_s: float = 0.1):
        self.cfg = config
        self.dt = float(dt_s)
        self.resize(0)

    def resize(self, n: int) -> None:
        self.mode = np.zeros(n, dtype=int)
        self.t_mode = np.zeros(n)
        self.t_yield = np.zeros(n)
        self.still_before = np.zeros(n, dtype=bool)
        # the look's sums over its samples: n, t, t^2, y, t y (the least-squares fit of the
        # residual y) and the ground speed across the watched heading (m/s)
        self.sums = np.zeros((n, 6))
        self.anchor = np.zeros((n, 3))
        self.r_last = np.full(n, np.inf)
        self.no_echo = np.zeros(n)
        self.since = np.zeros(n)
        self.watch_dir = np.zeros((n, 3))
        self.watch_dir[:, 0] = 1.0
        self.hurry = np.zeros(n, dtype=bool)
        self.t_hurry = np.zeros(n)
        self.rate = np.zeros(n)

    def reset(self, mask: np.ndarray) -> None:
        self.mode[mask] = CRUISE
        self.still_before[mask] = False
        self.hurry[mask] = False
        for arr in (self.t_mode, self.t_yield, self.sums, self.no_echo, self.since, self.rate):
            arr[mask] = 0.0
        self.r_last[mask] = np.inf

    def past_lane(self, points_w: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """[n] bool: robots crossing the lane of a mover just let pass (``hurry``) whose
        point ``points_w`` [n, 3] lies ``lane_depth_m`` or more past the place where the
        mover was seen, along ``direction`` [n, 3]."""
        depth = self.cfg.lane_depth_m
        along = np.einsum("ni,ni->n", points_w - self.anchor, direction)
        return self.hurry & (depth > 0) & (along >= depth)

    def residual_rate(self) -> np.ndarray:
        """Least-squares slope (m/s) of the residual over the look window."""
        s0, st, stt, sy, sty = self.sums[:, :5].T
        denom = s0 * stt - st * st
        return np.where(denom > 1e-9, (s0 * sty - st * sy) / np.maximum(denom, 1e-9), 0.0)

    def update(self, memory: SonarMemory, dec: Decoded, direction: np.ndarray,
               reading: np.ndarray) -> np.ndarray:
        """Advance one step; returns the mode [n]. ``direction`` [n, 3] is the desired
        (LOS) direction, ``reading`` [n] the forward range (m)."""
        cfg, dt = self.cfg, self.dt
        echo = memory.echo
        rel = memory.echo_point - dec.pos
        along = np.einsum("ni,ni->n", rel, direction)
        off = np.linalg.norm(rel - along[:, None] * direction, axis=1)
        on_route = (echo & (reading < cfg.range_m) & (reading > cfg.near_m) & (along > 0)
                    & (off < cfg.corridor_m))
        self.t_mode += dt
        # crossing the lane of a mover that has just passed: no stop to look
        self.t_hurry += dt
        lane_gap = np.einsum("ni,ni->n", dec.pos - self.anchor, direction)
        self.hurry &= (lane_gap < cfg.lane_pass_m) & (self.t_hurry < cfg.hurry_s)
        # cruise -> look
        look = (self.mode == CRUISE) & memory.fresh & on_route & ~self.hurry
        self.mode = np.where(look, LOOK, self.mode)
        self.t_mode = np.where(look, 0.0, self.t_mode)
        # hold the heading the echo was seen on, level, so that the beam stays on it
        nose = dec.rot[:, :, 0] * np.array([1.0, 1.0, 0.0])
        nose = nose / np.maximum(np.linalg.norm(nose, axis=1, keepdims=True), 1e-9)
        # level: a pitching, diving beam fakes a range rate (a post read as receding)
        nose[:, 2] = 0.0 if cfg.level_look else direction[:, 2]
        self.watch_dir = np.where(look[:, None], nose, self.watch_dir)
        self.anchor = np.where(look[:, None], memory.level_echo_point, self.anchor)
        self.r_last = np.where(look, reading, self.r_last)
        self.sums[look] = 0.0
        self.since = np.where(look, memory.clock - memory.dt, self.since)
        # the watched echo: near the last reading of it
        watched = echo & (np.abs(reading - self.r_last) < cfg.jump_m)
        self.r_last = np.where(watched, reading, self.r_last)
        m = self.mode
        gap = self.anchor - memory.mount_w
        pred = np.hypot(gap[:, 0], gap[:, 1]) / np.maximum(memory.beam_horiz, 0.5)
        steady = ((np.abs(dec.omega_b[:, 2]) < cfg.steady_rate_radps)
                  & (dec.speed < cfg.steady_speed_mps))
        sample = (((m == LOOK) | (m == YIELD)) & watched & steady).astype(float)
        y = reading - pred
        t = self.t_mode
        v_h = dec.vel_w * np.array([1.0, 1.0, 0.0])
        v_along = np.einsum("ni,ni->n", v_h, self.watch_dir)
        across = np.linalg.norm(v_h - v_along[:, None] * self.watch_dir, axis=1)
        self.sums += sample[:, None] * np.stack([np.ones_like(y), t, t * t, y, t * y, across],
                                                axis=1)
        # look -> yield / cruise
        enough = self.sums[:, 0] >= cfg.min_samples
        # a look without enough steady readings is extended once
        done = (m == LOOK) & (((self.t_mode >= cfg.look_s)
                               & (enough | (self.t_mode >= 2 * cfg.look_s)))
                              | (echo & (reading < cfg.near_m)))
        res = self.residual_rate()
        bias = cfg.cross_drift_share * self.sums[:, 5] / np.maximum(self.sums[:, 0], 1.0)
        moving = done & enough & ((res < -cfg.approach_mps) | (res > cfg.recede_mps + bias))
        # the obstacle's own speed along the line of sight (+ receding): eq. (34)'s
        # u_MO cos(beta - theta_OB), refreshed by every window while it is let pass
        self.rate = np.where(moving, res, self.rate)
        self.mode = np.where(moving, YIELD, np.where(done, CRUISE, self.mode))
        self.t_mode = np.where(done, 0.0, self.t_mode)
        self.sums[done] = 0.0
        self.t_yield = np.where(moving, 0.0, self.t_yield + dt)
        self.still_before = np.where(moving, False, self.still_before)
        # yield -> cruise when a window shows the mover stopped (a linear mover parks at
        # its end point): from then on it is an ordinary static obstacle
        window = (self.mode == YIELD) & (self.t_mode >= cfg.look_s) & enough
        window_rate = self.residual_rate()
        self.rate = np.where(window, window_rate, self.rate)
        still = window & (np.abs(window_rate) < cfg.parked_mps)
        stopped = still & self.still_before
        self.still_before = np.where(window, still, self.still_before)
        self.mode = np.where(stopped, CRUISE, self.mode)
        restart = window & ~stopped
        self.sums[restart] = 0.0
        # yield -> clear (it has left the beam) or cruise (timeout)
        y_mode = self.mode == YIELD
        self.no_echo = np.where(y_mode & ~watched, self.no_echo + dt, 0.0)
        left = y_mode & (self.no_echo >= cfg.left_time_s)
        if left.any():
            memory.forget_since(left, self.since)
        timeout = y_mode & (self.t_yield >= cfg.max_yield_s)
        self.mode = np.where(left, CLEAR, np.where(timeout, CRUISE, self.mode))
        self.t_mode = np.where(left | timeout | stopped | restart, 0.0, self.t_mode)
        cleared = (self.mode == CLEAR) & (self.t_mode >= cfg.clear_wait_s)
        self.hurry |= cleared
        self.t_hurry = np.where(cleared, 0.0, self.t_hurry)
        self.mode = np.where(cleared, CRUISE, self.mode)
        self.t_mode = np.where(cleared, 0.0, self.t_mode)
        return self.mode.copy()
