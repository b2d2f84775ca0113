"""Job planning for the leaderboard: statistics computed in the worker, trajectories kept."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

from eval.evaluate import assemble, plan, run_job
from eval.meta import collect
from eval.suites import Suite


def test_a_whole_suite_job_computes_the_same_statistics_as_the_parent():
    suite = Suite("two", ("table3", "table3_mirrored_r0p08"), ("table3", "table3_mirrored_r0p08"))
    (job,) = plan("pid", suite, 3, seed=0, seed_groups=1, n_resamples=300,
                  trajectory_scenarios=["table3_mirrored_r0p08"])
    result = run_job(job)
    assert result.statistics is not None
    assert {t["scenario"] for t in result.trajectories} == {"table3_mirrored_r0p08"}
    meta = collect({})
    ours = assemble("pid", suite, [result], meta, n_resamples=300)
    theirs = assemble("pid", suite, [dataclasses.replace(result, statistics=None)], meta,
                      n_resamples=300)
    assert ours.model_dump() == theirs.model_dump()
    # other resamples: the worker's statistics are not reused
    other = assemble("pid", suite, [result], meta, n_resamples=200)
    assert other.aggregate != ours.aggregate or other.per_scenario != ours.per_scenario


def test_a_worker_compiles_after_limiting_its_threads():
    # numba read its thread count (the cores) at import; limit_threads sets the
    # environment to one thread and starts the threads: a function compiled afterwards
    # (one not in numba's cache) must not find the environment changed under it
    code = ("import numba, numpy as np\n"
            "from eval.evaluate import limit_threads\n"
            "limit_threads()\n"
            "f = numba.njit(lambda x: x + 1)\n"
            "assert f(np.int64(1)) == 2 and numba.get_num_threads() == 1\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    env["NUMBA_NUM_THREADS"] = "2"  # as on a 2-core machine before the worker limits it
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
