"""SUR-Obstacles-v0: 3-D path following with obstacle avoidance by a spherical underwater robot.

## Description
A bioinspired spherical underwater robot (SUR, 540 mm hull, 7.9 kg; Yang et al., J. Bionic
Eng. 2022) follows a waypoint reference path to a target while avoiding static and moving
obstacles it perceives only through a forward ultrasonic range sensor, under ocean
currents, bounded disturbance forces and parameter uncertainty. The physics (6-DOF
rigid body in water, RK4) lives in :mod:`sur_gym.world`, the sensor model in
:mod:`sur_gym.sensor`, the reward in :mod:`sur_gym.reward`, the task's settings in
:class:`sur_gym.task.TaskConfig`; what the faces share is :mod:`sur_gym.envs.common`;
this file is the v0 env and its native vector env.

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
argument, defaults in :data:`sur_gym.reward.DEFAULT_REWARD_WEIGHTS`): progress along the
path (+ per metre), path_error (- distance from the path x dt), time (- dt), effort
(- mean squared command x dt), smoothness (- mean squared command change), proximity
(- when the hull clearance is inside the safety band), collision (- once), reached (+ once).
SUR-Obstacles-v1 keeps the terms and measures them in shares of an episode (progress as
the share of the path, costs per share of the time limit, defaults
:data:`sur_gym.reward.RANKED_WEIGHTS`), which ranks success > time-out > collision.
``info["cost"]`` is 1 when the clearance is below ``cost_margin_m`` (includes collisions).

## Starting State
The robot rests at the scenario's start, level, facing its first path segment.

## Episode End
Terminated on a collision (hull touching an obstacle, another robot, a wall, the floor or
the surface) or on reaching the target (within ``target_radius_m``). Truncated at the
scenario's ``time_limit_s``. The rule is :meth:`sur_gym.world.World.outcome`.

## Arguments
``gym.make("SUR-Obstacles-v0", scenario="table3", render_mode=None, sensor=None,
params=None, dt_s=0.1, substeps=1, lookahead_m=1.0, reward_weights=None,
safety_band_m=0.1, cost_margin_m=0.05)``: the keywords after ``params`` are the fields of
:class:`sur_gym.task.TaskConfig` (invalid values raise ``ValueError`` naming the field,
unknown keywords ``TypeError``). ``scenario`` is a shipped name, a path to a YAML/JSON
file, a :class:`~sur_gym.scenarios.Scenario`, a dict, ``"procedural-<level>"`` (a new
layout at every reset) or ``"procedural-<level>@<seed>"``. ``reset(options={"scenario":
...})`` switches scenario. ``sensor`` is a :class:`~sur_gym.sensor.SensorConfig` or a
dict of its fields.

## Version History
* v2: v1's reward; the path point is tracked (``path_tracking="tracked"``,
  :func:`sur_gym.path.track`: it follows the robot along the path, not across a bend or
  away from it) and the target counts only at the end of the path, so that a shortcut
  neither pays progress nor succeeds.
* v1: a reward that ranks outcomes, success > time-out > collision for every episode
  (``reward="v1"``, :func:`sur_gym.reward.v1_terms`); the world is v0's.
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
from sur_gym.checks import whole_number
from sur_gym.envs.common import (
    ACTION_SIZE,
    MAX_ROBOTS,
    SURTask,
    check_actions,
    observation_space,
)
from sur_gym.parameters import SURParams
from sur_gym.scenarios import scenario_source
from sur_gym.sensor import SensorConfig

__all__ = ["ACTION_SIZE", "SURObstaclesEnv", "SURObstaclesVectorEnv", "check_actions",
           "episode_time_limit_steps", "observation_space"]


MAX_SEED = 2**63 - 1  # numpy's SeedSequence takes any non-negative int; int64 suffices


class SURObstaclesEnv(SURTask, gym.Env):
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, scenario: Any = "table3", render_mode: str | None = None,
                 sensor: SensorConfig | dict | None = None, *, params: SURParams | None = None,
                 **task_settings: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} not in {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.init_task(1, scenario, sensor, params, **task_settings)
        self.observation_space = observation_space(self.sensor_config.n_beams)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), dtype=np.float32)
        self._renderer = None
        self._trail: list[np.ndarray] = []
        self._scenario = None
        self._episode_over = False

    @property
    def scenario(self):
        """The scenario of the current episode."""
        return self._scenario

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        if "scenario" in options:
            self.source = self.check_source(scenario_source(options.pop("scenario")))
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; known: ['scenario']")
        self._scenario = self.source.sample(self.np_random)
        self.world.load([0], self._scenario, self.np_random)
        self._episode_over = False
        self._trail = [self.world.position(0)]
        if self.render_mode == "human":
            self.render()
        return self.world.obs[0].copy(), self.info_row(0)

    def step(self, action):
        if self._scenario is None:
            raise RuntimeError("call reset() before step()")
        if self._episode_over:  # the robot would move on through the target or the wall
            raise RuntimeError("the episode is over (terminated or truncated): call reset() "
                               "before step()")
        w = self.world
        w.step(check_actions(action, 1, single=True))
        reward = w.metrics[0, world_mod.M_REWARD].item()  # == sum of the terms, same order
        terminated, truncated = w.outcome()
        self._episode_over = bool(terminated[0] or truncated[0])
        if self.render_mode is not None:
            self._trail.append(w.position(0))
            if self.render_mode == "human":
                self.render()
        return (w.obs[0].copy(), reward, terminated.item(), truncated.item(),
                self.info_row(0))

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


class SURObstaclesVectorEnv(SURTask, gym.vector.VectorEnv):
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
                 render_mode: str | None = None, sensor: SensorConfig | dict | None = None, *,
                 params: SURParams | None = None,
                 autoreset_mode: str | gym.vector.AutoresetMode = "NextStep",
                 num_threads: int = 1, **task_settings: Any):
        self.num_envs = whole_number("num_envs", num_envs, 1, MAX_ROBOTS)
        self.render_mode = render_mode
        mode = gym.vector.AutoresetMode(autoreset_mode)
        if mode not in (gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode {mode} not supported (NEXT_STEP or SAME_STEP)")
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.init_task(self.num_envs, scenario, sensor, params, num_threads, **task_settings)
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
        seeds = self._seeds(seed)
        options = dict(options or {})
        reset_mask = options.pop("reset_mask", None)
        if "scenario" in options:
            self.source = self.check_source(scenario_source(options.pop("scenario")))
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; "
                             "known: ['scenario', 'reset_mask']")
        which = np.ones(self.num_envs, bool) if reset_mask is None else self._mask(reset_mask)
        for i in np.flatnonzero(which):
            if seeds[i] is not None or not self._started:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_many(np.flatnonzero(which))
        self._needs_reset[which] = False
        self._started = True
        return self.world.obs.copy(), self.info_arrays(self._info_mask)

    def _seeds(self, seed) -> list[int | None]:
        """One seed (or None) per sub-env from ``reset``'s ``seed``: None, an int (sub-env
        i gets seed + i) or a list of ints and Nones; negative seeds and bools refused."""
        if seed is None:
            return [None] * self.num_envs
        if not isinstance(seed, (list, tuple, np.ndarray)):
            first = whole_number("seed", seed, 0, MAX_SEED)
            return [first + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"got {len(seeds)} seeds for {self.num_envs} envs")
        return [None if s is None else whole_number(f"seed[{i}]", s, 0, MAX_SEED)
                for i, s in enumerate(seeds)]

    def _mask(self, reset_mask) -> np.ndarray:
        """``reset_mask`` as Gymnasium defines it: a bool array, one entry per sub-env
        (an index list such as [0, 2] is refused: read as a mask it would reset sub-env 1)."""
        mask = np.asarray(reset_mask)
        if mask.dtype != np.bool_ or mask.shape != (self.num_envs,):
            raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},), "
                             f"got dtype {mask.dtype} and shape {mask.shape} (for indices "
                             f"use a mask: np.isin(np.arange(num_envs), indices))")
        return mask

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
        terminated, truncated = (flags.copy() for flags in w.outcome())
        if resetting.any():
            terminated[resetting] = False
            truncated[resetting] = False
        done = terminated | truncated
        obs = w.obs.copy()
        infos = self.info_arrays(self._info_mask)
        if self.autoreset_mode == gym.vector.AutoresetMode.SAME_STEP:
            if done.any():
                # copies: the reset below overwrites these rows of obs with the new
                # episodes' first observations (Gymnasium's form: one array per sub-env)
                final_obs = np.full(self.num_envs, None, dtype=object)
                for i in np.flatnonzero(done):
                    final_obs[i] = obs[i].copy()
                final_info = self._final_info(infos, done)
                self._reset_many(np.flatnonzero(done))
                obs[done] = w.obs[done]
                infos = self.info_arrays(self._info_mask)  # the new episodes' first infos
                infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
                infos["final_info"], infos["_final_info"] = final_info, done.copy()
            self._needs_reset[:] = False
        else:
            self._needs_reset = done
        return obs, rewards, terminated, truncated, infos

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
