"""The batched world: N robots, their scenes, one numba kernel per control step.

One file on purpose (over 500 lines): the kernel and the tables it reads are one unit;
the per-concern parts it calls live in their own rooms (dynamics, currents, obstacles,
sensor, path, reward), and splitting the kernel itself cost speed (numba inlines across
its two phases).

Every face of the simulator (the single env, the native vector env, the multi-robot
PettingZoo env) owns one ``World`` and differs only in how many robots it loads and how
they are grouped. Robots in the same *group* share a scene and see each other as moving
obstacles (spheres of the hull radius) through their sensors; robots in different
groups never interact. Arrays are shaped ``[n_robots, ...]``.

A control step (default 0.1 s, the sensor's 10 Hz) for each live robot: advance the
current and disturbance force, allocate thrust, integrate the dynamics with RK4
substeps; then, once every robot has moved, move the obstacles, measure clearances and
collisions, sample the sensor, project on the path, write the observation, the reward
terms and the episode outcome.

The kernel owns the physics and the bookkeeping; the models it inlines live with their
concern: the sensor's reading in :func:`sur_gym.sensor.read_beam` (and its sampling
clock, :func:`~sur_gym.sensor.sample_due`), the reward in
:func:`sur_gym.reward.step_reward`, the task's settings in
:class:`sur_gym.task.TaskConfig`.
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Sequence

import numba
import numpy as np

from sur_gym import currents, dynamics, obstacles, path, reward, sensor
from sur_gym.noise import normal, seed_stream, uniform
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.reward import DEFAULT_REWARD_WEIGHTS, REWARD_TERMS  # noqa: F401  (re-exported: their first home)
from sur_gym.task import TaskConfig

# ----- observation layout (named slices; classical controllers read these) -------------
_OBS_FIELDS = (
    ("velocity_body_mps", 3),  # u, v, w (over ground, body frame)
    ("angular_velocity_radps", 3),  # p, q, r
    ("attitude", 4),  # roll phi, pitch theta (rad), sin(psi), cos(psi)
    ("depth_m", 1),  # -z, from the depth sensor
    ("cross_track_body_m", 3),  # robot -> nearest path point, body frame
    ("lookahead_body_m", 3),  # robot -> path point lookahead_m further along, body frame
    ("path_tangent_body", 3),  # unit tangent of the current path segment, body frame
    ("target_body_m", 3),  # robot -> final target, body frame
    ("progress", 1),  # arc length of the nearest path point / path length
    ("previous_action", 3),  # last command after saturation
)


def observation_layout(n_beams: int = 1) -> dict[str, slice]:
    """Name -> slice of the flat observation vector; ``sensor_range`` holds the ranges
    normalised to [0, 1] by the maximum range (1 = no echo). Read every slot by its name:
    code that assumes an order breaks when a field is added."""
    out, start = {}, 0
    for name, size in (*_OBS_FIELDS, ("sensor_range", n_beams)):
        out[name] = slice(start, start + size)
        start += size
    return out


def observation_columns(names, n_beams: int = 1) -> np.ndarray:
    """The sorted indices of the named fields of the observation vector (each name a key
    of :func:`observation_layout`); an unknown name is a ValueError that lists the known."""
    layout = observation_layout(n_beams)
    unknown = [n for n in names if n not in layout]
    if unknown:
        raise ValueError(f"unknown observation field(s) {unknown}; the fields are "
                         f"{list(layout)}")
    return np.array(sorted({i for n in names for i in range(layout[n].start, layout[n].stop)}),
                    dtype=np.int64)


def observation_size(n_beams: int = 1) -> int:
    """Length of the observation vector with ``n_beams`` sensor beams."""
    return max(sl.stop for sl in observation_layout(n_beams).values())


#: size of every field but the sensor ranges
OBS_BASE_SIZE = sum(size for _, size in _OBS_FIELDS)
# start indices the kernel writes at, derived from the layout (never typed by hand)
_LAYOUT = observation_layout(1)
O_VEL = _LAYOUT["velocity_body_mps"].start
O_ATT = _LAYOUT["attitude"].start
O_DEPTH = _LAYOUT["depth_m"].start
O_VECTORS = _LAYOUT["cross_track_body_m"].start  # then lookahead, tangent, target
O_PROGRESS = _LAYOUT["progress"].start
O_PREV_ACTION = _LAYOUT["previous_action"].start
O_SENSOR = _LAYOUT["sensor_range"].start  # the same for any number of beams
assert [_LAYOUT[k].start for k in ("lookahead_body_m", "path_tangent_body", "target_body_m")] \
    == [O_VECTORS + 3, O_VECTORS + 6, O_VECTORS + 9]

# ----- per-step metrics (float; the env faces' info table reads them) -------------------
# cost: 1.0 when the hull clearance is below the task's cost margin (collisions included)
METRICS = ("time_s", "path_distance_m", "along_track_m", "min_clearance_m", "cost", "reward")
M_TIME, M_PATH_DIST, M_ALONG, M_CLEARANCE, M_COST, M_REWARD = range(len(METRICS))

# scalar settings packed for the kernel (K_REWARD: the kernel id of the reward function;
# K_TRACKING: how the path point is found, a value of sur_gym.path.TRACKING_IDS)
(K_DT, K_SUBSTEPS, K_HULL, K_LOOKAHEAD, K_SAFETY_BAND, K_REWARD, K_COST_MARGIN,
 K_TRACKING) = range(8)
#: the tracked path point (v2; sur_gym.path.track), which follows the robot only while
#: it keeps to the path or avoids an obstacle; the target counts only once that point is
#: at the end of the path
TRACKING_TRACKED_ID = path.TRACKING_IDS["tracked"]
#: under tracked path points, how close to the path's end (m of arc, in target radii)
#: the path point must be for the target to count
END_OF_PATH_RADII = 2.0

# Per-robot scalars live in one float table [n_robots, TABLE_SIZE] and one int table
# [n_robots, ITABLE_SIZE]: few kernel arguments keep numba's call overhead small (it
# dominates a single env's step). ``World`` exposes named views into both.
T_COEF = 0
T_DIST_PAR = T_COEF + dynamics.COEF_SIZE
T_DIST_STATE = T_DIST_PAR + currents.DIST_PARAM_SIZE
T_TARGET = T_DIST_STATE + currents.DIST_STATE_SIZE  # 3
T_TARGET_RADIUS = T_TARGET + 3
T_ACTIVATION = T_TARGET_RADIUS + 1
T_TIME_LIMIT = T_ACTIVATION + 1
T_SENSOR_NEXT = T_TIME_LIMIT + 1
T_TIME = T_SENSOR_NEXT + 1
T_PREV_ACTION = T_TIME + 1  # 3
T_S_ALONG = T_PREV_ACTION + 3
T_BOUNDS = T_S_ALONG + 1  # 6
TABLE_SIZE = T_BOUNDS + obstacles.BOUNDS_FIELDS
I_N_OBS, I_N_WP, I_SEG, I_GROUP_START, I_GROUP_END = range(5)
ITABLE_SIZE = 5
# per-robot flags as of its last observation; terminated and truncated are the outcome;
# obstacle_active: an obstacle or robot surface within the scenario's activation radius
FLAGS = ("collision", "reached", "terminated", "truncated", "obstacle_active")
F_COLLISION, F_REACHED, F_TERMINATED, F_TRUNCATED, F_ACTIVE = range(len(FLAGS))


@numba.njit(cache=True)
def _integrate_range(lo, hi, integrate, actions, state, table, streams, settings):
    """Dynamics of the live robots lo..hi-1 over one control step."""
    dt = settings[K_DT]
    substeps = int(settings[K_SUBSTEPS])
    work = np.empty((6, dynamics.STATE_SIZE))
    levels = np.empty(3)
    current = np.empty(3)
    force = np.empty(3)
    for i in range(lo, hi):
        if not integrate[i]:
            continue
        row = table[i]
        currents.advance_disturbance(row[T_DIST_PAR:T_DIST_STATE],
                                     row[T_DIST_STATE:T_TARGET], streams, i, dt, current, force)
        dynamics.allocate(actions[i], levels)
        dynamics.rk4_advance(state[i], levels, row[T_COEF:T_DIST_PAR], current, force, dt,
                             substeps, work)
        row[T_TIME] += dt


@numba.njit(cache=True)
def _observe_range(lo, hi, observe, with_reward, actions, state, table, itable, streams, obst,
                   wps, cum, sens_par, beam_dirs, sensor_hold, weights, settings, obs, terms,
                   flags, metrics):
    """Perception, path projection, observation, reward and outcome of robots lo..hi-1.

    ``with_reward[i]`` is False for a robot observed right after its reset: its reward
    terms are zero and its arc length becomes the progress origin."""
    n = state.shape[0]
    dt = settings[K_DT]
    hull = settings[K_HULL]
    reward_id = int(settings[K_REWARD])
    tracked = int(settings[K_TRACKING]) == TRACKING_TRACKED_ID
    max_obs = obst.shape[1]
    centers = np.empty((max(max_obs, 1), 3))
    peers = np.empty((n, 3))
    proj = np.empty(8)
    ahead = np.empty(3)
    sonar = sensor.model(sens_par)  # the sensor's scalars, read once
    n_beams = beam_dirs.shape[0]
    for i in range(lo, hi):
        if not observe[i]:
            continue
        row = table[i]
        irow = itable[i]
        bounds_i = row[T_BOUNDS:TABLE_SIZE]
        t_i = row[T_TIME]
        n_obs_i = irow[I_N_OBS]
        n_wp_i = irow[I_N_WP]
        px, py, pz = state[i, 0], state[i, 1], state[i, 2]
        q0 = dynamics.QUAT
        rot = dynamics.quaternion_rotation(state[i, q0], state[i, q0 + 1], state[i, q0 + 2],
                                           state[i, q0 + 3])
        # obstacles now, clearance, activation
        clearance = obstacles.bounds_distance(px, py, pz, bounds_i) - hull
        nearest_obstacle = np.inf
        for k in range(n_obs_i):
            obstacles.obstacle_center(obst[i, k], t_i, centers[k])
            d = obstacles.surface_distance(px, py, pz, int(obst[i, k, obstacles.O_KIND]),
                                           centers[k, 0], centers[k, 1], centers[k, 2],
                                           obst[i, k, obstacles.O_RADIUS],
                                           obst[i, k, obstacles.O_HALF_HEIGHT])
            nearest_obstacle = min(nearest_obstacle, d)
        n_peers = 0
        for j in range(irow[I_GROUP_START], irow[I_GROUP_END]):
            if j != i:
                peers[n_peers, 0] = state[j, 0]
                peers[n_peers, 1] = state[j, 1]
                peers[n_peers, 2] = state[j, 2]
                n_peers += 1
                d = math.sqrt((px - state[j, 0]) ** 2 + (py - state[j, 1]) ** 2
                              + (pz - state[j, 2]) ** 2) - hull
                nearest_obstacle = min(nearest_obstacle, d)
        clearance = min(clearance, nearest_obstacle - hull)
        # sensor: sample when due (the model is sur_gym.sensor's), hold otherwise
        if sensor.sample_due(t_i, row[T_SENSOR_NEXT]):
            mx, my, mz = sensor.mount_point(sonar, rot, px, py, pz)
            for b in range(n_beams):
                bx, by, bz = sensor.body_to_world(rot, beam_dirs[b, 0], beam_dirs[b, 1],
                                                  beam_dirs[b, 2])
                r_true = sensor.true_range(mx, my, mz, bx, by, bz, sonar.half_angle_rad,
                                           sonar.min_range_m, obst[i], centers, n_obs_i, peers,
                                           n_peers, hull, bounds_i)
                sensor_hold[i, b] = sensor.read_beam(sonar, r_true, normal(streams, i),
                                                     uniform(streams, i))
            row[T_SENSOR_NEXT] = sensor.next_sample_time(sonar, t_i, row[T_SENSOR_NEXT])
        # path projection and guidance points
        s_old = row[T_S_ALONG]
        if tracked and with_reward[i]:  # (a fresh robot's first point is the nearest)
            # the path point is blocked while an obstacle's surface is within R_s of it:
            # it may then follow a robot that swerves round (eval.metrics' free points)
            path.point_at(wps[i], cum[i], n_wp_i, s_old, ahead)
            blocked = False
            for k in range(n_obs_i):
                blocked |= obstacles.surface_distance(
                    ahead[0], ahead[1], ahead[2], int(obst[i, k, obstacles.O_KIND]),
                    centers[k, 0], centers[k, 1], centers[k, 2],
                    obst[i, k, obstacles.O_RADIUS],
                    obst[i, k, obstacles.O_HALF_HEIGHT]) < row[T_ACTIVATION]
            irow[I_SEG] = path.track(px, py, pz, wps[i], cum[i], n_wp_i, s_old,
                                     path.TRACK_SPEED_MPS * dt, path.TRACK_AHEAD_M,
                                     path.TRACK_CAPTURE_M, blocked, proj)
        else:
            irow[I_SEG] = path.project(px, py, pz, wps[i], cum[i], n_wp_i, irow[I_SEG],
                                       proj)
        s_new = proj[6]
        path.point_at(wps[i], cum[i], n_wp_i, s_new + settings[K_LOOKAHEAD], ahead)
        row[T_S_ALONG] = s_new
        tx, ty, tz = row[T_TARGET + 0] - px, row[T_TARGET + 1] - py, row[T_TARGET + 2] - pz
        target_dist = math.sqrt(tx * tx + ty * ty + tz * tz)
        # observation (body-frame vectors are R^T times world vectors)
        o = obs[i]
        for j in range(6):
            o[O_VEL + j] = state[i, 6 + j]  # velocity, then angular velocity
        o[O_ATT] = state[i, 3]
        o[O_ATT + 1] = state[i, 4]
        o[O_ATT + 2] = math.sin(state[i, 5])
        o[O_ATT + 3] = math.cos(state[i, 5])
        o[O_DEPTH] = -pz
        vecs = ((proj[0] - px, proj[1] - py, proj[2] - pz),
                (ahead[0] - px, ahead[1] - py, ahead[2] - pz),
                (proj[3], proj[4], proj[5]),
                (tx, ty, tz))
        for v in range(4):
            wx, wy, wz = vecs[v]
            for j in range(3):
                o[O_VECTORS + 3 * v + j] = rot[j] * wx + rot[3 + j] * wy + rot[6 + j] * wz
        total = cum[i, n_wp_i - 1]
        path_fraction = s_new / total if total > 0 else 1.0
        o[O_PROGRESS] = path_fraction
        for b in range(n_beams):
            o[O_SENSOR + b] = sensor_hold[i, b] / sonar.max_range_m
        # metrics and the outcome: one rule for every face (World.outcome)
        m = metrics[i]
        m[M_TIME] = t_i
        m[M_PATH_DIST] = proj[7]
        m[M_ALONG] = s_new
        m[M_CLEARANCE] = clearance
        m[M_COST] = 1.0 if clearance < settings[K_COST_MARGIN] else 0.0
        collision = clearance < 0.0
        reached = (target_dist < row[T_TARGET_RADIUS]) and not collision
        if tracked:  # the target counts at the end of the path only
            reached = reached and total - s_new <= END_OF_PATH_RADII * row[T_TARGET_RADIUS]
        terminated = collision or reached
        truncated = (not terminated) and t_i >= row[T_TIME_LIMIT] - 1e-9
        flags[i, F_COLLISION] = collision
        flags[i, F_REACHED] = reached
        flags[i, F_TERMINATED] = terminated
        flags[i, F_TRUNCATED] = truncated
        flags[i, F_ACTIVE] = nearest_obstacle < row[T_ACTIVATION]
        # reward terms
        a0 = min(1.0, max(-1.0, actions[i, 0]))
        a1 = min(1.0, max(-1.0, actions[i, 1]))
        a2 = min(1.0, max(-1.0, actions[i, 2]))
        if with_reward[i]:
            step = reward.RewardInputs(
                dt_s=dt, safety_band_m=settings[K_SAFETY_BAND], time_s=t_i,
                time_limit_s=row[T_TIME_LIMIT], progress_m=s_new - s_old, path_length_m=total,
                path_distance_m=proj[7], path_fraction=path_fraction,
                target_distance_m=target_dist, clearance_m=clearance,
                obstacle_active=flags[i, F_ACTIVE], collision=collision, reached=reached,
                truncated=truncated, action=(a0, a1, a2),
                previous_action=(row[T_PREV_ACTION + 0], row[T_PREV_ACTION + 1],
                                 row[T_PREV_ACTION + 2]))
            m[M_REWARD] = reward.step_reward(reward_id, weights, step, terms[i])
            row[T_PREV_ACTION + 0], row[T_PREV_ACTION + 1], row[T_PREV_ACTION + 2] = a0, a1, a2
        else:
            for j in range(terms.shape[1]):
                terms[i, j] = 0.0
            m[M_REWARD] = 0.0
        for j in range(3):
            o[O_PREV_ACTION + j] = row[T_PREV_ACTION + j]


def _world_update_impl(n_chunks, integrate, observe, with_reward, actions, state, table, itable,
                       streams, obst, wps, cum, sens_par, beam_dirs, sensor_hold, weights,
                       settings, obs, terms, flags, metrics):
    """Both phases over ``n_chunks`` contiguous blocks of robots; the perception phase
    starts only after every robot has moved (peers see each other's new positions)."""
    n = state.shape[0]
    for c in numba.prange(n_chunks):
        lo, hi = c * n // n_chunks, (c + 1) * n // n_chunks
        _integrate_range(lo, hi, integrate, actions, state, table, streams, settings)
    for c in numba.prange(n_chunks):
        lo, hi = c * n // n_chunks, (c + 1) * n // n_chunks
        _observe_range(lo, hi, observe, with_reward, actions, state, table, itable, streams,
                       obst, wps, cum, sens_par, beam_dirs, sensor_hold, weights, settings, obs,
                       terms, flags, metrics)


# one source, two compilations: serial for small batches (no thread start-up cost) and
# multi-threaded over robot blocks for large ones; per-robot results are identical.
def _renamed(fn, name):
    """A copy of ``fn`` under another name: numba's on-disk cache is keyed by the
    function's qualified name, and the two compilations must not share an entry."""
    copy = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__,
                              fn.__closure__)
    copy.__qualname__ = name
    return copy


_world_update_serial = numba.njit(cache=True)(_renamed(_world_update_impl, "_world_serial"))
_world_update_parallel = numba.njit(cache=True, parallel=True)(
    _renamed(_world_update_impl, "_world_parallel"))
#: batches at least this large use the threaded kernel when threads are enabled
PARALLEL_MIN_ROBOTS = 256


class World:
    """Batched state of ``n_robots`` robots and their scenes (see the module docstring).

    ``task`` is the :class:`~sur_gym.task.TaskConfig`; as a convenience its fields may
    be given as keywords instead (``World(8, dt_s=0.05)``), or on top of it."""

    def __init__(
        self,
        n_robots: int,
        params: SURParams = DEFAULT_PARAMS,
        sensor_config: sensor.SensorConfig | None = None,
        task: TaskConfig | None = None,
        num_threads: int = 1,
        **task_settings,
    ):
        if n_robots < 1:
            raise ValueError(f"n_robots must be >= 1, got {n_robots}")
        if task is None:
            task = TaskConfig(**task_settings)
        elif task_settings:
            task = dataclasses.replace(task, **task_settings)
        self.n = int(n_robots)
        if int(num_threads) < 1:
            raise ValueError(f"num_threads must be >= 1, got {num_threads}")
        # threads are opt-in: on 2 busy cores the threaded kernel's barrier made a step
        # 30x slower, while serial costs at most 2x on an idle machine
        self.num_threads = min(int(num_threads), numba.config.NUMBA_NUM_THREADS)
        self.params = params
        self.sensor = sensor_config or sensor.SensorConfig()
        self.task = task
        self.reward_function = task.reward_function
        self.reward_terms = self.reward_function.terms
        self.reward_weights = dict(task.reward_weights)
        self.weights = np.array([self.reward_weights[k] for k in self.reward_terms])
        settings = {K_DT: task.dt_s, K_SUBSTEPS: task.substeps, K_HULL: params.hull_radius_m,
                    K_LOOKAHEAD: task.lookahead_m, K_SAFETY_BAND: task.safety_band_m,
                    K_REWARD: self.reward_function.kernel_id,
                    K_COST_MARGIN: task.cost_margin_m,
                    K_TRACKING: path.TRACKING_IDS[task.path_tracking]}
        self.settings = np.array([settings[k] for k in range(len(settings))], dtype=float)
        self.dt_s = task.dt_s
        n, nb = self.n, self.sensor.n_beams
        self.sens_par = self.sensor.packed()
        self.beam_dirs = self.sensor.unit_directions()
        self.state = np.zeros((n, dynamics.STATE_SIZE))
        self.table = np.zeros((n, TABLE_SIZE))
        self.itable = np.zeros((n, ITABLE_SIZE), dtype=np.int64)
        self.flags = np.zeros((n, len(FLAGS)), dtype=np.bool_)
        self._bind_views()
        self.coef[:] = dynamics.coefficients(params)
        self.dist_par[:, currents.D_CURRENT_TAU] = 1.0
        self.dist_par[:, currents.D_FORCE_TAU] = 1.0
        self.streams = np.zeros(n, dtype=np.uint64)
        self.obst = np.zeros((n, 1, obstacles.OBSTACLE_FIELDS))
        self.bounds[:] = np.array([-np.inf, -np.inf, -np.inf, np.inf, np.inf, 0.0])
        self.wps = np.zeros((n, 2, 3))
        self.wps[:, 1, 0] = 1.0
        self.cum = np.zeros((n, 2))
        self.cum[:, 1] = 1.0
        self.n_wp[:] = 2
        self.target_radius[:] = 0.15
        self.activation_radius[:] = 0.8
        self.time_limit[:] = np.inf
        self.sensor_hold = np.full((n, nb), self.sensor.max_range_m)
        self.groups[:, 0] = np.arange(n)
        self.groups[:, 1] = np.arange(n) + 1
        self.obs = np.zeros((n, observation_size(nb)), dtype=np.float32)
        self.terms = np.zeros((n, len(self.reward_terms)))
        self.metrics = np.zeros((n, len(METRICS)))
        self.scenarios: list = [None] * n
        self.robot_index = np.zeros(n, dtype=np.int64)
        self._no_actions = np.zeros((n, 3))
        self._all = np.ones(n, dtype=np.bool_)
        self._none = np.zeros(n, dtype=np.bool_)
        self._nominal_coef = dynamics.coefficients(params)
        self._scene_cache: dict[int, tuple] = {}

    _VIEWS = ("coef", "dist_par", "dist_state", "target", "target_radius",
              "activation_radius", "time_limit", "sensor_next", "t", "prev_action", "s_along",
              "bounds", "n_obs", "n_wp", "seg", "groups", "collision", "reached", "terminated",
              "truncated")

    def _bind_views(self):
        """Named views into the packed tables (never copies: the kernel writes the tables)."""
        self.coef = self.table[:, T_COEF:T_DIST_PAR]
        self.dist_par = self.table[:, T_DIST_PAR:T_DIST_STATE]
        self.dist_state = self.table[:, T_DIST_STATE:T_TARGET]
        self.target = self.table[:, T_TARGET:T_TARGET + 3]
        self.target_radius = self.table[:, T_TARGET_RADIUS]
        self.activation_radius = self.table[:, T_ACTIVATION]
        self.time_limit = self.table[:, T_TIME_LIMIT]
        self.sensor_next = self.table[:, T_SENSOR_NEXT]
        self.t = self.table[:, T_TIME]
        self.prev_action = self.table[:, T_PREV_ACTION:T_PREV_ACTION + 3]
        self.s_along = self.table[:, T_S_ALONG]
        self.bounds = self.table[:, T_BOUNDS:TABLE_SIZE]
        self.n_obs = self.itable[:, I_N_OBS]
        self.n_wp = self.itable[:, I_N_WP]
        self.seg = self.itable[:, I_SEG]
        self.groups = self.itable[:, I_GROUP_START:I_GROUP_END + 1]
        self.collision = self.flags[:, F_COLLISION]
        self.reached = self.flags[:, F_REACHED]
        # the outcome views are read-only: World.outcome hands them out without a copy
        self.terminated = self.flags[:, F_TERMINATED]
        self.truncated = self.flags[:, F_TRUNCATED]
        self.terminated.flags.writeable = self.truncated.flags.writeable = False

    def __getstate__(self):
        # views would unpickle as independent copies; rebuild them from the tables instead
        state = {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}
        state["_scene_cache"] = {}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._bind_views()

    # ----- capacity of the per-robot tables -------------------------------------------
    def _grow(self, name: str, axis_size: int, fill: float = 0.0):
        arr = getattr(self, name)
        if arr.shape[1] >= axis_size:
            return
        shape = list(arr.shape)
        shape[1] = axis_size
        grown = np.full(shape, fill, dtype=arr.dtype)
        grown[:, : arr.shape[1]] = arr
        setattr(self, name, grown)

    # ----- loading a scene --------------------------------------------------------------
    def _packed(self, scenario) -> dict:
        """Per-scene arrays, packed once per scenario object (resets of a fixed scenario
        then cost only the random draws and a few row copies)."""
        key = id(scenario)
        hit = self._scene_cache.get(key)
        if hit is not None and hit[0] is scenario:
            return hit[1]
        rows = [obstacles.pack_obstacle(o) for o in scenario.obstacles]
        dist_par = currents.disturbance_parameters(scenario.disturbance)
        robots = []
        for j, robot in enumerate(scenario.robots):
            wps = np.asarray(robot.path_m, dtype=float)
            robots.append((wps, path.cumulative_length(wps),
                           np.asarray(scenario.robot_start(j), dtype=float),
                           float(scenario.robot_heading(j))))
        unc = scenario.disturbance.uncertainty
        packed = {
            "obst": np.stack(rows) if rows else np.zeros((0, obstacles.OBSTACLE_FIELDS)),
            "bounds": obstacles.pack_bounds(scenario.bounds),
            "dist_par": dist_par,
            "dist_state": currents.initial_disturbance_state(dist_par),
            "robots": robots,
            "uncertain": (unc.drag_scale, unc.added_mass_scale, unc.g_q_max, unc.g_r_max),
        }
        if len(self._scene_cache) >= 64:
            self._scene_cache.pop(next(iter(self._scene_cache)))
        self._scene_cache[key] = (scenario, packed)
        return packed

    def _templates(self, scenario, packed: dict) -> list[tuple]:
        """Per robot of the scene: the float-table, state and int-table rows every fresh
        episode of it starts from (built once per scenario object)."""
        if "templates" not in packed:
            out = []
            n_rows = len(packed["obst"])
            for wps, _, start, heading in packed["robots"]:
                table = np.zeros(TABLE_SIZE)
                table[T_COEF:T_DIST_PAR] = self._nominal_coef
                table[T_DIST_PAR:T_DIST_STATE] = packed["dist_par"]
                table[T_DIST_STATE:T_TARGET] = packed["dist_state"]
                table[T_TARGET:T_TARGET + 3] = wps[-1]
                table[T_TARGET_RADIUS] = scenario.target_radius_m
                table[T_ACTIVATION] = scenario.activation_radius_m
                table[T_TIME_LIMIT] = scenario.time_limit_s
                table[T_BOUNDS:TABLE_SIZE] = packed["bounds"]
                state = np.zeros(dynamics.STATE_SIZE)
                state[0:3] = start
                dynamics.set_attitude(state, 0.0, 0.0, heading)
                itab = np.array([n_rows, len(wps), 0, 0, 0], dtype=np.int64)
                out.append((table, state, itab))
            packed["templates"] = out
        return packed["templates"]

    def _place(self, idx: np.ndarray, scenario, j: int, rngs, group_start: np.ndarray,
               group_end: np.ndarray) -> None:
        """Robot ``j`` of ``scenario`` into slots ``idx`` (vectorised over slots), slot
        ``idx[k]`` drawing its uncertainties and noise stream from ``rngs[k]``."""
        packed = self._packed(scenario)
        n_rows = len(packed["obst"])
        self._grow("obst", max(1, n_rows))
        wps, cum, _, _ = packed["robots"][j]
        self._grow("wps", len(wps))
        self._grow("cum", len(wps))
        table, state, itab = self._templates(scenario, packed)[j]
        self.table[idx] = table
        self.state[idx] = state
        self.itable[idx] = itab
        self.groups[idx, 0] = group_start
        self.groups[idx, 1] = group_end
        self.obst[idx] = 0.0
        self.obst[idx, :n_rows] = packed["obst"]
        self.wps[idx] = 0.0
        self.wps[idx, : len(wps)] = wps
        self.cum[idx] = 0.0
        self.cum[idx, : len(wps)] = cum
        self.robot_index[idx] = j
        drag_scale, added_scale, g_q_max, g_r_max = packed["uncertain"]
        uncertain = bool(drag_scale or added_scale or g_q_max or g_r_max)
        for k, i in enumerate(idx.tolist()):
            u = rngs[k].uniform(-1.0, 1.0, size=4)  # drag, added mass, g_q, g_r: always
            self.streams[i] = seed_stream(rngs[k])
            if uncertain:
                self.coef[i] = dynamics.coefficients(self.params, 1.0 + drag_scale * u[0],
                                                     1.0 + added_scale * u[1],
                                                     g_q_max * u[2], g_r_max * u[3])
            self.scenarios[i] = scenario

    def load(self, indices: Sequence[int], scenario, rng: np.random.Generator,
             observe: bool = True):
        """Place ``scenario.robots[j]`` as robot ``indices[j]`` (contiguous indices form
        one group), draw its uncertainties and noise stream from ``rng``, reset its time
        and state, and (unless ``observe=False``, for batching several loads before one
        :meth:`observe_new`) compute its first observation."""
        indices = [int(i) for i in indices]
        if len(indices) != len(scenario.robots):
            raise ValueError(f"scenario {scenario.name!r} has {len(scenario.robots)} robots, "
                             f"{len(indices)} slots given")
        if indices != list(range(indices[0], indices[0] + len(indices))):
            raise ValueError("robots of one scene must occupy contiguous indices")
        first, last = indices[0], indices[-1] + 1
        for j, i in enumerate(indices):
            self._place(np.array([i]), scenario, j, [rng], first, last)
        if observe:
            mask = np.zeros(self.n, dtype=np.bool_)
            mask[first:last] = True
            self.observe_new(mask)

    def load_singles(self, indices: Sequence[int], scenario, rngs: Sequence[np.random.Generator]):
        """Vectorised :meth:`load` of a one-robot scenario into several independent slots
        (each its own group), robot ``indices[k]`` drawing from ``rngs[k]``; the numbers
        are those of loading them one by one. Observe them afterwards (:meth:`observe_new`
        or the ``fresh`` argument of :meth:`step`)."""
        if len(scenario.robots) != 1:
            raise ValueError("load_singles needs a one-robot scenario")
        idx = np.asarray(indices, dtype=np.int64)
        if len(idx):
            self._place(idx, scenario, 0, rngs, idx, idx + 1)

    def observe_new(self, mask: np.ndarray):
        """First observation of freshly loaded robots (no dynamics, no reward; the first
        projection on the path becomes the progress origin)."""
        self._update(self._none, mask, self._none, self._no_actions)

    # ----- stepping ---------------------------------------------------------------------
    def step(self, actions: np.ndarray, live: np.ndarray | None = None,
             fresh: np.ndarray | None = None):
        """Advance the robots in ``live`` (default all) by one control step, and in the
        same kernel call give the just-loaded robots in ``fresh`` their first
        observation."""
        live = self._all if live is None else live
        observe = live if fresh is None else (live | fresh)
        self._update(live, observe, live, actions)

    def _update(self, integrate, observe, with_reward, actions):
        if self.num_threads > 1 and self.n >= PARALLEL_MIN_ROBOTS:
            kernel, chunks = _world_update_parallel, self.num_threads
        else:
            kernel, chunks = _world_update_serial, 1
        kernel(chunks, integrate, observe, with_reward, actions, self.state, self.table,
               self.itable, self.streams, self.obst, self.wps, self.cum, self.sens_par,
               self.beam_dirs, self.sensor_hold, self.weights, self.settings, self.obs,
               self.terms, self.flags, self.metrics)

    def outcome(self) -> tuple[np.ndarray, np.ndarray]:
        """``(terminated, truncated)`` per robot, as of its last observation: terminated
        on a collision or on reaching the target, truncated when neither happened and the
        time reached the scenario's limit. The kernel applies this one rule as it
        observes a robot; the single, vector and multi-robot faces all read it here.

        Read-only views into the flags (no copy: a copy per step was 4 % of a single
        env's step), valid until the next kernel call; copy them to keep or change."""
        return self.terminated, self.truncated

    # ----- views ------------------------------------------------------------------------
    def position(self, i: int) -> np.ndarray:
        return self.state[i, 0:3].copy()

    def current_world(self, i: int) -> np.ndarray:
        st = self.dist_state[i]
        return np.array([st[currents.S_SPEED] * math.cos(st[currents.S_DIRECTION]),
                         st[currents.S_SPEED] * math.sin(st[currents.S_DIRECTION]), 0.0])

    def obstacle_positions(self, i: int) -> np.ndarray:
        return obstacles.obstacle_positions(self.obst[i, : self.n_obs[i]], self.t[i])
