"""Run a policy on episodes of a scenario, batched on the native vector env.

Episode ``k`` of a batch is sub-env ``k`` reset with ``seed = seeds[k]`` (the vector env
gives sub-env ``i`` the seed ``seed + i``, so we pass the explicit list). The batch steps
until every episode has ended; a finished sub-env's later outputs are ignored.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import sur_gym  # noqa: F401  (registers the ids)
from eval.metrics import Trajectory, episode_metrics

ENV_ID = "SUR-Obstacles-v0"
_STEP_KEYS = ("time_s", "position", "obstacle_active", "min_clearance_m", "collision",
              "reached")


def _row(infos: dict[str, Any], i: int) -> dict[str, Any]:
    return {k: infos[k][i] for k in _STEP_KEYS}


def run_episodes(policy, scenario: Any, seeds: Sequence[int], env_kwargs: dict | None = None,
                 max_batch: int = 256) -> list[dict[str, Any]]:
    """Episodes of ``policy`` on ``scenario`` (name, path, object or procedural spec), one
    per seed. Returns, per episode: seed, scenario name, metrics and the trajectory."""
    results: list[dict[str, Any]] = []
    seeds = [int(s) for s in seeds]
    for start in range(0, len(seeds), max_batch):
        chunk = seeds[start:start + max_batch]
        results.extend(_run_batch(policy, scenario, chunk, env_kwargs or {}))
    return results


def _run_batch(policy, scenario, seeds, env_kwargs):
    n = len(seeds)
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                        scenario=scenario, **env_kwargs)
    try:
        obs, infos = venv.reset(seed=list(seeds))
        world = venv.unwrapped.world
        scenes = list(world.scenarios)
        trajs = [Trajectory.start(scenes[i], _row(infos, i)) for i in range(n)]
        policy.reset(obs, [_row(infos, i) for i in range(n)], scenes)
        active = np.ones(n, dtype=bool)
        while active.any():
            actions = np.asarray(policy.act(obs), dtype=np.float64)
            obs, _, terminated, truncated, infos = venv.step(actions)
            for i in np.flatnonzero(active):
                trajs[i].record(actions[i], _row(infos, i))
            active &= ~(terminated | truncated)
    finally:
        venv.close()
    return [{"scenario": scenes[i].name, "seed": seeds[i], "metrics": episode_metrics(trajs[i]),
             "trajectory": trajs[i], "scene": scenes[i]} for i in range(n)]
