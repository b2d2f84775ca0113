"""Where jobs run: in this process, a local process pool (default), or a Ray cluster.

:func:`execute` yields :class:`eval.evaluate.JobResult` s as jobs finish, longest jobs
started first, with a progress bar of episodes (tqdm, on stderr); :func:`run_tasks` is the
same for any kind of task (the leaderboard's multi-robot section uses it), and
:func:`ray_stream` the Ray part alone (``sur-train`` runs its seeds through it). Workers
are separate processes started with ``spawn`` (no fork of a process that holds numba or
torch threads); each one limits numba and torch to one thread (:func:`eval.evaluate.
limit_threads`), so ``workers`` is the number of cores used. A worker imports the policy
by its spec, so it must be importable there: a baseline, a shipped agent, a model file,
or ``module:Class`` on the Python path (a name registered only inside the calling
process is not; use ``workers=1``).

Backends: ``local`` (this process with one worker, else a process pool) and ``ray``;
``process``, ``sur-eval``'s first name for ``local``, is a deprecated alias
(:func:`backend_name`).

Ray (the optional extra ``[ray]``): without ``address`` a private local Ray instance with
``workers`` CPUs is started for the call and shut down after it, whatever other Ray runs
on the machine (:func:`ray_session`); ``address`` joins a running cluster (``"auto"``: the
one in ``RAY_ADDRESS`` or the latest ``ray start`` on this machine; ``"host:port"``;
``"ray://host:10001"``), checked first so that a dead one is an error, not a hang. At
most ``workers`` tasks are in flight. The workers of a cluster run in their own folders:
every path handed to them must be absolute (the CLIs resolve them) and, across machines,
on storage every machine sees.
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing as mp
import os
import signal
import socket
import threading
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

from tqdm.auto import tqdm

from eval.evaluate import THREAD_ENV, Job, JobResult, run_job, worker_run_job

BACKENDS = ("local", "ray")
DEPRECATED_BACKENDS = {"process": "local"}  # sur-eval's name before sur-train's was chosen
RAY_CONNECT_TIMEOUT_S = 5.0
#: The work (episode time limits, simulated seconds; a job's ``cost``) that one more worker
#: must get before it is worth starting: a spawned worker pays 3-4 s of imports, and one
#: process runs about 2,500 simulated seconds of SMC-APF episodes per second, batched. On
#: this 2-core machine (shared, load 5-6) `paper` at 10 episodes (7,000 s of limits) took
#: 9.1 s on 1 worker and 18.6 s on 2, at 10 x 5 (35,000 s) 18.4 s and 28.1 s; at 10 x 10
#: (70,000 s; load 4-5) the two were even, 27.2 s and 25.9 s (docs/evaluation.md).
WORK_PER_WORKER_S = 60_000.0

log = logging.getLogger("sur-gym.backends")


class BackendError(RuntimeError):
    """A backend that cannot run (Ray missing, a cluster that does not answer, a job that
    failed)."""


def backend_name(name: str, warn: bool = True) -> str:
    """The backend ``name`` stands for: ``local`` or ``ray``; a deprecated alias is
    accepted (with a warning on the ``sur-gym.backends`` logger when ``warn``)."""
    if name in DEPRECATED_BACKENDS:
        new = DEPRECATED_BACKENDS[name]
        if warn:
            log.warning("--backend %s is deprecated and will be removed: use --backend %s",
                        name, new)
        else:
            warnings.warn(f"backend {name!r} is deprecated: use {new!r}", DeprecationWarning,
                          stacklevel=3)
        return new
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; choose from {', '.join(BACKENDS)}")
    return name


def usable_cores() -> int:
    """CPU cores this process may run on (its affinity, not the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def auto_workers(work_s: float, cores: int | None = None) -> int:
    """The default number of workers for ``work_s`` of work (see
    :data:`WORK_PER_WORKER_S`): 1 for a small run, never more than the usable cores."""
    cores = usable_cores() if cores is None else cores
    return max(1, min(cores, int(work_s // WORK_PER_WORKER_S)))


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


# ----- Ray -------------------------------------------------------------------------------
def import_ray():
    try:
        import ray
    except ImportError:
        raise BackendError("--backend ray needs Ray: install the extra, e.g. "
                           "`.venv/bin/python -m pip install -e '.[ray]'`") from None
    return ray


def _bootstrap_host_port(address: str) -> tuple[str, int] | None:
    """Where a cluster ``address`` is reached (host, port), ``None`` if it cannot be told
    without Ray's help. ``auto`` is looked up as Ray does (``RAY_ADDRESS``, then the
    latest ``ray start`` on this machine)."""
    text = address
    if text == "auto":
        try:  # Ray's own lookup (a private module: skipped if it moves)
            from ray._private.services import get_ray_address_from_environment
        except ImportError:
            return None
        try:
            text = get_ray_address_from_environment("auto", None)
        except Exception as err:  # Ray raises ConnectionError when it finds none
            raise BackendError(f"--address auto: no running Ray cluster found ({err}); "
                               "start one with `ray start --head`, or leave --address out "
                               "for a private local Ray") from None
        if not text or text == "auto":
            return None
    text = text.split("://", 1)[-1].rstrip("/")
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        raise BackendError(f"--address {address}: expected auto, host:port or "
                           "ray://host:port")
    return host.strip("[]") or "127.0.0.1", int(port)


def check_cluster(address: str, timeout_s: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Raise :class:`BackendError` unless something listens at the cluster ``address``:
    ``ray.init`` waits for minutes on a dead head node (a stale ``ray start``)."""
    where = _bootstrap_host_port(address)
    if where is None:
        return
    try:
        with socket.create_connection(where, timeout=timeout_s):
            pass
    except OSError as err:
        shown = f"{where[0]}:{where[1]}"
        raise BackendError(f"--address {address}: no Ray cluster answers at {shown} "
                           f"({err.strerror or err}); is its head node running (`ray "
                           "status`)? Leave --address out for a private local Ray") from None


@contextlib.contextmanager
def ray_session(cpus: int, address: str | None = None,
                env_vars: Mapping[str, str] = THREAD_ENV, log_to_driver: bool = False):
    """Ray, initialised for the block: a private local instance with ``cpus`` CPUs
    (``address`` None) or the cluster at ``address``; no dashboard. The workers get
    ``env_vars`` (one thread each). A Ray the caller already initialised is used as it
    is and left running."""
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    kwargs: dict[str, Any] = {"runtime_env": {"env_vars": dict(env_vars)},
                              "include_dashboard": False, "log_to_driver": log_to_driver}
    if address:
        check_cluster(address)
        try:
            ray.init(address=address, **kwargs)
        except Exception as err:  # a version mismatch, a cluster that went away, ...
            first = str(err).strip().splitlines()[0] if str(err).strip() else ""
            raise BackendError(f"--address {address}: Ray could not join the cluster "
                               f"({type(err).__name__}: {first})") from None
    else:
        # "local": never an existing cluster (RAY_ADDRESS, a running or stale `ray
        # start`), which refuses num_cpus or hangs on a dead head node
        ray.init(address="local", num_cpus=cpus, **kwargs)
    try:
        yield ray
    finally:
        ray.shutdown()


def ray_stream(tasks: Sequence[Any], run: Callable[[Any], Any], workers: int,
               address: str | None = None, describe: Callable[[Any], str] = repr,
               num_cpus: float = 1, env_vars: Mapping[str, str] = THREAD_ENV,
               log_to_driver: bool = False) -> Iterator[tuple[Any, Any]]:
    """``run(task)`` for every task on Ray (:func:`ray_session`; a private instance gets
    ``workers`` x ``num_cpus`` CPUs), at most ``workers`` in flight, each asking for
    ``num_cpus`` CPUs; yields ``(task, result)`` as they finish. A failed task raises
    :class:`BackendError` naming it; leaving early (an error, Ctrl-C) cancels the tasks
    still running."""
    cpus = max(1, math.ceil(workers * num_cpus))
    with ray_session(cpus, address, env_vars, log_to_driver) as ray:
        remote = ray.remote(num_cpus=num_cpus, max_retries=0)(run)
        queue, pending = list(tasks), {}
        try:
            while queue or pending:
                while queue and len(pending) < workers:
                    task = queue.pop(0)
                    pending[remote.remote(task)] = task
                done, _ = ray.wait(list(pending), num_returns=1)
                task = pending.pop(done[0])
                try:
                    result = ray.get(done[0])
                except Exception as e:
                    raise BackendError(f"job failed on Ray: {describe(task)}: "
                                       f"{type(e).__name__}: {e}") from None
                yield task, result
        finally:
            for ref in pending:
                ray.cancel(ref)


# ----- every backend ---------------------------------------------------------------------
def run_tasks(tasks: Sequence[Any], run: Callable[[Any], Any],
              worker_run: Callable[[Any], Any], backend: str = "local", workers: int = 2,
              address: str | None = None, progress: bool = True, desc: str = "sur-eval",
              describe: Callable[[Any], str] = repr) -> Iterator[tuple[Any, Any]]:
    """Run ``tasks`` (objects with ``cost`` and ``episodes``), longest first; yields
    ``(task, result)`` as they finish (order not defined). ``run`` computes a result in
    this process, ``worker_run`` in a worker (a module-level function, so that a spawned
    process or Ray can import it; it should limit its threads); ``describe`` names a
    task in an error."""
    backend = backend_name(backend, warn=False)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    tasks = sorted(tasks, key=lambda t: -t.cost)
    if backend == "ray":
        stream = ray_stream(tasks, worker_run, workers, address, describe)
    elif workers == 1 or len(tasks) == 1:
        stream = ((task, run(task)) for task in tasks)
    else:
        stream = _process_pool(tasks, worker_run, workers, describe)
    total = sum(len(t.episodes) for t in tasks)
    with tqdm(total=total, unit="ep", desc=desc, disable=not progress, leave=False) as bar:
        for task, result in stream:
            bar.update(len(task.episodes))
            yield task, result


def execute(jobs: Sequence[Job], backend: str = "local", workers: int = 2,
            address: str | None = None, progress: bool = True, desc: str = "sur-eval"
            ) -> Iterator[JobResult]:
    """Run evaluation ``jobs``; yields their results as they finish (order not defined)."""
    for _, result in run_tasks(jobs, run_job, worker_run_job, backend, workers, address,
                               progress, desc, _describe):
        yield result
