"""Training-only ``VecEnv`` wrappers over :mod:`sur_gym.sb3`'s native adapters."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper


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


class HiddenInputsWrapper(VecEnvWrapper):
    """Zeroes the observation columns ``columns`` (``sur_gym.world.observation_columns``
    of the config's ``hide_inputs``) in every observation and terminal observation, so
    that the network never sees those fields: placed under ``VecNormalize``, whose
    statistics of a column that is always 0 normalise it to 0 again. The agent zeroes the
    same columns before it normalises (``policies.agents.SB3Policy``). The inputs a
    wrapper below it appends (the coin, a memory, a base action) are computed from the
    whole observation, as the agent computes them."""

    def __init__(self, venv, columns: np.ndarray):
        super().__init__(venv)
        self.columns = np.asarray(columns, dtype=np.int64)

    def reset(self) -> np.ndarray:
        obs = np.array(self.venv.reset(), copy=True)  # never write into the env's buffer
        obs[:, self.columns] = 0.0
        return obs

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        obs = np.array(obs, copy=True)
        obs[:, self.columns] = 0.0
        for i in np.flatnonzero(dones):
            terminal = np.array(infos[i]["terminal_observation"], copy=True)
            terminal[self.columns] = 0.0
            infos[i]["terminal_observation"] = terminal
        return obs, rewards, dones, infos
