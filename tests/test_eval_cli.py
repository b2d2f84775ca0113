"""sur-eval end to end on tiny runs: run, seeds, suites, policies, compare, plot, list,
video, Ray (the cluster case: tests/test_ray_cluster.py), tables, help, default workers."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from rich.console import Console
from test_eval_support import TEST_POLICY, synthetic_results

from eval.backends import WORK_PER_WORKER_S, auto_workers
from eval.cli import build_parser, main, print_results_table
from eval.evaluate import episode_seeds, plan
from eval.results import read_leaderboard, read_results, write_results
from eval.suites import STANDARD_SUITES, SuiteError, available_suites, load_suite, resolve
from policies import PolicyError, load_policy
from sur_gym.scenarios import SHIPPED_SCENARIOS, load_scenario

TESTS_DIR = Path(__file__).resolve().parent
IMPORT_SPEC = "test_eval_support:ConstantPolicy"  # importable in spawned workers too


def run_cli(*args):
    return main(["run", "--no-progress", "--resamples", "200", *map(str, args)])


@pytest.fixture(scope="module")
def table3_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "r.json"
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 2,
                   "--workers", 1, "--out", out) == 0
    return read_results(out)


def test_run_end_to_end(table3_run):
    r = table3_run
    assert r.policy == TEST_POLICY and r.scenario == "table3"
    assert [(e.scenario, e.seed, e.seed_group) for e in r.episodes] == [
        ("table3", 0, 0), ("table3", 1, 0)]
    # straight ahead at half surge hits OS1, the post halfway along the path
    assert all(e.collisions == 1 and not e.success for e in r.episodes)
    assert r.aggregate.episodes == 2 and r.aggregate.success_rate == 0.0
    assert r.aggregate.max_error_m.n == 0  # over successful episodes only
    assert r.aggregate.rms_error_m.n == 2
    assert r.meta.settings["episodes"] == 2 and r.meta.hardware["cpu_count"] >= 1
    assert len(r.trajectories) == 1 and r.trajectories[0].seed == 0
    assert load_scenario(r.scenes["table3"]).name == "table3"


def test_seed_groups_and_batches():
    assert episode_seeds(5, 3, 2) == [(5, 6, 7), (1005, 1006, 1007)]
    with pytest.raises(ValueError, match="at most 1000 episodes"):
        episode_seeds(0, 1001, 2)
    paper = load_suite("paper")
    jobs = plan("p", paper, episodes=10, seed_groups=5, min_jobs=3)  # 300 episodes
    assert [len(j.episodes) for j in jobs] == [100, 100, 100]
    assert all(len(j.scenarios) == 6 for j in jobs)  # scenarios mixed in every job
    assert jobs[0].episodes[0][0] in ("case1_tracking", "case2_static", "case3_moving")
    every = sorted(e for j in jobs for e in j.episodes)
    assert len(set(every)) == 300 and ("table3", 4003, 4) in every
    assert len(plan("p", resolve("table3"), episodes=2, min_jobs=2)) == 2


def test_process_pool_gives_the_same_episodes(tmp_path, table3_run):
    out = tmp_path / "pool.json"
    assert run_cli("--policy", IMPORT_SPEC, "--scenario", "table3", "--episodes", 2,
                   "--seeds", 2, "--workers", 2, "--trajectories", "none", "--out", out) == 0
    r = read_results(out)
    assert [(e.seed, e.seed_group) for e in r.episodes] == [(0, 0), (1, 0), (1000, 1),
                                                            (1001, 1)]
    assert r.trajectories == []
    assert r.episodes[:2] == table3_run.episodes  # same seeds, same numbers, any backend


def test_a_failing_job_in_a_worker_is_reported_with_the_job(tmp_path, capsys):
    assert run_cli("--policy", "test_eval_support:FailingPolicy", "--scenario", "table3",
                   "--episodes", 2, "--workers", 2, "--out", tmp_path / "x.json") == 1
    err = capsys.readouterr().err
    assert "job failed" in err and "table3" in err and "policy exploded" in err
    assert not (tmp_path / "x.json").exists()


def test_module_entry_point_runs(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS_DIR),
                                                        os.environ.get("PYTHONPATH", "")])}
    res = subprocess.run([sys.executable, "-m", "eval.cli", "run", "--policy", IMPORT_SPEC,
                          "--scenario", "table3", "--episodes", "1", "--workers", "1",
                          "--no-progress", "--out", str(tmp_path / "m.json")],
                         capture_output=True, text=True, env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    assert read_results(tmp_path / "m.json").episodes[0].seed == 0


def test_unknown_policy_lists_the_known_ones(capsys):
    assert run_cli("--policy", "no-such-policy", "--scenario", "table3") == 2
    err = capsys.readouterr().err
    assert "unknown policy 'no-such-policy'" in err
    assert TEST_POLICY in err and "known policies" in err
    with pytest.raises(PolicyError, match="cannot import"):
        load_policy("no_such_module:Policy")


def test_unknown_scenario_lists_scenarios_and_suites(capsys):
    assert run_cli("--policy", TEST_POLICY, "--scenario", "no_such_scenario") == 2
    err = capsys.readouterr().err
    assert "table3" in err and "paper" in err


def test_model_file_without_a_loader_or_corrupt_is_a_clear_error(tmp_path):
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(PolicyError, match="model.zip"):
        load_policy(str(bad), trust=True)


# ----- suites --------------------------------------------------------------------------
def test_standard_suites():
    assert set(STANDARD_SUITES) <= set(available_suites())
    assert load_suite("paper").names == SHIPPED_SCENARIOS
    for level in ("easy", "medium", "hard"):
        s = load_suite(f"procedural-{level}")
        assert len(s.names) >= 50 and all(n.startswith(f"procedural-{level}@")
                                          for n in s.names)


def test_scenario_file_and_suite_file_work_like_shipped_ones(tmp_path):
    scene = load_scenario("table3").to_dict()
    scene["name"] = "my_pool"
    (tmp_path / "layouts").mkdir()
    (tmp_path / "layouts" / "my_pool.yaml").write_text(json.dumps(scene))
    single = resolve(tmp_path / "layouts" / "my_pool.yaml")
    assert single.names == ("my_pool",) and not single.is_suite
    (tmp_path / "mine.yaml").write_text(
        "schema: sur-suite/1\nname: mine\nscenarios:\n  - layouts/my_pool.yaml\n"
        "  - procedural-easy@3\n")
    suite = resolve(tmp_path / "mine.yaml")
    assert suite.name == "mine" and suite.names == ("my_pool", "procedural-easy@3")
    assert Path(suite.specs[0]).is_absolute()
    out = tmp_path / "r.json"
    assert run_cli("--policy", TEST_POLICY, "--scenario", tmp_path / "mine.yaml",
                   "--episodes", 1, "--workers", 1, "--out", out) == 0
    assert list(read_results(out).per_scenario) == ["my_pool", "procedural-easy@3"]


@pytest.mark.parametrize("text, expected", [
    ("schema: sur-suite/1\nname: x\nscenarios: []\n", "scenarios: List should have at least"),
    ("schema: sur-suite/1\nname: x\nscenario: [table3]\n", "scenario: unknown key"),
    ("schema: sur-suite/1\nname: x\nscenarios: [table3, nope]\n", "scenarios[1] (nope)"),
    ("schema: sur-suite/1\nname: x\nscenarios: [table3, table3]\n", "names must be unique"),
    ("schema: sur-suite/1\nname: x\nscenarios: [missing.yaml]\n", "missing.yaml"),
])
def test_invalid_suite_files(tmp_path, text, expected):
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(SuiteError) as err:
        load_suite(tmp_path / "s.yaml")
    assert expected in str(err.value)


# ----- compare -------------------------------------------------------------------------
def test_compare(tmp_path, capsys):
    a = write_results(tmp_path / "a.json", synthetic_results("A", episodes=6))
    b = write_results(tmp_path / "b.json", synthetic_results("B", episodes=6, offset=0.2))
    assert main(["compare", str(a), str(b), "--resamples", "300"]) == 0
    out = capsys.readouterr().out
    assert "Max error (cm)" in out and "B worse" in out
    assert main(["compare", str(a), str(b), "--json", "--resamples", "300"]) == 0
    data = json.loads(capsys.readouterr().out)
    max_err = data["metrics"]["max_error_m"]
    assert max_err["diff"] == pytest.approx(0.2, abs=0.005)  # SI units in JSON
    assert max_err["ci95"][0] > 0 and max_err["verdict"] == "B worse"
    assert data["metrics"]["success"]["verdict"] == "no clear difference"
    (tmp_path / "bad.json").write_text("{}")
    assert main(["compare", str(a), str(tmp_path / "bad.json")]) == 2
    assert "no \"schema\" key" in capsys.readouterr().err


# ----- video and Ray -------------------------------------------------------------------
def test_video(tmp_path):
    from PIL import Image

    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 1,
                   "--workers", 1, "--video", tmp_path / "vid", "--video-frames", 6) == 0
    gif = tmp_path / "vid" / f"{TEST_POLICY}_table3_seed0.gif"
    with Image.open(gif) as im:
        assert im.n_frames >= 3 and im.size == (960, 480)


def test_ray_backend(tmp_path, monkeypatch, table3_run):
    # Ray is in the set-up (extra [ray]): no skip
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS_DIR),
                                                      os.environ.get("PYTHONPATH", "")]))
    out = tmp_path / "ray.json"
    assert run_cli("--policy", IMPORT_SPEC, "--scenario", "table3", "--episodes", 2,
                   "--backend", "ray", "--workers", 1, "--out", out) == 0
    assert read_results(out).episodes == table3_run.episodes


def test_video_mp4_without_a_system_ffmpeg(tmp_path, monkeypatch):
    import imageio_ffmpeg

    monkeypatch.setenv("PATH", str(tmp_path / "no-bin"))  # no ffmpeg on the PATH
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 1,
                   "--workers", 1, "--video", tmp_path, "--video-format", "mp4",
                   "--video-frames", 4) == 0
    mp4 = tmp_path / f"{TEST_POLICY}_table3_seed0.mp4"
    assert mp4.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    frames = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(frames)
    assert meta["size"] == (960, 480) and meta["codec"] == "h264"
    assert sum(1 for _ in frames) >= 3
    frames.close()
    assert not list(tmp_path.glob(".*.tmp.mp4"))


def test_leaderboard_end_to_end_and_rerender(tmp_path, capsys):
    (tmp_path / "tiny.yaml").write_text("schema: sur-suite/1\nname: tiny\n"
                                        "scenarios: [table3]\n")
    out = tmp_path / "reports"
    assert main(["leaderboard", "--policies", TEST_POLICY, "--suites",
                 str(tmp_path / "tiny.yaml"), "--seeds", "1", "--episodes", "2",
                 "--workers", "1", "--no-progress", "--resamples", "200",
                 "--out-dir", str(out)]) == 0
    lb = read_leaderboard(out / "leaderboard.json")
    assert lb.policies == [TEST_POLICY] and lb.suites == {"tiny": ["table3"]}
    assert lb.protocol["seed_groups"] == 1 and lb.protocol["episodes"] == 2
    assert "table3" in (out / "leaderboard.md").read_text()
    (out / "leaderboard.html").unlink()
    assert main(["leaderboard", "--from", str(out / "leaderboard.json"), "--out-dir",
                 str(out)]) == 0
    assert (out / "leaderboard.html").read_text().startswith("<!DOCTYPE html>")
    assert main(["leaderboard", "--policies", "nope", "--out-dir", str(out)]) == 2
    assert "unknown policy 'nope'" in capsys.readouterr().err


def test_exported_agent_folder_runs_like_a_baseline(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    from train.export import export_agent

    model = PPO("MlpPolicy", gym.make("SUR-Obstacles-v0", scenario="table3"), n_steps=64,
                batch_size=32, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    folder = export_agent(model, None, tmp_path / "tiny-agent", {"name": "tiny"})
    short = load_scenario("table3").to_dict()
    short.update(name="table3_short", time_limit_s=3.0)  # an untrained agent just drifts
    (tmp_path / "short.json").write_text(json.dumps(short))
    out = tmp_path / "agent.json"
    assert run_cli("--policy", folder, "--scenario", tmp_path / "short.json", "--episodes", 1,
                   "--workers", 1, "--out", out) == 0
    assert read_results(out).episodes[0].time_s == pytest.approx(3.0)


# ----- --json, plot, list, tables, help, workers ---------------------------------------
def test_run_json_writes_the_results_alone_to_stdout(tmp_path, capsys):
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 2,
                   "--workers", 1, "--json", "--out", tmp_path / "r.json") == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)  # stdout is the JSON and nothing else
    assert data["schema"] == "sur-eval/1" and len(data["episodes"]) == 2
    assert data == json.loads((tmp_path / "r.json").read_text())
    assert "Success (%)" in captured.err and "wrote" in captured.err  # the rest: stderr


def test_plot_overlays_several_results_files(tmp_path, table3_run, capsys):
    a = write_results(tmp_path / "a.json", table3_run)
    b = write_results(tmp_path / "b.json", synthetic_results("other", episodes=3))
    fig = tmp_path / "figs" / "fig.png"
    assert main(["plot", str(a), str(b), "--out", str(fig), "--dpi", "40"]) == 0
    from PIL import Image

    with Image.open(fig) as im:
        assert im.format == "PNG" and im.size[1] > im.size[0] / 2  # views above errors
    assert f"table3: {TEST_POLICY}, other" in capsys.readouterr().out
    none = tmp_path / "none.json"
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 1,
                   "--workers", 1, "--trajectories", "none", "--out", none) == 0
    capsys.readouterr()
    for args, problem in (([str(a), str(none)], "no trajectories recorded"),
                          ([str(a), "--scenario", "case2_static"], "no trajectory of "
                                                                    "scenario 'case2_static'"),
                          ([str(tmp_path / "missing.json")], "missing.json")):
        assert main(["plot", *args, "--out", str(tmp_path / "x.png")]) == 2
        err = capsys.readouterr().err.strip()
        assert problem in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_list_names_the_multi_robot_scenarios(capsys):
    from sur_gym.scenarios import SHIPPED_MULTI_SCENARIOS

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in SHIPPED_MULTI_SCENARIOS)
    assert "procedural-multi" in out


def test_results_tables_fit_100_columns_without_cutting_a_cell():
    results = synthetic_results("a-policy-name", scenarios=("table3", "case1_tracking",
                                                             "case2_static", "pool_tracking"),
                                episodes=5)
    console = Console(width=100, record=True, color_system=None)
    print_results_table(console, results)
    text = console.export_text()
    assert max(map(len, text.splitlines())) <= 100
    assert "…" not in text
    from eval import tables

    for column in tables.COLUMNS:
        assert tables.header(column) in text
        for agg in [*results.per_scenario.values(), results.aggregate]:
            point, ci = tables.cell_parts(agg, column)
            assert point in text and ci in text  # whole, on one line each
    for name in [*results.per_scenario, "all"]:
        assert name in text


def test_compare_table_fits_100_columns(tmp_path):
    a = write_results(tmp_path / "a.json", synthetic_results("A", episodes=6))
    b = write_results(tmp_path / "b.json", synthetic_results("B", episodes=6, offset=0.2))
    res = subprocess.run([sys.executable, "-m", "eval.cli", "compare", str(a), str(b),
                          "--resamples", "200"], capture_output=True, text=True,
                         env={**os.environ, "COLUMNS": "100"}, timeout=120)
    assert res.returncode == 0, res.stderr
    assert max(map(len, res.stdout.splitlines())) <= 100 and "…" not in res.stdout
    assert "Max tracking error (cm)" in res.stdout and "no clear difference" in res.stdout


def test_every_option_has_help_and_its_default_shown():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        for action in p._actions:
            assert action.help, f"sur-eval {name} {action.option_strings}: no help"
    text = sub.choices["run"].format_help()
    assert "(default: 10)" in text and "(default: local)" in text


def test_deprecated_backend_name_still_works_with_a_warning(tmp_path, caplog, table3_run):
    out = tmp_path / "p.json"
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 2,
                   "--workers", 1, "--backend", "process", "--out", out) == 0
    assert "--backend process is deprecated" in caplog.text and "local" in caplog.text
    r = read_results(out)
    assert r.meta.settings["backend"] == "local" and r.episodes == table3_run.episodes


def test_default_workers_follow_the_work(tmp_path):
    assert auto_workers(7_000, cores=2) == 1  # paper x 10 episodes: one process
    assert auto_workers(WORK_PER_WORKER_S * 2, cores=2) == 2
    assert auto_workers(WORK_PER_WORKER_S * 50, cores=4) == 4  # never above the cores
    out = tmp_path / "r.json"
    assert run_cli("--policy", TEST_POLICY, "--scenario", "table3", "--episodes", 2,
                   "--out", out) == 0
    assert read_results(out).meta.settings["workers"] == 1


def test_an_unknown_backend_is_a_one_line_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["run", "--policy", TEST_POLICY, "--scenario", "table3", "--backend", "threads"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "unknown backend 'threads'" in err and len(err.splitlines()) == 1
