"""The leaderboard's training-seeds table: every run of a shipped agent beside the shipped
one, the mean over seeds with an interval over seeds."""

import json
from types import SimpleNamespace

import pytest

from eval import report
from policies import agents


def _rates(rate):
    return {"episodes": 20, "success_rate": rate, "collision_rate": 1 - rate}


def test_rows_give_the_shipped_seed_beside_the_mean_over_seeds(tmp_path, monkeypatch):
    folder = tmp_path / agents.SHIPPED["ppo"]
    folder.mkdir()
    runs = [{"seed": s, "selection": _rates(r), "paper": _rates(p)}
            for s, r, p in ((0, 0.5, 0.0), (1, 0.7, 0.5), (2, 0.9, 1.0))]
    (folder / "selection.json").write_text(json.dumps(runs))
    (folder / "card.json").write_text(json.dumps({"seed": 2}))
    monkeypatch.setattr(agents, "AGENTS_DIR", tmp_path)
    lb = SimpleNamespace(protocol={"agents": ["ppo", "sac"]})  # sac: no record here
    rows = report.training_seed_rows(lb)
    assert len(rows) == 1
    name, n, shipped, sel, sel_all, second, paper, paper_all = rows[0]
    assert (name, n, shipped, sel, paper) == ("ppo", "3", "2", "0.90", "1.00")
    assert second == report.OLD_SECOND_SET  # a record without "paper_set"
    mean, lo, hi = (float(x) for x in sel_all.replace("[", "").replace("]", "")
                    .replace(",", "").split())
    assert mean == pytest.approx(0.7) and 0.5 <= lo < mean < hi <= 0.9
    assert paper_all.startswith("0.50 [")
    assert "## Training seeds" in "\n".join(report._md_seeds(lb))


def test_a_record_that_names_its_second_set_is_shown_with_that_name():
    """The shipped ppo's selection.json names its second set (train.ship's paper-like
    selection layouts); the table must say so, not the old default."""
    from train.ship import PAPER_SET

    record = json.loads((agents.AGENTS_DIR / agents.SHIPPED["ppo"] / "selection.json")
                        .read_text())
    assert {r.get("paper_set") for r in record} == {PAPER_SET}
    rows = report.training_seed_rows(SimpleNamespace(protocol={"agents": ["ppo"]}))
    assert rows[0][5] == PAPER_SET != report.OLD_SECOND_SET
