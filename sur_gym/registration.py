"""Registration of the sur-gym ids with Gymnasium (idempotent, string entry points)."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = ("SUR-Obstacles-v0",)


def register_envs() -> None:
    if "SUR-Obstacles-v0" not in gym.registry:
        gym.register(
            id="SUR-Obstacles-v0",
            entry_point="sur_gym.envs.sur_obstacles_v0:SURObstaclesEnv",
            vector_entry_point="sur_gym.envs.sur_obstacles_v0:SURObstaclesVectorEnv",
            # episodes end by the scenario's own time limit (truncated inside the env)
            max_episode_steps=None,
        )
