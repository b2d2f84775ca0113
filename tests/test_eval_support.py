"""Test policies for the eval tests, importable as ``test_eval_support:ConstantPolicy``
(pytest puts ``tests/`` on ``sys.path``; spawned pool workers inherit it, Ray workers get
it through ``PYTHONPATH``), synthetic trajectories with known metrics, and a check that
two policies act alike along one episode."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from baselines.base import Policy, register_policy
from eval.metrics import Trajectory

TEST_POLICY = "test-constant"


class ConstantPolicy(Policy):
    """Half surge, no yaw or pitch: straight ahead (into table3's post, a quick episode)."""

    name = TEST_POLICY

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = self.check_obs(obs)
        out = np.zeros((len(obs), 3))
        out[:, 0] = 0.5
        return out


register_policy(TEST_POLICY, ConstantPolicy)


class FailingPolicy(ConstantPolicy):
    """Raises on its first action (for error reporting from workers)."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        raise RuntimeError("policy exploded")


def synthetic_trajectory(positions, waypoints, commands=None, active=None, clearance=None,
                         dt=0.1, collision_at=None, reached=False) -> Trajectory:
    """A Trajectory from arrays: positions [T + 1, 3], commands [T, 3] (default zeros)."""
    positions = np.asarray(positions, dtype=float)
    n = len(positions)
    active = np.zeros(n, bool) if active is None else np.asarray(active, bool)
    clearance = np.ones(n) if clearance is None else np.asarray(clearance, float)
    commands = np.zeros((n - 1, 3)) if commands is None else np.asarray(commands, float)
    scene = SimpleNamespace(robots=[SimpleNamespace(path_m=[list(w) for w in waypoints])])

    def info(k):
        return {"time_s": k * dt, "position": positions[k], "obstacle_active": active[k],
                "min_clearance_m": clearance[k], "collision": k == collision_at,
                "reached": bool(reached and k == n - 1)}

    traj = Trajectory.start(scene, info(0))
    for k in range(1, n):
        traj.record(commands[k - 1], info(k))
    return traj


def test_constant_policy_acts_on_a_batch():
    policy = ConstantPolicy()
    actions = policy.act(np.zeros((4, policy.obs_dim)))
    assert actions.shape == (4, 3)
    np.testing.assert_array_equal(actions[:, 0], 0.5)


def synthetic_results(policy: str, scenarios=("table3",), episodes: int = 4,
                      offset: float = 0.0, seed: int = 0, suite: str = "synthetic"):
    """A ResultsFile without running the simulator: each episode follows the scenario's
    path (40 points evenly spaced along it) with a sideways bump (``0.05 + offset`` m,
    more per seed), trajectories included."""
    from eval.evaluate import Job, JobResult, assemble, trajectory_record
    from eval.meta import collect
    from eval.suites import Suite
    from sur_gym.scenarios import load_scenario

    results = []
    for name in scenarios:
        scene = load_scenario(name)
        wps = scene.path_array(0)
        s = np.linspace(0.0, 1.0, 40)
        # along the path by arc length (a U-shaped path is followed, not cut across)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(wps, axis=0), axis=1))])
        line = np.stack([np.interp(s * arc[-1], arc, wps[:, i]) for i in range(3)], axis=1)
        rows, trajs = [], []
        for k in range(episodes):
            pos = line.copy()
            bump = (0.05 + offset + 0.01 * k) * np.sin(np.pi * s)
            pos[:, 1] += bump
            active = np.abs(s - 0.5) < 0.2
            traj = synthetic_trajectory(pos, [tuple(w) for w in wps],
                                        commands=np.full((39, 3), 0.3 + 0.01 * k),
                                        active=active, clearance=0.2 - bump,
                                        dt=0.4 + 0.01 * k, reached=k != episodes - 1)
            from eval.metrics import episode_metrics

            rows.append({"scenario": scene.name, "seed": seed + k, "seed_group": 0,
                         **episode_metrics(traj)})
            if k == 0:
                trajs.append(trajectory_record(traj, scene.name, seed + k, 100))
        job = Job(policy, tuple((name, s, 0) for s in range(seed, seed + episodes)), suite)
        results.append(JobResult(job, rows, trajs, {scene.name: scene.to_dict()}, 0.1))
    names = tuple(load_scenario(n).name for n in scenarios)
    return assemble(policy, Suite(suite, tuple(scenarios), names), results,
                    collect({"synthetic": True}), n_resamples=200)


def synthetic_leaderboard(policies=("smc-apf", "test-agent"), agents=("test-agent",),
                          suites=None, offsets=None):
    """A tiny Leaderboard: by default two suites of one scenario each, synthetic episodes
    (the i-th policy's bump ``0.03 * i`` m larger, or ``offsets[policy]``)."""
    from eval.meta import collect
    from eval.results import Leaderboard

    suites = suites or {"paper": ["table3"], "procedural-easy": ["procedural-easy@7005"]}
    offsets = offsets or {p: 0.03 * i for i, p in enumerate(policies)}
    results = [synthetic_results(p, tuple(names), episodes=4, offset=offsets[p], suite=suite)
               for p in policies for suite, names in suites.items()]
    return Leaderboard(protocol={"name": "synthetic", "seed_groups": 1, "episodes": 4,
                                 "seed": 0, "group_seeds": [0], "n_resamples": 200,
                                 "agents": list(agents)},
                       suites=suites, policies=list(policies), agents_note="synthetic agents",
                       results=results, meta=collect({"workers": 1, "backend": "local"},
                                                     wall_time_s=1.0))


def assert_act_alike(a: Policy, b: Policy, env_id: str, steps: int,
                     scenario: str = "table3") -> None:
    """``a`` and ``b`` give the same actions (to 1e-5) along ``steps`` steps of one episode
    (seed 0) that ``a`` drives."""
    import gymnasium as gym

    env = gym.make(env_id, scenario=scenario)
    obs, _ = env.reset(seed=0)
    a.reset(obs[None])
    b.reset(obs[None])
    for _ in range(steps):
        action = a.act(obs[None])
        np.testing.assert_allclose(action, b.act(obs[None]), atol=1e-5)
        obs, *_ = env.step(action[0])

