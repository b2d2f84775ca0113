"""python -m eval.tune_baselines: baselines are tuned; agents are only scored, as shipped."""

import json

import pytest

from eval.tune_baselines import main
from policies import PolicyError


def test_an_agent_is_scored_on_the_dev_set_but_never_tuned(tmp_path, capsys):
    out = tmp_path / "dev.json"
    assert main(["dev", "--policy", "ppo", "--layouts", "1", "--perturbations", "0",
                 "--episodes", "1", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    assert {"procedural-easy", "table3~variants"} <= set(res["groups"])
    # on the path: a success that covered the path's free stretches (eval.metrics)
    assert all(0.0 <= g["on_path_rate"] <= g["success_rate"] for g in res["groups"].values())
    printed = capsys.readouterr().out
    assert "score" in printed and "on path" in printed
    for argv in (["tune", "--policy", "ppo"],
                 ["dev", "--policy", "ppo", "--set", "cruise_speed_mps=0.2"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
    assert "is not a baseline" in capsys.readouterr().err
    with pytest.raises(PolicyError, match="unknown policy 'nope'"):
        main(["test", "--policy", "nope"])


def test_a_config_override_naming_no_field_is_refused_by_name(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["dev", "--policy", "smc-apf", "--set", "avoidance.side.wholeecho=True"])
    assert exc.value.code == 2
    assert "no config field 'wholeecho' in SideConfig" in capsys.readouterr().err
