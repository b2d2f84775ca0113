"""Oracle: a privileged planner-controller that knows the whole scenario (a feasibility check).

The plan and the passage table are in :mod:`baselines.oracle_plan`; this module is the
controller that reads them, per robot.

Not a fair competitor: it answers "can this layout be solved at all?", so that a suite
holds only layouts some controller can solve and a sensor-only policy's failures mean
something. The leaderboard ranks it on its own privileged track.

What it knows, beyond the observation: at ``reset`` each robot's scenario, all of it: the
bounds, every static obstacle, every moving obstacle's motion (deterministic in time, see
:mod:`sur_gym.obstacles`; the oracle keeps its own clock from the reset) and the mean
current. It does not know an episode's random draws (current fluctuations, force noise,
parameter spread), nor where other robots will go.

Plan, at reset (once per scenario and robot, cached). Every static obstacle, and every
linear mover at the point R where it stops, becomes a pillar over the full depth; the plan
is the shortest path through the reference waypoints that keeps hull radius +
``plan_margins_m[k]`` from those pillars and hull radius + ``wall_margin_m`` from the walls
(:func:`sur_gym.ideal.path_around` on that map), trying the margins in turn. The
procedural generator keeps pillars 0.84 m apart (hull diameter + 0.3 m), so a margin of
0.15 m always leaves a passage there; the true shapes are tried next, then the reference
itself. Chords shorten it, smoothing rounds its corners, and it is resampled evenly (at
most ``resample_m`` apart). If it cannot pass the movers with the largest timing margin,
the plan on the true shapes first is the other candidate.

Timing (at reset): a passage table per candidate (:func:`passage_table`), a dynamic
programme over time step, arc-length cell and present speed that gives, from every state,
the speed for the next step that reaches the target soonest while the hull on the plan
keeps ``timing_margins_m[k]`` from every mover (tried in turn), with the speed changing by
at most one level a step (the robot cannot change its speed at once). Every table step the
robot reads its next speed from its state; where the table has no passage from there, a
reactive choice steps in (constant speeds over ``horizon_s``, with hysteresis).

Tracking, every step: a velocity controller. The desired ground velocity runs along the
plan's tangent ``lead_m`` ahead of the robot's projection, plus a bounded pull onto the
plan, with what closes on an obstacle or a wall too fast taken out (a safety filter on the
true positions and motions: the hull strays from the plan under noise and current). The
force it needs (the velocity error over ``velocity_time_constant_s`` with an integral,
plus the drag at the desired velocity through the water, with the scenario's mean current)
sets the heading (the hull along the plan, turned by the crab angle that points its
thrust, forward or backward, where the force is needed), the pitch (thrust acts along the
hull's axis) and the surge command; heading and pitch follow through the nominal plane
models (:mod:`baselines.plane`). Batched over robots with numpy: the per-robot Python work
is at reset only.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.base import Policy, register_policy
from baselines.common import decode, scenario_reset, unit, wrap
from baselines.guidance import mix_commands
from baselines.oracle_plan import (
    NO_PASSAGE,
    OracleConfig,
    arrival_step,
    mover_centres,
    mover_rows,
    passage_table,
    plan_path,
    resample,
    surface_distances,
)
from baselines.plane import PlaneModel
from sur_gym.ideal import (
    centre_box,
)
from sur_gym.obstacles import (
    MOTION_LINEAR,
    O_MOTION,
    O_Q,
    O_R,
    O_SPEED,
    OBSTACLE_FIELDS,
    pack_obstacle,
)
from sur_gym.parameters import DEFAULT_PARAMS, HULL_RADIUS_M, SURParams
from sur_gym.sensor import SensorConfig

_PLAN_CACHE_SIZE = 64  # a hard layout's passage table is about 3 MB
_POOL_CELLS = 64 * 2**20  # int8 cells of passage tables kept for the robots at once


@dataclasses.dataclass(frozen=True)
class _RobotPlan:
    plan: np.ndarray  # [P, 3] evenly resampled
    limits: np.ndarray  # [P] speed limit at each point (m/s)
    movers: np.ndarray  # [M, F] obstacle rows
    table: np.ndarray | None  # passage table [T, S, V] (None without movers)


class OraclePolicy(Policy):
    """Plans around the known map, times its passage past the known movers, tracks it."""

    name = "oracle"
    version = "2"
    needs_scenarios = True
    #: knows every obstacle's state and motion: never ranked with sensor-only policies
    privileged = True

    def __init__(self, config: OracleConfig | None = None, sensor: SensorConfig | None = None,
                 params: SURParams = DEFAULT_PARAMS, dt_s: float = 0.1):
        super().__init__(len((sensor or SensorConfig()).unit_directions()))
        config = config or OracleConfig()
        self.cfg = config
        self.plane = PlaneModel.from_params(params)
        self.max_range_m = float((sensor or SensorConfig()).max_range_m)
        self.dt = float(dt_s)
        self.speeds = np.asarray(sorted(config.speeds_mps), dtype=float)
        self.horizon = np.arange(1, int(round(config.horizon_s / config.horizon_step_s)) + 1
                                 ) * config.horizon_step_s
        self._plans: dict[tuple[str, int], _RobotPlan] = {}
        self._pool = np.zeros(0, dtype=np.int8)  # passage tables of the robots, flat
        self._pool_offsets: dict[tuple[str, int], int] = {}
        self._resize(0)

    # ----- per-robot state ---------------------------------------------------------------
    def _resize(self, n: int) -> None:
        self.n = n
        self.plan = np.zeros((n, 2, 3))  # evenly resampled plan, padded with its end
        self.spacing = np.ones(n)  # its spacing (m)
        self.plan_length = np.zeros(n)
        self.speed_limit = np.zeros((n, 2))  # per plan point (m/s)
        self.movers = np.zeros((n, 0, OBSTACLE_FIELDS))
        self.mover_mask = np.zeros((n, 0), dtype=bool)
        self.arrival_s = np.zeros((n, 0))  # when a linear mover stops at R (inf: never)
        self.obstacles = np.zeros((n, 0, OBSTACLE_FIELDS))  # all of them, for the filter
        self.obstacle_mask = np.zeros((n, 0), dtype=bool)
        self.box_lo = np.full((n, 3), -np.inf)  # where the hull centre may be
        self.box_hi = np.full((n, 3), np.inf)
        self.target = np.zeros((n, 3))
        self.current = np.zeros((n, 3))
        self.s_along = np.zeros(n)
        self.time_s = np.zeros(n)
        self.velocity_integral = np.zeros((n, 3))
        self.speed_pick = np.full(n, len(self.speeds) - 1)  # candidate chosen last step
        self.backing = np.zeros(n, dtype=bool)  # backing up along the plan (tail first)
        self.pushing = np.ones(n, dtype=bool)  # the force along the plan is forward
        self.table_keys: list[tuple[str, int] | None] = [None] * n
        self.table_offset = np.full(n, -1)  # in the pool (-1: no movers, no table)
        self.table_shape = np.ones((n, 3), dtype=int)  # steps, cells, moves
        self.move = np.zeros(n, dtype=int)  # the present move's index in the table
        self.move_step = np.full(n, -1)  # the table step it was chosen at
        self.stuck = np.zeros(n, dtype=bool)  # no passage from the state: reactive

    def _robot_plan(self, scenario, robot: int) -> tuple[tuple[str, int], _RobotPlan]:
        """The key and the plan of one robot, cached: a function of the scenario alone.
        The plan around pillars if its passage keeps the largest timing margin, else the
        better of it and the one around the true shapes (the map alone cannot tell which
        side of a post a shuttle sweeps): the larger margin, then the earlier arrival."""
        key = (scenario.model_dump_json(), robot)
        if key not in self._plans:
            movers = mover_rows(scenario)
            best, best_score = None, (math.inf, math.inf)
            for pillars_first in (True, False):
                plan = resample(plan_path(scenario, robot, self.cfg, pillars_first),
                                self.cfg.resample_m)
                if best is not None and np.array_equal(plan, best.plan):
                    continue
                limits = self._speed_limits(plan, scenario)
                table, rank = self._passage(plan, limits, movers, scenario.time_limit_s)
                score = (rank, arrival_step(table, self.cfg.backing_cells))
                if score < best_score:
                    best, best_score = _RobotPlan(plan, limits, movers, table), score
                if best_score[0] == 0 and best_score[1] < math.inf:
                    break  # the pillar plan if it passes with the largest margin
            if len(self._plans) >= _PLAN_CACHE_SIZE:
                self._plans.pop(next(iter(self._plans)))
            self._plans[key] = best
        return key, self._plans[key]

    def _passage(self, plan: np.ndarray, limits: np.ndarray, movers: np.ndarray,
                 time_limit_s: float) -> tuple[np.ndarray | None, int]:
        """The passage table with the largest timing margin that has a passage from the
        start (the smallest margin's if none has), and that margin's rank (0: the
        largest; the number of margins: none has a passage); (None, 0) without movers."""
        table, margins = None, self.cfg.timing_margins_m if len(movers) else ()
        for rank, margin in enumerate(margins):
            table = passage_table(plan, limits, movers, time_limit_s, self.cfg, margin)
            if arrival_step(table, self.cfg.backing_cells) < math.inf:
                return table, rank
        return table, len(margins)

    def _table_offset(self, key: tuple[str, int], table: np.ndarray) -> int:
        """Where ``table`` starts in the flat pool of passage tables that ``act`` indexes
        for all robots at once; appended once, and the pool compacted to the tables in
        use when it outgrows :data:`_POOL_CELLS`."""
        if key not in self._pool_offsets:
            if self._pool.size + table.size > _POOL_CELLS:
                in_use = {k: self._plans[k].table for k in self.table_keys
                          if k is not None and k in self._plans}
                self._pool, self._pool_offsets = np.zeros(0, dtype=np.int8), {}
                for k, t in in_use.items():
                    self._pool_offsets[k] = self._pool.size
                    self._pool = np.concatenate([self._pool, t.ravel()])
                self.table_offset[:] = [self._pool_offsets.get(k, -1) if k else -1
                                        for k in self.table_keys]
            self._pool_offsets[key] = self._pool.size
            self._pool = np.concatenate([self._pool, table.ravel()])
        return self._pool_offsets[key]

    def _speed_limits(self, plan: np.ndarray, scenario) -> np.ndarray:
        """Speed limit over ground at every plan point: the curvature's
        (:meth:`_corner_speeds`), and what the hull makes through the water at the cruise
        speed plus the mean current along the plan (a head current slows it; the passage
        table must not count on speed the robot does not have)."""
        current = scenario.disturbance.current
        flow = current.speed_mps * np.array([math.cos(current.direction_rad),
                                             math.sin(current.direction_rad), 0.0])
        tangents = unit(np.diff(plan, axis=0))
        along = np.concatenate([tangents, tangents[-1:]]) @ flow
        reach = np.clip(self.cfg.cruise_speed_mps + along, self.cfg.min_corner_speed_mps,
                        self.cfg.cruise_speed_mps)
        return np.minimum(self._corner_speeds(plan), reach)

    def _corner_speeds(self, plan: np.ndarray) -> np.ndarray:
        """Speed limit at every plan point: the speed at which the plan's curvature there
        (its turn within ``curvature_window_m``, over that length) needs
        ``lateral_accel_mps2``, between ``min_corner_speed_mps`` and the cruise speed."""
        cfg = self.cfg
        tangents = unit(np.diff(plan, axis=0))
        tangents = np.vstack([tangents, tangents[-1:]])
        spacing = max(float(np.linalg.norm(plan[1] - plan[0])), 1e-9)
        half = max(1, int(round(0.5 * cfg.curvature_window_m / spacing)))
        index = np.arange(len(plan))
        before = tangents[np.maximum(index - half, 0)]
        after = tangents[np.minimum(index + half, len(plan) - 1)]
        turn = np.arccos(np.clip(np.einsum("ij,ij->i", before, after), -1.0, 1.0))
        curvature = turn / (2 * half * spacing)
        limit = np.sqrt(cfg.lateral_accel_mps2 / np.maximum(curvature, 1e-9))
        return np.clip(limit, cfg.min_corner_speed_mps, cfg.cruise_speed_mps)

    @staticmethod
    def _robot_index(scenario, position_from_target: np.ndarray) -> int:
        """Which of the scenario's robots this one is: the one whose start sits where the
        observation puts the robot relative to its target."""
        if scenario.n_robots == 1:
            return 0
        offsets = [np.asarray(scenario.robot_start(j)) - scenario.target(j)
                   for j in range(scenario.n_robots)]
        return int(np.argmin([np.linalg.norm(o - position_from_target) for o in offsets]))

    def reset(self, obs: np.ndarray, infos: Sequence[dict[str, Any]] | None = None,
              scenarios: Sequence[Any] | None = None, mask: np.ndarray | None = None) -> None:
        arr, robots = scenario_reset(self, obs, scenarios, mask, self.n,
                                     "the oracle plans on the whole map")
        n = arr.shape[0]
        if n != self.n:
            self._resize(n)
        dec = decode(self, arr, self.max_range_m)
        for i in np.flatnonzero(robots):
            scen = scenarios[i]
            robot = self._robot_index(scen, dec.pos[i])
            key, robot_plan = self._robot_plan(scen, robot)
            self._store(i, robot_plan.plan, robot_plan.limits, robot_plan.movers)
            self._store_obstacles(i, scen)
            table = robot_plan.table
            self.table_keys[i] = key if table is not None else None
            self.table_offset[i] = -1 if table is None else self._table_offset(key, table)
            self.table_shape[i] = (1, 1, 1) if table is None else table.shape
            self.target[i] = scen.target(robot)
            current = scen.disturbance.current
            self.current[i] = current.speed_mps * np.array(
                [math.cos(current.direction_rad), math.sin(current.direction_rad), 0.0])
        self.time_s[robots] = 0.0
        self.s_along[robots] = 0.0
        self.velocity_integral[robots] = 0.0
        self.speed_pick[robots] = len(self.speeds) - 1
        self.move[robots] = self.cfg.backing_cells  # at rest
        self.move_step[robots] = -1
        self.stuck[robots] = False
        self.backing[robots] = False
        self.pushing[robots] = True

    def _store(self, i: int, plan: np.ndarray, limits: np.ndarray, movers: np.ndarray) -> None:
        """Put robot ``i``'s plan and movers into the padded batch arrays (grown as needed)."""
        points = len(plan)
        if points > self.plan.shape[1]:  # a plan is padded with its end point
            pad = ((0, 0), (0, points - self.plan.shape[1]))
            self.plan = np.pad(self.plan, (*pad, (0, 0)), mode="edge")
            self.speed_limit = np.pad(self.speed_limit, pad, mode="edge")
        self.plan[i, :points] = plan
        self.plan[i, points:] = plan[-1]
        self.speed_limit[i, :points] = limits
        self.speed_limit[i, points:] = limits[-1]
        self.spacing[i] = max(float(np.linalg.norm(plan[1] - plan[0])), 1e-9)
        self.plan_length[i] = self.spacing[i] * (points - 1)
        self.movers, self.mover_mask = _put_rows(self.movers, self.mover_mask, i, movers)
        self.arrival_s = _widened(self.arrival_s, len(movers))
        stroke = np.linalg.norm(movers[:, O_R:O_R + 3] - movers[:, O_Q:O_Q + 3], axis=1)
        self.arrival_s[i] = np.inf
        self.arrival_s[i, :len(movers)] = np.where(
            movers[:, O_MOTION] == MOTION_LINEAR,
            stroke / np.maximum(movers[:, O_SPEED], 1e-12), np.inf)

    def _store_obstacles(self, i: int, scenario) -> None:
        """Robot ``i``'s obstacles (true shapes and motions) and box, for the safety filter."""
        rows = np.array([pack_obstacle(ob) for ob in scenario.obstacles],
                        dtype=float).reshape(-1, OBSTACLE_FIELDS)
        self.obstacles, self.obstacle_mask = _put_rows(self.obstacles, self.obstacle_mask,
                                                       i, rows)
        self.box_lo[i], self.box_hi[i] = centre_box(scenario.bounds)

    def _safe_velocity(self, pos: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``v`` [n, 3] with what closes on a surface too fast taken out: for every obstacle
        (at its true position, moving with it) and wall within ``safety_range_m`` of the
        hull, the velocity relative to it along the surface normal n must be at least
        -``safety_rate_per_s`` x (clearance - ``safety_floor_m``); a violation is added
        back along n, surface by surface. The plan keeps its margins, but the hull strays
        from it under noise and current, and the timing table assumes it on the plan."""
        cfg = self.cfg
        out = np.array(v, dtype=float)
        if self.obstacles.shape[1]:
            rows = self.obstacles
            now = mover_centres(rows, self.time_s[:, None])[:, 0]  # [n, K, 3]
            ahead = mover_centres(rows, self.time_s[:, None] + self.dt)[:, 0]
            moving = (ahead - now) / self.dt
            eps = 1e-4
            offsets = np.concatenate([np.eye(3), -np.eye(3)]) * eps  # [6, 3]
            probes = pos[:, None, None] + offsets[None, :, None]  # [n, 6, 1, 3]
            d = surface_distances(probes, now[:, None], rows[:, None])  # [n, 6, K]
            normal = unit(np.moveaxis((d[:, :3] - d[:, 3:]) / (2 * eps), 1, 2))  # [n, K, 3]
            clear = surface_distances(pos[:, None], now, rows) - HULL_RADIUS_M  # [n, K]
            active = self.obstacle_mask & (clear < cfg.safety_range_m)
            for k in np.flatnonzero(active.any(axis=0)):
                rel = np.einsum("ni,ni->n", out - moving[:, k], normal[:, k])
                need = -cfg.safety_rate_per_s * (clear[:, k] - cfg.safety_floor_m)
                add = np.where(active[:, k], np.maximum(need - rel, 0.0), 0.0)
                out += add[:, None] * normal[:, k]
        for axis in range(3):  # the walls, floor and surface (none in open water)
            for bound, sign in ((self.box_lo, 1.0), (self.box_hi, -1.0)):
                clear = sign * (pos[:, axis] - bound[:, axis])
                need = -cfg.safety_rate_per_s * (clear - cfg.safety_floor_m)
                add = np.where(clear < cfg.safety_range_m,
                               np.maximum(need - sign * out[:, axis], 0.0), 0.0)
                out[:, axis] += sign * add
        return out

    # ----- acting ------------------------------------------------------------------------
    def _point_at(self, s_m: np.ndarray, table: np.ndarray | None = None) -> np.ndarray:
        """Plan points (or ``table`` values) at arc lengths ``s_m`` [n, ...] (clamped)."""
        table = self.plan if table is None else table
        width = table.shape[1]
        shape = s_m.shape
        k = np.clip(s_m.reshape(self.n, -1) / self.spacing[:, None], 0.0, width - 1.0)
        k0 = np.minimum(np.floor(k).astype(int), width - 2)
        frac = k - k0
        rows = np.arange(self.n)[:, None]
        a, b = table[rows, k0], table[rows, k0 + 1]
        if table.ndim == 3:
            frac = frac[..., None]
        return (a + frac * (b - a)).reshape(*shape, *table.shape[2:])

    def _tangent_at(self, s_m: np.ndarray) -> np.ndarray:
        """Unit tangents [n, 3] of the plan at arc lengths ``s_m`` [n]."""
        half = 0.5 * self.spacing
        return unit(self._point_at(s_m + half) - self._point_at(np.maximum(s_m - half, 0.0)))

    def _project(self, pos: np.ndarray) -> np.ndarray:
        """Arc length of the nearest plan point within the window around the last one."""
        cfg = self.cfg
        width = self.plan.shape[1]
        # plans are resampled at spacings between resample_m / 2 and resample_m: a width
        # that does not depend on the batch keeps every robot's result its own
        span = int(math.ceil((cfg.window_back_m + cfg.window_ahead_m) / (0.5 * cfg.resample_m))) + 2
        first = np.floor((self.s_along - cfg.window_back_m) / self.spacing).astype(int)
        k = np.clip(first[:, None] + np.arange(span), 0, width - 2)
        rows = np.arange(self.n)[:, None]
        a, b = self.plan[rows, k], self.plan[rows, k + 1]
        ab = b - a
        t = np.einsum("nwi,nwi->nw", pos[:, None] - a, ab) / np.maximum(
            np.einsum("nwi,nwi->nw", ab, ab), 1e-12)
        t = np.clip(t, 0.0, 1.0)
        dist = np.linalg.norm(a + t[..., None] * ab - pos[:, None], axis=-1)
        best = np.argmin(dist, axis=1)
        pick = np.arange(self.n)
        return np.minimum((k[pick, best] + t[pick, best]) * self.spacing, self.plan_length)

    def _choose_speed(self, pos: np.ndarray, s_now: np.ndarray, along_speed: np.ndarray,
                      alignment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The fastest candidate speed that keeps the mover margin over the horizon, at
        most the plan's limit there times ``alignment`` (of the hull with the plan), and
        its index among the candidates (the caller keeps it for the hysteresis)."""
        cfg = self.cfg
        limit = self._point_at(s_now, self.speed_limit) * alignment
        speeds = np.minimum(self.speeds[None], limit[:, None])  # [n, C]
        if not self.mover_mask.any():
            return speeds[:, -1], np.full(self.n, len(self.speeds) - 1)
        tau = self.horizon[None, None]  # [1, 1, H]
        lag = cfg.speed_time_constant_s * (1.0 - np.exp(-tau / cfg.speed_time_constant_s))
        s_pred = s_now[:, None, None] + speeds[..., None] * tau \
            + (along_speed[:, None, None] - speeds[..., None]) * lag  # [n, C, H]
        s_pred = np.clip(s_pred, 0.0, self.plan_length[:, None, None])
        offset = pos - self._point_at(s_now)
        points = self._point_at(s_pred) + offset[:, None, None] * np.exp(-tau / 2.0)[..., None]
        centres = mover_centres(self.movers, self.time_s[:, None] + self.horizon[None])
        clear = surface_distances(points[:, :, :, None], centres[:, None],
                                  self.movers[:, None, None]) - HULL_RADIUS_M  # [n, C, H, M]
        # a linear mover that has stopped at R is in the plan already (a pillar)
        times = self.time_s[:, None, None] + self.horizon[None, :, None]
        watched = self.mover_mask[:, None] & (times < self.arrival_s[:, None])  # [n, H, M]
        clear = np.where(watched[:, None], clear, np.inf).min(axis=(2, 3))
        # hysteresis: a new choice needs the full margin, the last one only a little, so a
        # passage ahead of a mover, once begun, is not given up halfway for a small error
        last = np.arange(len(self.speeds))[None] == self.speed_pick[:, None]
        safe = clear >= np.where(last, cfg.mover_keep_margin_m, cfg.mover_margin_m)
        fastest_safe = speeds.shape[1] - 1 - np.argmax(safe[:, ::-1], axis=1)
        pick = np.where(safe.any(axis=1), fastest_safe, np.argmax(clear, axis=1))
        return speeds[np.arange(self.n), pick], pick

    def _timed_speed(self, pos: np.ndarray, s_now: np.ndarray, along_speed: np.ndarray,
                     alignment: np.ndarray) -> np.ndarray:
        """Speed along the plan: the passage table's move where there are movers (capped by
        the speed limit), else the limit; the reactive choice where the table has no
        passage from the robot's state (it fell behind or strayed)."""
        cfg = self.cfg
        limit = self._point_at(s_now, self.speed_limit) * alignment
        tabled = self.table_offset >= 0
        if not tabled.any():
            return limit
        steps, cells, levels = self.table_shape.T
        j = np.minimum((self.time_s / cfg.timing_step_s).astype(int), steps - 1)
        c = np.clip(np.rint(s_now / cfg.timing_cell_m).astype(int), 0, cells - 1)
        back = cfg.backing_cells
        # a new move once per table step, from the present one; where the robot's speed has
        # left the schedule's by more than a move (it was held up), from the one it makes
        measured = np.clip(np.rint(along_speed * cfg.timing_step_s / cfg.timing_cell_m)
                           + back, 0, levels - 1).astype(int)
        present = np.where(np.abs(measured - self.move) > 1, measured, self.move)
        due = tabled & (j != self.move_step)
        index = self.table_offset + (j * cells + c) * levels + present
        entry = self._pool[np.where(due, index, 0)]
        none = due & (entry == NO_PASSAGE)
        self.stuck = tabled & np.where(due, none, self.stuck)  # for the rest of the step
        self.move = np.where(due, np.where(none, measured, entry), self.move)
        self.move_step = np.where(due, j, self.move_step)
        stuck = self.stuck
        timed = np.minimum((self.move - back) * (cfg.timing_cell_m / cfg.timing_step_s), limit)
        speed = np.where(tabled, timed, limit)
        if stuck.any():
            reactive, pick = self._choose_speed(pos, s_now, along_speed, alignment)
            speed = np.where(stuck, reactive, speed)
            self.speed_pick = np.where(stuck, pick, self.speed_pick)
        return speed

    def _crab_heading(self, force: np.ndarray, tangent: np.ndarray, speed: np.ndarray
                      ) -> np.ndarray:
        """Desired heading: the hull along the plan (tail first while backing up), turned
        by the crab angle that gives the thrust, forward or backward, the needed force
        across the plan; at most ``crab_max_rad``. The thrust's sign and the backing up
        switch with hysteresis, so that the hull does not swing round when the force
        along the plan changes sign; the thrust sign's grows with the force across the plan,
        where a flip swings the hull through twice the crab angle."""
        cfg = self.cfg
        self.backing = np.where(self.backing, speed < 0.01, speed < -0.03)
        axis = unit(np.where(self.backing[:, None], -tangent[:, :2], tangent[:, :2]))
        normal = np.stack([-axis[:, 1], axis[:, 0]], axis=1)
        f_along = np.einsum("ni,ni->n", force[:, :2], axis)
        f_across = np.einsum("ni,ni->n", force[:, :2], normal)
        h = cfg.thrust_sign_hysteresis_n + cfg.thrust_sign_hysteresis_across * np.abs(f_across)
        self.pushing = np.where(self.pushing, f_along > -h, f_along > h)
        sign = np.where(self.pushing, 1.0, -1.0)
        floor = np.abs(f_across) / math.tan(cfg.crab_max_rad)
        delta = np.arctan2(sign * f_across, np.maximum(np.abs(f_along), floor + 1e-9))
        return np.arctan2(axis[:, 1], axis[:, 0]) + delta

    def act(self, obs: np.ndarray) -> np.ndarray:
        arr = self.check_obs(obs)
        if arr.shape[0] != self.n:
            raise ValueError(f"{self.name}: act on {arr.shape[0]} robots after a reset of "
                             f"{self.n}; reset with their scenarios first")
        cfg, pm = self.cfg, self.plane
        dec = decode(self, arr, self.max_range_m)
        pos = self.target + dec.pos
        self.s_along = s_now = self._project(pos)
        tangent = self._tangent_at(s_now)
        along_speed = np.einsum("ni,ni->n", dec.vel_w, tangent)
        psi_path = np.arctan2(tangent[:, 1], tangent[:, 0])
        alignment = np.clip(np.abs(np.cos(dec.psi - psi_path)), cfg.min_alignment, 1.0)
        speed = self._timed_speed(pos, s_now, along_speed, alignment)
        # a vector field: along the plan a little ahead, plus a bounded pull onto it
        to_plan = self._point_at(s_now) - pos
        pull = np.minimum(cfg.cross_gain_per_s * np.linalg.norm(to_plan, axis=1),
                          cfg.max_cross_speed_mps)
        v_desired = self._safe_velocity(pos, speed[:, None] * self._tangent_at(
            s_now + cfg.lead_m) + pull[:, None] * unit(to_plan))
        error = v_desired - dec.vel_w
        limit = cfg.velocity_integral_limit_mps
        self.velocity_integral = np.clip(self.velocity_integral + self.dt * error
                                         * cfg.velocity_integral_per_s, -limit, limit)
        v_water = v_desired - self.current
        drag = (pm.x_u + pm.x_uu * np.linalg.norm(v_water, axis=1))[:, None] * v_water
        force = pm.m11 * (error + self.velocity_integral) / cfg.velocity_time_constant_s + drag
        psi_d = self._crab_heading(force, tangent, speed)
        heading = np.stack([np.cos(dec.psi), np.sin(dec.psi)], axis=1)
        thrust = np.einsum("ni,ni->n", force[:, :2], heading)  # along the hull, horizontal
        # the thrust tilts with the nose: nose down dives going ahead, climbs backing up
        ahead = np.clip(thrust / cfg.heading_from_force_n, -1.0, 1.0)
        theta_d = np.clip(-ahead * np.arctan2(
            force[:, 2], np.maximum(np.abs(thrust), cfg.heading_from_force_n)),
            -cfg.max_pitch_rad, cfg.max_pitch_rad)
        surge = np.einsum("ni,ni->n", force, dec.rot[:, :, 0]) / pm.max_surge_n
        w_yaw, w_pitch = cfg.yaw_bandwidth_radps, cfg.pitch_bandwidth_radps
        r, q = dec.omega_b[:, 2], dec.omega_b[:, 1]
        yaw = pm.yaw_command(w_yaw**2 * wrap(psi_d - dec.psi) - 2.0 * w_yaw * r, r,
                             dec.vel_b[:, 0], dec.vel_b[:, 1])
        # the propellers share surge and yaw: a turn leaves some of them to brake with
        yaw = np.clip(yaw, -cfg.max_yaw_command, cfg.max_yaw_command)
        pitch = pm.pitch_command(w_pitch**2 * (theta_d - dec.theta) - 2.0 * w_pitch * q, q,
                                 dec.theta)
        self.time_s += self.dt
        return mix_commands(surge, yaw, pitch)


def _widened(arr: np.ndarray, width: int) -> np.ndarray:
    """``arr`` [n, w, ...] with zeros appended along axis 1 up to ``width`` slots."""
    if width <= arr.shape[1]:
        return arr
    pad = [(0, 0)] * arr.ndim
    pad[1] = (0, width - arr.shape[1])
    return np.pad(arr, pad)


def _put_rows(rows: np.ndarray, mask: np.ndarray, i: int, new: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Robot ``i``'s obstacle rows [K, F] into the padded batch ``rows`` [n, slots, F] and
    its ``mask`` [n, slots] (both widened when K exceeds the slots)."""
    rows, mask = _widened(rows, len(new)), _widened(mask, len(new))
    rows[i] = 0.0
    rows[i, :len(new)] = new
    mask[i] = False
    mask[i, :len(new)] = True
    return rows, mask


register_policy("oracle", OraclePolicy)
