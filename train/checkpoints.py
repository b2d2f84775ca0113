"""Checkpoints that a kill cannot tear, and resuming from the newest one that is whole.

SB3's ``CheckpointCallback`` writes each file in place, the model first, so a kill
during a write leaves a torn zip or a torn statistics file beside a whole model.
:class:`AtomicCheckpoint` writes every file to a temporary name and renames it, the
VecNormalize statistics and the replay buffer first and the model zip last: a
``model_<n>_steps.zip`` exists only once its checkpoint is complete.

:func:`saved_checkpoints` lists a run's checkpoints newest first; a resume
(``train.run``) tries them in that order and skips, with a message, one that does not load
(a torn file from an older run, a disk error), so that a bad newest checkpoint costs the
steps since the previous one, not the run. Loading one unpickles its files: only with
the user's trust (``--resume`` needs ``--trust-model``).
"""

from __future__ import annotations

import contextlib
import os
import re
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path

from stable_baselines3.common.callbacks import CheckpointCallback

PREFIX = "model"
_MODEL_RE = re.compile(rf"^{PREFIX}_(\d+)_steps\.zip$")
#: what every SB3 model zip holds (``BaseAlgorithm.save``)
_ZIP_MEMBERS = ("data", "policy.pth")


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message says which file and why."""


def atomic_save(target: Path, save: Callable[[str], object]) -> Path:
    """``save(temporary path)``, then fsync and rename onto ``target``: ``target`` is the
    old file or the whole new one, never a part. The temporary name starts with a dot and
    ends in ``.tmp``, so no listing of checkpoints sees it."""
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        save(str(tmp))
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return target


def checkpoint_files(folder: Path, steps: int) -> dict[str, Path]:
    """The files of the checkpoint at ``steps`` (SB3's names, so that SB3 tools and
    ``policies.agents.load_agent_file`` read them as before)."""
    return {"model": folder / f"{PREFIX}_{steps}_steps.zip",
            "vecnormalize": folder / f"{PREFIX}_vecnormalize_{steps}_steps.pkl",
            "replay_buffer": folder / f"{PREFIX}_replay_buffer_{steps}_steps.pkl"}


def write_checkpoint(model, folder: Path, replay_buffer: bool) -> Path:
    """Save ``model`` at its step count into ``folder``; returns the model zip's path."""
    folder.mkdir(parents=True, exist_ok=True)
    files = checkpoint_files(folder, int(model.num_timesteps))
    vec_normalize = model.get_vec_normalize_env()
    if vec_normalize is not None:
        atomic_save(files["vecnormalize"], vec_normalize.save)
    if replay_buffer and getattr(model, "replay_buffer", None) is not None:
        atomic_save(files["replay_buffer"], model.save_replay_buffer)
    return atomic_save(files["model"], model.save)  # last: it marks the checkpoint whole


class AtomicCheckpoint(CheckpointCallback):
    """SB3's ``CheckpointCallback`` (same arguments, same file names) with every file
    written atomically and the model zip last; ``save_now()`` writes one at once (the
    final checkpoint of an interrupted run)."""

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            self.save_now()
        return True

    def save_now(self) -> Path:
        return write_checkpoint(self.model, Path(self.save_path), self.save_replay_buffer)


def saved_checkpoints(folder: Path) -> Iterator[tuple[Path, int]]:
    """(model zip, steps) of the checkpoints in ``folder``, newest first."""
    found = []
    for f in folder.glob(f"{PREFIX}_*_steps.zip") if folder.is_dir() else ():
        m = _MODEL_RE.match(f.name)
        if m:
            found.append((f, int(m.group(1))))
    return iter(sorted(found, key=lambda item: -item[1]))


def check_model_zip(path: Path) -> None:
    """A whole SB3 model zip: every member's CRC matches, ``data`` and the policy are in
    it (reads the bytes, unpickles nothing)."""
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
            missing = [m for m in _ZIP_MEMBERS if m not in z.namelist()]
    except (zipfile.BadZipFile, OSError, EOFError) as err:
        raise CheckpointError(f"{path.name} is not a whole zip ({err})") from None
    if bad is not None:
        raise CheckpointError(f"{path.name}: member {bad} is corrupt")
    if missing:
        raise CheckpointError(f"{path.name}: no {', '.join(missing)} (not an SB3 model)")
