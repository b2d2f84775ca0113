"""sur-train under bad input and interruption (issue 16; docs/robustness.md): nothing of an
earlier run is lost, nothing is unpickled without --trust-model, bad arguments end with
exit 2 and one line before any run starts, torn checkpoints are skipped on resume, and
Ctrl-C or SIGTERM end with a final checkpoint and exit 130."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_train import small_config

from train.checkpoints import AtomicCheckpoint, saved_checkpoints
from train.cli import main as train_main

REPO = Path(__file__).resolve().parent.parent


def train(tmp_path: Path, *extra: str) -> int:
    """``sur-train`` on the small PPO config into ``tmp_path/runs``; its exit status."""
    args = ["--algo", "ppo", "--hyperparams", str(small_config(tmp_path, "ppo")), "--out",
            str(tmp_path / "runs"), "--eval-freq", "100000", "--checkpoint-freq", "128",
            "--no-progress", *extra]
    try:
        return train_main(args)
    except SystemExit as exit_:  # argparse
        return exit_.code


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    """A finished 256-step run (checkpoints at 128 and 256 steps)."""
    tmp = tmp_path_factory.mktemp("finished")
    assert train(tmp, "--timesteps", "256") == 0
    return tmp


def run_files(run: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*"))
            if p.is_file() and "tb" not in p.parts}


def test_a_fresh_run_refuses_an_earlier_runs_folder_and_changes_nothing(finished_run,
                                                                        capsys):
    run = finished_run / "runs" / "ppo" / "seed0"
    before = run_files(run)
    assert train(finished_run, "--timesteps", "128") == 2
    err = capsys.readouterr().err
    assert "holds an earlier run" in err and "--overwrite" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert run_files(run) == before  # final model, export, run.json, checkpoints


def test_overwrite_replaces_the_earlier_run_entirely(tmp_path):
    assert train(tmp_path, "--timesteps", "256") == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    assert train(tmp_path, "--timesteps", "128", "--overwrite") == 0
    # no checkpoint of the old run is left for a later --resume to continue
    assert [steps for _, steps in saved_checkpoints(run / "checkpoints")] == [128]
    assert json.loads((run / "run.json").read_text())["timesteps"] == 128


@pytest.mark.parametrize("extra, problem", [
    (["--timesteps", "0"], "--timesteps: must be at least 1, got 0"),
    (["--timesteps", "-5"], "--timesteps: must be at least 1, got -5"),
    (["--checkpoint-freq", "0"], "--checkpoint-freq: must be at least 1"),
    (["--eval-freq", "-1"], "--eval-freq: must be at least 1"),
    (["--n-envs", "2.5"], "--n-envs: expected a whole number"),
    (["--workers", "100000"], "--workers: must be at most 1024"),
    (["--seeds", "0", "0"], "--seeds: [0] given more than once"),
    (["--seeds", "-1"], "--seeds: must be at least 0"),
    (["--resume"], "--resume loads the run's checkpoints, which unpickle code"),
    (["--resume", "--trust-model", "--overwrite"], "choose one"),
    (["--init-from", "no/such/agent"], "no card.json"),
])
def test_bad_arguments_exit_2_with_one_line_before_any_run(tmp_path, capsys, extra,
                                                            problem):
    assert train(tmp_path, *extra) == 2
    err = capsys.readouterr().err
    assert problem in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "runs" / "ppo").exists()


@pytest.mark.parametrize("content, problem", [
    (None, "hyperparameter file not found"),
    (b"\xff\xfe\x00binary", "cannot read the hyperparameter file"),
    (b"SUR-Obstacles-v1: [unclosed", "not valid YAML"),
    (b"SUR-Obstacles-v1: {n_timesteps: 10}\nSUR-Obstacles-v1: {n_timesteps: 20}\n",
     "duplicate key 'SUR-Obstacles-v1'"),
    (b"SUR-Obstacles-v1: {n_timesteps: 10, n_envs: 0}\n", "n_envs"),
])
def test_a_bad_or_missing_yaml_exits_2_with_one_line(tmp_path, capsys, content, problem):
    path = tmp_path / "bad.yml"
    if content is not None:
        path.write_bytes(content)
    args = ["--algo", "ppo", "--hyperparams", str(path), "--out", str(tmp_path / "runs")]
    assert train_main(args) == 2
    err = capsys.readouterr().err
    assert problem in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_resume_skips_a_torn_checkpoint_for_the_one_before(tmp_path, capsys):
    assert train(tmp_path, "--timesteps", "256") == 0
    checkpoints = tmp_path / "runs" / "ppo" / "seed0" / "checkpoints"
    newest = checkpoints / "model_256_steps.zip"
    newest.write_bytes(newest.read_bytes()[:1000])  # a kill during SB3's in-place write
    assert train(tmp_path, "--timesteps", "384", "--resume", "--trust-model") == 0
    err = capsys.readouterr().err
    assert "skipping checkpoint" in err and "model_256_steps.zip" in err
    summary = json.loads((tmp_path / "runs" / "ppo" / "seed0" / "run.json").read_text())
    assert summary["resumed_from_steps"] == 128 and summary["timesteps"] >= 384


def test_resume_skips_a_checkpoint_with_torn_statistics(tmp_path, capsys):
    assert train(tmp_path, "--timesteps", "256") == 0
    stats = tmp_path / "runs" / "ppo" / "seed0" / "checkpoints" / \
        "model_vecnormalize_256_steps.pkl"
    stats.write_bytes(stats.read_bytes()[:50])
    assert train(tmp_path, "--timesteps", "384", "--resume", "--trust-model") == 0
    assert "model_vecnormalize_256_steps.pkl does not load" in capsys.readouterr().err
    summary = json.loads((tmp_path / "runs" / "ppo" / "seed0" / "run.json").read_text())
    assert summary["resumed_from_steps"] == 128


def test_a_checkpoint_whose_write_fails_leaves_no_file_behind(tmp_path):
    class FailingModel:
        num_timesteps = 64

        def get_vec_normalize_env(self):
            return None

        def save(self, path):
            Path(path).write_bytes(b"PK half a zip")
            raise OSError("disk full")

    callback = AtomicCheckpoint(1, str(tmp_path), name_prefix="model")
    callback.model = FailingModel()
    with pytest.raises(OSError, match="disk full"):
        callback.save_now()
    assert list(tmp_path.iterdir()) == []  # neither a torn model_64_steps.zip nor a temp


def _when_checkpointed(folder: Path, action, timeout_s: float = 300.0) -> threading.Thread:
    """Run ``action()`` in a thread as soon as ``folder`` holds a checkpoint."""
    def watch():
        deadline = time.time() + timeout_s
        while time.time() < deadline and not any(saved_checkpoints(folder)):
            time.sleep(0.1)
        action()
    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def test_ctrl_c_stops_with_a_final_checkpoint_and_exit_130(tmp_path, capsys):
    checkpoints = tmp_path / "runs" / "ppo" / "seed0" / "checkpoints"
    _when_checkpointed(checkpoints, lambda: os.kill(os.getpid(), signal.SIGINT))
    assert train(tmp_path, "--timesteps", "10000000") == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "interrupted: ppo seed 0: final checkpoint" in err and "--resume" in err
    newest, steps = next(saved_checkpoints(checkpoints))
    assert str(newest) in err and 128 <= steps < 10000000
    assert not (tmp_path / "runs" / "ppo" / "seed0" / "final_model.zip").exists()
    # the final checkpoint is whole: the run resumes from it
    assert train(tmp_path, "--timesteps", str(steps + 128), "--resume", "--trust-model") == 0
    summary = json.loads((tmp_path / "runs" / "ppo" / "seed0" / "run.json").read_text())
    assert summary["resumed_from_steps"] == steps


def test_sigterm_to_the_parent_stops_every_worker_with_a_checkpoint(tmp_path):
    config = small_config(tmp_path, "ppo")
    cmd = [sys.executable, "-m", "train.cli", "--algo", "ppo", "--hyperparams", str(config),
           "--out", str(tmp_path / "runs"), "--timesteps", "10000000", "--eval-freq",
           "100000", "--checkpoint-freq", "128", "--no-progress", "--seeds", "0", "1",
           "--workers", "2"]
    proc = subprocess.Popen(cmd, cwd=REPO, stderr=subprocess.PIPE, text=True)
    folders = [tmp_path / "runs" / "ppo" / f"seed{k}" / "checkpoints" for k in (0, 1)]
    deadline = time.time() + 300
    while time.time() < deadline and not all(any(saved_checkpoints(f)) for f in folders):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)  # the parent only, as `kill` sends it
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if "interrupted" in line]
    assert len(lines) == 2 and all("final checkpoint" in line for line in lines)
