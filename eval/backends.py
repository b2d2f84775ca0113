"""Where jobs run: in this process, a local process pool (default), or a Ray cluster.

:func:`execute` yields :class:`eval.evaluate.JobResult` s as jobs finish, longest jobs
started first, with a progress bar of episodes (tqdm, on stderr); :func:`run_tasks` is the
same for any kind of task (the leaderboard's multi-robot section uses it). Workers are separate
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
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from tqdm.auto import tqdm

from eval.evaluate import THREAD_ENV, Job, JobResult, run_job, worker_run_job

BACKENDS = ("process", "ray")


class BackendError(RuntimeError):
    """A backend that cannot run (Ray missing, a job that failed)."""


def _describe(job: Job) -> str:
    names = job.scenarios
    where = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
    return f"policy {job.policy!r}, {len(job.episodes)} episodes on {where}"


def _pool_task(args: tuple[Callable[[Any], Any], Any]) -> tuple[Any, Any, str | None]:
    """A worker's task: the result, or the error as text (raised again in the parent)."""
    run, task = args
    try:
        return task, run(task), None
    except Exception as e:  # reported with the task that failed
        return task, None, f"{type(e).__name__}: {e}"


def _process_pool(tasks: Sequence[Any], run: Callable[[Any], Any], workers: int,
                  describe: Callable[[Any], str]) -> Iterator[tuple[Any, Any]]:
    ctx = mp.get_context("spawn")
    # Pool's context exit terminates the workers: an error or Ctrl-C does not wait for
    # the running tasks to finish; the workers ignore Ctrl-C themselves (it reaches the
    # whole process group), so that the parent alone reports it, in one line. They are
    # born ignoring it (an ignored signal survives exec), not only after their
    # initializer: a Ctrl-C while a worker still imports would print its traceback.
    main = threading.current_thread() is threading.main_thread()  # handlers live there
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        pool = ctx.Pool(processes=min(workers, len(tasks)), initializer=signal.signal,
                        initargs=(signal.SIGINT, signal.SIG_IGN))
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)
    with pool:
        for task, result, error in pool.imap_unordered(_pool_task, [(run, t) for t in tasks]):
            if error is not None:
                raise BackendError(f"job failed: {describe(task)}: {error}")
            yield task, result


def _ray(tasks: Sequence[Any], run: Callable[[Any], Any], workers: int, address: str | None,
         describe: Callable[[Any], str]) -> Iterator[tuple[Any, Any]]:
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
        remote = ray.remote(num_cpus=1, max_retries=0)(run)
        pending = {remote.remote(task): task for task in tasks}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            task = pending.pop(done[0])
            try:
                yield task, ray.get(done[0])
            except Exception as e:
                for ref in pending:
                    ray.cancel(ref)
                raise BackendError(f"job failed on Ray: {describe(task)}: {e}") from e
    finally:
        if started:
            ray.shutdown()


def run_tasks(tasks: Sequence[Any], run: Callable[[Any], Any],
              worker_run: Callable[[Any], Any], backend: str = "process", workers: int = 2,
              address: str | None = None, progress: bool = True, desc: str = "sur-eval",
              describe: Callable[[Any], str] = repr) -> Iterator[tuple[Any, Any]]:
    """Run ``tasks`` (objects with ``cost`` and ``episodes``), longest first; yields
    ``(task, result)`` as they finish (order not defined). ``run`` computes a result in
    this process, ``worker_run`` in a worker (a module-level function, so that a spawned
    process or Ray can import it; it should limit its threads); ``describe`` names a
    task in an error."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    tasks = sorted(tasks, key=lambda t: -t.cost)
    if backend == "ray":
        stream = _ray(tasks, worker_run, workers, address, describe)
    elif workers == 1 or len(tasks) == 1:
        stream = ((task, run(task)) for task in tasks)
    else:
        stream = _process_pool(tasks, worker_run, workers, describe)
    total = sum(len(t.episodes) for t in tasks)
    with tqdm(total=total, unit="ep", desc=desc, disable=not progress, leave=False) as bar:
        for task, result in stream:
            bar.update(len(task.episodes))
            yield task, result


def execute(jobs: Sequence[Job], backend: str = "process", workers: int = 2,
            address: str | None = None, progress: bool = True, desc: str = "sur-eval"
            ) -> Iterator[JobResult]:
    """Run evaluation ``jobs``; yields their results as they finish (order not defined)."""
    for _, result in run_tasks(jobs, run_job, worker_run_job, backend, workers, address,
                               progress, desc, _describe):
        yield result
