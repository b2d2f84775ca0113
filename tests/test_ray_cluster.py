"""Ray as on a cluster: a head node started apart (``ray start --head`` in its own folder),
joined through ``--address`` by ``sur-eval run`` and ``sur-train`` from another folder with
relative paths; the results equal the local backend's. Also: without ``--address`` a
private Ray starts even when ``RAY_ADDRESS`` names a running cluster, and an address where
nothing listens is a one-line error, not a hang.

The head is stopped through the process that started it (SIGTERM to ``ray start --block``,
which ends the Ray processes it began): ``ray stop`` would end every Ray on the machine.
Its traffic stays on this machine (Ray names the node by the machine's own address).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import torch
from test_train import small_config

from eval.cli import main as eval_main
from eval.results import read_results
from sur_gym.scenarios import load_scenario
from train.cli import main as train_main

TESTS_DIR = Path(__file__).resolve().parent
RAY = Path(sys.executable).with_name("ray")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return True
    except OSError:
        return False


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    """A two-CPU Ray head node started in its own folder; yields its address."""
    cwd = tmp_path_factory.mktemp("head-cwd")
    temp_dir = tempfile.mkdtemp(prefix="sur-ray-", dir="/tmp")  # sockets: short paths
    port = free_port()
    env = {**os.environ,
           "PYTHONPATH": os.pathsep.join([str(TESTS_DIR), os.environ.get("PYTHONPATH", "")]),
           "RAY_GRACEFUL_SHUTDOWN_DRAIN_TIMEOUT_S": "0"}  # SIGTERM stops at once
    log = (cwd / "head.log").open("w")
    started = time.perf_counter()
    proc = subprocess.Popen(
        [str(RAY), "start", "--head", "--block", f"--port={port}", "--num-cpus=2",
         "--disable-usage-stats", "--include-dashboard=false", f"--temp-dir={temp_dir}"],
        cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        while not _listening(port):
            assert proc.poll() is None, (cwd / "head.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "the Ray head did not start in 90 s"
            time.sleep(0.2)
        print(f"ray head up in {time.perf_counter() - started:.1f} s")
        yield {"address": f"127.0.0.1:{port}", "cwd": cwd}
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()
        shutil.rmtree(temp_dir, ignore_errors=True)


def _short_table3(folder: Path) -> Path:
    scene = load_scenario("table3").to_dict()
    scene.update(name="table3_short", time_limit_s=8.0)
    path = folder / "scenes" / "short.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(scene))
    return path


def test_eval_and_train_through_address_match_the_local_backend(head, tmp_path,
                                                                  monkeypatch, capsys):
    driver = tmp_path / "driver"
    driver.mkdir()
    _short_table3(driver)
    monkeypatch.chdir(driver)  # every path below is relative to the driver's folder
    common = ["run", "--policy", "pid", "--scenario", "scenes/short.json", "--episodes",
              "3", "--no-progress", "--resamples", "200"]
    t0 = time.perf_counter()
    assert eval_main([*common, "--backend", "ray", "--address", head["address"],
                      "--workers", "2", "--out", "cluster.json"]) == 0
    t_eval = time.perf_counter() - t0
    assert eval_main([*common, "--backend", "local", "--workers", "1",
                      "--out", "local.json"]) == 0
    cluster, local = read_results("cluster.json"), read_results("local.json")
    assert cluster.meta.settings["backend"] == "ray"
    assert [e.seed for e in cluster.episodes] == [0, 1, 2]
    assert cluster.episodes == local.episodes  # same episodes, same numbers

    config = small_config(driver, "ppo").name  # ppo.yml in the driver's folder
    train = ["--algo", "ppo", "--hyperparams", config, "--timesteps", "64",
             "--eval-freq", "100000", "--checkpoint-freq", "100000", "--no-progress"]
    t0 = time.perf_counter()
    assert train_main([*train, "--seeds", "0", "1", "--workers", "2", "--backend", "ray",
                       "--address", head["address"], "--out", "cluster_runs"]) == 0
    t_train = time.perf_counter() - t0
    assert train_main([*train, "--seed", "1", "--out", "local_runs"]) == 0
    out = capsys.readouterr().out
    assert "sur-eval run --policy cluster_runs/ppo/seed1/export" in out
    for seed in (0, 1):  # written where the driver runs, not in the head's folder
        assert (driver / "cluster_runs" / "ppo" / f"seed{seed}" / "run.json").is_file()
    assert not list(head["cwd"].glob("**/run.json"))
    a = torch.load(driver / "cluster_runs/ppo/seed1/export/policy.pt", weights_only=True)
    b = torch.load(driver / "local_runs/ppo/seed1/export/policy.pt", weights_only=True)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    print(f"through --address: sur-eval {t_eval:.1f} s, sur-train (2 seeds) {t_train:.1f} s")


def test_without_address_a_private_ray_starts_beside_a_running_cluster(head, tmp_path,
                                                                       monkeypatch):
    # Ray would join the cluster named here; before the fix sur-eval then failed ("When
    # connecting to an existing cluster, num_cpus and num_gpus must not be provided")
    monkeypatch.setenv("RAY_ADDRESS", head["address"])
    monkeypatch.chdir(tmp_path)
    _short_table3(tmp_path)
    assert eval_main(["run", "--policy", "pid", "--scenario", "scenes/short.json",
                      "--episodes", "1", "--no-progress", "--resamples", "100",
                      "--backend", "ray", "--workers", "1", "--out", "r.json"]) == 0
    assert read_results("r.json").episodes[0].seed == 0


def test_an_address_where_no_cluster_listens_is_a_one_line_error(tmp_path, capsys):
    port = free_port()  # nothing listens there
    started = time.perf_counter()
    assert eval_main(["run", "--policy", "pid", "--scenario", "table3", "--episodes", "1",
                      "--backend", "ray", "--address", f"127.0.0.1:{port}",
                      "--no-progress"]) == 1
    err = capsys.readouterr().err.strip()
    assert f"no Ray cluster answers at 127.0.0.1:{port}" in err and len(err.splitlines()) == 1
    assert train_main(["--algo", "ppo", "--backend", "ray", "--address",
                       f"127.0.0.1:{port}", "--out", str(tmp_path), "--timesteps", "64"]) == 1
    assert "no Ray cluster answers" in capsys.readouterr().err
    assert time.perf_counter() - started < 30  # Ray alone waits for minutes
