"""The leaderboard's multi-robot section: every policy on every robot of ``sur_multi_v0``.

Each policy drives every robot of a scene (no coordination channel: a robot sees the
others only through its range sensor, docs/multi.md): the baselines, the single-robot
agents zero-shot, and the shared-parameter multi-robot agents (``ppo-multi``, only here).
Two suites, frozen:

- ``multi-shipped``: the shipped multi-robot scenarios
  (:data:`sur_gym.scenarios.SHIPPED_MULTI_SCENARIOS`);
- ``procedural-multi-medium``: 10 held-out layouts ``procedural-multi-medium@<seed>``
  (:data:`PROCEDURAL_MULTI_SEEDS`, drawn once, never tuned on).

The episode seeds are the single-robot leaderboard's (:func:`eval.evaluate.episode_seeds`
of the protocol: reduced 0..4 and 1000..1004 per scenario, full 5 groups x 10). Episodes
run through :func:`eval.multi_rollout.evaluate_multi_episodes` (scenarios with the same robot
count as worlds of one ``World``) and are summarised by :func:`eval.multi_rollout.summarize_multi`
(metrics from :mod:`eval.metrics`, aggregates from :mod:`eval.aggregate`): one
:class:`MultiRow` per policy and scenario, and one per policy and suite (pooled,
stratified by scenario). The section is stored compactly (aggregates, no episodes or
trajectories) under the leaderboard file's ``multi`` key.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any, Literal

from pydantic import ConfigDict, Field

from eval import stats, tables
from eval.backends import run_tasks
from eval.evaluate import SEED_GROUP_STRIDE, episode_seeds, limit_threads
from eval.multi_rollout import evaluate_multi_episodes, summarize_multi
from eval.results import Aggregate, Interval, OptFloat, StrictModel, parse
from policies import (
    agent_names,
    discover_baselines,
    load_policy,
    shipped_agents,
    shipped_multi_agents,
)
from sur_gym.scenarios import SHIPPED_MULTI_SCENARIOS, load_scenario

MULTI_SECTION_SCHEMA = "sur-multi-board/1"
SHIPPED_SUITE = "multi-shipped"
PROCEDURAL_SUITE = "procedural-multi-medium"
# held out: numpy.random.default_rng(2026).integers(1000, 100000, 10), sorted; never used
# to tune a baseline or to select an agent (train.ship-style selection uses other seeds)
PROCEDURAL_MULTI_SEEDS = (3615, 8902, 18714, 36136, 37182, 37679, 47259, 64351, 64701, 85333)
MULTI_SUITES: dict[str, tuple[str, ...]] = {
    SHIPPED_SUITE: tuple(SHIPPED_MULTI_SCENARIOS),
    PROCEDURAL_SUITE: tuple(f"procedural-multi-medium@{s}" for s in PROCEDURAL_MULTI_SEEDS),
}
# a task's worlds run as one batch: a policy's step costs little more for 300 robots than
# for 150 (SMC-APF on the reduced procedural suite: 17 s CPU in one batch, 20 s in two)
MAX_WORLDS_PER_TASK = 100
# Left out of the *reduced* protocol's section unless named (--policies), in the full one:
# ACO plans each robot on a grid at its start and on every replan (0.4-0.8 s a plan), about
# 5 CPU-minutes for the reduced section's 380 robot-episodes, 4x the rest of the section.
REDUCED_LEFT_OUT = {
    "aco": "left out of the reduced protocol's multi-robot section (about 5 CPU-minutes: a "
           "grid plan per robot at the start and at every replan); in --full, or name it "
           "with --policies",
}


# ----- the stored section ------------------------------------------------------------------
class MultiRow(StrictModel):
    """One policy on one scenario (``scenario`` set) or a whole suite (``scenario`` None,
    pooled over its scenarios, the aggregate stratified by scenario)."""

    policy: str
    suite: str
    scenario: str | None
    n_robots: int | None  # None: a suite of scenarios with different robot counts
    episodes: int = Field(ge=0)
    agent_episodes: int = Field(ge=0)
    agent_success_rate: dict[str, OptFloat]
    all_success_rate: OptFloat
    all_success_ci95: Interval
    min_separation_m: dict[str, OptFloat]  # "mean" and "min" over episodes
    inter_robot_collisions: int = Field(ge=0)
    robot_collision_rate: OptFloat
    aggregate: Aggregate  # per agent-episode: success rate + Wilson CI, every metric


class MultiSection(StrictModel):
    """The multi-robot section of a leaderboard (``Leaderboard.multi``)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    schema_: Literal["sur-multi-board/1"] = Field(default=MULTI_SECTION_SCHEMA, alias="schema")
    protocol: dict[str, Any]
    suites: dict[str, list[str]]  # suite -> scenario names
    robots: dict[str, int]  # scenario -> robot count
    policies: list[str]
    agents: list[str]  # the learned ones among them
    # the ones that know more than their sensors (never the best baseline in findings)
    privileged: list[str] = Field(default_factory=list)
    left_out: dict[str, str] = Field(default_factory=dict)  # policy -> why not evaluated
    rows: list[MultiRow]
    wall_time_s: dict[str, float]  # per policy (summed over its tasks) and "total"
    cpu_time_s: dict[str, float] = Field(default_factory=dict)  # the same, CPU time


def section_of(lb) -> MultiSection | None:
    """The validated multi-robot section of a Leaderboard, or None if it has none."""
    data = getattr(lb, "multi", None)
    if not data:
        return None
    if isinstance(data, MultiSection):
        return data
    return parse(data, MultiSection, MULTI_SECTION_SCHEMA, "leaderboard multi section")


# ----- which policies and suites ------------------------------------------------------------
def default_multi_policies() -> tuple[list[str], list[str]]:
    """(every policy of the section, the learned ones): every baseline, the shipped
    single-robot agents (zero-shot on every robot) and the shipped multi-robot agents."""

    agents = [*shipped_agents(), *shipped_multi_agents()]
    return [*discover_baselines(), *agents], agents


# Left out of the section unless named (--policies): the oracle knows every obstacle's
# motion, not where the other robots will go, so it is no oracle among robots
LEFT_OUT = {
    "oracle": "left out: it knows every obstacle's motion but not where the other robots "
              "go, so among robots it is no oracle; name it with --policies",
}


def multi_policies(protocol, policies: Sequence[str] | None = None
                   ) -> tuple[list[str], dict[str, str]]:
    """(the policies the section evaluates, the defaults left out -> why): ``policies``
    if given, else :func:`default_multi_policies`, without :data:`LEFT_OUT` and, in the
    reduced protocol, :data:`REDUCED_LEFT_OUT`."""
    if policies:
        return list(policies), {}
    names = default_multi_policies()[0]
    skipped = {**LEFT_OUT, **(REDUCED_LEFT_OUT if protocol.name == "reduced" else {})}
    left_out = {p: why for p, why in skipped.items() if p in names}
    return [p for p in names if p not in left_out], left_out


def learned(names: Sequence[str]) -> list[str]:

    known = {*agent_names(), *shipped_agents(), *shipped_multi_agents()}
    return [p for p in names if p in known]


# ----- running ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class MultiTask:
    """Episodes ``(scenario spec, seed, seed group)`` of one policy on one suite, all of
    scenarios with ``n_robots`` robots (one batch)."""

    policy: str
    suite: str
    n_robots: int
    episodes: tuple[tuple[str, int, int], ...]
    cost: float = 1.0


def plan_multi(policies: Sequence[str], suites: Sequence[str], episodes: int, seed: int = 0,
               seed_groups: int = 1) -> list[MultiTask]:
    """The tasks of the section: per policy, suite and robot count, at most
    :data:`MAX_WORLDS_PER_TASK` episodes each."""

    groups = episode_seeds(seed, episodes, seed_groups)
    tasks = []
    for suite in suites:
        scenes = {spec: load_scenario(spec) for spec in MULTI_SUITES[suite]}
        by_count: dict[int, list[tuple[str, int, int]]] = {}
        for spec, scene in scenes.items():
            by_count.setdefault(scene.n_robots, []).extend(
                (spec, s, g) for g, seeds in enumerate(groups) for s in seeds)
        for n_robots, items in by_count.items():
            parts = math.ceil(len(items) / MAX_WORLDS_PER_TASK)
            for k in range(parts):
                part = tuple(items[k::parts])
                cost = n_robots * max(scenes[spec].time_limit_s for spec, _, _ in part) * len(part)
                tasks.extend(MultiTask(p, suite, n_robots, part, cost) for p in policies)
    return tasks


def run_task(task: MultiTask, worker: bool = False
             ) -> tuple[list[dict[str, Any]], float, float]:
    """The task's episodes (compact: no trajectories), each with its ``seed_group``, its
    wall time and its CPU time (s)."""

    if worker:
        limit_threads()
    start, cpu = time.perf_counter(), time.process_time()
    policy = load_policy(task.policy)
    if worker:
        limit_threads()  # again: loading an agent may have imported torch
    results = evaluate_multi_episodes(policy, [(spec, s) for spec, s, _ in task.episodes],
                                      max_worlds=MAX_WORLDS_PER_TASK, trajectories=False)
    for r, (_, _, group) in zip(results, task.episodes):
        r["seed_group"] = group
    return results, time.perf_counter() - start, time.process_time() - cpu


def worker_run_task(task: MultiTask) -> tuple[list[dict[str, Any]], float, float]:
    """:func:`run_task` in a worker process (one thread for numba and torch)."""
    return run_task(task, worker=True)


def describe_task(task: MultiTask) -> str:
    return (f"multi-robot policy {task.policy!r}, {len(task.episodes)} episodes of suite "
            f"{task.suite!r}")


def _row(policy: str, suite: str, scenario: str | None, summary: dict[str, Any],
         n_robots: int | None) -> MultiRow:
    return MultiRow(policy=policy, suite=suite, scenario=scenario, n_robots=n_robots,
                    **{k: summary[k] for k in (
                        "episodes", "agent_episodes", "agent_success_rate",
                        "all_success_rate", "all_success_ci95", "min_separation_m",
                        "inter_robot_collisions", "robot_collision_rate", "aggregate")})


def run_multi(protocol, policies: Sequence[str] | None = None,
              suites: Sequence[str] = tuple(MULTI_SUITES), workers: int = 2,
              progress: bool = True, n_resamples: int = stats.N_RESAMPLES,
              backend: str = "local", address: str | None = None,
              privileged: Sequence[str] = ()) -> MultiSection:
    """Evaluate ``policies`` (default: :func:`multi_policies`) on the multi-robot
    ``suites`` with the seeds of ``protocol`` (an :class:`eval.leaderboard.Protocol`), on
    the backend of the single-robot jobs (:func:`eval.backends.run_tasks`: this process
    with ``workers=1``, else spawned local workers or Ray, one thread each; policies must
    be loadable by name there). ``privileged`` names the policies that know more than
    their sensors."""

    start = time.perf_counter()
    unknown = [s for s in suites if s not in MULTI_SUITES]
    if unknown:
        raise ValueError(f"unknown multi-robot suite(s) {unknown}; known: {list(MULTI_SUITES)}")
    chosen, left_out = multi_policies(protocol, policies)
    if not chosen:
        raise ValueError("no policies for the multi-robot section")
    for name in chosen:  # fail fast, before any worker starts
        load_policy(name)
    tasks = plan_multi(chosen, suites, protocol.episodes, protocol.seed, protocol.seed_groups)
    collected: dict[tuple[str, str], list[dict[str, Any]]] = {}
    walls: dict[str, float] = {p: 0.0 for p in chosen}
    cpus: dict[str, float] = {p: 0.0 for p in chosen}
    for task, (results, wall, cpu) in run_tasks(tasks, run_task, worker_run_task, backend,
                                                workers, address, progress, "multi-robot",
                                                describe_task):
        collected.setdefault((task.policy, task.suite), []).extend(results)
        walls[task.policy] += wall
        cpus[task.policy] += cpu
    scenes = {suite: [load_scenario(spec) for spec in MULTI_SUITES[suite]] for suite in suites}
    names = {suite: [s.name for s in scenes[suite]] for suite in suites}
    robots = {s.name: s.n_robots for suite in suites for s in scenes[suite]}
    rows = []
    for p in chosen:
        for suite in suites:
            order = {name: i for i, name in enumerate(names[suite])}
            rs = sorted(collected.get((p, suite), []),
                        key=lambda r: (order[r["scenario"]], r["seed_group"], r["seed"]))
            if not rs:
                continue
            pooled = summarize_multi(rs, by=lambda r, name=suite: name,
                                     n_resamples=n_resamples)[suite]
            counts = {robots[n] for n in names[suite]}
            rows.append(_row(p, suite, None, pooled,
                             counts.pop() if len(counts) == 1 else None))
            for name, summary in summarize_multi(rs, n_resamples=n_resamples).items():
                rows.append(_row(p, suite, name, summary, robots[name]))
    group_seeds = [protocol.seed + g * SEED_GROUP_STRIDE for g in range(protocol.seed_groups)]
    walls["total"] = time.perf_counter() - start
    return MultiSection(
        protocol={**dataclasses.asdict(protocol), "group_seeds": group_seeds,
                  "n_resamples": n_resamples, "workers": workers, "backend": backend},
        suites=names, robots=robots, policies=chosen, agents=learned(chosen),
        privileged=[p for p in chosen if p in privileged], left_out=left_out, rows=rows,
        wall_time_s={k: round(v, 1) for k, v in walls.items()},
        cpu_time_s={k: round(v, 1) for k, v in cpus.items()})


# ----- rendering helpers (eval.report draws the Markdown and HTML) ----------------------------
COLUMNS = ("success", "by_robot", "all_success", "time_s", "path_length_m", "max_error_m",
           "inter_robot_collisions", "robot_collision_rate", "sep_mean", "sep_min")
HEADERS = {
    "success": "Success per agent (%)",
    "by_robot": "By robot (%)",
    "all_success": "All robots (%)",
    "inter_robot_collisions": "Inter-robot collisions (pairs / episodes)",
    "robot_collision_rate": "Robot-collision rate (%)",
    "sep_mean": "Min separation, mean (cm)",
    "sep_min": "Min separation, min (cm)",
}
MEAN_METRICS = ("time_s", "path_length_m", "max_error_m")  # over successful agents


def header(column: str) -> str:
    if column in MEAN_METRICS:
        return f"{tables.header(column)}, mean"
    return HEADERS[column]


def _pct(v: float | None, digits: int = 0) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{100.0 * v:.{digits}f}"


def _cm(v: float | None) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{100.0 * v:.1f}"


def cell_parts(row: MultiRow, column: str) -> tuple[str, str]:
    """(value, "[lo, hi]" or "") of one cell."""
    agg = row.aggregate
    if column == "success":
        return tables.cell_parts(agg, "success")
    if column in MEAN_METRICS:
        return tables.cell_parts(agg, column, statistic="mean")
    if column == "all_success":
        lo, hi = row.all_success_ci95
        ci = "" if lo is None else f"[{_pct(lo)}, {_pct(hi)}]"
        return _pct(row.all_success_rate), ci
    if column == "by_robot":  # sur_0, sur_1, ...; not for a suite of mixed robot counts
        if row.n_robots is None:
            return "–", ""
        return ", ".join(_pct(v) for v in row.agent_success_rate.values()), ""
    if column == "inter_robot_collisions":
        return f"{row.inter_robot_collisions} / {row.episodes}", ""
    if column == "robot_collision_rate":
        return _pct(row.robot_collision_rate), ""
    if column == "sep_mean":
        return _cm(row.min_separation_m.get("mean")), ""
    if column == "sep_min":
        return _cm(row.min_separation_m.get("min")), ""
    raise KeyError(column)


def cell(row: MultiRow, column: str) -> str:
    point, ci = cell_parts(row, column)
    return f"{point} {ci}".strip()


def sort_rows(rows: Sequence[MultiRow], policies: Sequence[str]) -> list[MultiRow]:
    """By per-agent success (highest first), then every robot's success, then the
    section's policy order."""
    order = {p: i for i, p in enumerate(policies)}

    def key(r: MultiRow):
        s = r.aggregate.success_rate
        a = r.all_success_rate
        return (-(s if s is not None else -1.0), -(a if a is not None else -1.0),
                order.get(r.policy, len(order)))

    return sorted(rows, key=key)


def best_success(rows: Sequence[MultiRow]) -> set[int]:
    """Indices of the rows with the best per-agent success (bold)."""
    return tables.best_cells([r.aggregate for r in rows], "success")


def tables_of(section: MultiSection) -> list[tuple[str, str | None, list[MultiRow]]]:
    """(suite, scenario or None for the suite summary, sorted rows) in report order."""
    out = []
    for suite, names in section.suites.items():
        for scenario in (None, *names):
            rows = [r for r in section.rows if r.suite == suite and r.scenario == scenario]
            if rows:
                out.append((suite, scenario, sort_rows(rows, section.policies)))
    return out


def protocol_text(section: MultiSection) -> str:
    return (f"Every robot of a scene is driven by the same policy, without communication "
            f"(robots see each other only through their range sensors). Suites: "
            f"`{SHIPPED_SUITE}` (the shipped multi-robot scenarios) and `{PROCEDURAL_SUITE}` "
            f"(10 frozen held-out layouts). {tables.protocol_summary(section.protocol)}. "
            f"Success per agent: over agent-episodes, with a 95 % "
            f"Wilson interval; all robots: episodes in which every robot succeeds (Wilson "
            f"interval); time, length and maximum error: mean [95 % bootstrap CI of the "
            f"mean] over successful agents; inter-robot collisions: robot pairs that "
            f"touched, summed over the episodes; robot-collision rate: agent-episodes that "
            f"ended in a collision with another robot; min separation: per episode the "
            f"smallest hull-to-hull distance between two robots, mean and minimum over "
            f"the episodes. Rows sorted by success per agent. Single-robot agents run "
            f"zero-shot on every robot.")


def wall_text(section: MultiSection) -> str:
    w, c = section.wall_time_s, section.cpu_time_s
    per = ", ".join(f"{p} {w[p]:.0f} s" + (f" ({c[p]:.0f} s CPU)" if p in c else "")
                    for p in section.policies if p in w)
    text = (f"Multi-robot section wall time {w.get('total', float('nan')):.0f} s "
            f"({section.protocol.get('workers', '?')} workers; per policy, summed over its "
            f"tasks: {per}).")
    for p, why in section.left_out.items():
        text += f" Not evaluated: {p}, {why}."
    return text


def label(section: MultiSection, policy: str) -> str:
    """A row's policy name, marked when it knows more than its sensors."""
    return f"{policy} (privileged)" if policy in section.privileged else policy


def findings(section: MultiSection) -> list[str]:
    """Per suite: the best per-agent success, and each learned agent against the best
    baseline (Wilson intervals apart or overlapping), as for the single-robot suites."""
    out = []
    agents = set(section.agents)
    for suite in section.suites:
        rows = [r for r in section.rows if r.suite == suite and r.scenario is None
                and r.aggregate.success_rate is not None]
        if not rows:
            continue
        best = max(rows, key=lambda r: r.aggregate.success_rate)
        out.append(f"multi-robot {suite}: highest success per agent {label(section, best.policy)} "
                   f"({cell(best, 'success')} %).")
        baselines = [r for r in rows if r.policy not in agents
                     and r.policy not in section.privileged]
        if not baselines:
            continue
        top = max(baselines, key=lambda r: r.aggregate.success_rate)
        for r in rows:
            if r.policy not in agents:
                continue
            verdict = tables.beat_verdict(r.aggregate, top.aggregate)
            out.append(f"multi-robot {suite}: agent {r.policy} {verdict} the best baseline "
                       f"{top.policy}: success per agent {cell(r, 'success')} % vs "
                       f"{cell(top, 'success')} %.")
    return out
