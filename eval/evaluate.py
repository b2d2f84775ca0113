"""Plan, run and assemble an evaluation: one policy on one scenario or suite.

Seeds: ``seed`` S, ``episodes`` N and ``seed_groups`` K give K groups of N episodes; group
g uses the episode seeds ``S + g * SEED_GROUP_STRIDE + k`` for k = 0..N-1 (so K = 1 is just
S..S+N-1). A group is the unit of independent repetition that the leaderboard's
"seeds x episodes" counts; every episode is an independent draw of the env's randomness
(disturbances, uncertainty, noise; the layout itself is fixed by the scenario).

A :class:`Job` runs episodes of a suite through one native vector env of at most
:data:`MAX_BATCH` sub-envs, a queue in which a finished episode's slot starts the next
one, scenarios mixed (:func:`eval.rollout.run_mixed`): a vectorised policy's step costs
about 3 ms at 10 robots and 7 ms at 100, so a full batch is far cheaper per episode than
many small ones. Scenarios with the longest time limit are queued first (the batch
drains evenly). A suite is split into several jobs only to give every worker something
to do (``min_jobs``). Jobs are independent and deterministic, so the result does not
depend on the backend, the number of workers, the batching or the completion order
(episodes are sorted by suite order, seed group and seed when assembled).
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from eval import stats
from eval.aggregate import aggregate, per_scenario
from eval.metrics import error_series
from eval.results import SCHEMA, Aggregate, Meta, ResultsFile
from eval.rollout import ENV_ID, run_mixed
from eval.suites import Suite
from policies import load_policy
from sur_gym.scenarios import load_scenario

SEED_GROUP_STRIDE = 1000
TRAJECTORY_MODES = ("none", "first", "all")
MAX_TRAJECTORY_POINTS = 300
MAX_BATCH = 128  # sub-envs per job: the policy's cost per robot-step levels off here
THREAD_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}


@dataclasses.dataclass(frozen=True)
class Job:
    """A batch of episodes of one policy: ``(scenario spec, seed, seed group)`` triples,
    all from the suite named ``suite``."""

    policy: str
    episodes: tuple[tuple[str, int, int], ...]
    suite: str = ""
    trust: bool = False
    trajectories: str = "first"  # keep: none, the episodes with seed first_seed, or all
    first_seed: int = 0
    max_points: int = MAX_TRAJECTORY_POINTS
    cost: float = 1.0  # relative expected run time (used to start long jobs first)
    env_id: str = ENV_ID
    # the scenario specs whose trajectories are kept (None: every scenario's)
    trajectory_specs: frozenset[str] | None = None
    # a job that holds all of its suite's episodes may compute the results file's
    # statistics itself, in the worker: the suite's scenario names in order, and resamples
    suite_names: tuple[str, ...] | None = None
    n_resamples: int | None = None

    @property
    def scenarios(self) -> list[str]:
        return list(dict.fromkeys(spec for spec, _, _ in self.episodes))


@dataclasses.dataclass
class JobResult:
    job: Job
    episodes: list[dict[str, Any]]
    trajectories: list[dict[str, Any]]
    scenes: dict[str, dict[str, Any]]
    wall_time_s: float
    # the statistics of a job that holds its whole suite (``job.n_resamples`` set)
    statistics: tuple[Aggregate, dict[str, Aggregate]] | None = None


def suite_order(names: Sequence[str], episodes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``episodes`` sorted as a results file holds them: by the suite's scenario order
    (``names``), seed group and seed."""
    order = {name: i for i, name in enumerate(names)}
    return sorted(episodes, key=lambda e: (order.get(e["scenario"], len(order)), e["scenario"],
                                           e["seed_group"], e["seed"]))


def episode_seeds(seed: int, episodes: int, seed_groups: int) -> list[tuple[int, ...]]:
    """The episode seeds of each seed group (see the module docstring)."""
    if episodes < 1 or seed_groups < 1:
        raise ValueError(f"episodes and seed groups must be >= 1, got {episodes}, "
                         f"{seed_groups}")
    if seed_groups > 1 and episodes > SEED_GROUP_STRIDE:
        raise ValueError(f"with several seed groups at most {SEED_GROUP_STRIDE} episodes per "
                         f"group (groups are {SEED_GROUP_STRIDE} seeds apart), got {episodes}")
    return [tuple(seed + g * SEED_GROUP_STRIDE + k for k in range(episodes))
            for g in range(seed_groups)]


def plan(policy: str, suite: Suite, episodes: int, seed: int = 0, seed_groups: int = 1,
         trust: bool = False, trajectories: str = "first", min_jobs: int = 1,
         env_id: str = ENV_ID, trajectory_scenarios: Sequence[str] | None = None,
         n_resamples: int | None = None) -> list[Job]:
    """The jobs of one policy on one suite (see the module docstring): ``min_jobs`` jobs
    (fewer if there are fewer episodes), episodes dealt round-robin, longest first;
    ``trajectory_scenarios`` (scenario names) narrows the kept trajectories to those;
    with ``n_resamples`` a single job computes the statistics in its worker."""
    if trajectories not in TRAJECTORY_MODES:
        raise ValueError(f"trajectories must be one of {TRAJECTORY_MODES}, got "
                         f"{trajectories!r}")

    groups = episode_seeds(seed, episodes, seed_groups)
    limits = {}
    for spec in suite.specs:
        scene = load_scenario(spec)
        if len(scene.robots) != 1:  # refused here, not by the env in every worker
            raise ValueError(f"scenario {scene.name!r} has {len(scene.robots)} robots; "
                             "sur-eval run and the single-robot leaderboard take "
                             "single-robot scenarios (multi-robot: docs/multi.md)")
        limits[spec] = scene.time_limit_s
    items = [(spec, s, g) for spec in sorted(suite.specs, key=lambda sp: -limits[sp])
             for g, seeds in enumerate(groups) for s in seeds]
    keep = None
    if trajectory_scenarios is not None:
        wanted = set(trajectory_scenarios)
        keep = frozenset(spec for spec, name in zip(suite.specs, suite.names) if name in wanted)
    chunks = min(len(items), max(1, min_jobs))
    whole = chunks == 1 and n_resamples is not None
    jobs = []
    for c in range(chunks):
        part = tuple(items[c::chunks])
        cost = sum(limits[spec] for spec, _, _ in part)
        jobs.append(Job(policy, part, suite.name, trust, trajectories, seed, cost=cost,
                        env_id=env_id, trajectory_specs=keep,
                        suite_names=tuple(suite.names) if whole else None,
                        n_resamples=n_resamples if whole else None))
    return jobs


def limit_threads() -> None:
    """One thread for numba and torch in a worker (2 cores, several workers)."""
    os.environ.update(THREAD_ENV)
    try:
        import numba

        # numba read its thread count from the environment when it was imported: it must
        # see the new one before its threads start, or the next function it compiles
        # (not found in its cache) refuses the change with a RuntimeError
        numba.config.reload_config()
        numba.set_num_threads(1)
    except (ImportError, ValueError):
        pass
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def trajectory_record(traj, scenario: str, seed: int, max_points: int) -> dict[str, Any]:
    """A trajectory down-sampled to at most ``max_points`` states (first and last kept),
    with its error series, rounded to 0.1 mm / 1 ms."""
    n = len(traj.time_s)
    idx = np.unique(np.linspace(0, n - 1, min(n, max_points)).round().astype(int))
    pos = np.asarray(traj.position_m, dtype=float)[idx]
    return {"scenario": scenario, "seed": seed,
            "time_s": np.round(np.asarray(traj.time_s)[idx], 3).tolist(),
            "position_m": np.round(pos, 4).tolist(),
            "error_m": np.round(error_series(traj)[idx], 4).tolist(),
            "obstacle_active": np.asarray(traj.obstacle_active, dtype=bool)[idx].tolist()}


def run_job(job: Job, worker: bool = False) -> JobResult:
    """Run one job (in this process; ``worker=True`` first limits threads to one)."""

    if worker:
        limit_threads()
    start = time.perf_counter()
    policy = load_policy(job.policy, trust=job.trust)
    if worker:
        limit_threads()  # again: loading an agent may have imported torch
    def keep(k: int) -> bool:
        spec, episode_seed, _ = job.episodes[k]
        if job.trajectory_specs is not None and spec not in job.trajectory_specs:
            return False
        return job.trajectories == "all" or (job.trajectories == "first"
                                             and episode_seed == job.first_seed)

    rows = run_mixed(policy, [(spec, s) for spec, s, _ in job.episodes], max_batch=MAX_BATCH,
                     keep_trajectory=keep, env_id=job.env_id)
    episodes, trajectories, scenes = [], [], {}
    for (_, _, group), row in zip(job.episodes, rows):
        name = row["scenario"]
        episodes.append({"scenario": name, "seed": row["seed"], "seed_group": group,
                         **row["metrics"]})
        scenes.setdefault(name, row["scene"].to_dict())
        if row["trajectory"] is not None:
            trajectories.append(trajectory_record(row["trajectory"], name, row["seed"],
                                                  job.max_points))
    statistics = None
    if job.n_resamples is not None and job.suite_names is not None:
        ordered = suite_order(job.suite_names, episodes)
        statistics = (aggregate(ordered, job.n_resamples),
                      per_scenario(ordered, job.n_resamples))
    return JobResult(job, episodes, trajectories, scenes, time.perf_counter() - start,
                     statistics)


def worker_run_job(job: Job) -> JobResult:
    """Entry point of pool and Ray workers."""
    return run_job(job, worker=True)


def assemble(policy: str, suite: Suite, results: Sequence[JobResult], meta: Meta,
             n_resamples: int = stats.N_RESAMPLES) -> ResultsFile:
    """The results file of one policy on one suite from its job results (statistics that
    a single job of the whole suite computed with the same resamples are taken as they
    are: the same episodes in the same order give the same numbers)."""
    order = {name: i for i, name in enumerate(suite.names)}
    episodes = suite_order(suite.names, [e for r in results for e in r.episodes])
    trajectories = sorted((t for r in results for t in r.trajectories),
                          key=lambda t: (order.get(t["scenario"], len(order)), t["seed"]))
    scenes: dict[str, dict] = {}
    for r in sorted(results, key=lambda r: order.get(next(iter(r.scenes), ""), 0)):
        for name, scene in r.scenes.items():
            scenes.setdefault(name, scene)
    names = list(dict.fromkeys(e["scenario"] for e in episodes))
    done = (results[0].statistics if len(results) == 1 and results[0].job.n_resamples
            == n_resamples and results[0].job.suite_names == tuple(suite.names) else None)
    summary, scenarios = done or (aggregate(episodes, n_resamples),
                                  per_scenario(episodes, n_resamples))
    return ResultsFile(schema=SCHEMA, policy=policy, scenario=suite.name, scenarios=names,
                       episodes=episodes, aggregate=summary, per_scenario=scenarios,
                       trajectories=trajectories, scenes=scenes, meta=meta)
