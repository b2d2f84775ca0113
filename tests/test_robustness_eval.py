"""sur-eval under bad input (issue 16; docs/robustness.md): results files that contradict
themselves are refused, bad arguments and output paths end with exit 2 and one line
before any work, and the leaderboard's reports are written as a unit."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest
from test_eval_support import TEST_POLICY, synthetic_leaderboard, synthetic_results

from eval import report
from eval.atomic import atomic_write_many, signals_deferred
from eval.cli import main
from eval.compare import compare
from eval.results import ResultsError, read_results
from sur_gym.scenarios import load_scenario


@pytest.fixture(autouse=True)
def default_ctrl_c():
    """Python's own Ctrl-C handler while these tests run: a library that an earlier test
    used in this process may have set SIGINT to be ignored, which a subprocess would
    inherit and which would hide what these tests look for."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="module")
def results_data():
    r = synthetic_results("A", ("table3", "pool_tracking"), episodes=3)
    return json.loads(r.model_dump_json(by_alias=True))


def _edited(tmp_path: Path, data: dict, edit, name: str = "edited.json") -> Path:
    data = json.loads(json.dumps(data))
    edit(data)
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("edit, problem", [
    (lambda d: d["episodes"][0].update(success="yes"), "episodes[0].success"),
    (lambda d: d["episodes"][0].update(success=1), "episodes[0].success"),
    (lambda d: d["episodes"][0].update(collisions=True), "episodes[0].collisions"),
    (lambda d: d["episodes"][0].update(collisions=-1), "episodes[0].collisions"),
    (lambda d: d["episodes"][0].update(seed=-3), "episodes[0].seed"),
    (lambda d: d["episodes"][0].update(path_length_m=-2.0), "episodes[0].path_length_m"),
    (lambda d: d["episodes"][0].update(time_s="12"), "episodes[0].time_s"),
    (lambda d: d["episodes"][0].update(chattering=5.0), "episodes[0].chattering"),
    (lambda d: d["episodes"][0].update(max_error_m=1e400), "episodes[0].max_error_m"),
    (lambda d: d["episodes"][0].update(scenario=""), "episodes[0].scenario"),
    (lambda d: d.update(episodes=[]), "at least one episode"),
    (lambda d: d["episodes"].pop(), "aggregate.episodes: says 6, there are 5"),
    (lambda d: d["aggregate"].update(success_rate=1.0), "aggregate.success_rate: says 1.0"),
    (lambda d: d["aggregate"].update(success_rate=7.0), "aggregate.success_rate"),
    (lambda d: d["aggregate"]["time_s"].update(mean=1.0), "aggregate.time_s.mean: says 1.0"),
    (lambda d: d["aggregate"]["time_s"].update(n=99), "aggregate.time_s.n: says 99"),
    (lambda d: d["aggregate"]["time_s"].update(ci95=[2.0, 1.0]), "ci95: [2.0, 1.0] is reversed"),
    (lambda d: d["per_scenario"].pop("pool_tracking"), "per_scenario: has ['table3']"),
    (lambda d: d["per_scenario"]["table3"].update(episodes=2),
     "per_scenario.table3.episodes"),
    (lambda d: d.update(scenarios=["table3"]), "scenarios: lists ['table3']"),
    (lambda d: d["episodes"][0].update(collisions=1), "success without reaching"),
])
def test_a_results_file_that_contradicts_itself_is_refused(tmp_path, results_data, edit,
                                                           problem):
    path = _edited(tmp_path, results_data, edit)
    with pytest.raises(ResultsError) as err:
        read_results(path)
    assert problem in str(err.value)
    # and compare, which believed anything, refuses it with exit 2 and the problem
    good = _edited(tmp_path, results_data, lambda d: None, "good.json")
    assert main(["compare", str(good), str(path), "--resamples", "50"]) == 2


def test_compare_refuses_episodes_it_cannot_pair(tmp_path):
    a = synthetic_results("A", episodes=3)
    twice = a.model_copy(update={"episodes": [*a.episodes[:2], a.episodes[0]]})
    with pytest.raises(ValueError, match="more than once"):
        compare(a, twice)


def run_cli(*args) -> int:
    """``sur-eval run``'s exit status, whether argparse or the command gave it."""
    try:
        return main(["run", "--no-progress", *map(str, args)])
    except SystemExit as exit_:
        return exit_.code


@pytest.mark.parametrize("args, problem", [
    (("--seed", "-5"), "--seed: must be at least 0, got -5"),
    (("--seeds", "1000000000"), "--seeds: must be at most 1000"),  # not a billion groups
    (("--episodes", "1000000000"), "--episodes: must be at most 100000"),
    (("--scenario", "multi_swap4"), "has 4 robots"),
    (("--policy", "os:system"), "system is a builtin_function_or_method"),
    (("--policy", "json:loads"), "json:loads"),
    (("--policy", "test_robustness_eval:_raising_factory"), "calling it failed"),
])
def test_bad_run_arguments_exit_2_with_one_line(capsys, args, problem):
    argv = {"--policy": TEST_POLICY, "--scenario": "table3", "--episodes": "1",
            "--workers": "1"}
    argv.update(dict(zip(args[::2], args[1::2])))
    assert run_cli(*[x for kv in argv.items() for x in kv]) == 2
    err = capsys.readouterr().err
    assert problem in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def _raising_factory():
    raise RuntimeError("my factory needs a config file")


@pytest.fixture()
def a_file(tmp_path) -> Path:
    path = tmp_path / "a_file"
    path.write_text("x")
    return path


@pytest.mark.parametrize("option, target, problem", [
    ("--out", "a_file/results.json", "a_file is a file, not a folder"),
    ("--out", "folder", "is a folder; give a file name"),
    ("--out", "/proc/results.json", "cannot write there"),
    ("--out", "/proc/no/such/results.json", "cannot create the folder"),
    ("--video", "a_file", "a_file is a file, not a folder"),
])
def test_output_paths_are_checked_before_any_episode(tmp_path, a_file, capsys, option,
                                                     target, problem):
    if target.startswith("/proc") and not Path("/proc").is_dir():
        pytest.skip("needs Linux /proc as a folder nobody can write in")
    (tmp_path / "folder").mkdir()
    target = target if target.startswith("/") else str(tmp_path / target)
    started = time.perf_counter()
    # 1000 episodes would take minutes: a prompt exit shows nothing ran
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 1000,
                   "--workers", 1, option, target) == 2
    assert time.perf_counter() - started < 30
    err = capsys.readouterr().err
    assert problem in err and "Traceback" not in err


def test_leaderboard_out_dir_onto_a_file_exits_2_before_evaluating(a_file, capsys):
    assert main(["leaderboard", "--policies", TEST_POLICY, "--suites", "paper",
                 "--out-dir", str(a_file), "--no-progress"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


# ----- the leaderboard's reports as a unit ---------------------------------------------
@pytest.fixture(scope="module")
def leaderboard():
    return synthetic_leaderboard()


def test_an_interrupted_report_leaves_the_old_set_untouched(tmp_path, leaderboard,
                                                            monkeypatch):
    old = {name: f"old {name}" for name in report.REPORT_FILES}
    for name, text in old.items():
        (tmp_path / name).write_text(text)

    def interrupted(*args, **kwargs):  # Ctrl-C while the figures render
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "render_html", interrupted)
    with pytest.raises(KeyboardInterrupt):
        report.write_reports(leaderboard, tmp_path, figures=False)
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == old  # no temp files


def test_a_signal_during_the_swap_waits_until_every_file_is_new(tmp_path):
    paths = [tmp_path / f"f{k}" for k in range(3)]
    for p in paths:
        p.write_text("old")
    real_replace = os.replace

    def replace_then_interrupt(src, dst):
        real_replace(src, dst)
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C after the first rename

    import eval.atomic as atomic

    original = atomic.os.replace
    atomic.os.replace = replace_then_interrupt
    try:
        with pytest.raises(KeyboardInterrupt):
            atomic_write_many({p: "new" for p in paths})
    finally:
        atomic.os.replace = original
    assert [p.read_text() for p in paths] == ["new"] * 3
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f0", "f1", "f2"]


def test_signals_deferred_passes_the_signal_on_afterwards():
    with pytest.raises(KeyboardInterrupt):
        with signals_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # the handler runs here, and only records it
            reached = True
    assert reached


def test_the_reports_are_still_written_and_read_back(tmp_path, leaderboard):
    paths = report.write_reports(leaderboard, tmp_path, figures=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(report.REPORT_FILES)
    assert "table3" in paths["leaderboard.md"].read_text()
    assert load_scenario("table3").name == "table3"


@pytest.mark.parametrize("args, problem", [
    (["--policy", "nope"], "unknown policy 'nope'"),
    (["--scenario", "nope.yaml"], "scenario file not found"),
    (["--seed", "-1"], "--seed: must be at least 0"),
    (["--out", "A_FILE"], "is a file, not a folder"),
])
def test_sur_demo_bad_input_exits_2_with_one_line(a_file, capsys, args, problem):
    from eval.demo import main as demo_main

    args = [str(a_file) if a == "A_FILE" else a for a in args]
    try:
        code = demo_main(args)
    except SystemExit as exit_:
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2 and problem in err and "Traceback" not in err


def test_sur_demo_bad_input_is_one_line_on_stderr_as_a_user_sees_it(tmp_path):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "eval.demo", "--scenario", "nope.yaml",
                          "--out", str(tmp_path)], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2 and res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sur-demo: error: ") and "nope.yaml" in lines[0]


@pytest.mark.parametrize("how", ["ctrl-c to the group", "sigterm to the parent"])
def test_an_interrupted_evaluation_ends_with_one_line_and_exit_130(tmp_path, how):
    import subprocess
    import sys

    children = Path("/proc/self/task")  # Linux: a process's children are listed there
    if not children.is_dir():
        pytest.skip("needs /proc to see the worker processes start")
    repo = Path(__file__).resolve().parent.parent
    proc = subprocess.Popen(
        [sys.executable, "-m", "eval.cli", "run", "--policy", "pid", "--scenario", "paper",
         "--episodes", "50", "--workers", "2", "--no-progress", "--out",
         str(tmp_path / "r.json")], cwd=repo, stderr=subprocess.PIPE, stdout=subprocess.PIPE,
        text=True, start_new_session=True)
    listing = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
    deadline = time.time() + 120
    while time.time() < deadline and len(listing.read_text().split()) < 2:
        time.sleep(0.2)
    time.sleep(3.0)  # the workers are running episodes now
    if how == "ctrl-c to the group":
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends
    else:
        proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert err.strip() == "sur-eval: interrupted"
    assert not (tmp_path / "r.json").exists()
