"""The oracle's plan and its timing (:mod:`baselines.oracle` is the controller that reads them).

Plan, at reset: every static obstacle, and every linear mover at the point R where it
stops, becomes a pillar over the full depth; the plan is the shortest path through the
reference waypoints that keeps hull radius + a margin from those pillars and from the walls
(:func:`sur_gym.ideal.path_around`), then shortened by chords, smoothed and resampled.
Timing: :func:`passage_table`, a dynamic programme over time step, arc-length cell and
present speed that keeps the hull on the plan clear of every mover. The settings of both,
and of the controller, are one :class:`OracleConfig`. The module docstring of
:mod:`baselines.oracle` has the whole method.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence

import numba
import numpy as np

from sur_gym.ideal import (
    admissible_point,
    centre_box,
    clearances,
    line_intervals,
    path_around,
    push_out,
)
from sur_gym.obstacles import (
    KIND_CYLINDER,
    MOTION_CIRCLE,
    MOTION_LINEAR,
    MOTION_STATIC,
    O_HALF_HEIGHT,
    O_KIND,
    O_MOTION,
    O_PERIOD,
    O_Q,
    O_R,
    O_RADIUS,
    O_SPEED,
    OBSTACLE_FIELDS,
    pack_obstacle,
)
from sur_gym.parameters import HULL_RADIUS_M

#: half-height of a pillar: taller than any water column a scenario can hold
_PILLAR_HALF_HEIGHT_M = 1.0e4


@dataclasses.dataclass(frozen=True)
class OracleConfig:
    """Planner, timing and tracking settings (lengths m, speeds m/s, times s)."""

    plan_margins_m: tuple[float, ...] = (0.15, 0.1, 0.05)  # beyond the hull, tried in turn
    wall_margin_m: float = 0.1  # beyond the hull, where the waypoints allow it
    resample_m: float = 0.1
    shortcut_m: float = 1.5  # longest stretch of the plan a straight chord may replace
    shortcut_slack_m: float = 0.03
    smoothing_passes: int = 30
    max_slope: float = 0.35  # a plan over or under an obstacle climbs at most this much ...
    slope_run_m: float = 0.3  # ... over this run, else the pillar map is used
    cruise_speed_mps: float = 0.25
    min_corner_speed_mps: float = 0.05
    curvature_window_m: float = 0.4
    lateral_accel_mps2: float = 0.03
    timing_cell_m: float = 0.025  # the passage table: arc-length cells ...
    timing_step_s: float = 0.4  # ... and time steps
    backing_cells: int = 2  # the table may back up this many cells a step
    timing_blur_steps: int = 2  # a state is open if open this many steps before and after
    timing_margins_m: tuple[float, ...] = (0.25, 0.15, 0.08)  # hull to mover, in turn
    speeds_mps: tuple[float, ...] = (-0.15, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2, 0.25)
    horizon_s: float = 8.0
    horizon_step_s: float = 0.5
    speed_time_constant_s: float = 1.0  # first-order response assumed in the prediction
    mover_margin_m: float = 0.2  # hull surface to mover surface, to choose a speed ...
    mover_keep_margin_m: float = 0.05  # ... and to keep the last one
    lead_m: float = 0.15  # the desired velocity follows the plan's tangent this far ahead
    cross_gain_per_s: float = 0.5  # pull onto the plan per m of distance from it ...
    max_cross_speed_mps: float = 0.1  # ... up to this speed
    window_back_m: float = 0.3  # the projection on the plan searches this far back ...
    window_ahead_m: float = 1.5  # ... and this far ahead of the last one
    velocity_time_constant_s: float = 0.6
    velocity_integral_per_s: float = 0.5
    velocity_integral_limit_mps: float = 0.1
    heading_from_force_n: float = 0.3  # thrust below this tilts the nose less (pitch)
    min_alignment: float = 0.15  # the speed limit's factor for a hull across the plan
    yaw_bandwidth_radps: float = 2.0
    pitch_bandwidth_radps: float = 2.0
    max_pitch_rad: float = 0.45
    max_yaw_command: float = 0.6
    crab_max_rad: float = 1.0  # the hull turns from the plan at most this far ...
    thrust_sign_hysteresis_n: float = 0.2  # ... and flips its thrust past this force ...
    thrust_sign_hysteresis_across: float = 0.45  # ... plus this times the force across
    # the safety filter on the desired velocity: closing on an obstacle's (or a wall's)
    # surface at most this rate per m of clearance beyond ``safety_floor_m`` ...
    safety_rate_per_s: float = 0.3
    safety_floor_m: float = 0.08
    safety_range_m: float = 0.5  # ... for the surfaces nearer than this


# ----- the map and the plan ------------------------------------------------------------
def map_rows(scenario, pillars: bool) -> np.ndarray:
    """The planning map as rows of the obstacle table: every static obstacle and every
    linear mover at the point R where it stops, as it is or (``pillars``) as a pillar
    over the full depth."""
    rows = []
    for ob in scenario.obstacles:
        row = pack_obstacle(ob)
        if ob.motion.type == "linear":
            row[O_Q:O_Q + 3] = row[O_R:O_R + 3]
        elif ob.is_moving:
            continue
        row[O_MOTION] = MOTION_STATIC
        if pillars:
            row[O_KIND] = KIND_CYLINDER
            row[O_HALF_HEIGHT] = _PILLAR_HALF_HEIGHT_M
        rows.append(row)
    return np.array(rows, dtype=float).reshape(-1, OBSTACLE_FIELDS)


def mover_rows(scenario) -> np.ndarray:
    """The moving obstacles (rows of the obstacle table)."""
    rows = [pack_obstacle(ob) for ob in scenario.obstacles if ob.is_moving]
    return np.array(rows, dtype=float).reshape(-1, OBSTACLE_FIELDS)


def _planning_box(scenario, robot: int, wall_margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The hull-centre box shrunk by ``wall_margin_m``, but never past the start or a
    waypoint."""
    lo, hi = centre_box(scenario.bounds)
    points = np.vstack([scenario.robot_start(robot), scenario.path_array(robot)])
    return (np.minimum(lo + wall_margin_m, points.min(axis=0)),
            np.maximum(hi - wall_margin_m, points.max(axis=0)))


@dataclasses.dataclass(frozen=True)
class PlanMaps:
    """The planning map twice (:func:`map_rows`): as it is and as pillars, and the box."""

    true_rows: np.ndarray
    pillar_rows: np.ndarray
    box: tuple[np.ndarray, np.ndarray]

    def rows(self, pillars: bool) -> np.ndarray:
        return self.pillar_rows if pillars else self.true_rows


def _clear(points: np.ndarray, rows: np.ndarray, clearance_m: float) -> bool:
    return not len(rows) or bool(clearances(points, rows).min() >= clearance_m - 1e-6)


def _pushed_waypoint(point: np.ndarray, maps: PlanMaps, margins: Sequence[float]
                     ) -> np.ndarray:
    """A reference waypoint moved out to the largest margin it can keep from the pillars
    (else from the true shapes; else left where it is)."""
    for pillars in (True, False):
        rows = maps.rows(pillars)
        for margin in margins:
            moved = admissible_point(point, rows, HULL_RADIUS_M + margin, *maps.box)
            if _clear(moved[None], rows, HULL_RADIUS_M + margin):
                return moved
    return point


def _leg(start: np.ndarray, end: np.ndarray, maps: PlanMaps, config: OracleConfig,
         pillars_first: bool) -> tuple[np.ndarray, float, bool]:
    """One leg of the plan: (path [K, 3], clearance, on the pillar map), the largest
    margin first, on one map and then the other (a true-shape detour over or under an
    obstacle only if it is no steeper than ``max_slope``); the straight leg if none."""
    ends = np.stack([start, end])
    for pillars in (pillars_first, not pillars_first):
        rows = maps.rows(pillars)
        for margin in config.plan_margins_m:
            clearance = HULL_RADIUS_M + margin
            if not _clear(ends, rows, clearance):
                continue
            with warnings.catch_warnings():  # no detour at this margin: try the next
                warnings.simplefilter("ignore")
                leg = path_around(ends, rows, clearance, maps.box)
            if leg.complete and (pillars or max_slope(resample(leg.path_m, config.resample_m),
                                                      config.slope_run_m) <= config.max_slope):
                return leg.path_m, clearance, pillars
    return ends, HULL_RADIUS_M, False


def shortcut(plan: np.ndarray, clearance_m: np.ndarray, pillars: np.ndarray, maps: PlanMaps,
             max_chord_m: float, slack_m: float) -> np.ndarray:
    """``plan`` [P, 3] with every stretch up to ``max_chord_m`` long that a straight chord
    can replace replaced by it, greedily from the start: removes the spikes a pushed-out
    waypoint leaves between two obstacles while keeping the reference's larger shape. A
    chord keeps the smallest clearance of the points it replaces (``clearance_m`` [P]) on
    the pillar map if they all were on it (``pillars`` [P]), less ``slack_m`` (the relaxed
    plan itself cuts its sharpest turns by about 2 cm); the box is convex."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(plan, axis=0), axis=1))])
    kept, i = [0], 0
    while i < len(plan) - 1:
        ends = np.arange(i + 1, max(i + 2, int(np.searchsorted(arc, arc[i] + max_chord_m,
                                                               "right"))))
        ends = ends[ends < len(plan)]
        chords = plan[ends] - plan[i]
        lengths = np.maximum(np.linalg.norm(chords, axis=1), 1e-12)
        need = np.minimum.accumulate(clearance_m[i + 1:ends[-1] + 1]) - slack_m
        on_pillars = np.logical_and.accumulate(pillars[i + 1:ends[-1] + 1])
        clear = np.ones(len(ends), dtype=bool)
        for use_pillars in (True, False):
            rows = maps.rows(use_pillars)
            which = on_pillars == use_pillars
            if len(rows) and which.any():
                gap = line_intervals(rows, np.repeat(plan[i:i + 1], which.sum(), 0),
                                     chords[which] / lengths[which, None], lengths[which],
                                     0.0)[0].min(axis=1)
                clear[which] = gap >= need[which]
        i = int(ends[np.flatnonzero(clear)[-1]]) if clear.any() else i + 1
        kept.append(i)
    return np.asarray(kept)


def smooth(plan: np.ndarray, clearance_m: np.ndarray, pillars: np.ndarray, maps: PlanMaps,
           iterations: int) -> np.ndarray:
    """``plan`` [P, 3] (about evenly spaced) with its corners rounded: ``iterations``
    passes of moving every inner point halfway to the mean of its neighbours, each
    followed by a push back out to the point's own clearance on its own map (a kink
    becomes an arc of a few tenths of a metre, which the hull follows without stopping
    to turn)."""
    out = np.array(plan, dtype=float)
    lo, hi = (np.asarray(c, dtype=float) for c in maps.box)
    groups = [(np.flatnonzero((clearance_m[1:-1] == c) & (pillars[1:-1] == f)) + 1, c, f)
              for c, f in {(c, f) for c, f in zip(clearance_m[1:-1], pillars[1:-1])}]
    for _ in range(iterations):
        out[1:-1] += 0.5 * (0.5 * (out[:-2] + out[2:]) - out[1:-1])
        for index, clearance, on_pillars in groups:
            rows = maps.rows(bool(on_pillars))
            if len(rows):
                part = np.ascontiguousarray(out[index])
                push_out(part, rows, float(clearance), lo, hi, 4)
                out[index] = part
    return out


def max_slope(plan: np.ndarray, run_m: float) -> float:
    """The steepest climb or dive of ``plan`` (rise over horizontal run) over ``run_m``."""
    spacing = max(float(np.linalg.norm(plan[1] - plan[0])), 1e-9) if len(plan) > 1 else 1.0
    step = max(1, int(round(run_m / spacing)))
    if len(plan) <= step:
        return 0.0
    delta = plan[step:] - plan[:-step]
    return float((np.abs(delta[:, 2]) / np.maximum(np.hypot(delta[:, 0], delta[:, 1]),
                                                   1e-9)).max())


def plan_path(scenario, robot: int = 0, config: OracleConfig = OracleConfig(),
              pillars_first: bool = True) -> np.ndarray:
    """A static plan [P, 3] for robot ``robot`` (module docstring): every leg on the
    pillar map if it can be (``pillars_first``), else on the true shapes first."""
    maps = PlanMaps(map_rows(scenario, False), map_rows(scenario, True),
                    _planning_box(scenario, robot, config.wall_margin_m))
    reference = scenario.path_array(robot)
    via = [scenario.robot_start(robot),
           *[_pushed_waypoint(w, maps, config.plan_margins_m) for w in reference[1:-1]],
           reference[-1]]
    points, clearance, pillars = [via[0][None]], [np.array([HULL_RADIUS_M])], [np.array([True])]
    for a, b in zip(via[:-1], via[1:]):
        leg, leg_clearance, on_pillars = _leg(a, b, maps, config, pillars_first)
        leg = resample(leg, config.resample_m)[1:]
        points.append(leg)
        clearance.append(np.full(len(leg), leg_clearance))
        pillars.append(np.full(len(leg), on_pillars))
    plan, clearance, pillars = (np.concatenate(x) for x in (points, clearance, pillars))
    clearance[0] = clearance[1] if len(clearance) > 1 else clearance[0]
    kept = shortcut(plan, clearance, pillars, maps, config.shortcut_m, config.shortcut_slack_m)
    # carry each kept point's own clearance and map along the resampled chords
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(plan[kept], axis=0),
                                                          axis=1))])
    even = resample(plan[kept], config.resample_m)
    at = np.searchsorted(arc, np.linspace(0.0, arc[-1], len(even)), "right") - 1
    source = kept[np.clip(at + 1, 0, len(kept) - 1)]
    return smooth(even, clearance[source], pillars[source], maps, config.smoothing_passes)


def resample(polyline: np.ndarray, spacing_m: float) -> np.ndarray:
    """``polyline`` [N, 3] at evenly spaced arc lengths at most ``spacing_m`` apart (the
    vertices in between are dropped: chords of an arc of radius R sit at most
    spacing^2 / (8 R) inside it)."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(polyline, axis=0), axis=1))])
    count = max(1, math.ceil(s[-1] / spacing_m))
    at = np.linspace(0.0, s[-1], count + 1)
    return np.stack([np.interp(at, s, polyline[:, k]) for k in range(3)], axis=1)


# ----- batched geometry ----------------------------------------------------------------
def mover_centres(rows: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """Centres [n, H, M, 3] of obstacles ``rows`` [n, M, F] at times ``t_s`` [n, H]: the
    motions of :func:`sur_gym.obstacles.obstacle_center`, vectorised."""
    q = rows[:, None, :, O_Q:O_Q + 3]
    r = rows[:, None, :, O_R:O_R + 3]
    motion = rows[:, None, :, O_MOTION]
    t = t_s[:, :, None]
    d = r - q
    length = np.linalg.norm(d, axis=-1)
    safe_length = np.maximum(length, 1e-12)
    travelled = rows[:, None, :, O_SPEED] * t
    phase = np.mod(travelled, 2.0 * safe_length)
    along = np.where(motion == MOTION_LINEAR, np.minimum(travelled, length),
                     np.where(phase <= length, phase, 2.0 * safe_length - phase))
    straight = q + d * (along / safe_length)[..., None]
    orbit = np.hypot(q[..., 0] - r[..., 0], q[..., 1] - r[..., 1])
    period = np.where(motion == MOTION_CIRCLE, rows[:, None, :, O_PERIOD], 1.0)
    angle = np.arctan2(q[..., 1] - r[..., 1], q[..., 0] - r[..., 0]) + 2.0 * np.pi * t / period
    circle = np.stack([r[..., 0] + orbit * np.cos(angle), r[..., 1] + orbit * np.sin(angle),
                       np.broadcast_to(q[..., 2], angle.shape)], axis=-1)
    centre = np.where((motion == MOTION_CIRCLE)[..., None], circle, straight)
    return np.where((motion == MOTION_STATIC)[..., None], np.broadcast_to(q, centre.shape),
                    centre)


def surface_distances(points: np.ndarray, centres: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Distances from ``points`` to obstacle surfaces (broadcast shapes [..., 3]; ``rows``
    broadcast [..., F]): :func:`sur_gym.obstacles.surface_distance`, vectorised."""
    delta = points - centres
    radius = rows[..., O_RADIUS]
    sphere = np.linalg.norm(delta, axis=-1) - radius
    dr = np.hypot(delta[..., 0], delta[..., 1]) - radius
    dz = np.abs(delta[..., 2]) - rows[..., O_HALF_HEIGHT]
    outside = np.sqrt(np.maximum(dr, 0.0) ** 2 + np.maximum(dz, 0.0) ** 2)
    cylinder = np.where((dr <= 0.0) & (dz <= 0.0), np.maximum(dr, dz), outside)
    return np.where(rows[..., O_KIND] == KIND_CYLINDER, cylinder, sphere)


NO_PASSAGE = -128  # a passage-table entry from which the target cannot be reached in time


def speed_levels(limits: np.ndarray, config: OracleConfig) -> int:
    """The fastest move of the passage table, in cells per step (the moves are
    ``-backing_cells`` to it, one cell per step apart)."""
    return int(max(1, np.floor(limits.max() * config.timing_step_s / config.timing_cell_m
                               + 1e-9)))


def passage_table(plan: np.ndarray, limits: np.ndarray, movers: np.ndarray,
                  time_limit_s: float, config: OracleConfig, margin_m: float) -> np.ndarray:
    """When to move along ``plan`` past the ``movers``: for every time step j, arc-length
    cell c (``timing_step_s`` by ``timing_cell_m``) and present move v (in cells per step,
    index v - ``backing_cells``) the move to make in step j that reaches the target
    soonest (its index; :data:`NO_PASSAGE` if the target cannot be reached within
    ``time_limit_s``), as int8 [T, S, V]. A move differs from the present one by at most
    one cell per step (about 0.16 m/s^2: the robot cannot change its speed at once, and a
    schedule that assumed so would have it go and stop by turns), and is at most the
    speed limit of its cell (``limits``, at the plan's points). A backward dynamic
    programme over the earliest arrival step (a move is given for closed states too, so
    that a robot that strayed into one is led out of it): a state is open when the hull on
    the plan there keeps ``margin_m`` from every mover at that step and
    ``timing_blur_steps`` either side; a linear mover that has stopped at R counts no more
    (the plan keeps clear of R). Ties go to the larger move."""
    cell, step = config.timing_cell_m, config.timing_step_s
    spacing = max(float(np.linalg.norm(plan[1] - plan[0])), 1e-9)
    length = spacing * (len(plan) - 1)
    cells = int(length // cell) + 1
    at = np.minimum(np.arange(cells) * cell, length)
    grid = np.arange(len(plan)) * spacing
    points = np.stack([np.interp(at, grid, plan[:, k]) for k in range(3)], axis=1)
    steps = int(math.ceil(time_limit_s / step)) + 2
    times = np.arange(steps) * step
    centres = mover_centres(movers[None], times[None])[0]  # [T, M, 3]
    stroke = np.linalg.norm(movers[:, O_R:O_R + 3] - movers[:, O_Q:O_Q + 3], axis=1)
    arrival = np.where(movers[:, O_MOTION] == MOTION_LINEAR,
                       stroke / np.maximum(movers[:, O_SPEED], 1e-12), np.inf)
    open_ = np.ones((steps, cells), dtype=bool)
    for m in range(len(movers)):
        clear = surface_distances(points[None], centres[:, m, None], movers[m]) - HULL_RADIUS_M
        open_ &= (clear >= margin_m) | (times >= arrival[m])[:, None]
    closed = ~open_  # open only if open ``timing_blur_steps`` before and after too: the
    for shift in range(1, config.timing_blur_steps + 1):  # robot may run late or early
        open_[shift:] &= ~closed[:-shift]
        open_[:-shift] &= ~closed[shift:]
    most = np.maximum(1, np.floor(np.interp(at, grid, limits) * step / cell + 1e-9)).astype(int)
    back = config.backing_cells
    moves = np.arange(-back, speed_levels(limits, config) + 1)  # index v: move v - back
    return _passage_programme(open_, most, moves, back)


@numba.njit(cache=True)
def _passage_programme(open_: np.ndarray, most: np.ndarray, moves: np.ndarray,
                       back: int) -> np.ndarray:
    """The backward programme of :func:`passage_table` over the open states ``open_``
    [T, S], the cells' fastest moves ``most`` [S] and the moves ``moves`` [V]."""
    steps, cells = open_.shape
    levels = len(moves)
    unreachable = np.iinfo(np.int32).max
    table = np.full((steps, cells, levels), NO_PASSAGE, dtype=np.int8)
    arrive = np.full((cells, levels), unreachable, dtype=np.int32)
    arrive[cells - 1, :] = steps - 1
    table[steps - 1, cells - 1, :] = back
    fresh = np.empty_like(arrive)
    for j in range(steps - 2, -1, -1):
        for c in range(cells):
            if c == cells - 1:
                fresh[c, :] = j
                table[j, c, :] = back
                continue
            for v in range(levels):
                best, choice = unreachable, NO_PASSAGE
                for change in (1, 0, -1):  # faster first: a tie keeps the larger move
                    n = v + change
                    if n < 0 or n >= levels or moves[n] > most[c]:
                        continue
                    after = arrive[min(max(c + moves[n], 0), cells - 1), n]
                    if after < best:
                        best, choice = after, n
                table[j, c, v] = choice
                fresh[c, v] = best if open_[j, c] else unreachable
        arrive, fresh = fresh, arrive
    return table


def arrival_step(table: np.ndarray | None, backing_cells: int) -> float:
    """The step at which following ``table`` from the start at rest reaches the target (0
    without a table, inf without a passage)."""
    if table is None:
        return 0.0
    step, cell, level, last = 0, 0, backing_cells, table.shape[1] - 1
    while cell < last:
        if step >= table.shape[0] - 1 or table[step, cell, level] == NO_PASSAGE:
            return math.inf
        level = int(table[step, cell, level])
        cell = max(0, cell + level - backing_cells)
        step += 1
    return float(step)
