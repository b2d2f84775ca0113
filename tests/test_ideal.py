"""The ideal avoidance trajectory and the smallest maximum error, against hand-computed
geometry: tangent-arc-tangent around a post, the same over a mound, rings around a sphere."""

import math

import numpy as np
import pytest
from test_eval_support import synthetic_trajectory

from eval.metrics import Trajectory, episode_metrics
from sur_gym.ideal import (
    IDEAL_CLEARANCE_M,
    compute_ideal_path,
    ideal_path,
    min_max_error_m,
)
from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.scenarios import Scenario, load_scenario

LENGTH_M = 4.0  # straight reference from (0, 0, -1) to (4, 0, -1)
DEPTH_M = -1.0


def scene(*obstacles, z=DEPTH_M, bounds=None):
    return Scenario.model_validate({
        "name": "hand", "bounds": bounds or {"type": "open_water"}, "time_limit_s": 60.0,
        "robots": [{"path_m": [[0.0, 0.0, z], [LENGTH_M, 0.0, z]]}],
        "obstacles": list(obstacles)})


def post(x=2.0, y=0.0, radius=0.1, name="P"):
    """A vertical post from 3 m depth to the surface."""
    return {"type": "cylinder", "name": name, "center_m": [x, y, -1.5], "radius_m": radius,
            "height_m": 3.0}


def around_circle_m(distance_m: float, radius_m: float) -> float:
    """Shortest path between two points ``distance_m`` either side of a circle's centre
    (on one line through it) around the circle: two tangents and the arc between them."""
    return (2.0 * math.sqrt(distance_m**2 - radius_m**2)
            + radius_m * (math.pi - 2.0 * math.acos(radius_m / distance_m)))


def follow(path_m, scenario, n=400):
    """A trajectory through the points of ``path_m``, densely resampled."""
    path_m = np.asarray(path_m)
    seg = np.linalg.norm(np.diff(path_m, axis=0), axis=1)
    s = np.linspace(0.0, seg.sum(), n)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    pos = np.stack([np.interp(s, cum, path_m[:, k]) for k in range(3)], axis=1)
    info = {"time_s": 0.0, "position": pos[0], "obstacle_active": False,
            "min_clearance_m": 1.0}
    traj = Trajectory.start(scenario, info)
    for k in range(1, n):
        traj.record(np.zeros(3), {**info, "time_s": 0.1 * k, "position": pos[k],
                                  "collision": False, "reached": k == n - 1})
    return traj


# ----- the ideal path --------------------------------------------------------------------
def test_one_post_on_a_straight_path():
    s = scene(post())
    ideal = compute_ideal_path(s)
    rho = 0.1 + IDEAL_CLEARANCE_M  # the post widened by hull radius + 5 cm: 0.42 m
    assert IDEAL_CLEARANCE_M == pytest.approx(0.32)
    # tangent, arc around the widened post, tangent; its mirror image ties
    assert ideal.length_m == pytest.approx(around_circle_m(LENGTH_M / 2, rho), abs=2e-4)
    assert len(ideal.pieces) == 2
    for piece in ideal.pieces:
        assert np.abs(piece[:, 1]).max() == pytest.approx(rho, abs=1e-4)
        assert np.abs(piece[:, 2] - DEPTH_M).max() < 1e-9  # stays in the horizontal plane
    # the reference point a quarter along lies rho / 2 from the tangent from the start
    # (the tangent leaves at asin(rho / 2) from the path, the point is 1 m out)
    quarter = [LENGTH_M / 4, 0.0, DEPTH_M]
    assert ideal.distance_m([quarter])[0] == pytest.approx(rho / (LENGTH_M / 2), abs=1e-4)
    # beyond the top of the arc, sideways or up: the distance to it; either side alike
    out = ideal.distance_m([[2.0, rho + 0.1, DEPTH_M], [2.0, -rho - 0.1, DEPTH_M],
                            [2.0, rho, DEPTH_M + 0.1], [LENGTH_M / 2, 0.0, DEPTH_M]])
    assert out == pytest.approx([0.1, 0.1, 0.1, rho], abs=1e-4)


def test_following_the_ideal_path_has_no_ideal_error():
    s = scene(post())
    traj = follow(ideal_path(s).path_m, s)
    m = episode_metrics(traj)
    assert m["max_ideal_error_m"] < 2e-4 and m["rms_ideal_error_m"] < 2e-4
    assert m["max_error_m"] == pytest.approx(0.1 + IDEAL_CLEARANCE_M, abs=1e-3)
    # the mirror-image detour is just as ideal
    mirrored = ideal_path(s).path_m * [1.0, -1.0, 1.0]
    assert episode_metrics(follow(mirrored, s))["max_ideal_error_m"] < 2e-4


def test_no_obstacle_the_ideal_is_the_reference():
    s = scene()
    ideal = ideal_path(s)
    np.testing.assert_array_equal(ideal.path_m, s.path_array())
    assert ideal.alternatives_m == ()
    pos = [(k * 0.4, 0.3 * math.sin(k), DEPTH_M + 0.1 * math.cos(k)) for k in range(11)]
    traj = synthetic_trajectory(pos, s.robots[0].path_m)
    traj.ideal = ideal
    m = episode_metrics(traj)
    assert m["max_ideal_error_m"] == pytest.approx(m["max_error_m"], abs=1e-12)
    assert m["rms_ideal_error_m"] == pytest.approx(m["rms_error_m"], abs=1e-12)


def test_an_obstacle_off_the_path_beyond_the_clearance_changes_nothing():
    # surface 0.35 m from the path: the hull centre keeps the 0.32 m clearance on it
    s = scene(post(y=0.45), {"type": "sphere", "name": "B", "center_m": [1.0, 0.0, -1.7],
                             "radius_m": 0.35})
    np.testing.assert_array_equal(ideal_path(s).path_m, s.path_array())
    assert min_max_error_m(s) == 0.0


def test_a_wall_leaves_one_side():
    # table3: the post on the path, the near wall 0.52 m away: only the far side is clear
    ideal = ideal_path(load_scenario("table3"))
    assert ideal.alternatives_m == ()
    assert ideal.path_m[:, 1].max() == pytest.approx(0.52 + 0.05 + IDEAL_CLEARANCE_M,
                                                     abs=1e-4)
    assert ideal.length_m == pytest.approx(around_circle_m(1.25, 0.05 + IDEAL_CLEARANCE_M),
                                           abs=2e-4)


def test_a_sphere_on_the_path_has_a_ring_of_ties():
    # deep enough that over is as free as under or sideways
    s = scene({"type": "sphere", "name": "B", "center_m": [2.0, 0.0, -3.0],
               "radius_m": 0.3}, z=-3.0)
    ideal = ideal_path(s)
    rho = 0.3 + IDEAL_CLEARANCE_M
    assert len(ideal.pieces) == 8  # 45 degrees apart around the path
    for piece in ideal.pieces:
        length = float(np.linalg.norm(np.diff(piece, axis=0), axis=1).sum())
        assert length == pytest.approx(around_circle_m(LENGTH_M / 2, rho), abs=2e-4)
    # the top of a ring member at 45 degrees is on the ideal set
    c = rho / math.sqrt(2.0)
    assert ideal.distance_m([[2.0, c, -3.0 + c]])[0] < 1e-4


def test_a_low_mound_is_passed_over():
    # case2's S1: a wide block from 3 m to 1.1 m depth under a path at 1 m depth
    core_m, top_m = 0.5, -1.1
    s = scene({"type": "cylinder", "name": "S1", "center_m": [2.0, 0.0, -2.05],
               "radius_m": core_m, "height_m": 1.9})
    ideal = ideal_path(s)
    r = IDEAL_CLEARANCE_M
    assert ideal.path_m[:, 2].max() == pytest.approx(top_m + r, abs=1e-4)
    assert np.abs(ideal.path_m[:, 1]).max() < 1e-6  # in the vertical plane of the path
    # in that plane: tangent to the rounded edge (a circle of radius r about the top rim),
    # around it to the flat top, across the top, and the same down again
    vx, vz = -(2.0 - core_m), DEPTH_M - top_m
    dist = math.hypot(vx, vz)
    touch = math.atan2(vz, vx) - math.acos(r / dist)  # the tangent point's angle
    expected = 2.0 * (math.sqrt(dist**2 - r**2) + r * (touch - math.pi / 2)) + 2.0 * core_m
    assert ideal.length_m == pytest.approx(expected, abs=1e-3)


def test_a_waypoint_inside_the_clearance_is_moved_out():
    s = Scenario.model_validate({
        "name": "corner", "bounds": {"type": "open_water"}, "time_limit_s": 60.0,
        "robots": [{"path_m": [[0.0, 0.0, -1.0], [2.0, 0.0, -1.0], [2.0, 2.0, -1.0]]}],
        "obstacles": [post(x=2.2, y=-0.2)]})
    ideal = ideal_path(s)
    corner = ideal.waypoints_m[1]
    # pushed straight away from the post's axis to the clearance
    assert math.hypot(corner[0] - 2.2, corner[1] + 0.2) == pytest.approx(0.1 + 0.32)
    assert corner[0] < 2.0 and corner[1] > 0.0
    assert ideal.complete


def test_ideal_path_is_computed_once_per_scenario_content():
    s = scene(post())
    assert ideal_path(s) is ideal_path(s)
    again = scene(post())  # another object, the same layout: the cached path
    assert ideal_path(again) is ideal_path(s)
    other = scene(post(y=0.05))  # another layout: its own path
    assert ideal_path(other) is not ideal_path(s)
    assert ideal_path(other).length_m != ideal_path(s).length_m


def test_movers_are_ignored():
    moving = {**post(), "motion": {"type": "linear", "to_m": [2.0, 3.0, -1.5],
                                   "speed_mps": 0.1}}
    s = scene(moving)
    np.testing.assert_array_equal(ideal_path(s).path_m, s.path_array())
    assert min_max_error_m(s) == 0.0


# ----- what no hull can beat -------------------------------------------------------------
def test_min_max_error_of_a_post():
    # Table 3's post (radius 5 cm) on the path: the hull centre must leave it by 0.32 m
    assert min_max_error_m(load_scenario("table3")) == pytest.approx(HULL_RADIUS_M + 0.05,
                                                                     abs=1e-5)
    # a post 10 cm off the path: passing on its far side needs 0.1 + 0.27 - 0.1 m
    assert min_max_error_m(scene(post(y=0.1))) == pytest.approx(HULL_RADIUS_M, abs=1e-5)
    assert min_max_error_m(scene()) == 0.0


def test_min_max_error_of_a_mound_is_the_climb():
    s = scene({"type": "cylinder", "name": "S1", "center_m": [2.0, 0.0, -2.05],
               "radius_m": 0.5, "height_m": 1.9})
    assert min_max_error_m(s) == pytest.approx(-1.1 + HULL_RADIUS_M - DEPTH_M, abs=1e-5)


def test_min_max_error_bounds_the_ideal_path():
    # the ideal path is a collision-free run: its largest distance from the reference
    # cannot be below the bound
    for name in ("table3", "case2_static", "pool_obstacles"):
        s = load_scenario(name)
        m = episode_metrics(follow(ideal_path(s).path_m, s, n=2000))
        assert min_max_error_m(s) <= m["max_error_m"] + 1e-6, name


def test_a_layout_without_a_passage():
    # a full-depth post across a 1 m wide pool: no side leaves room for the hull
    s = Scenario.model_validate({
        "name": "blocked", "time_limit_s": 60.0,
        "bounds": {"type": "pool", "min_m": [0.0, 0.0, -1.0], "max_m": [4.0, 1.0, 0.0]},
        "robots": [{"path_m": [[0.3, 0.5, -0.5], [3.7, 0.5, -0.5]]}],
        "obstacles": [{"type": "cylinder", "name": "P", "center_m": [2.0, 0.5, -0.5],
                       "radius_m": 0.1, "height_m": 1.0}]})
    with pytest.warns(UserWarning, match="no path from waypoint 0 to 1"):
        ideal = compute_ideal_path(s)
    assert not ideal.complete and np.isnan(ideal.distance_m([[1.0, 0.5, -0.5]])).all()
    assert min_max_error_m(s) == math.inf
