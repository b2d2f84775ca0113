"""``sur-eval leaderboard``: every baseline and shipped agent on the standard suites.

Protocols (per scenario and seed group; see :class:`Protocol`):
- ``reduced`` (default): 2 seed groups; 5 episodes on a suite of few scenarios (``paper``,
  ``table3-variants``), 1 on each layout of a many-layout suite (``procedural-*``):
  episode seeds 0..4 and 1000..1004, or 0 and 1000;
- ``full`` (``--full``): 5 seed groups; 10 episodes (0..9, 1000..1009, ..., 4000..4009),
  or 2 per layout (0..1, ..., 4000..4001).
A suite of fifty layouts learns more from another layout than from another seed of the
same one (its intervals resample layouts first), so it spends its episodes on layouts.

A (policy, suite) is one job (a queue of its episodes through up to 128 sub-envs); all
jobs of the leaderboard share one pool (longest first); each computes its statistics in
its worker (in parallel, while other jobs run), and they are assembled into one results
file per (policy, suite) and into a :class:`eval.results.Leaderboard`, from which
:mod:`eval.report` writes the Markdown, JSON and HTML files. Only the trajectories the
report draws are kept (:func:`eval.report.plotted_names`). Policies that know more than
their observation (:func:`is_privileged`: the oracle, and ACO, which reads the true static
map) are listed in ``protocol["privileged"]`` and reported on their own track.

Then the multi-robot section (:mod:`eval.multi_board`, the leaderboard's ``multi``):
every baseline, the single-robot agents zero-shot and the shared-parameter multi-robot
agents (``ppo-multi``, evaluated only there) on every robot of the multi-robot suites
``multi-shipped`` and ``procedural-multi-medium``, with the same episode seeds.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

from baselines.base import Policy
from eval import meta, stats
from eval.backends import execute
from eval.evaluate import SEED_GROUP_STRIDE, JobResult, assemble, plan
from eval.multi_board import MULTI_SUITES, multi_policies, run_multi
from eval.report import plotted_names
from eval.results import LEADERBOARD_SCHEMA, Leaderboard
from eval.rollout import ENV_ID
from eval.suites import STANDARD_SUITES, load_suite
from policies import (
    agents_status,
    discover_baselines,
    load_policy,
    shipped_agents,
    shipped_multi_agents,
)

#: suites of many layouts: the protocol's ``layout_episodes`` per layout and seed group
LAYOUT_SUITES = ("procedural-easy", "procedural-medium", "procedural-hard")


@dataclasses.dataclass(frozen=True)
class Protocol:
    """``seed_groups`` groups of ``episodes`` episodes per scenario, from ``seed``; on the
    many-layout suites (:data:`LAYOUT_SUITES`) ``layout_episodes`` per layout instead
    (None: ``episodes`` there too)."""

    name: str
    seed_groups: int
    episodes: int
    seed: int = 0
    layout_episodes: int | None = None

    def episodes_on(self, suite: str) -> int:
        """Episodes per scenario and seed group on ``suite``."""
        if self.layout_episodes is not None and suite in LAYOUT_SUITES:
            return self.layout_episodes
        return self.episodes


PROTOCOLS = {"reduced": Protocol("reduced", 2, 5, layout_episodes=1),
             "full": Protocol("full", 5, 10, layout_episodes=2)}


def is_privileged(policy) -> bool:
    """Whether ``policy`` knows more than its observation: what its class says
    (``privileged``, set below the base class); failing that, whether it reads the
    scenarios at reset (``needs_scenarios``: a map is knowledge no sensor gave it)."""
    for klass in type(policy).__mro__:
        if klass is Policy:
            break
        if "privileged" in vars(klass):
            return bool(vars(klass)["privileged"])
    return bool(getattr(policy, "privileged", False) or getattr(policy, "needs_scenarios",
                                                                  False))


def default_policies() -> tuple[list[str], list[str]]:
    """(baselines, shipped single-robot agents) known in this checkout."""
    return discover_baselines(), shipped_agents()


def split_suites(suites: Sequence[str], multi_suites: Sequence[str] | None = None
                 ) -> tuple[list[str], list[str]]:
    """(single-robot suites, multi-robot suites) to run. ``multi_suites`` None: the
    multi-robot suites named in ``suites``; if none is named, both of them when ``suites``
    is the standard set (the default leaderboard), else none (``--suites`` narrowed it)."""
    single = [s for s in suites if s not in MULTI_SUITES]
    if multi_suites is None:
        named = [s for s in suites if s in MULTI_SUITES]
        if named:
            multi_suites = named
        elif tuple(suites) == tuple(STANDARD_SUITES):
            multi_suites = list(MULTI_SUITES)
        else:
            multi_suites = []
    return single, list(multi_suites)


def run_leaderboard(protocol: Protocol, policies: Sequence[str] | None = None,
                    suites: Sequence[str] = STANDARD_SUITES, workers: int = 2,
                    backend: str = "local", address: str | None = None,
                    progress: bool = True, n_resamples: int = stats.N_RESAMPLES,
                    settings: dict[str, Any] | None = None,
                    multi_suites: Sequence[str] | None = None,
                    env_id: str = ENV_ID) -> Leaderboard:
    """Evaluate ``policies`` (default: every baseline and shipped agent) on ``suites``,
    then the multi-robot section on ``multi_suites`` (see :func:`split_suites`), both on
    ``backend``."""
    start = time.perf_counter()
    baselines, agents = default_policies()
    multi_agents = shipped_multi_agents()
    suites, multi_suites = split_suites(suites, multi_suites)
    multi_chosen = multi_policies(protocol, policies)[0] if multi_suites else []
    # multi-robot agents are evaluated in the multi-robot section only
    chosen = [p for p in (policies or [*baselines, *agents]) if p not in multi_agents
              ] if suites else []
    if not chosen and not multi_chosen:
        raise ValueError("no policies to evaluate: no baseline is registered and no agent "
                         "is shipped")
    # fail fast, before any worker
    privileged = [name for name in dict.fromkeys([*chosen, *multi_chosen])
                  if is_privileged(load_policy(name))]
    loaded = {name: load_suite(name) for name in suites}
    jobs = [job for p in chosen for s in loaded.values()
            for job in plan(p, s, protocol.episodes_on(s.name), protocol.seed,
                            protocol.seed_groups, env_id=env_id,
                            trajectory_scenarios=plotted_names(s.name, s.names),
                            n_resamples=n_resamples)]
    by_key: dict[tuple[str, str], list[JobResult]] = {}
    if jobs:
        for result in execute(jobs, backend, workers, address, progress, desc="leaderboard"):
            by_key.setdefault((result.job.policy, result.job.suite), []).append(result)
    evaluated = time.perf_counter()
    multi = (run_multi(protocol, policies, multi_suites, workers, progress, n_resamples,
                       backend, address, privileged) if multi_suites else None)
    multi_done = time.perf_counter()
    run_settings = {**(settings or {}), "protocol": protocol.name, "workers": workers,
                    "backend": backend, "n_resamples": n_resamples,
                    "command": meta.command_line()}
    placeholder = meta.collect(run_settings)
    assembled = [(p, s, assemble(p, s, by_key.get((p, s.name), []), placeholder, n_resamples))
                 for p in chosen for s in loaded.values()]
    done = time.perf_counter()
    run_settings["timing_s"] = {
        "single_robot": round(evaluated - start, 1),
        "multi_robot": round(multi_done - evaluated, 1),
        "statistics": round(done - multi_done, 1),
        # per policy: its jobs' run times summed (about its CPU time: one thread a job)
        "jobs_per_policy": {p: round(sum(r.wall_time_s for (q, _), rs in by_key.items()
                                         if q == p for r in rs), 1) for p in chosen}}
    lb_meta = meta.collect(run_settings, wall_time_s=done - start)
    results = [r.model_copy(update={"meta": lb_meta.model_copy(update={"settings": {
        **run_settings, "policy": p, "suite": s.name}})}) for p, s, r in assembled]
    group_seeds = [protocol.seed + g * SEED_GROUP_STRIDE for g in range(protocol.seed_groups)]
    return Leaderboard(
        schema=LEADERBOARD_SCHEMA,
        protocol={**dataclasses.asdict(protocol), "group_seeds": group_seeds,
                  "episodes_per_suite": {s: protocol.episodes_on(s) for s in loaded},
                  "n_resamples": n_resamples,
                  "agents": [p for p in chosen if p in agents],
                  "privileged": privileged},
        suites={s.name: list(s.names) for s in loaded.values()},
        policies=chosen, agents_note=agents_status(), results=results,
        multi=multi.model_dump(mode="json", by_alias=True) if multi is not None else None,
        meta=lb_meta)
