"""Where jobs run: in this process, a local process pool (default), or a Ray cluster.

:func:`execute` yields :class:`eval.evaluate.JobResult` s as jobs finish, longest jobs
started first, with a progress bar of episodes (tqdm, on stderr). Workers are separate
processes started with ``spawn`` (no fork of a process that holds numba or torch
threads); each one limits numba and torch to one thread (:func:`eval.evaluate.
limit_threads`), so ``workers`` is the number of cores used. A worker imports the policy
by its spec, so it must be importable there: a baseline, a shipped agent, a model file,
or ``module:Class`` on the Python path (a name registered only inside the calling
process is not; use ``workers=1``).

Ray (the optional extra ``[ray]``, ``pip install 'ray[default]'``): ``address`` joins a
running cluster (``"auto"``, ``"ray://host:10001"``); without one a local Ray with
``workers`` CPUs is started for the call and shut down after it.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterator, Sequence

from tqdm.auto import tqdm

from eval.evaluate import THREAD_ENV, Job, JobResult, run_job, worker_run_job

BACKENDS = ("process", "ray")


class BackendError(RuntimeError):
    """A backend that cannot run (Ray missing, a job that failed)."""


def _describe(job: Job) -> str:
    names = job.scenarios
    where = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
    return f"policy {job.policy!r}, {len(job.episodes)} episodes on {where}"


def _serial(jobs: Sequence[Job]) -> Iterator[JobResult]:
    for job in jobs:
        yield run_job(job)


def _pool_task(job: Job) -> tuple[Job, JobResult | None, str | None]:
    """A worker's task: the result, or the error as text (raised again in the parent)."""
    try:
        return job, worker_run_job(job), None
    except Exception as e:  # reported with the job that failed
        return job, None, f"{type(e).__name__}: {e}"


def _process_pool(jobs: Sequence[Job], workers: int) -> Iterator[JobResult]:
    ctx = mp.get_context("spawn")
    # Pool's context exit terminates the workers: an error or Ctrl-C does not wait for
    # the running jobs to finish
    with ctx.Pool(processes=min(workers, len(jobs))) as pool:
        for job, result, error in pool.imap_unordered(_pool_task, jobs):
            if error is not None:
                raise BackendError(f"job failed: {_describe(job)}: {error}")
            yield result


def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _ray(jobs: Sequence[Job], workers: int, address: str | None) -> Iterator[JobResult]:
    try:
        import ray
    except ImportError:
        raise BackendError("--backend ray needs Ray: install the extra, e.g. "
                           "`.venv/bin/python -m pip install 'ray[default]'` "
                           "(or `pip install -e '.[ray]'`)") from None
    started = not ray.is_initialized()
    if started:
        kwargs = {"runtime_env": {"env_vars": dict(THREAD_ENV)}, "include_dashboard": False,
                  "log_to_driver": False}
        if address:
            ray.init(address=address, **kwargs)
        else:
            ray.init(num_cpus=workers, **kwargs)
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(worker_run_job)
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            job = pending.pop(done[0])
            try:
                yield ray.get(done[0])
            except Exception as e:
                for ref in pending:
                    ray.cancel(ref)
                raise BackendError(f"job failed on Ray: {_describe(job)}: {e}") from e
    finally:
        if started:
            ray.shutdown()


def execute(jobs: Sequence[Job], backend: str = "process", workers: int = 2,
            address: str | None = None, progress: bool = True, desc: str = "sur-eval"
            ) -> Iterator[JobResult]:
    """Run ``jobs``; yields results as they finish (order not defined)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    jobs = sorted(jobs, key=lambda j: -j.cost)
    if backend == "ray":
        stream = _ray(jobs, workers, address)
    elif workers == 1 or len(jobs) == 1:
        stream = _serial(jobs)
    else:
        stream = _process_pool(jobs, workers)
    total = sum(len(j.episodes) for j in jobs)
    with tqdm(total=total, unit="ep", desc=desc, disable=not progress, leave=False) as bar:
        for result in stream:
            bar.update(len(result.job.episodes))
            yield result
