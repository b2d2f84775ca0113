"""Training-only reward shaping: extra terms computed from the observation and added to
the env's reward before ``VecNormalize``.

``SUR-Obstacles-v0``'s reward is part of the env id and never changes; these terms exist
only in the training env, and the held-out evaluation, the leaderboard and every report
use the env as it is. Why a heading term: a memoryless policy with one forward beam
learned to pirouette along the path (a constant full yaw command, so the smoothness term
never objects), sweeping the beam round like a scanning sonar. That is safe in open water
and fatal 0.25 m from a pool wall, where the paper's experiments run.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from sur_gym.world import observation_layout

_TANGENT_X = observation_layout(1)["path_tangent_body"].start  # cos(nose, path tangent)


class HeadingShaping(VecEnvWrapper):
    """Adds ``-heading_per_s * (1 - cos(angle between the nose and the path tangent)) *
    dt_s`` to every step's reward: 0 when the robot points along its path, up to
    ``2 * heading_per_s`` per second pointing backwards, ``heading_per_s`` per second on
    average over a full turn. The observation of the step (the terminal one for an episode
    that just ended) gives the angle."""

    def __init__(self, venv, heading_per_s: float, dt_s: float = 0.1):
        super().__init__(venv)
        if heading_per_s < 0:
            raise ValueError(f"heading_per_s must be >= 0, got {heading_per_s}")
        self.heading_per_s = float(heading_per_s)
        self.dt_s = float(dt_s)

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        cos = np.asarray(obs[:, _TANGENT_X], dtype=np.float64).copy()
        for i in np.flatnonzero(dones):
            cos[i] = infos[i]["terminal_observation"][_TANGENT_X]
        rewards = rewards - (self.heading_per_s * (1.0 - cos) * self.dt_s).astype(rewards.dtype)
        return obs, rewards, dones, infos
