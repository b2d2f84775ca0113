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


def test_a_config_override_of_the_wrong_kind_is_refused_by_name(capsys):
    """A string for a switch was taken as true (any non-empty string is truthy)."""
    with pytest.raises(SystemExit) as exc:
        main(["dev", "--policy", "smc-apf", "--set", "avoidance.side.echo_centre='no'"])
    assert exc.value.code == 2
    assert "config field 'avoidance.side.echo_centre' is a bool, got 'no'" in \
        capsys.readouterr().err


def test_config_overrides_take_numbers_for_floats_and_none_for_switched_off_fields():
    from baselines.base import make_configured

    policy = make_configured("smc-apf", {"hold_drift_band_m": 0,
                                         "avoidance.vertical.follow_push_mps2": None})
    assert policy.cfg.hold_drift_band_m == 0
    assert policy.cfg.avoidance.vertical.follow_push_mps2 is None
    for path, value in (("hold_drift_band_m", True), ("avoidance.side.scan_first", 1),
                        ("avoidance.memory.capacity", 64.0)):
        with pytest.raises(ValueError, match=f"config field '{path}'"):
            make_configured("smc-apf", {path: value})


def test_mirror_pairs_each_dev_layout_with_its_mirror_image_on_dev_seeds():
    """The mirror-gap measurement: each paper scenario with obstacles, perturbed with the
    first dev perturbation seeds, as it is and mirrored, on the same dev episode seeds;
    no leaderboard seed, no shipped layout (check_dev_episode)."""
    from eval.tune_baselines import LEADERBOARD_SEEDS, MIRROR_SCENARIOS, mirror_episodes

    eps = mirror_episodes(perturbations=2, episodes=3)
    assert len(eps) == len(MIRROR_SCENARIOS) * 2 * 2 * 3
    groups = {}
    for scenario, seed, group in eps:
        groups.setdefault(group, []).append((scenario.name, seed))
        assert seed not in LEADERBOARD_SEEDS
    for group, rows in groups.items():
        if group.endswith(":plain"):
            mirror = groups[group[:-len(":plain")] + ":mirror"]
            assert [s for _, s in rows] == [s for _, s in mirror]  # the same seeds
            assert all(m == f"{p}~mirror-y" for (p, _), (m, _) in zip(rows, mirror))


def test_mirror_gaps_are_success_minus_the_mirror_images():
    from eval.tune_baselines import mirror_gaps

    groups = {"a@1:plain": {"success_rate": 0.5}, "a@1:mirror": {"success_rate": 0.9},
              "b@1:plain": {"success_rate": 1.0}, "b@1:mirror": {"success_rate": 0.9}}
    res = mirror_gaps(groups)
    assert res["gaps"] == pytest.approx({"a@1": -0.4, "b@1": 0.1})
    assert res["mean_abs_gap"] == pytest.approx(0.25)
    assert res["largest_gap"]["layout"] == "a@1"
    assert res["success_rate"] == pytest.approx(0.825)
