"""Stable-Baselines3 faces of the simulator: native ``VecEnv`` adapters over the batched
core, so that SB3 steps every training robot with one kernel call (not a DummyVecEnv of
single envs).

* :class:`SURVecEnv` - the single-robot task: sub-env ``i`` is robot ``i`` of one
  :class:`sur_gym.envs.sur_obstacles_v0.SURObstaclesVectorEnv`. SB3 expects same-step
  autoreset with the last observation in ``infos[i]["terminal_observation"]`` and
  ``"TimeLimit.truncated"``; the native env's ``SAME_STEP`` mode provides exactly that.
  Terminal infos also carry ``is_success`` (target reached without collision), which
  SB3's evaluation callback reports.
* :class:`MultiSURVecEnv` - every robot of every world of a multi-robot scenario is one
  sub-env: ``n_worlds`` worlds in one :class:`sur_gym.world.World` (one group of
  contiguous robots per world).

Robots that leave early (in :class:`MultiSURVecEnv`). SB3 needs an observation from
every sub-env at every step, and a world can only restart once all its robots are done.
A robot that collides or arrives reports ``done`` once, with its last observation in
``terminal_observation`` and its episode statistics in ``info["episode"]``; it then stays
in the world as a static obstacle (not integrated, as in the parallel env) and its
sub-env is *parked*: it returns its frozen last observation with reward 0 and
``done=False`` until the world restarts, when it reports ``done`` again (no bootstrap,
no ``episode`` entry, ``info["parked"] = True``). The parked pseudo-episode is an
absorbing zero-reward state: its value target is 0 and its advantage tends to 0, so it
barely moves the policy, but it does take rollout samples (SB3 has no per-sample mask);
:attr:`MultiSURVecEnv.parked_fraction` reports how many. A world restarts when none of
its robots is live (all arrived, collided, or hit the time limit together).

Importing this module imports Stable-Baselines3 (``import sur_gym`` alone does not).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env import VecEnv

from sur_gym.envs.multi_v0_env import MultiRobotCore
from sur_gym.envs.sur_obstacles_v0 import (
    ACTION_SIZE,
    SURObstaclesVectorEnv,
    check_actions,
    observation_space,
)
from sur_gym.registration import ENV_IDS, LATEST_ENV_ID

DEFAULT_MULTI_SCENARIO = "procedural-multi-medium"


class SURVecEnv(VecEnv):
    """``num_envs`` robots of ``env_id`` (its registered keyword arguments, then
    ``env_kwargs``) as one SB3 ``VecEnv``."""

    def __init__(self, num_envs: int, scenario: Any = "procedural-medium",
                 env_id: str = LATEST_ENV_ID, **env_kwargs: Any):
        if env_id not in ENV_IDS:
            raise ValueError(f"unknown env id {env_id!r}; known: {list(ENV_IDS)}")
        kwargs = {**gym.spec(env_id).kwargs, **env_kwargs}
        self.env_id = env_id
        self.venv = SURObstaclesVectorEnv(num_envs=num_envs, scenario=scenario,
                                          autoreset_mode="SameStep", **kwargs)
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions: np.ndarray | None = None
        #: the vector env's own info of the last step (arrays over robots, ``final_info``
        #: for the robots whose episode ended), for training wrappers that read more
        #: than SB3's per-env dicts carry (``train.path_gate``)
        self.last_infos: dict[str, Any] = {}

    def reset(self) -> np.ndarray:
        # SB3 hands seeds through seed() (sub-env i gets seed + i); None keeps streams going
        seeds = list(self._seeds) if any(s is not None for s in self._seeds) else None
        obs, _ = self.venv.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        self.last_infos = infos
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final_obs = infos["final_obs"]
            final = infos["final_info"]
            for i in np.flatnonzero(dones):
                out[i] = {
                    "terminal_observation": final_obs[i],
                    "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                    "is_success": bool(final["reached"][i] and not final["collision"][i]),
                    "collision": bool(final["collision"][i]),
                }
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    # ----- the parts of the VecEnv API that address sub-envs ----------------------------
    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any):
        return [getattr(self.venv, method_name)(*args, **kwargs)
                for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs



class MultiSURVecEnv(VecEnv):
    """SB3 ``VecEnv``: sub-env ``w * n_robots + j`` is robot ``j`` of world ``w`` (see
    the module docstring for robots that leave early). ``seed(s)`` then ``reset()``
    seeds world ``w`` with ``s + w * n_robots`` (the seed of its first robot's sub-env),
    which gives the episode of ``parallel_env().reset(seed=s + w * n_robots)``."""

    def __init__(self, n_worlds: int, scenario: Any = DEFAULT_MULTI_SCENARIO,
                 **env_kwargs: Any):
        self.core = MultiRobotCore(n_worlds, scenario, **env_kwargs)
        self.world = self.core.world
        self.n_worlds, self.n_robots = self.core.n_worlds, self.core.n_robots
        self.render_mode = None
        obs_space = observation_space(self.core.sensor_config.n_beams)
        act_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), dtype=np.float32)
        super().__init__(self.core.n, obs_space, act_space)
        self._rngs = [seeding.np_random()[0] for _ in range(self.n_worlds)]
        self._ep_return = np.zeros(self.num_envs)
        self._ep_len = np.zeros(self.num_envs, dtype=np.int64)
        self._ep_start = np.zeros(self.num_envs)
        self._actions: np.ndarray | None = None
        self.live_steps = 0
        self.parked_steps = 0

    @property
    def parked_fraction(self) -> float:
        """Share of the sub-env steps so far that were parked (robot already left)."""
        total = self.live_steps + self.parked_steps
        return self.parked_steps / total if total else 0.0

    def _restart(self, worlds: Sequence[int]) -> np.ndarray:
        mask = np.zeros(self.num_envs, dtype=np.bool_)
        for w in worlds:
            self.core.load(w, self._rngs[w], observe=False)
            mask[self.core.rows(w)] = True
        self.world.observe_new(mask)
        self.core.update_separation()
        self._ep_return[mask] = 0.0
        self._ep_len[mask] = 0
        self._ep_start[mask] = time.time()
        return mask

    def reset(self) -> np.ndarray:
        if any(s is not None for s in self._seeds):
            for w in range(self.n_worlds):
                seed = self._seeds[w * self.n_robots]
                self._rngs[w] = seeding.np_random(seed)[0]
        self._restart(range(self.n_worlds))
        self._reset_seeds()
        self._reset_options()
        return self.world.obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_async() must come before step_wait()")
        core = self.core
        acts = check_actions(self._actions, self.num_envs)
        was_live = core.live.copy()
        rewards, terminated, truncated = core.step(acts)
        rewards = np.where(was_live, rewards, 0.0).astype(np.float32)
        done_now = was_live & (terminated | truncated)
        n_live = int(np.count_nonzero(was_live))
        self.live_steps += n_live
        self.parked_steps += self.num_envs - n_live
        self._ep_return += rewards
        self._ep_len += was_live
        obs = self.world.obs.copy()
        dones = done_now.copy()
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        now = time.time()
        for i in np.flatnonzero(done_now):
            info = core.info(int(i))
            infos[i] = {
                "terminal_observation": obs[i].copy(),
                "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                "is_success": bool(info["reached"] and not info["collision"]),
                "collision": bool(info["collision"]),
                "robot_collision": bool(info["robot_collision"]),
                "episode": {"r": float(self._ep_return[i]), "l": int(self._ep_len[i]),
                            "t": round(now - self._ep_start[i], 6)},
            }
        core.live &= ~done_now
        ended = np.flatnonzero(~core.live.reshape(self.n_worlds, self.n_robots).any(axis=1))
        if len(ended):
            for w in ended:
                rows = core.rows(int(w))
                for i in range(rows.start, rows.stop):
                    if not done_now[i]:  # parked since an earlier step
                        dones[i] = True
                        infos[i] = {"terminal_observation": obs[i].copy(),
                                    "TimeLimit.truncated": False, "parked": True}
            mask = self._restart([int(w) for w in ended])
            obs[mask] = self.world.obs[mask]
        self._actions = None
        return obs, rewards, dones, infos

    def close(self) -> None:
        pass

    # ----- the parts of the VecEnv API that address sub-envs ----------------------------
    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any):
        return [getattr(self, method_name)(*args, **kwargs)
                for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs


