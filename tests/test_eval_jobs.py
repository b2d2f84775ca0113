"""Job planning for the leaderboard: statistics computed in the worker, trajectories kept."""

from __future__ import annotations

import dataclasses

from eval.evaluate import assemble, plan, run_job
from eval.meta import collect
from eval.suites import Suite


def test_a_whole_suite_job_computes_the_same_statistics_as_the_parent():
    suite = Suite("two", ("table3", "table3_mirrored"), ("table3", "table3_mirrored"))
    (job,) = plan("pid", suite, 3, seed=0, seed_groups=1, n_resamples=300,
                  trajectory_scenarios=["table3_mirrored"])
    result = run_job(job)
    assert result.statistics is not None
    assert {t["scenario"] for t in result.trajectories} == {"table3_mirrored"}
    meta = collect({})
    ours = assemble("pid", suite, [result], meta, n_resamples=300)
    theirs = assemble("pid", suite, [dataclasses.replace(result, statistics=None)], meta,
                      n_resamples=300)
    assert ours.model_dump() == theirs.model_dump()
    # other resamples: the worker's statistics are not reused
    other = assemble("pid", suite, [result], meta, n_resamples=200)
    assert other.aggregate != ours.aggregate or other.per_scenario != ours.per_scenario
