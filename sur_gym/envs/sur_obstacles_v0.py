"""SUR-Obstacles-v0: 3-D path following with obstacle avoidance by a spherical underwater robot.

## Description
A bioinspired spherical underwater robot (SUR, 540 mm hull, 7.9 kg; Yang et al., J. Bionic
Eng. 2022) follows a waypoint reference path to a target while avoiding static and moving
obstacles it perceives only through a forward ultrasonic range sensor, under ocean
currents, bounded disturbance forces and parameter uncertainty. The physics (6-DOF
rigid body in water, RK4) lives in :mod:`sur_gym.world`; this file is the task.

## Action Space
``Box(-1, 1, (3,), float32)``: normalised [surge, yaw, pitch] commands. The thrust
allocation maps them to the two propellers (surge +- yaw) and the water-jet pair (pitch)
and saturates each actuator at +-1 (documented clipping: values outside [-1, 1] are
saturated like a real thruster). NaN, infinite or wrongly shaped actions raise
``ValueError``. Actuators follow their command with a 0.1 s first-order lag.

## Observation Space
``Box(float32)`` of size ``27 + n_beams``, named slices in
:func:`sur_gym.world.observation_layout` (``env.unwrapped.obs_layout``):
velocity_body_mps (3), angular_velocity_radps (3), attitude (roll, pitch, sin yaw,
cos yaw), depth_m (1), cross_track_body_m (3), lookahead_body_m (3), path_tangent_body (3),
target_body_m (3), progress (1), previous_action (3), sensor_range (n_beams, range /
max range, 1 = no echo). Vectors are in the body frame (x forward, y port, z up).

## Rewards
The sum of the terms in ``info["reward_terms"]`` (weights are the ``reward_weights``
argument, defaults in :data:`sur_gym.world.DEFAULT_REWARD_WEIGHTS`): progress along the
path (+ per metre), path_error (- distance from the path x dt), time (- dt), effort
(- mean squared command x dt), smoothness (- mean squared command change), proximity
(- when the hull clearance is inside the safety band), collision (- once), reached (+ once).
``info["cost"]`` is 1 when the clearance is below ``cost_margin_m`` (includes collisions).

## Starting State
The robot rests at the scenario's start, level, facing its first path segment.

## Episode End
Terminated on a collision (hull touching an obstacle, another robot, a wall, the floor or
the surface) or on reaching the target (within ``target_radius_m``). Truncated at the
scenario's ``time_limit_s``.

## Arguments
``gym.make("SUR-Obstacles-v0", scenario="table3", render_mode=None, sensor=None,
dt_s=0.1, substeps=1, lookahead_m=1.0, reward_weights=None, safety_band_m=0.1,
cost_margin_m=0.05, params=None)``. ``scenario`` is a shipped name, a path to a YAML/JSON
file, a :class:`~sur_gym.scenarios.Scenario`, a dict, ``"procedural-<level>"`` (a new
layout at every reset) or ``"procedural-<level>@<seed>"``. ``reset(options={"scenario":
...})`` switches scenario. ``sensor`` is a :class:`~sur_gym.sensor.SensorConfig` or a
dict of its fields.

## Version History
* v0: initial release.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from sur_gym import world as world_mod
from sur_gym.parameters import DEFAULT_PARAMS, SURParams
from sur_gym.scenarios import scenario_source
from sur_gym.sensor import SensorConfig

ACTION_SIZE = 3


def _sensor_config(sensor: SensorConfig | dict | None) -> SensorConfig:
    if sensor is None:
        return SensorConfig()
    if isinstance(sensor, SensorConfig):
        return sensor
    if isinstance(sensor, dict):
        fields = {k: tuple(map(tuple, v)) if k == "directions" else v for k, v in sensor.items()}
        try:
            return SensorConfig(**fields)
        except TypeError as err:
            raise ValueError(f"invalid sensor settings: {err}") from None
    raise TypeError(f"sensor must be a SensorConfig or a dict, got {type(sensor).__name__}")


def observation_space(n_beams: int) -> spaces.Box:
    layout = world_mod.observation_layout(n_beams)
    low = np.full(world_mod.OBS_BASE_SIZE + n_beams, -np.inf, dtype=np.float32)
    high = -low
    for name in ("previous_action", "sensor_range", "progress"):
        sl = layout[name]
        low[sl], high[sl] = (0.0 if name != "previous_action" else -1.0), 1.0
    att = layout["attitude"]
    low[att.start + 2: att.stop], high[att.start + 2: att.stop] = -1.0, 1.0
    return spaces.Box(low, high, dtype=np.float32)


def check_actions(actions: Any, n: int) -> np.ndarray:
    """Validate a batch of actions: shape (n, 3) (or (3,) when n == 1), all finite."""
    arr = np.asarray(actions, dtype=np.float64)
    if arr.shape == (ACTION_SIZE,) and n == 1:
        arr = arr.reshape(1, ACTION_SIZE)
    if arr.shape != (n, ACTION_SIZE):
        expected = f"({ACTION_SIZE},)" if n == 1 else f"({n}, {ACTION_SIZE})"
        raise ValueError(f"action has shape {np.shape(actions)}, expected {expected}")
    # a finite sum is the cheap common case; only then is the full check needed
    if not math.isfinite(arr.sum()) and not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"action contains a non-finite value {arr[tuple(bad)]!r} at index "
                         f"{tuple(int(b) for b in bad)}; actions must be finite numbers")
    return arr


class _SURTask:
    """What the single and vector env share: the world, spaces and per-robot info."""

    single_robot = True  # the multi-robot face (sur_gym.multi_v0) sets False

    def _init_task(self, n, scenario, sensor, dt_s, substeps, lookahead_m, reward_weights,
                   safety_band_m, cost_margin_m, params, num_threads=1):
        self.sensor_config = _sensor_config(sensor)
        self.params = params or DEFAULT_PARAMS
        if not isinstance(self.params, SURParams):
            raise TypeError("params must be a SURParams")
        self.world = world_mod.World(n, self.params, self.sensor_config, dt_s, substeps,
                                     lookahead_m, safety_band_m, reward_weights, num_threads)
        self.cost_margin_m = float(cost_margin_m)
        self.obs_layout = world_mod.observation_layout(self.sensor_config.n_beams)
        self.source = self._check_source(scenario_source(scenario))
        self.reward_names = world_mod.REWARD_TERMS

    def _check_source(self, source):
        fixed = source.scenario
        if self.single_robot and fixed is not None and len(fixed.robots) != 1:
            raise ValueError(f"scenario {fixed.name!r} has {len(fixed.robots)} robots; "
                             "SUR-Obstacles-v0 is single-robot, use sur_gym.multi_v0")
        return source

    def _info(self, i: int, terms: list[float] | None = None,
              flags: list[bool] | None = None) -> dict[str, Any]:
        w = self.world
        m = w.metrics[i].tolist()
        st = w.state[i]
        if terms is None:
            terms = w.terms[i].tolist()
        if flags is None:
            flags = w.flags[i].tolist()
        return {
            "position": st[0:3].copy(),
            "velocity": st[6:12].copy(),
            "attitude": st[3:6].copy(),
            "reward_terms": dict(zip(self.reward_names, terms)),
            "cost": 1.0 if m[world_mod.M_CLEARANCE] < self.cost_margin_m else 0.0,
            "collision": flags[world_mod.F_COLLISION],
            "reached": flags[world_mod.F_REACHED],
            "time_s": m[world_mod.M_TIME],
            "path_distance_m": m[world_mod.M_PATH_DIST],
            "along_track_m": m[world_mod.M_ALONG],
            "min_clearance_m": m[world_mod.M_CLEARANCE],
            "obstacle_active": m[world_mod.M_ACTIVE] > 0.5,
        }


class SURObstaclesEnv(_SURTask, gym.Env):
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, scenario: Any = "table3", render_mode: str | None = None,
                 sensor: SensorConfig | dict | None = None, dt_s: float = 0.1,
                 substeps: int = 1, lookahead_m: float = 1.0,
                 reward_weights: dict[str, float] | None = None, safety_band_m: float = 0.1,
                 cost_margin_m: float = 0.05, params: SURParams | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} not in {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self._init_task(1, scenario, sensor, dt_s, substeps, lookahead_m, reward_weights,
                        safety_band_m, cost_margin_m, params)
        self.observation_space = observation_space(self.sensor_config.n_beams)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), dtype=np.float32)
        self._renderer = None
        self._trail: list[np.ndarray] = []
        self._scenario = None

    @property
    def scenario(self):
        """The scenario of the current episode."""
        return self._scenario

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        if "scenario" in options:
            self.source = self._check_source(scenario_source(options.pop("scenario")))
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; known: ['scenario']")
        self._scenario = self.source.sample(self.np_random)
        self.world.load([0], self._scenario, self.np_random)
        self._trail = [self.world.position(0)]
        if self.render_mode == "human":
            self.render()
        return self.world.obs[0].copy(), self._info(0)

    def step(self, action):
        if self._scenario is None:
            raise RuntimeError("call reset() before step()")
        w = self.world
        w.step(check_actions(action, 1))
        terms = w.terms[0].tolist()
        reward = w.metrics[0, world_mod.M_REWARD].item()  # == sum(terms), same order
        flags = w.flags[0].tolist()
        terminated = flags[0] or flags[1]
        truncated = (not terminated) and w.t[0] >= w.time_limit[0] - 1e-9
        if self.render_mode is not None:
            self._trail.append(w.position(0))
            if self.render_mode == "human":
                self.render()
        return w.obs[0].copy(), reward, terminated, bool(truncated), self._info(0, terms, flags)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode= to make()")
            return None
        from sur_gym.render import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.render_mode)
        return self._renderer.draw(self.world, 0, np.asarray(self._trail))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class SURObstaclesVectorEnv(_SURTask, gym.vector.VectorEnv):
    """Native batched version: ``num_envs`` robots in one World (one kernel call per step).

    Sub-env ``i`` reset with ``seed=s`` uses seed ``s + i`` and then gives exactly the
    numbers of a single ``SURObstaclesEnv`` reset with ``seed=s + i``. Autoreset follows
    Gymnasium 1.x: ``NEXT_STEP`` by default (the step after an episode ends resets that
    sub-env and returns its first observation with reward 0), or ``SAME_STEP`` (reset at
    once; the last observation is in ``infos["final_obs"]``, its info in
    ``infos["final_info"]``). ``num_threads > 1`` runs the kernel on that many threads for
    batches of 256 robots or more (about 2x on 2 idle cores; on busy cores it can be far
    slower than serial, hence opt-in)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10,
                "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario: Any = "table3",
                 render_mode: str | None = None, sensor: SensorConfig | dict | None = None,
                 dt_s: float = 0.1, substeps: int = 1, lookahead_m: float = 1.0,
                 reward_weights: dict[str, float] | None = None, safety_band_m: float = 0.1,
                 cost_margin_m: float = 0.05, params: SURParams | None = None,
                 autoreset_mode: str | gym.vector.AutoresetMode = "NextStep",
                 num_threads: int = 1):
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        mode = gym.vector.AutoresetMode(autoreset_mode)
        if mode not in (gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode {mode} not supported (NEXT_STEP or SAME_STEP)")
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self._init_task(self.num_envs, scenario, sensor, dt_s, substeps, lookahead_m,
                        reward_weights, safety_band_m, cost_margin_m, params, num_threads)
        self.single_observation_space = observation_space(self.sensor_config.n_beams)
        self.single_action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] = [seeding.np_random()[0]
                                                 for _ in range(self.num_envs)]
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._live = np.ones(self.num_envs, dtype=np.bool_)
        self._info_mask = np.ones(self.num_envs, dtype=bool)
        self._started = False

    def _reset_many(self, indices, observe: bool = True) -> None:
        """Load new episodes for the sub-envs in ``indices`` and (unless the caller folds
        it into the next step) observe them at once."""
        if len(indices) == 0:
            return
        mask = np.zeros(self.num_envs, dtype=np.bool_)
        by_scene: dict[int, tuple[Any, list[int]]] = {}
        for i in indices:
            scenario = self.source.sample(self._rngs[i])
            by_scene.setdefault(id(scenario), (scenario, []))[1].append(int(i))
            mask[i] = True
        for scenario, members in by_scene.values():
            self.world.load_singles(members, scenario, [self._rngs[i] for i in members])
        if observe:
            self.world.observe_new(mask)

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
        options = dict(options or {})
        reset_mask = options.pop("reset_mask", None)
        if "scenario" in options:
            self.source = self._check_source(scenario_source(options.pop("scenario")))
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; "
                             "known: ['scenario', 'reset_mask']")
        which = np.ones(self.num_envs, bool) if reset_mask is None else np.asarray(reset_mask)
        for i in np.flatnonzero(which):
            if seeds[i] is not None or not self._started:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_many(np.flatnonzero(which))
        self._needs_reset[which] = False
        self._started = True
        return self.world.obs.copy(), self._batched_info()

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        acts = check_actions(actions, self.num_envs)
        w = self.world
        resetting = self._needs_reset.copy()
        np.logical_not(resetting, out=self._live)
        # NEXT_STEP autoreset: load the new episodes first, then one kernel call steps
        # the live robots and observes the fresh ones
        self._reset_many(np.flatnonzero(resetting), observe=False)
        w.step(acts, self._live, resetting if resetting.any() else None)
        rewards = w.metrics[:, world_mod.M_REWARD].copy()  # 0 for the fresh episodes
        terminated = w.collision | w.reached
        truncated = ~terminated & (w.t >= w.time_limit - 1e-9)
        if resetting.any():
            terminated[resetting] = False
            truncated[resetting] = False
        done = terminated | truncated
        obs = w.obs.copy()
        infos = self._batched_info()
        if self.autoreset_mode == gym.vector.AutoresetMode.SAME_STEP:
            if done.any():
                final_obs = np.array([obs[i] if done[i] else None
                                      for i in range(self.num_envs)], dtype=object)
                final_info = self._final_info(infos, done)
                self._reset_many(np.flatnonzero(done))
                obs[done] = w.obs[done]
                infos = self._batched_info()  # the new episodes' first infos
                infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
                infos["final_info"], infos["_final_info"] = final_info, done.copy()
            self._needs_reset[:] = False
        else:
            self._needs_reset = done
        return obs, rewards, terminated, truncated, infos

    def _batched_info(self) -> dict[str, Any]:
        """Per-key arrays over sub-envs (with Gymnasium's ``_key`` masks); three copies of
        the world's tables, the entries are views into them."""
        w = self.world
        state = w.state.copy()
        m = w.metrics.copy()
        terms = w.terms.copy()
        flags = w.flags.copy()
        mask = self._info_mask
        info = {
            "position": state[:, 0:3],
            "velocity": state[:, 6:12],
            "attitude": state[:, 3:6],
            "reward_terms": {k: terms[:, j] for j, k in enumerate(self.reward_names)},
            "cost": (m[:, world_mod.M_CLEARANCE] < self.cost_margin_m).astype(np.float64),
            "collision": flags[:, world_mod.F_COLLISION],
            "reached": flags[:, world_mod.F_REACHED],
            "time_s": m[:, world_mod.M_TIME],
            "path_distance_m": m[:, world_mod.M_PATH_DIST],
            "along_track_m": m[:, world_mod.M_ALONG],
            "min_clearance_m": m[:, world_mod.M_CLEARANCE],
            "obstacle_active": m[:, world_mod.M_ACTIVE] > 0.5,
        }
        for key in list(info):
            info["_" + key] = mask
        for k in self.reward_names:
            info["reward_terms"]["_" + k] = mask
        return info

    @staticmethod
    def _final_info(infos: dict[str, Any], done: np.ndarray) -> dict[str, Any]:
        out = {}
        for key, value in infos.items():
            if key.startswith("_"):
                continue
            if isinstance(value, dict):
                out[key] = {k: v for k, v in value.items()}
            else:
                out[key] = value.copy()
            out["_" + key] = done.copy()
        return out

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from sur_gym.render import Renderer

        if getattr(self, "_renderer", None) is None:
            self._renderer = Renderer("rgb_array")
        return tuple(self._renderer.draw(self.world, i, None) for i in range(self.num_envs))

    def close_extras(self, **kwargs):
        if getattr(self, "_renderer", None) is not None:
            self._renderer.close()
            self._renderer = None


def episode_time_limit_steps(scenario, dt_s: float = 0.1) -> int:
    """Number of control steps before truncation (for users who want a step budget)."""
    return int(math.ceil(scenario.time_limit_s / dt_s))
