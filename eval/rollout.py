"""Run a policy on episodes, batched on the native vector env.

Episode ``k`` of a batch is sub-env ``k`` reset with ``seed = seeds[k]`` (the vector env
gives sub-env ``i`` the seed ``seed + i``, so we pass the explicit list). The batch steps
until every episode has ended; a finished sub-env's later outputs are ignored.

:func:`run_episodes` runs one scenario; :func:`run_mixed` runs (scenario, seed) pairs of
any scenarios as a queue over at most ``max_batch`` sub-envs (*slots*): when an episode
ends, its slot starts the next pending one, with ``reset(seed=..., options={"scenario":
..., "reset_mask": ...})`` on the env and ``policy.reset(..., mask=...)`` on the policy,
so the batch stays full until the queue runs dry. Every episode is still the one a single
env gives for its scenario and seed (the vector env re-seeds a sub-env it resets; the
policy starts the robot afresh). This matters because a vectorised policy's step costs
about 3 ms at 10 robots and 7 ms at 100: many small batches, or a batch that keeps
stepping robots that have finished, spend most of their time in that fixed cost.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import sur_gym  # noqa: F401  (registers the ids)
from eval.metrics import Trajectory, episode_metrics
from sur_gym.registration import LATEST_ENV_ID
from sur_gym.scenarios import scenario_source

ENV_ID = LATEST_ENV_ID  # episode metrics do not depend on the reward, returns would
_STEP_KEYS = ("time_s", "position", "obstacle_active", "min_clearance_m", "collision",
              "reached")


def _row(infos: dict[str, Any], i: int) -> dict[str, Any]:
    return {k: infos[k][i] for k in _STEP_KEYS}


def run_episodes(policy, scenario: Any, seeds: Sequence[int], env_kwargs: dict | None = None,
                 max_batch: int = 256, env_id: str = ENV_ID) -> list[dict[str, Any]]:
    """Episodes of ``policy`` on ``scenario`` (name, path, object or procedural spec), one
    per seed. Returns, per episode: seed, scenario name, metrics and the trajectory."""
    return run_mixed(policy, [(scenario, s) for s in seeds], env_kwargs, max_batch,
                     env_id=env_id)


def run_mixed(policy, episodes: Sequence[tuple[Any, int]], env_kwargs: dict | None = None,
              max_batch: int = 256, keep_trajectory: Callable[[int], bool] | None = None,
              env_id: str = ENV_ID) -> list[dict[str, Any]]:
    """Episodes of ``policy``, one per ``(scenario, seed)`` pair, at most ``max_batch`` at
    a time on one vector env (see the module docstring); results in the input order, as
    :func:`run_episodes` gives them. ``keep_trajectory(k)`` false drops episode k's
    trajectory (``None`` in its result) as soon as its metrics are computed, so that long
    queues hold only the running episodes in memory (default: keep all)."""
    pairs = [(scenario, int(seed)) for scenario, seed in episodes]
    if not pairs:
        return []
    return _Queue(policy, pairs, min(max_batch, len(pairs)), env_kwargs or {},
                  keep_trajectory, env_id).run()


def _scenario_key(scenario: Any) -> Any:
    return scenario if isinstance(scenario, str) else id(scenario)


def with_sources(episodes: Sequence[tuple[Any, int]]) -> list[tuple[Any, int]]:
    """``(scenario, seed)`` pairs with each scenario (name, path, object or procedural
    spec) parsed and validated once into a source that every reset reuses (a file costs
    about 20 ms)."""
    sources: dict[Any, Any] = {}
    out = []
    for scenario, seed in episodes:
        key = _scenario_key(scenario)
        if key not in sources:
            sources[key] = scenario_source(scenario)
        out.append((sources[key], int(seed)))
    return out


class _StepLog:
    """The running episode of every slot as arrays [slots, steps, ...]: one write per
    field and step for the whole batch, not a Python call per robot and step (which cost
    a cheap policy more than the policy itself)."""

    def __init__(self, n: int, capacity: int = 512):
        self.steps = np.zeros(n, dtype=int)  # steps recorded per slot (states: steps + 1)
        self.time_s = np.zeros((n, capacity))
        self.position_m = np.zeros((n, capacity, 3))
        self.obstacle_active = np.zeros((n, capacity), dtype=bool)
        self.min_clearance_m = np.zeros((n, capacity))
        self.command = np.zeros((n, capacity, 3))
        self.collision = np.zeros(n, dtype=bool)
        self.reached = np.zeros(n, dtype=bool)

    def _grow(self) -> None:
        for name in ("time_s", "position_m", "obstacle_active", "min_clearance_m", "command"):
            old = getattr(self, name)
            setattr(self, name, np.concatenate([old, np.zeros_like(old)], axis=1))

    def _state(self, slots: np.ndarray, at: np.ndarray, infos: dict[str, Any]) -> None:
        self.time_s[slots, at] = infos["time_s"][slots]
        self.position_m[slots, at] = infos["position"][slots]
        self.obstacle_active[slots, at] = infos["obstacle_active"][slots]
        self.min_clearance_m[slots, at] = infos["min_clearance_m"][slots]

    def start(self, slots: np.ndarray, infos: dict[str, Any]) -> None:
        self.steps[slots] = 0
        self.collision[slots] = self.reached[slots] = False
        self._state(slots, np.zeros(len(slots), dtype=int), infos)

    def record(self, slots: np.ndarray, actions: np.ndarray, infos: dict[str, Any]) -> None:
        """One step of the robots in ``slots``: the command sent and the info returned."""
        at = self.steps[slots]
        while at.max(initial=0) + 1 >= self.time_s.shape[1]:
            self._grow()
        self.command[slots, at] = np.clip(actions[slots], -1.0, 1.0)
        self._state(slots, at + 1, infos)
        self.steps[slots] = at + 1
        self.collision[slots] |= np.asarray(infos["collision"], dtype=bool)[slots]
        self.reached[slots] |= np.asarray(infos["reached"], dtype=bool)[slots]

    def trajectory(self, slot: int, scene: Any) -> Trajectory:
        n = int(self.steps[slot]) + 1
        return Trajectory.from_arrays(
            scene, time_s=self.time_s[slot, :n].copy(),
            position_m=self.position_m[slot, :n].copy(),
            command=self.command[slot, :n - 1].copy(),
            obstacle_active=self.obstacle_active[slot, :n].copy(),
            min_clearance_m=self.min_clearance_m[slot, :n].copy(),
            collision=bool(self.collision[slot]), reached=bool(self.reached[slot]))


class _Queue:
    """Episodes ``pairs`` run through ``n`` slots of one vector env."""

    def __init__(self, policy, pairs, n: int, env_kwargs: dict, keep_trajectory=None,
                 env_id: str = ENV_ID):
        self.keep = keep_trajectory or (lambda k: True)
        pairs = with_sources(pairs)
        self.policy, self.pairs, self.n = policy, pairs, n
        self.venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                                 scenario=pairs[0][0], **env_kwargs)
        self.pending = deque(range(len(pairs)))
        self.slot_episode = np.full(n, -1)  # episode index per slot, -1 when idle
        self.log = _StepLog(n)
        self.scenes: list[Any] = [None] * len(pairs)
        self.results: list[dict[str, Any] | None] = [None] * len(pairs)

    def _start(self, slots: np.ndarray, initial: bool):
        """Start the next pending episodes in ``slots``: one masked reset per scenario
        (``initial``: first a plain reset of every slot, which loads the env's own
        scenario, the one of the first episode). Returns obs, infos and the scenes."""
        seeds: list[int | None] = [None] * self.n
        groups: dict[Any, tuple[Any, list[int]]] = {}
        for i in slots:
            k = self.pending.popleft()
            self.slot_episode[i] = k
            scenario, seeds[i] = self.pairs[k]
            groups.setdefault(_scenario_key(scenario), (scenario, []))[1].append(int(i))
        loaded = None
        if initial:
            obs, infos = self.venv.reset(seed=seeds)
            loaded = _scenario_key(self.pairs[0][0])
        for key, (scenario, members) in groups.items():
            if key == loaded:
                continue
            mask = np.zeros(self.n, dtype=bool)
            mask[members] = True
            obs, infos = self.venv.reset(seed=seeds,
                                         options={"scenario": scenario, "reset_mask": mask})
        scenes = list(self.venv.unwrapped.world.scenarios)
        for i in slots:
            self.scenes[self.slot_episode[i]] = scenes[i]
        self.log.start(np.asarray(slots), infos)
        return obs, infos, scenes

    def _finish(self, i: int) -> None:
        k = int(self.slot_episode[i])
        traj = self.log.trajectory(i, self.scenes[k])
        self.results[k] = {"scenario": self.scenes[k].name, "seed": self.pairs[k][1],
                           "metrics": episode_metrics(traj),
                           "trajectory": traj if self.keep(k) else None,
                           "scene": self.scenes[k]}
        self.slot_episode[i] = -1

    def run(self) -> list[dict[str, Any]]:
        all_slots = np.arange(self.n)
        try:
            obs, infos, scenes = self._start(all_slots, initial=True)
            self.policy.reset(obs, [_row(infos, i) for i in all_slots], scenes)
            while (self.slot_episode >= 0).any():
                active = self.slot_episode >= 0
                actions = np.asarray(self.policy.act(obs), dtype=np.float64)
                obs, _, terminated, truncated, infos = self.venv.step(actions)
                self.log.record(np.flatnonzero(active), actions, infos)
                ended = np.flatnonzero(active & (terminated | truncated))
                for i in ended:
                    self._finish(int(i))
                refill = ended[:len(self.pending)]
                if len(refill):
                    obs, infos, scenes = self._start(refill, initial=False)
                    mask = np.zeros(self.n, dtype=bool)
                    mask[refill] = True
                    self.policy.reset(obs, [_row(infos, i) for i in all_slots], scenes, mask)
        finally:
            self.venv.close()
        return self.results
