"""The privileged oracle: what it is, that it acts per robot, that it solves what it should."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import make_policy
from baselines.oracle import OraclePolicy
from baselines.oracle_plan import (
    NO_PASSAGE,
    OracleConfig,
    mover_centres,
    passage_table,
    speed_levels,
    surface_distances,
)
from eval.leaderboard import is_privileged
from eval.rollout import run_episodes, run_mixed
from eval.suites import load_suite
from sur_gym.obstacles import (
    KIND_SPHERE,
    MOTION_SHUTTLE,
    O_KIND,
    O_MOTION,
    O_Q,
    O_R,
    O_RADIUS,
    O_SPEED,
    OBSTACLE_FIELDS,
    obstacle_center,
    pack_obstacle,
    surface_distance,
)
from sur_gym.parameters import HULL_RADIUS_M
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


def _follow(table: np.ndarray, back: int) -> list[tuple[int, int, int]]:
    """(step, cell, move) along the schedule a passage table gives from the start at rest."""
    step, cell, level, out = 0, 0, back, []
    while cell < table.shape[1] - 1:
        level = int(table[step, cell, level])
        assert level != NO_PASSAGE
        out.append((step, cell, level - back))
        cell, step = max(0, cell + level - back), step + 1
    return out


def test_the_passage_table_changes_speed_a_level_a_step_and_waits_for_a_mover():
    cfg = OracleConfig()
    plan = np.stack([np.linspace(0.0, 4.0, 41), np.zeros(41), np.full(41, -1.0)], axis=1)
    limits = np.full(len(plan), cfg.cruise_speed_mps)
    top = speed_levels(limits, cfg)  # 4 cells a step at 0.25 m/s
    free = passage_table(plan, limits, np.zeros((0, OBSTACLE_FIELDS)), 60.0, cfg, 0.25)
    moves = [m for _, _, m in _follow(free, cfg.backing_cells)]
    assert moves[:top] == list(range(1, top + 1))  # from rest, one level a step
    assert set(moves[top:-1]) == {top}  # then the top speed (the last step may be any)
    # a shuttle across the plan at x = 2 m, 0.5 m either side of it, at 0.1 m/s
    mover = np.zeros(OBSTACLE_FIELDS)
    mover[O_KIND], mover[O_RADIUS] = KIND_SPHERE, 0.2
    mover[O_Q:O_Q + 3], mover[O_R:O_R + 3] = (2.0, -1.5, -1.0), (2.0, 1.5, -1.0)
    mover[O_MOTION], mover[O_SPEED] = MOTION_SHUTTLE, 0.1
    table = passage_table(plan, limits, mover[None], 120.0, cfg, 0.25)
    path = _follow(table, cfg.backing_cells)
    assert all(abs(b[2] - a[2]) <= 1 for a, b in zip(path, path[1:]))
    cells = np.array([c for _, c, _ in path]) * cfg.timing_cell_m
    times = np.array([s for s, _, _ in path]) * cfg.timing_step_s
    centres = mover_centres(mover[None, None], times[None])[0, :, 0]
    points = np.stack([cells, np.zeros_like(cells), np.full_like(cells, -1.0)], axis=1)
    clear = surface_distances(points, centres, mover) - HULL_RADIUS_M
    assert clear.min() >= 0.25 - 1e-9  # every scheduled state keeps the margin
    assert len(path) > len(_follow(free, cfg.backing_cells))  # it had to wait or slow


def test_the_safety_filter_stops_closing_on_a_post_but_not_passing_it():
    scen = load_scenario("table3")
    oracle = make_policy("oracle")
    oracle.reset(np.zeros((1, oracle.obs_dim)), scenarios=[scen])
    post = next(o for o in scen.obstacles if o.name == "OS1")
    cfg = oracle.cfg
    gap = 0.1  # hull clearance, beside the post on the -x side
    pos = np.array([[post.center_m[0] - post.radius_m - HULL_RADIUS_M - gap,
                     post.center_m[1], -0.42]])
    head_on = oracle._safe_velocity(pos, np.array([[0.2, 0.0, 0.0]]))
    assert head_on[0, 0] == pytest.approx(cfg.safety_rate_per_s * (gap - cfg.safety_floor_m))
    along = oracle._safe_velocity(pos, np.array([[0.0, 0.2, 0.0]]))  # tangential: untouched
    np.testing.assert_allclose(along, [[0.0, 0.2, 0.0]], atol=1e-6)


def test_the_thrust_sign_holds_while_the_force_is_mostly_across_the_plan():
    """Flipping the thrust swings the hull through twice the crab angle; with the force
    mostly across the plan (holding station in a cross current) a small change of its
    component along the plan must not flip it, a force mostly backward must."""
    oracle = make_policy("oracle")
    oracle.reset(np.zeros((1, oracle.obs_dim)), scenarios=[load_scenario("table3")])
    cfg = oracle.cfg
    tangent, speed = np.array([[1.0, 0.0, 0.0]]), np.zeros(1)
    across = 1.0  # N, to port of the plan
    slightly_back = -(cfg.thrust_sign_hysteresis_n + 0.1)  # past the fixed hysteresis alone
    assert cfg.thrust_sign_hysteresis_n + cfg.thrust_sign_hysteresis_across * across \
        > -slightly_back
    forward = oracle._crab_heading(np.array([[0.3, across, 0.0]]), tangent, speed)
    held = oracle._crab_heading(np.array([[slightly_back, across, 0.0]]), tangent, speed)
    assert oracle.pushing[0] and held[0] == pytest.approx(forward[0], abs=0.35)
    flipped = oracle._crab_heading(np.array([[-3.0, across, 0.0]]), tangent, speed)
    assert not oracle.pushing[0] and flipped[0] < 0.0 < forward[0]
