"""Registration of the sur-gym ids with Gymnasium (idempotent, string entry points)."""

from __future__ import annotations

import gymnasium as gym

#: env id -> the task settings that make the version (sur_gym.task.TaskConfig fields: the
#: reward function, sur_gym.reward.REWARD_FUNCTIONS, and the path tracking); the versions
#: share dynamics, sensor, observation layout and scenarios (docs/environment.md, Version
#: History)
ENV_VERSIONS = {
    "SUR-Obstacles-v0": {"reward": "v0"},
    "SUR-Obstacles-v1": {"reward": "v1"},
    "SUR-Obstacles-v2": {"reward": "v1", "path_tracking": "tracked"},
}
ENV_IDS = tuple(ENV_VERSIONS)
#: the version sur-train, sur-eval and sur-bench use unless told otherwise
LATEST_ENV_ID = "SUR-Obstacles-v2"


def register_envs() -> None:
    for env_id, version in ENV_VERSIONS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="sur_gym.envs.sur_obstacles_v0:SURObstaclesEnv",
            vector_entry_point="sur_gym.envs.sur_obstacles_v0:SURObstaclesVectorEnv",
            # episodes end by the scenario's own time limit (truncated inside the env)
            max_episode_steps=None,
            kwargs=dict(version),
        )
