"""What the project's command lines share (``sur-eval``, ``sur-demo``, ``sur-train``).

- Exit status 2 and one line for bad input: :class:`OneLineParser` (argparse without
  the usage block; ``--help`` shows every option's default) and the checks below; 130
  and one line when interrupted.
- Output paths checked before any work (:func:`check_output_file`,
  :func:`check_output_folder`): a long evaluation or a training run must not end in
  "cannot write there". Each check makes the folder the output will go to (as the writer
  would) and creates and removes a temporary file in it, so what it reports is what the
  writer would meet.
- SIGTERM unwinds like Ctrl-C (:func:`sigterm_as_interrupt`), so that ``kill`` gets the
  same clean end as a keyboard interrupt.
- One ``--backend`` (``local`` or ``ray``, :func:`backend_arg`) and ``--address`` in
  both ``sur-eval`` and ``sur-train``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from eval.backends import BACKENDS, DEPRECATED_BACKENDS, backend_name

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` names each option's default, except where there is none to name (a
    required option, a flag that is off, an unset option) or the help says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        nothing = action.default is None or action.default is False  # (0 is a default)
        if nothing or action.default == argparse.SUPPRESS or "default" in text:
            return text
        return super()._get_help_string(action)


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line, ``prog: error: message`` (exit status 2):
    the usage block is for ``--help``, which shows every option's default (its
    subcommands' parsers are of this class too)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def at_least(minimum: int, maximum: int | None = None):
    """An argparse ``type``: a whole number >= ``minimum`` (and <= ``maximum``):
    ``--timesteps 0`` and ``--seed -5`` are errors, not defaults or tracebacks, and
    ``--seeds 1000000000`` is not a plan of a billion episodes."""
    def whole_number(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum}, got {value}")
        return value
    return whole_number


def backend_arg(text: str) -> str:
    """An argparse ``type`` for ``--backend``: ``local`` or ``ray`` (``process``, a
    deprecated alias of ``local``, with a warning)."""
    try:
        return backend_name(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


BACKEND_METAVAR = "{" + ",".join(BACKENDS) + "}"
BACKEND_HELP = ("local: this process, or a pool of local processes with several workers; "
                "ray: a private local Ray instance, or the cluster at --address (extra "
                f"[ray]); {', '.join(DEPRECATED_BACKENDS)}: deprecated alias of local")
ADDRESS_HELP = ("Ray cluster to join: auto (RAY_ADDRESS, else the latest `ray start` on "
                "this machine), host:port or ray://host:10001; unset: a private local Ray "
                "with --workers CPUs. Paths are made absolute here: on a cluster of "
                "several machines they must be on storage every machine sees")


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While the block runs, SIGTERM raises ``KeyboardInterrupt`` as Ctrl-C does (worker
    pools are then shut down by the same code). Off the main thread: nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class OutputPathError(ValueError):
    """An output path that cannot be written; the message names it and says why."""


def _writable_folder(folder: Path, what: str) -> None:
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputPathError(f"{what} {folder}: {existing} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputPathError(f"{what} {folder}: cannot create the folder "
                              f"({err.strerror or err})") from None
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise OutputPathError(f"{what} {folder}: cannot write there "
                              f"({err.strerror or err})") from None


def check_output_file(path: str | os.PathLike, what: str = "output file") -> Path:
    """``path`` can be written as a file (its folder is made if missing)."""
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(f"{what} {path} is a folder; give a file name")
    _writable_folder(path.parent if str(path.parent) else Path("."), what + " folder")
    return path


def check_output_folder(path: str | os.PathLike, what: str = "output folder") -> Path:
    """``path`` is, or can be made, a folder that can be written in."""
    path = Path(path)
    _writable_folder(path, what)
    return path
