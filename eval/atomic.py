"""Atomic file writes: a reader sees the old file or the complete new one, never a part.

The content goes to a temporary file in the target's directory (same file system), is
flushed and fsynced, then ``os.replace`` swaps it in. If the writer raises, the temporary
file is removed and the target is left as it was. :func:`atomic_write_many` writes several
files as a unit (a report's JSON, Markdown and HTML: all new or all old).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w", encoding: str | None = "utf-8"
                ) -> Iterator[IO]:
    """``with atomic_open(path) as f: f.write(...)``; ``path`` appears only on success."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    fd, tmp = _temporary_beside(target)
    try:
        with os.fdopen(fd, mode, encoding=None if "b" in mode else encoding) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _temporary_beside(target: Path) -> tuple[int, str]:
    """A new temporary file in ``target``'s folder (made if missing): (fd, path)."""
    if target.is_dir():
        raise IsADirectoryError(f"{target} is a folder, not a file")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a normal file follows umask
    return fd, tmp


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` atomically."""
    with atomic_open(path, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)


@contextlib.contextmanager
def signals_deferred(signums: tuple[int, ...] = (signal.SIGINT, signal.SIGTERM)
                     ) -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM until the block ends, then act on them as usual: for a few
    renames that must happen together. Python runs signal handlers in the main thread, so
    recording handlers there catch a signal whichever thread the OS gave it to; off the
    main thread (no handlers can be set) the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum))
                for s in signums}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for s in dict.fromkeys(caught):
            signal.raise_signal(s)  # now the usual handler runs (KeyboardInterrupt, ...)


def atomic_write_many(contents: Mapping[str | os.PathLike, str | bytes]) -> None:
    """Write several files as a unit: every one new, or (on an error or a signal before
    the swap) every one as it was. Each content goes to a temporary file first; the swap
    is one rename per file with signals deferred. A crash of the machine during the swap
    can still leave a mix: a file system has no multi-file transaction."""
    staged: list[tuple[str, Path]] = []
    try:
        for path, data in contents.items():
            target = Path(path)
            fd, tmp = _temporary_beside(target)
            staged.append((tmp, target))
            with os.fdopen(fd, "wb") as f:
                f.write(data if isinstance(data, bytes) else data.encode("utf-8"))
                f.flush()
                os.fsync(f.fileno())
        with signals_deferred():
            for tmp, target in staged:
                os.replace(tmp, target)
    except BaseException:
        for tmp, _ in staged:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise
