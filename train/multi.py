"""Multi-robot training, evaluation and throughput (docs/multi.md).

* :class:`MultiSURVecEnv` - a Stable-Baselines3 ``VecEnv`` in which every robot of every
  world is one sub-env: ``n_worlds`` worlds of one multi-robot scenario (or procedural
  source) in one :class:`sur_gym.world.World` (one group of contiguous robots per
  world), so one kernel call steps every robot of every world.
* :func:`train_multi` - shared-parameter PPO (one policy drives every robot) with the
  single-robot pipeline's hyperparameters (``train/hyperparams/ppo.yml``) and export
  format (``train.agents.export_agent``).
* :func:`evaluate_multi` - any :class:`baselines.base.Policy` (or its name) on every
  robot of a scenario, one episode per seed: per-agent metrics from
  :func:`eval.metrics.episode_metrics`, the minimum inter-robot separation and the
  inter-robot collision count.
* :func:`benchmark_multi` - agent-steps per second of the PettingZoo parallel env and of
  the adapter, for ``sur-bench``.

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
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env import VecEnv

from sur_gym.envs.multi_v0_env import MultiRobotCore, agent_names
from sur_gym.envs.sur_obstacles_v0 import ACTION_SIZE, check_actions, observation_space

DEFAULT_TRAIN_SCENARIO = "procedural-multi-medium"
MULTI_ENV_ID = "sur_multi_v0"  # a block of this id in a hyperparameter file wins


class MultiSURVecEnv(VecEnv):
    """SB3 ``VecEnv``: sub-env ``w * n_robots + j`` is robot ``j`` of world ``w`` (see
    the module docstring for robots that leave early). ``seed(s)`` then ``reset()``
    seeds world ``w`` with ``s + w * n_robots`` (the seed of its first robot's sub-env),
    which gives the episode of ``parallel_env().reset(seed=s + w * n_robots)``."""

    def __init__(self, n_worlds: int, scenario: Any = DEFAULT_TRAIN_SCENARIO,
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


# ----- training ------------------------------------------------------------------------------
def _multi_config(hyperparams: str | Path | None):
    from train.config import ConfigError, load_config

    try:
        return load_config("ppo", hyperparams, env_id=MULTI_ENV_ID)
    except ConfigError as err:
        if f"no block for env id {MULTI_ENV_ID!r}" not in str(err):
            raise
        return load_config("ppo", hyperparams)  # the single-robot block


def train_multi(seed: int, timesteps: int | None, out_dir: str | Path,
                scenario: Any = DEFAULT_TRAIN_SCENARIO, n_worlds: int | None = None,
                hyperparams: str | Path | None = None, torch_threads: int = 1,
                progress_bar: bool = False, checkpoint_freq: int = 50_000,
                env_kwargs: dict[str, Any] | None = None,
                init_from: str | Path | None = None) -> dict[str, Any]:
    """Shared-parameter PPO on every robot of ``scenario``; writes
    ``<out_dir>/ppo_multi/seed<seed>/`` (TensorBoard logs, checkpoints,
    ``final_model.zip``, ``vecnormalize.pkl``, ``export/`` and ``run.json``) and returns
    the run summary.

    Hyperparameters: the ``sur_multi_v0`` block of ``hyperparams`` (default
    ``train/hyperparams/ppo.yml``) if it has one, else its ``SUR-Obstacles-v0`` block;
    ``n_envs`` there is the number of robots trained at once, so ``n_worlds`` defaults
    to ``ceil(n_envs / n_robots)``. ``frame_stack`` and ``env_kwargs`` mean what they
    mean for ``sur-train`` (``train.cli.wrap_vec_env``: ``VecFrameStack`` after
    ``VecNormalize``; ``env_kwargs`` for the training env only); the ``env_kwargs``
    argument is merged over the file's. ``timesteps`` counts sub-env steps (parked ones
    included; ``run.json`` gives the parked share). ``init_from`` (an exported agent
    folder or a shipped name, e.g. ``ppo``) warm-starts the network and the observation
    statistics (:func:`train.agents.warm_start`)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback

    from train.agents import export_agent, warm_start
    from train.cli import _configure_threads, _git_commit, wrap_vec_env

    user_numba = "NUMBA_NUM_THREADS" in os.environ
    _configure_threads(torch_threads)
    if not user_numba:  # sur_gym (so numba) is already imported: set it, as train.cli intends
        import numba

        numba.set_num_threads(1)
    cfg = _multi_config(hyperparams)
    unsupported = [name for name, on in (("action_repeat", cfg.action_repeat > 1),
                                         ("echo_memory", cfg.echo_memory > 0),
                                         ("pretrain", cfg.pretrain is not None),
                                         ("residual", cfg.residual is not None)) if on]
    if unsupported:
        from train.config import ConfigError

        raise ConfigError(f"{', '.join(unsupported)} not supported by shared-parameter "
                          "(--multi) training")
    total = int(timesteps or cfg.n_timesteps)
    train_kwargs = {**cfg.env_kwargs, **(env_kwargs or {})}
    n_robots = MultiRobotCore(1, scenario, **train_kwargs).n_robots
    n_worlds = int(n_worlds or max(1, math.ceil(cfg.n_envs / n_robots)))
    run_dir = Path(out_dir) / "ppo_multi" / f"seed{seed}"
    run_dir.mkdir(parents=True, exist_ok=True)
    raw = MultiSURVecEnv(n_worlds, scenario, **train_kwargs)
    raw.seed(seed)
    env, normalized = wrap_vec_env(raw, cfg)
    model = PPO(cfg.policy, env, seed=seed, verbose=0, device="cpu",
                tensorboard_log=str(run_dir / "tb"), **cfg.hyperparams)
    warm = warm_start(model, normalized, init_from) if init_from is not None else None
    callback = CheckpointCallback(save_freq=max(checkpoint_freq // raw.num_envs, 1),
                                  save_path=str(run_dir / "checkpoints"), name_prefix="model",
                                  save_vecnormalize=True)
    started = time.time()
    model.learn(total_timesteps=total, callback=callback, progress_bar=progress_bar,
                tb_log_name="run")
    wall = time.time() - started
    model.save(run_dir / "final_model.zip")
    normalized.save(str(run_dir / "vecnormalize.pkl"))
    scenario_name = raw.core.source.name
    summary = {
        "algo": "ppo", "multi_robot": True, "shared_parameters": True, "seed": seed,
        "scenario": scenario_name, "n_robots": n_robots, "n_worlds": n_worlds,
        "frame_stack": cfg.frame_stack, "env_kwargs": train_kwargs, "warm_start": warm,
        "timesteps": int(model.num_timesteps), "parked_fraction": round(raw.parked_fraction, 4),
        "wall_time_s": round(wall, 1),
        "hyperparams_file": str(hyperparams or "train/hyperparams/ppo.yml"),
        "config": cfg.model_dump(), "commit": _git_commit(), "run_dir": str(run_dir),
    }
    export_agent(model, normalized, run_dir / "export", {
        "name": "ppo-multi", "version": "0", "seed": seed, "timesteps": int(model.num_timesteps),
        "train_wall_time_s": round(wall, 1), "commit": summary["commit"],
        "frame_stack": cfg.frame_stack,
        "multi_robot": {"scenario": scenario_name, "n_robots": n_robots, "n_worlds": n_worlds,
                        "shared_parameters": True, "env_kwargs": train_kwargs,
                        "warm_start": warm},
        "hyperparams": cfg.model_dump()})
    (run_dir / "run.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    env.close()
    return summary


# ----- evaluation ----------------------------------------------------------------------------
def _resolve_policy(policy_or_name: Any):
    from eval.policies import as_policy, load_policy

    if isinstance(policy_or_name, str):
        return load_policy(policy_or_name)
    return as_policy(policy_or_name, getattr(policy_or_name, "name", "policy"))


def evaluate_multi(policy_or_name: Any, scenario: Any, seeds: Sequence[int],
                   env_kwargs: dict[str, Any] | None = None,
                   max_worlds: int = 64) -> list[dict[str, Any]]:
    """One episode per seed of ``policy_or_name`` (a Policy, a model with ``predict``,
    or a name/path for :func:`eval.policies.load_policy`) on every robot of
    ``scenario``. Episode ``k`` is the episode of ``parallel_env(scenario).reset(
    seed=seeds[k])``; the policy sees a batch of all robots of all worlds (rows of robots
    that left are frozen and their actions ignored).

    Each result: ``scenario``, ``seed``, ``agents`` (agent -> the
    :func:`eval.metrics.episode_metrics` dict plus ``robot_collision``),
    ``min_separation_m`` (smallest hull-surface to hull-surface distance between any two
    robots during the episode), ``inter_robot_collisions`` (robot pairs that touched),
    ``all_success``, and the per-agent ``trajectories`` (:class:`eval.metrics.Trajectory`)
    and the ``scene``."""
    return evaluate_multi_episodes(policy_or_name, [(scenario, s) for s in seeds],
                                   env_kwargs, max_worlds)


def evaluate_multi_episodes(policy_or_name: Any, episodes: Sequence[tuple[Any, int]],
                            env_kwargs: dict[str, Any] | None = None, max_worlds: int = 64,
                            trajectories: bool = True) -> list[dict[str, Any]]:
    """:func:`evaluate_multi` for a list of ``(scenario, seed)`` episodes, scenarios
    mixed: episodes of scenarios with the same robot count run as worlds of one
    ``World`` (at most ``max_worlds`` at a time), so a suite of layouts costs one batch,
    not one per layout. Each episode is still the parallel env's episode for its
    scenario and seed (the result does not depend on the batching for a policy that acts
    on each robot independently, the rule of :class:`baselines.base.Policy`). Results
    come in the order of ``episodes``; ``trajectories=False`` leaves out the
    trajectories and the scene (the metrics are computed from them either way)."""
    from eval.rollout import with_sources
    from sur_gym.scenarios import robots_per_episode

    policy = _resolve_policy(policy_or_name)
    items = with_sources(episodes)
    groups: dict[int, list[int]] = {}
    for k, (source, _) in enumerate(items):
        groups.setdefault(robots_per_episode(source), []).append(k)
    results: list[dict[str, Any] | None] = [None] * len(items)
    for indices in groups.values():
        for start in range(0, len(indices), max_worlds):
            chunk = indices[start:start + max_worlds]
            runs = _run_worlds(policy, [items[k] for k in chunk], env_kwargs or {},
                               trajectories)
            for k, r in zip(chunk, runs):
                results[k] = r
    return results  # type: ignore[return-value]


def _run_worlds(policy, items: Sequence[tuple[Any, int]], env_kwargs: dict[str, Any],
                trajectories: bool) -> list[dict[str, Any]]:
    """One episode per ``(source, seed)`` of ``items`` (same robot count), world ``w``
    the episode of ``items[w]``, all in one ``World``."""
    from eval.metrics import Trajectory, episode_metrics

    core = MultiRobotCore(len(items), items[0][0], **env_kwargs)
    n, n_robots, world = core.n, core.n_robots, core.world
    names = agent_names(n_robots)
    for w, (source, seed) in enumerate(items):
        core.set_source(source)
        core.load(w, seeding.np_random(seed)[0], observe=False)
    world.observe_new(np.ones(n, dtype=np.bool_))
    core.update_separation()
    infos = [core.info(i) for i in range(n)]
    scenes = [core.scenarios[i // n_robots] for i in range(n)]
    trajs = [Trajectory.start(scenes[i], infos[i], robot=i % n_robots) for i in range(n)]
    robot_hit = np.zeros(n, dtype=bool)
    for i, info in enumerate(infos):
        info["robot_index"] = i % n_robots
    policy.reset(world.obs.copy(), infos, scenes)
    min_sep = core.separation.reshape(len(items), n_robots).min(axis=1)
    pairs: list[set[tuple[int, int]]] = [set() for _ in items]
    _touching_pairs(core, pairs)
    while core.live.any():
        live = core.live.copy()
        actions = np.asarray(policy.act(world.obs.copy()), dtype=np.float64)
        if actions.shape != (n, ACTION_SIZE):
            raise ValueError(f"policy {getattr(policy, 'name', policy)!r} returned actions "
                             f"of shape {actions.shape}, expected {(n, ACTION_SIZE)}")
        actions = np.where(live[:, None], actions, 0.0)
        _, terminated, truncated = core.step(actions)
        for i in np.flatnonzero(live):
            info = core.info(int(i))
            trajs[i].record(actions[i], info)
            robot_hit[i] |= info["robot_collision"]
        min_sep = np.minimum(min_sep, core.separation.reshape(len(items), n_robots).min(1))
        if (world.collision & live).any():
            _touching_pairs(core, pairs)
        core.live &= ~(live & (terminated | truncated))
    results = []
    for w, (_, seed) in enumerate(items):
        agents, agent_trajs = {}, {}
        for j, name in enumerate(names):
            i = w * n_robots + j
            agents[name] = {**episode_metrics(trajs[i]), "robot_collision": bool(robot_hit[i])}
            agent_trajs[name] = trajs[i]
        result = {
            "scenario": core.scenarios[w].name, "seed": seed, "agents": agents,
            "min_separation_m": float(min_sep[w]),
            "inter_robot_collisions": len(pairs[w]),
            "all_success": all(a["success"] for a in agents.values()),
        }
        if trajectories:
            result.update(trajectories=agent_trajs, scene=core.scenarios[w])
        results.append(result)
    return results


def _touching_pairs(core: MultiRobotCore, pairs: list[set[tuple[int, int]]]) -> None:
    """Add the robot pairs of each world whose hulls touch now."""
    pos = core.world.state[:, 0:3].reshape(core.n_worlds, core.n_robots, 3)
    touch = 2.0 * core.hull_radius_m
    for w in range(core.n_worlds):
        d = np.linalg.norm(pos[w][:, None] - pos[w][None], axis=2)
        for a, b in zip(*np.nonzero(np.triu(d < touch, k=1))):
            pairs[w].add((int(a), int(b)))


def summarize_multi(results: Sequence[dict[str, Any]], by: Any = None,
                    n_resamples: int | None = None) -> dict[str, Any]:
    """Per scenario (or per ``by(result)``, e.g. one name for a whole suite): per-agent
    success rates (``agent_success_rate``: agent -> rate; ``success_rate`` over every
    agent-episode, its 95 % Wilson interval in ``aggregate.success_ci95``), every robot's
    success (``all_success_rate`` with its Wilson interval ``all_success_ci95``), the
    separation and the inter-robot collisions, and the aggregate of the per-agent metrics
    (:func:`eval.aggregate.aggregate`, one episode per agent, stratified by scenario)."""
    from eval import stats
    from eval.aggregate import aggregate

    key = by or (lambda r: r["scenario"])
    resamples = stats.N_RESAMPLES if n_resamples is None else n_resamples
    out: dict[str, Any] = {}
    for name in dict.fromkeys(key(r) for r in results):
        rs = [r for r in results if key(r) == name]
        agent_names_ = list(dict.fromkeys(a for r in rs for a in r["agents"]))
        per_agent = {a: float(np.mean([r["agents"][a]["success"] for r in rs
                                       if a in r["agents"]])) for a in agent_names_}
        flat = [{**m, "scenario": r["scenario"]} for r in rs for m in r["agents"].values()]
        seps = np.array([r["min_separation_m"] for r in rs])
        wins = int(sum(bool(r["all_success"]) for r in rs))
        out[name] = {
            "episodes": len(rs),
            "agent_episodes": len(flat),
            "agent_success_rate": per_agent,
            "success_rate": float(np.mean([m["success"] for m in flat])),
            "all_success_rate": wins / len(rs),
            "all_success_ci95": stats.wilson_interval(wins, len(rs)),
            "min_separation_m": {"mean": float(seps.mean()), "min": float(seps.min())},
            "inter_robot_collisions": int(sum(r["inter_robot_collisions"] for r in rs)),
            "robot_collision_rate": float(np.mean([m["robot_collision"] for m in flat])),
            "aggregate": aggregate(flat, resamples),
        }
    return out


# ----- throughput ----------------------------------------------------------------------------
def _pettingzoo_rate(env, seconds: float, seed: int) -> float:
    rng = np.random.default_rng(seed)
    table = rng.uniform(-1.0, 1.0, size=(256, len(env.possible_agents), ACTION_SIZE)).astype(
        np.float32)
    index = {a: j for j, a in enumerate(env.possible_agents)}
    env.reset(seed=seed)
    steps, k, start = 0, 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        row = table[k % len(table)]
        n_live = len(env.agents)
        env.step({a: row[index[a]] for a in env.agents})
        steps += n_live
        k += 1
        if not env.agents:
            env.reset()
    return steps / (time.perf_counter() - start)


def _vec_rate(venv, seconds: float, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    table = rng.uniform(-1.0, 1.0, size=(64, venv.num_envs, ACTION_SIZE)).astype(np.float32)
    venv.seed(seed)
    venv.reset()
    steps, k, live0 = 0, 0, venv.live_steps
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        venv.step(table[k % len(table)])
        steps += venv.num_envs
        k += 1
    wall = time.perf_counter() - start
    return steps / wall, (venv.live_steps - live0) / wall


def benchmark_multi(seconds: float = 2.0, scenario: Any = "multi_swap4", n_worlds: int = 64,
                    seed: int = 0, supersuit: bool = False) -> dict[str, float]:
    """Throughput with random actions (drawn before the clock starts), resets included:

    - ``parallel_env_agent_steps_per_s``: live agent-steps/s of one
      ``multi_v0.parallel_env`` (a dict in, five dicts out per step);
    - ``vec_env_steps_per_s``: sub-env steps/s of :class:`MultiSURVecEnv` with
      ``n_worlds`` worlds (what SB3 consumes), and ``vec_env_live_agent_steps_per_s``
      the live robots' share of it;
    - with ``supersuit=True`` and SuperSuit installed,
      ``supersuit_vec_env_steps_per_s``: the same parallel env through SuperSuit's
      ``black_death_v3`` + ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``
      (``n_worlds`` copies, in-process).
    """
    from sur_gym.envs.multi_v0_env import SURMultiParallelEnv

    par = SURMultiParallelEnv(scenario=scenario)
    _pettingzoo_rate(par, min(0.2, seconds), seed)  # warm-up (numba, caches)
    out = {"parallel_env_agent_steps_per_s": _pettingzoo_rate(par, seconds, seed)}
    venv = MultiSURVecEnv(n_worlds, scenario)
    _vec_rate(venv, min(0.2, seconds), seed)
    rate, live = _vec_rate(venv, seconds, seed)
    out["vec_env_steps_per_s"] = rate
    out["vec_env_live_agent_steps_per_s"] = live
    if supersuit:
        try:
            import supersuit as ss
        except ImportError:
            out["supersuit_vec_env_steps_per_s"] = math.nan
        else:
            base = ss.black_death_v3(SURMultiParallelEnv(scenario=scenario))
            vec = ss.pettingzoo_env_to_vec_env_v1(base)
            vec = ss.concat_vec_envs_v1(vec, n_worlds, num_cpus=0,
                                        base_class="stable_baselines3")
            n_sub = vec.num_envs
            table = np.random.default_rng(seed).uniform(
                -1.0, 1.0, size=(64, n_sub, ACTION_SIZE)).astype(np.float32)
            vec.venv.reset(seed=seed)  # SuperSuit 3.11's SB3 wrapper cannot seed()
            steps, k, start = 0, 0, time.perf_counter()
            while time.perf_counter() - start < seconds:
                vec.step(table[k % len(table)])
                steps += n_sub
                k += 1
            out["supersuit_vec_env_steps_per_s"] = steps / (time.perf_counter() - start)
            vec.close()
    return out


__all__ = ["MultiSURVecEnv", "benchmark_multi", "evaluate_multi", "evaluate_multi_episodes",
           "summarize_multi", "train_multi"]
