"""Rollout hashes: every policy, single, vector and multi-robot, bit for bit.

A refactor must not change what any policy does in any face of the simulator. Each case
hashes the observations, actions, rewards, flags and the info entries of a short rollout
and compares them with ``tests/data/rollout_hashes.json``. A change of behaviour is a new
env version (``-v1``), never an edit of v0: if this test fails, the change altered v0.
Regenerate the file only for a deliberate, documented change of a *policy*
(``SUR_REGEN_HASHES=1 python -m pytest tests/test_rollout_hashes.py``).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import sur_gym  # noqa: F401
from policies import load_policy
from sur_gym import multi_v0

HASH_FILE = Path(__file__).parent / "data" / "rollout_hashes.json"
SCENARIOS = ("table3", "case1_tracking", "case2_static", "case3_moving", "pool_tracking",
             "pool_obstacles", "procedural-easy@7005", "procedural-medium@5262",
             "procedural-hard@1308")
POLICIES = ("smc-apf", "smc-apf-paper", "pid", "fc", "aco", "ppo", "sac", "ppo-residual",
            "sac-residual")
VECTOR_STEPS, SINGLE_STEPS, MULTI_STEPS = 80, 40, 80
INFO_KEYS = ("position", "velocity", "cost", "collision", "reached", "time_s",
             "path_distance_m", "min_clearance_m", "obstacle_active")


class _Digest:
    def __init__(self):
        self.h = hashlib.sha256()

    def add(self, *arrays):
        for a in arrays:
            a = np.ascontiguousarray(np.asarray(a))
            self.h.update(str(a.dtype).encode())
            self.h.update(a.tobytes())

    def info(self, info):
        self.add(*(np.asarray(info[k], dtype=np.float64) for k in INFO_KEYS))
        self.add(*(np.asarray(v, dtype=np.float64) for k, v in info["reward_terms"].items()
                   if not k.startswith("_")))


def vector_hash(policy_name: str, env_id: str = "SUR-Obstacles-v0") -> str:
    """Two seeds of every scenario in one vector env, NextStep autoreset."""
    d = _Digest()
    for scenario in SCENARIOS:
        policy = load_policy(policy_name)
        venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                            scenario=scenario)
        obs, infos = venv.reset(seed=11)
        scenes = list(venv.unwrapped.world.scenarios)
        policy.reset(obs, [{k: infos[k][i] for k in INFO_KEYS} for i in range(2)], scenes)
        d.add(obs)
        for _ in range(VECTOR_STEPS):
            actions = np.asarray(policy.act(obs), dtype=np.float64)
            obs, rewards, terminated, truncated, infos = venv.step(actions)
            d.add(actions, obs, rewards, terminated, truncated)
            d.info(infos)
            done = terminated | truncated
            if done.any():  # the next step resets them; the policy restarts them now
                break
        venv.close()
    return d.h.hexdigest()


def single_hash(policy_name: str, env_id: str = "SUR-Obstacles-v0") -> str:
    d = _Digest()
    for scenario in ("table3", "case3_moving", "procedural-medium@5262"):
        policy = load_policy(policy_name)
        env = gym.make(env_id, scenario=scenario)
        obs, info = env.reset(seed=5)
        policy.reset(obs[None], [info], [env.unwrapped.scenario])
        d.add(obs)
        for _ in range(SINGLE_STEPS):
            action = np.asarray(policy.act(obs[None]), dtype=np.float64)[0]
            obs, reward, terminated, truncated, info = env.step(action)
            d.add(action, obs, np.float64(reward), terminated, truncated)
            d.info(info)
            if terminated or truncated:
                break
        env.close()
    return d.h.hexdigest()


def multi_hash(policy_name: str) -> str:
    d = _Digest()
    for scenario in ("multi_swap4", "multi_crossing"):
        policy = load_policy(policy_name)
        env = multi_v0.parallel_env(scenario=scenario)
        obs, infos = env.reset(seed=3)
        agents = list(env.agents)
        batch = np.stack([obs[a] for a in agents])
        policy.reset(batch, [infos[a] for a in agents], [env.scenario] * len(agents))
        d.add(batch)
        for _ in range(MULTI_STEPS):
            live = list(env.agents)
            if not live:
                break
            rows = [agents.index(a) for a in live]
            acts = np.asarray(policy.act(batch), dtype=np.float64)
            obs, rewards, terms, truncs, infos = env.step({a: acts[j] for a, j in
                                                           zip(live, rows)})
            for a in live:
                batch[agents.index(a)] = obs[a]
                d.add(acts[agents.index(a)], obs[a], np.float64(rewards[a]), terms[a],
                      truncs[a])
                d.info(infos[a])
        env.close()
    return d.h.hexdigest()


CASES = {
    **{f"vector/{p}": (vector_hash, p) for p in POLICIES},
    "vector-v1/smc-apf": (lambda p: vector_hash(p, "SUR-Obstacles-v1"), "smc-apf"),
    "vector-v2/smc-apf": (lambda p: vector_hash(p, "SUR-Obstacles-v2"), "smc-apf"),
    **{f"single/{p}": (single_hash, p) for p in ("smc-apf", "ppo", "sac-residual")},
    **{f"multi/{p}": (multi_hash, p) for p in ("smc-apf", "ppo-multi")},
}


def _stored() -> dict[str, str]:
    return json.loads(HASH_FILE.read_text()) if HASH_FILE.exists() else {}


@pytest.mark.parametrize("case", sorted(CASES))
def test_rollout_hash_unchanged(case):
    fn, policy = CASES[case]
    got = fn(policy)
    if os.environ.get("SUR_REGEN_HASHES") == "1":
        stored = _stored()
        stored[case] = got
        HASH_FILE.write_text(json.dumps(dict(sorted(stored.items())), indent=1) + "\n")
        return
    expected = _stored().get(case)
    assert expected is not None, f"no stored hash for {case}; see this module's docstring"
    assert got == expected, f"{case}: the rollout changed (v0 must stay bit for bit)"
