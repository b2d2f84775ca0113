"""Ctrl-C and SIGTERM end a training run cleanly: the step in progress finishes, a final
checkpoint is written, and the command says where it is (exit status 130).

While :class:`StopRequests` is active, the first SIGINT or SIGTERM is a request: during
``learn`` (``armed``) it stops training at the next step through :class:`StopOnRequest`
(an SB3 callback returning False); before it (building envs, DAgger pretraining) there is
nothing to save yet and it unwinds as ``KeyboardInterrupt``. Later signals are ignored:
the final checkpoint is being written, and a second Ctrl-C must not tear it.

Seeds trained in a process pool (``sur-train --workers``) also stop when the parent sets
a shared event (the parent got the signal, e.g. ``kill`` of the parent alone); between
jobs the workers ignore SIGINT, so that no job is lost and the pool never hangs.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable

from stable_baselines3.common.callbacks import BaseCallback

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequests:
    """A context in which SIGINT and SIGTERM are requests to stop (see the module
    docstring); ``requested`` tells whether one came. Off the main thread (no handlers
    can be set there) it changes nothing."""

    def __init__(self, shared=None):
        self.armed = False
        self.shared = shared  # a multiprocessing Event the parent of a worker pool sets
        self._signalled = False
        self._previous: dict[int, object] = {}

    @property
    def requested(self) -> bool:
        return self._signalled or (self.shared is not None and self.shared.is_set())

    def _handle(self, signum, frame) -> None:
        if self._signalled:
            return  # the first request is being acted on
        self._signalled = True
        if not self.armed:
            raise KeyboardInterrupt

    def __enter__(self) -> StopRequests:
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in STOP_SIGNALS}
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous = {}


class StopOnRequest(BaseCallback):
    """Ends ``learn`` at the next environment step once a stop was requested."""

    def __init__(self, requests: StopRequests):
        super().__init__()
        self.requests = requests

    def _on_step(self) -> bool:
        return not self.requests.requested


def interrupted_summary(algo: str, seed: int, checkpoint: str | None = None,
                        timesteps: int | None = None) -> dict:
    """What a run returns when a stop request ended it (``checkpoint`` None: it had not
    begun training)."""
    return {"algo": algo, "seed": seed, "interrupted": True, "checkpoint": checkpoint,
            "timesteps": timesteps}


def run_stoppable(run: Callable[[StopRequests], dict], algo: str, seed: int,
                  shared=None) -> dict:
    """``run(requests)`` with Ctrl-C and SIGTERM as stop requests; a request before
    training began (``KeyboardInterrupt``) returns :func:`interrupted_summary`."""
    with StopRequests(shared) as requests:
        try:
            return run(requests)
        except KeyboardInterrupt:
            return interrupted_summary(algo, seed)
