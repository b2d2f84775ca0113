"""train.ship: picks the best seed on the selection set, ships it loadable, writes a card."""

import json

import pytest

import policies.agents
import train.ship as ship
from tests.test_train import small_config
from train.cli import main as train_main


@pytest.fixture(scope="module")
def two_seed_runs(tmp_path_factory):
    """Two tiny PPO runs (seeds 0 and 1) and two tiny shared-parameter multi-robot runs."""
    tmp = tmp_path_factory.mktemp("ship")
    hyper = small_config(tmp, "ppo")
    common = ["--algo", "ppo", "--hyperparams", str(hyper), "--out", str(tmp / "runs"),
              "--timesteps", "128", "--no-progress", "--seeds", "0", "1", "--workers", "1"]
    assert train_main([*common, "--eval-freq", "128", "--checkpoint-freq", "128"]) == 0
    assert train_main([*common, "--multi", "--scenario", "multi_crossing",
                       "--checkpoint-freq", "128"]) == 0
    return tmp / "runs"


@pytest.mark.parametrize("algo", ["ppo", "ppo-multi"])
def test_ship_copies_the_best_seed_with_a_card(two_seed_runs, tmp_path, monkeypatch, algo):
    monkeypatch.setattr(policies.agents, "AGENTS_DIR", tmp_path / "agents")
    monkeypatch.setattr(ship, "AGENTS_DIR", tmp_path / "agents")
    monkeypatch.setattr(ship, "SELECTION", ["table3", "procedural-easy@3"])
    monkeypatch.setattr(ship, "paper_selection", lambda: ["case1_tracking"])
    monkeypatch.setattr(ship, "MULTI_SELECTION", ["multi_crossing"])
    monkeypatch.setattr(ship, "SHIPPED_MULTI_SCENARIOS", ["multi_crossing"])
    assert ship.main(["--algo", algo, "--runs", str(two_seed_runs), "--command", "CMD",
                      "--note", "a note"]) == 0
    shipped = {**policies.agents.SHIPPED, **policies.agents.SHIPPED_MULTI}
    folder = tmp_path / "agents" / shipped[algo]
    rows = json.loads((folder / "selection.json").read_text())
    assert [r["seed"] for r in rows] == [0, 1]
    if algo == "ppo":  # the mean of the procedural and the paper-like success
        best = max(rows, key=lambda r: (r["selection"]["success_rate"]
                                        + r["paper"]["success_rate"],
                                        -r["selection"]["collision_rate"]))
    else:
        best = max(rows, key=lambda r: (r["selection"]["success_rate"],
                                        -r["selection"]["collision_rate"]))
    card = (folder / "card.md").read_text()
    assert f"shipped seed {best['seed']} (best of 2" in card
    assert "`CMD`" in card and "- a note" in card and f"| seed{best['seed']} (shipped) |" in card
    # the shipped files are the best run's export, and load by name
    exported = json.loads((two_seed_runs / ship.RUN_FOLDERS[algo] / f"seed{best['seed']}"
                           / "export" / "card.json").read_text())
    assert json.loads((folder / "card.json").read_text())["sha256"] == exported["sha256"]
    assert policies.agents.load_agent(algo).obs_dim == 28


def test_a_residual_name_ships_only_residual_runs(two_seed_runs, tmp_path, monkeypatch):
    """The tiny runs are plain PPO: shipping them as ppo-residual finds no run."""
    monkeypatch.setattr(ship, "AGENTS_DIR", tmp_path / "agents")
    with pytest.raises(SystemExit, match="no exported runs"):
        ship.main(["--algo", "ppo-residual", "--runs", str(two_seed_runs)])
    assert not (tmp_path / "agents").exists()
