"""Stable-Baselines3 ``VecEnv`` over the native batched SUR env (not a DummyVecEnv of
single envs): one kernel call steps all training robots.

SB3 expects same-step autoreset with the last observation in
``infos[i]["terminal_observation"]`` and ``"TimeLimit.truncated"``; the native env's
``SAME_STEP`` mode provides exactly that. Terminal infos also carry ``is_success``
(target reached without collision), which SB3's evaluation callback reports.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from sur_gym.envs.sur_obstacles_v0 import SURObstaclesVectorEnv


class SURVecEnv(VecEnv):
    def __init__(self, num_envs: int, scenario: Any = "procedural-medium", **env_kwargs: Any):
        self.venv = SURObstaclesVectorEnv(num_envs=num_envs, scenario=scenario,
                                          autoreset_mode="SameStep", **env_kwargs)
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions: np.ndarray | None = None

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


class AppendedInputsWrapper(VecEnvWrapper):
    """Appends ``size`` per-robot inputs to every observation of a ``VecEnv``: the
    policy-side state a learned agent keeps (a sonar map, a controller's action).
    ``restart(obs, mask)`` starts the robots in ``mask`` afresh (all of them on ``reset``);
    ``inputs(obs)`` steps every robot once and returns its inputs ``[n, size]``. A robot's
    terminal observation carries the inputs of the step before: the state is not stepped
    on it. ``bound`` is the inputs' range in the observation space."""

    def __init__(self, venv, size: int, restart, inputs, bound: float = np.inf):
        from gymnasium import spaces

        base, limit = venv.observation_space, np.full(size, bound, dtype=np.float32)
        space = spaces.Box(np.concatenate([base.low, -limit]),
                           np.concatenate([base.high, limit]), dtype=np.float32)
        super().__init__(venv, observation_space=space)
        self._restart, self._inputs = restart, inputs
        self.last = np.zeros((venv.num_envs, size))  # the inputs of the latest step

    def _joined(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, self.last.astype(obs.dtype)], axis=1)

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self._restart(obs, np.ones(len(obs), dtype=bool))
        self.last = self._inputs(obs)
        return self._joined(obs)

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        if dones.any():
            for i in np.flatnonzero(dones):
                terminal = infos[i]["terminal_observation"]
                infos[i]["terminal_observation"] = np.concatenate(
                    [terminal, self.last[i].astype(terminal.dtype)])
            self._restart(obs, dones)
        self.last = self._inputs(obs)
        return self._joined(obs), rewards, dones, infos
