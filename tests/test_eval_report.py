"""The leaderboard report: Markdown and JSON content, and the HTML page in a real headless
Chromium (tables and images present, images decode, no console message, nothing loaded
from outside). Built from a tiny synthetic leaderboard, not a full run."""

import re
import shutil
import subprocess

import pytest
from test_eval_support import synthetic_leaderboard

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
