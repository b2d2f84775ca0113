"""The privileged oracle: what it is, that it acts per robot, that it solves what it should."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import make_policy
from baselines.oracle import OraclePolicy, mover_centres, surface_distances
from eval.leaderboard import is_privileged
from eval.rollout import run_episodes, run_mixed
from eval.suites import load_suite
from sur_gym.obstacles import obstacle_center, pack_obstacle, surface_distance
from sur_gym.scenarios import load_scenario


def test_the_oracle_is_registered_privileged_and_needs_the_scenarios():
    oracle = make_policy("oracle")
    assert isinstance(oracle, OraclePolicy)
    assert oracle.needs_scenarios and OraclePolicy.privileged is True
    assert is_privileged(oracle)
    assert is_privileged(make_policy("aco"))  # reads the true static map at reset
    assert not is_privileged(make_policy("pid"))
    with pytest.raises(ValueError, match="scenario"):
        oracle.reset(np.zeros((1, oracle.obs_dim)))


def test_mover_motion_matches_the_simulator():
    scen = load_scenario("procedural-hard@145955")
    rows = np.array([pack_obstacle(o) for o in scen.obstacles if o.is_moving])
    times = np.array([[0.0, 3.7, 41.0, 200.0]])
    ours = mover_centres(rows[None], times)[0]  # [H, M, 3]
    point = np.array([5.0, 5.0, -1.0])
    for h, t in enumerate(times[0]):
        for m, row in enumerate(rows):
            centre = np.zeros(3)
            obstacle_center(row, t, centre)
            np.testing.assert_allclose(ours[h, m], centre, atol=1e-9)
            expected = surface_distance(*point, int(row[0]), *centre, row[1], row[2])
            assert surface_distances(point, centre, row) == pytest.approx(expected)


def test_each_robot_gets_the_actions_it_would_get_alone():
    specs = ["case3_moving", load_suite("procedural-hard").specs[0], "table3"]
    alone = [run_episodes(make_policy("oracle"), s, [3])[0]["metrics"] for s in specs]
    # two slots for three episodes: the third starts mid-batch beside a running one
    mixed = run_mixed(make_policy("oracle"), [(s, 3) for s in specs], max_batch=2)
    assert alone == [r["metrics"] for r in mixed]


@pytest.mark.parametrize("scenario", ["table3", "case2_static", "case3_moving",
                                      "pool_obstacles"])
def test_the_oracle_solves_the_paper_scenarios_with_obstacles(scenario):
    (row,) = run_episodes(make_policy("oracle"), scenario, [0])
    assert row["metrics"]["success"]
