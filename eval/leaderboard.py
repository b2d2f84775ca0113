"""``sur-eval leaderboard``: every baseline and shipped agent on the standard suites.

Protocols (per scenario of every suite):
- ``reduced`` (default): 2 seed groups x 5 episodes (episode seeds 0..4 and 1000..1004);
  a few minutes on 2 cores;
- ``full`` (``--full``): 5 seed groups x 10 episodes (0..9, 1000..1009, ..., 4000..4009).

A (policy, suite) is one job (a queue of its episodes through up to 128 sub-envs); all
jobs of the leaderboard share one pool (longest first), then are assembled into one results file
per (policy, suite) and into a :class:`eval.results.Leaderboard`, from which
:mod:`eval.report` writes the Markdown, JSON and HTML files.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

from eval import meta, stats
from eval.backends import execute
from eval.evaluate import SEED_GROUP_STRIDE, JobResult, assemble, plan
from eval.policies import agents_status, discover_baselines, load_policy, shipped_agents
from eval.results import LEADERBOARD_SCHEMA, Leaderboard
from eval.suites import STANDARD_SUITES, load_suite


@dataclasses.dataclass(frozen=True)
class Protocol:
    name: str
    seed_groups: int
    episodes: int
    seed: int = 0


PROTOCOLS = {"reduced": Protocol("reduced", 2, 5), "full": Protocol("full", 5, 10)}


def default_policies() -> tuple[list[str], list[str]]:
    """(baselines, shipped agents) known in this checkout."""
    return discover_baselines(), shipped_agents()


def run_leaderboard(protocol: Protocol, policies: Sequence[str] | None = None,
                    suites: Sequence[str] = STANDARD_SUITES, workers: int = 2,
                    backend: str = "process", address: str | None = None,
                    progress: bool = True, n_resamples: int = stats.N_RESAMPLES,
                    settings: dict[str, Any] | None = None) -> Leaderboard:
    """Evaluate ``policies`` (default: every baseline and shipped agent) on ``suites``."""
    start = time.perf_counter()
    baselines, agents = default_policies()
    chosen = list(policies) if policies else [*baselines, *agents]
    if not chosen:
        raise ValueError("no policies to evaluate: no baseline is registered and no agent "
                         "is shipped")
    for name in chosen:  # fail fast, before any worker starts
        load_policy(name)
    loaded = {name: load_suite(name) for name in suites}
    jobs = [job for p in chosen for s in loaded.values()
            for job in plan(p, s, protocol.episodes, protocol.seed, protocol.seed_groups)]
    by_key: dict[tuple[str, str], list[JobResult]] = {}
    for result in execute(jobs, backend, workers, address, progress, desc="leaderboard"):
        by_key.setdefault((result.job.policy, result.job.suite), []).append(result)
    wall = time.perf_counter() - start
    run_settings = {**(settings or {}), "protocol": protocol.name, "workers": workers,
                    "backend": backend, "n_resamples": n_resamples,
                    "command": meta.command_line()}
    lb_meta = meta.collect(run_settings, wall_time_s=wall)
    results = []
    for p in chosen:
        for s in loaded.values():
            own = lb_meta.model_copy(update={"settings": {**run_settings, "policy": p,
                                                          "suite": s.name}})
            results.append(assemble(p, s, by_key.get((p, s.name), []), own, n_resamples))
    group_seeds = [protocol.seed + g * SEED_GROUP_STRIDE for g in range(protocol.seed_groups)]
    return Leaderboard(
        schema=LEADERBOARD_SCHEMA,
        protocol={**dataclasses.asdict(protocol), "group_seeds": group_seeds,
                  "n_resamples": n_resamples,
                  "agents": [p for p in chosen if p in agents]},
        suites={s.name: list(s.names) for s in loaded.values()},
        policies=chosen, agents_note=agents_status(), results=results, meta=lb_meta)
