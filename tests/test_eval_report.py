"""The leaderboard report: Markdown and JSON content, and the HTML page in a real headless
Chromium (tables and images present, images decode, no console message, nothing loaded
from outside). Built from a tiny synthetic leaderboard, not a full run."""

import json
import re
import shutil
import subprocess

import pytest
from test_eval_support import synthetic_leaderboard

from eval.findings import findings
from eval.report import render_html, render_markdown, write_reports
from eval.results import read_leaderboard

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


@pytest.fixture(scope="module")
def board():
    return synthetic_leaderboard()


@pytest.fixture(scope="module")
def written(board, tmp_path_factory):
    return write_reports(board, tmp_path_factory.mktemp("reports"))


def test_markdown_has_table3_beside_the_paper(board):
    md = render_markdown(board)
    assert "## Table 3 (`table3`): ours beside the paper" in md
    row = next(line for line in md.splitlines() if line.startswith("| SMC-APF |"))
    assert "| 309 |" in row and "| 16 |" in row and "| 5.63 |" in row
    assert "## Suite `paper`" in md and "### `procedural-easy@7005`" in md
    assert "Length (cm)" in md and "Min clearance (cm)" in md and "Control effort" in md
    assert "agent test-agent" in md  # a finding on the learned agent, whichever way it goes


def test_json_round_trip(board, written):
    back = read_leaderboard(written["leaderboard.json"])
    assert back.model_dump() == board.model_dump()
    assert back.result("smc-apf", "paper").per_scenario["table3"].episodes == 4


def find_browser():
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def run_chromium(browser, tmp_path, url, *extra):
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
           "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000", *extra, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=90)


def test_html_in_headless_chromium(board, written, tmp_path):
    browser = find_browser()
    if browser is None:
        pytest.skip("no Chromium/Chrome on this machine (Debian: apt-get install -y chromium)")
    html_path = written["leaderboard.html"]
    text = html_path.read_text()
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", text)  # nothing external
    res = run_chromium(browser, tmp_path, html_path.as_uri(), "--dump-dom")
    assert res.returncode == 0, res.stderr[-2000:]
    dom = res.stdout
    console = [line for line in res.stderr.splitlines() if ":CONSOLE" in line]
    assert console == [], console  # no console errors (or any console output)
    assert dom.count('<table class="results"') == 1 + 2 * 2  # table3 + 2 suites x (1 + 1)
    assert 'id="table3-comparison"' in dom and "SMC-APF" in dom and "309" in dom
    n_images = dom.count('src="data:image/png;base64,')
    assert n_images == 4  # trajectories and error of table3 and of the procedural layout
    loaded = re.search(r'data-images-loaded="(\d+)/(\d+)"', dom)
    assert loaded, "the page's load script did not run"
    assert loaded.groups() == (str(n_images), str(n_images))  # every image decoded
    shot = tmp_path / "page.png"
    res = run_chromium(browser, tmp_path, html_path.as_uri(), f"--screenshot={shot}",
                       "--window-size=1400,2400")
    assert res.returncode == 0 and shot.stat().st_size > 10_000


def test_html_without_figures_is_valid_too(board):
    page = render_html(board, figures=False)
    assert page.startswith("<!DOCTYPE html>") and "data:image/png" not in page
    assert "Content-Security-Policy" in page


# ----- the multi-robot section ------------------------------------------------------------
@pytest.fixture(scope="module")
def multi_board_run(tmp_path_factory):
    """A tiny real leaderboard with only the multi-robot section: two policies, one
    scenario per multi-robot suite, one episode each (a few seconds)."""
    import eval.multi_board as mb
    from eval.leaderboard import Protocol, run_leaderboard

    mp = pytest.MonkeyPatch()
    mp.setattr(mb, "MULTI_SUITES", {mb.SHIPPED_SUITE: ("multi_headon_pool",),
                                    mb.PROCEDURAL_SUITE: ("procedural-multi-medium@3615",)})
    mp.setattr("eval.leaderboard.MULTI_SUITES", mb.MULTI_SUITES)
    try:
        lb = run_leaderboard(Protocol("tiny", 1, 1), ["test-constant", "smc-apf"],
                             suites=[mb.SHIPPED_SUITE, mb.PROCEDURAL_SUITE], workers=1,
                             progress=False, n_resamples=50)
    finally:
        mp.undo()
    return lb, write_reports(lb, tmp_path_factory.mktemp("multi_reports"), figures=False)


def _md_rows(md: str, heading: str) -> list[list[str]]:
    """Data rows of the first table after ``heading``."""
    lines = md.splitlines()
    k = lines.index(heading)
    while not lines[k].startswith("| policy"):
        k += 1
    rows = []
    for line in lines[k + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_multi_section_in_markdown_json_and_html(multi_board_run):
    from eval.multi_board import MULTI_SECTION_SCHEMA, section_of

    lb, paths = multi_board_run
    assert lb.suites == {} and lb.results == []  # only the multi-robot suites were asked for
    md = paths["leaderboard.md"].read_text()
    assert "## Multi-robot (`sur_multi_v0`)" in md
    assert "### Multi-robot suite `multi-shipped`" in md
    assert "### Multi-robot suite `procedural-multi-medium`" in md
    for col in ("Success per agent (%)", "By robot (%)", "All robots (%)", "Time (s), mean",
                "Length (cm), mean", "Max error (cm), mean",
                "Inter-robot collisions (pairs / episodes)", "Robot-collision rate (%)",
                "Min separation, mean (cm)", "Min separation, min (cm)"):
        assert col in md, col
    for heading in ("#### `multi_headon_pool` (2 robots)",
                    "#### `procedural-multi-medium@3615` (3 robots)"):
        rows = _md_rows(md, heading)
        assert sorted(r[0] for r in rows) == ["smc-apf", "test-constant"]
        success = [float(r[3].strip("*").split()[0]) for r in rows]
        assert success == sorted(success, reverse=True)  # sorted by success per agent
        assert all("[" in r[3] for r in rows)  # with its Wilson interval
    # the JSON: a compact "multi" key (aggregates, no episodes or trajectories)
    data = json.loads(paths["leaderboard.json"].read_text())
    multi = data["multi"]
    assert multi["schema"] == MULTI_SECTION_SCHEMA and multi["policies"] == [
        "test-constant", "smc-apf"]
    assert "trajectories" not in json.dumps(multi) and "episodes\": [" not in json.dumps(multi)
    rows = {(r["policy"], r["suite"], r["scenario"]): r for r in multi["rows"]}
    assert len(rows) == 2 * (2 + 2)  # per policy: two suite summaries, two scenarios
    assert ("smc-apf", "multi-shipped", None) in rows  # a suite summary
    row = rows[("smc-apf", "procedural-multi-medium", "procedural-multi-medium@3615")]
    assert row["episodes"] == 1 and row["agent_episodes"] == 3 and row["n_robots"] == 3
    assert set(row["agent_success_rate"]) == {"sur_0", "sur_1", "sur_2"}
    for key in ("all_success_rate", "inter_robot_collisions", "robot_collision_rate"):
        assert key in row
    assert set(row["min_separation_m"]) == {"mean", "min"}
    lo, hi = row["aggregate"]["success_ci95"]
    assert 0.0 <= lo <= row["aggregate"]["success_rate"] <= hi <= 1.0
    # read back and re-rendered (sur-eval leaderboard --from) it is the same
    back = read_leaderboard(paths["leaderboard.json"])
    assert back.model_dump() == lb.model_dump()
    assert section_of(back).rows == section_of(lb).rows
    assert render_markdown(back) == md
    page = paths["leaderboard.html"].read_text()
    assert '<h2 id="multi">' in page and 'id="multi-multi-shipped-multi-headon-pool"' in page
    assert page.count('<table class="results multi"') == 4
    assert "Min separation, min (cm)" in page


def test_default_leaderboard_includes_the_multi_suites_and_suites_narrow_them():
    from eval.leaderboard import split_suites
    from eval.multi_board import MULTI_SUITES
    from eval.suites import STANDARD_SUITES

    assert split_suites(STANDARD_SUITES) == (list(STANDARD_SUITES), list(MULTI_SUITES))
    assert split_suites(["paper"]) == (["paper"], [])
    assert split_suites(["paper", "multi-shipped"]) == (["paper"], ["multi-shipped"])
    assert split_suites(STANDARD_SUITES, []) == (list(STANDARD_SUITES), [])


def test_reduced_multi_section_leaves_out_aco_and_says_so(multi_board_run):
    from eval.leaderboard import PROTOCOLS
    from eval.multi_board import REDUCED_LEFT_OUT, MultiSection, multi_policies, wall_text
    from policies import discover_baselines

    if "aco" not in discover_baselines():
        pytest.skip("baselines' aco is not registered")
    reduced, left_out = multi_policies(PROTOCOLS["reduced"])
    assert "aco" not in reduced and "aco" in left_out and "smc-apf" in reduced
    full, left_out_full = multi_policies(PROTOCOLS["full"])
    assert "aco" in full and set(full) - set(reduced) == {"aco"}
    # the oracle is no oracle among robots: left out of both unless named
    assert "oracle" not in full and set(left_out_full) <= {"oracle"}
    assert multi_policies(PROTOCOLS["reduced"], ["aco"]) == (["aco"], {})  # named: runs
    lb, _ = multi_board_run
    section = MultiSection.model_validate(
        {**lb.multi, "left_out": {"aco": REDUCED_LEFT_OUT["aco"]}})
    assert "Not evaluated: aco" in wall_text(section)


def test_a_leaderboard_without_multi_section_renders_as_before(board):
    assert board.multi is None
    assert "Multi-robot" not in render_markdown(board)
    assert 'id="multi"' not in render_html(board, figures=False)


def test_privileged_policies_have_their_own_track(tmp_path):
    from eval.report import tracks

    lb = synthetic_leaderboard(policies=("smc-apf", "oracle", "test-agent"))
    lb = lb.model_copy(update={"protocol": {**lb.protocol, "privileged": ["oracle"]}})
    sensor, privileged = tracks(lb, lb.results[:0] + [r for r in lb.results
                                                      if r.scenario == "paper"])
    assert sensor[0] is None and "oracle" not in [r.policy for r in sensor[1]]
    assert privileged[0].startswith("Privileged track")
    assert [r.policy for r in privileged[1]] == ["oracle"]
    md = render_markdown(lb)
    summary = md.split("## Suite `paper`")[1].split("###")[0]
    main, track = summary.split("Privileged track")
    assert "| oracle |" not in main and "| oracle |" in track and "| smc-apf |" in main
    assert "oracle (privileged)" in md.split("## Suite")[0]  # marked in Table 3 too
    notes = findings(lb)
    assert any("privileged track" in n and "oracle" in n for n in notes)
    assert not any("highest success rate" in n and "oracle" in n for n in notes)
    html = render_html(lb, figures=False)
    assert 'id="table-paper-privileged"' in html and 'class="privileged"' in html


def test_table3_shows_the_geometric_minimum_and_the_ideal_error(board):
    md = render_markdown(board)
    section = md.split("## Table 3")[1].split("## Suite")[0]
    assert "Max ideal error (cm) ours" in section
    assert "Geometric minimum of Max error" in section and "table3 32.0 cm" in section
    assert "real pool, one run per method" in section and "ideal trajectory" in section
    assert "stratified" not in md and "Wilson CI]" not in md


def _strip_on_path(result):
    """``result`` as a results file written before ``on_path`` existed."""
    def agg(a):
        return a.model_copy(update={"on_path_rate": None, "on_path_ci95": None})

    return result.model_copy(update={
        "episodes": [e.model_copy(update={"on_path": None}) for e in result.episodes],
        "aggregate": agg(result.aggregate),
        "per_scenario": {k: agg(v) for k, v in result.per_scenario.items()}})


def test_on_path_column_after_success_and_old_files_show_a_dash(board):
    from eval import tables

    assert tables.COLUMNS[:2] == ("success", "on_path")
    assert tables.header("on_path") == "On path (%)"
    agg = board.result("smc-apf", "paper").aggregate  # 3 of 4 succeed, all on the path
    assert agg.on_path_rate == pytest.approx(0.75)
    lo, hi = agg.on_path_ci95
    assert tables.cell(agg, "on_path") == f"75 [{100 * lo:.0f}, {100 * hi:.0f}]"
    assert 0 < lo < 0.75 < hi < 1  # an interval, not a point
    md = render_markdown(board)
    head = next(line for line in md.splitlines() if line.startswith("| policy | episodes"))
    assert "| Success (%) | On path (%) | Length (cm) |" in head
    old = board.model_copy(update={"results": [_strip_on_path(r) for r in board.results]})
    assert tables.cell(old.results[0].aggregate, "on_path") == "–"
    old_md = render_markdown(old)
    row = next(line for line in old_md.splitlines() if line.startswith("| smc-apf | 4 |"))
    assert row.split(" | ")[3] == "–"  # policy, episodes, success, on path
    assert "–" in render_html(old, figures=False)
    assert not any("on the path" in n for n in findings(old))


def test_on_path_is_bold_for_the_best_policy():
    from eval import tables

    lb = synthetic_leaderboard(policies=("follower", "shortcut"), agents=(),
                               offsets={"follower": 0.0, "shortcut": 2.0})
    aggs = [lb.result(p, "paper").aggregate for p in ("follower", "shortcut")]
    assert [a.success_rate for a in aggs] == [0.75, 0.75]
    assert [a.on_path_rate for a in aggs] == [0.75, 0.0]
    assert tables.best_cells(aggs, "on_path", summary=True) == {0}
    assert tables.best_cells(aggs, "success", summary=True) == {0, 1}


def test_findings_name_a_policy_that_leaves_the_path_and_not_one_that_follows_it():
    from eval.findings import on_path_findings

    # a 2 m bump passes well beyond R_s (0.8 m) of most of the path
    lb = synthetic_leaderboard(policies=("follower", "shortcut", "oracle"), agents=(),
                               suites={"paper": ["table3", "pool_tracking"]},
                               offsets={"follower": 0.0, "shortcut": 2.0, "oracle": 2.0})
    lb = lb.model_copy(update={"protocol": {**lb.protocol, "privileged": ["oracle"]}})
    lines = on_path_findings(lb, "paper")
    assert len(lines) == 1  # the follower stays on it, the oracle is not ranked
    assert lines[0].startswith("paper: shortcut reaches the target in 75 % [")
    assert "stays on the path in only 0 % [" in lines[0]
    assert "table3 75 → 0 %, pool_tracking 75 → 0 %" in lines[0]
    assert "passed within R_s of at least 80% of the path's free stretches" in lines[0]
    assert lines[0] in findings(lb) and lines[0] in render_markdown(lb)


def test_findings_on_path_gap_threshold_and_a_scenario_gap_alone():
    from eval.findings import on_path_findings

    lb = synthetic_leaderboard(policies=("follower",), agents=(),
                               suites={"paper": ["table3", "pool_tracking"]},
                               offsets={"follower": 0.0})
    result = lb.results[0]

    def with_rates(suite_rate, table3_rate):
        per = dict(result.per_scenario)
        per["table3"] = per["table3"].model_copy(update={"on_path_rate": table3_rate})
        r = result.model_copy(update={
            "aggregate": result.aggregate.model_copy(update={"on_path_rate": suite_rate}),
            "per_scenario": per})
        return on_path_findings(lb.model_copy(update={"results": [r]}), "paper")

    success = result.aggregate.success_rate
    assert with_rates(success - 0.19, success) == []  # 19 points: no line
    assert len(with_rates(success - 0.20, success)) == 1  # 20 points: a line
    (line,) = with_rates(success, 0.0)  # only table3 leaves the path
    assert line.startswith("paper: follower reaches the target far more often than it stays "
                           "on the path on some scenarios; by scenario (success → on path): "
                           "table3 75 → 0 %")
    assert "pool_tracking" not in line
