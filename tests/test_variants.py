"""Scenario variants (sur_gym.scenarios.variants) against geometry."""

import math

import numpy as np
import pytest

from sur_gym.scenarios import SHIPPED_SCENARIOS, ScenarioError, load_scenario
from sur_gym.scenarios.variants import (
    mirror_plane,
    mirrored,
    perturbed,
    resized_pool,
    shifted,
    with_current,
)

TOL_M = 1e-8


def _path_distance(path: np.ndarray, p) -> float:
    """Horizontal distance from point p to the polyline."""
    best = math.inf
    p = np.asarray(p, dtype=float)[:2]
    for a, b in zip(path[:-1, :2], path[1:, :2], strict=True):
        ab = b - a
        t = np.clip((p - a) @ ab / max(ab @ ab, 1e-12), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(p - (a + t * ab))))
    return best


def _reflect(scenario, p):
    origin, normal = mirror_plane(scenario)
    n = np.array([normal[0], normal[1], 0.0])
    q = np.asarray(p, dtype=float)
    return q - 2.0 * ((q - np.array([origin[0], origin[1], 0.0])) @ n) * n


@pytest.mark.parametrize("name", SHIPPED_SCENARIOS)
def test_mirroring_twice_is_the_identity(name):
    s = load_scenario(name)
    twice = mirrored(mirrored(s))
    np.testing.assert_allclose(twice.path_array(), s.path_array(), atol=TOL_M)
    for a, b in zip(s.obstacles, twice.obstacles, strict=True):
        np.testing.assert_allclose(a.center_m, b.center_m, atol=TOL_M)
        for t in (0.0, 7.0, 30.0):
            np.testing.assert_allclose(a.center_at(t), b.center_at(t), atol=TOL_M)
    assert math.isclose(twice.robot_heading(), s.robot_heading(), abs_tol=TOL_M)
    assert math.isclose(twice.disturbance.current.direction_rad,
                        s.disturbance.current.direction_rad, abs_tol=TOL_M)


@pytest.mark.parametrize("name", SHIPPED_SCENARIOS)
def test_mirroring_preserves_distances_and_reflects_motion(name):
    s = load_scenario(name)
    m = mirrored(s)
    assert m.bounds == s.bounds  # a pool maps onto itself, open water stays open
    assert math.isclose(m.path_length_m(), s.path_length_m(), rel_tol=1e-9)
    for a, b in zip(s.obstacles, m.obstacles, strict=True):
        assert math.isclose(_path_distance(m.path_array(), b.center_m),
                            _path_distance(s.path_array(), a.center_m), abs_tol=1e-7)
        for t in (0.0, 5.0, 25.0):  # the mover's position is the mirror of the original's
            np.testing.assert_allclose(b.center_at(t), _reflect(s, a.center_at(t)),
                                       atol=1e-7)
    # the heading (as a direction) and the current's direction are reflected too
    for angle_s, angle_m in ((s.robot_heading(), m.robot_heading()),
                             (s.disturbance.current.direction_rad,
                              m.disturbance.current.direction_rad)):
        d = _reflect(s, [math.cos(angle_s), math.sin(angle_s), 0.0]) - _reflect(s, [0, 0, 0])
        np.testing.assert_allclose([math.cos(angle_m), math.sin(angle_m)], d[:2], atol=1e-7)


def test_open_water_mirror_keeps_start_and_target_and_a_pool_its_walls():
    case = load_scenario("case2_static")
    m = mirrored(case)
    np.testing.assert_allclose(m.path_array()[[0, -1]], case.path_array()[[0, -1]],
                               atol=TOL_M)
    table3 = load_scenario("table3")
    m3 = mirrored(table3)  # the pool's mid-plane y = 1: the near wall is now at +y
    assert m3.path_array()[0, 1] == pytest.approx(2.0 - 0.52)
    assert m3.obstacles[0].center_m[1] == pytest.approx(2.0 - 0.52)


def test_a_circling_mover_cannot_be_mirrored():
    data = load_scenario("table3").to_dict()
    data["obstacles"].append({"type": "sphere", "name": "orbit", "center_m": [2.5, 1.5, -0.5],
                              "radius_m": 0.1, "motion": {"type": "circle",
                                                          "orbit_center_m": [2.5, 1.2, -0.5],
                                                          "period_s": 20.0}})
    with pytest.raises(ScenarioError, match="counter-clockwise"):
        mirrored(load_scenario(data))


def test_shifted_moves_static_obstacles_sideways_only():
    s = load_scenario("pool_obstacles")
    for offset in (-0.15, 0.15):
        v = shifted(s, offset)
        for a, b in zip(s.obstacles, v.obstacles, strict=True):
            move = np.asarray(b.center_m) - np.asarray(a.center_m)
            if a.is_moving:
                assert not move.any() and b.motion == a.motion
            else:  # the posts stand on the path: now |offset| off it, on the named side
                assert np.linalg.norm(move) == pytest.approx(abs(offset))
                assert move[2] == 0.0
                assert _path_distance(v.path_array(), b.center_m) == pytest.approx(abs(offset))
    # +: to port of the path direction (table3's path runs along +x: port is +y)
    assert shifted(load_scenario("table3"), 0.1).obstacles[0].center_m[1] == pytest.approx(0.62)
    assert shifted(s, 0.0).obstacles == s.obstacles


def test_an_invalid_variant_is_a_clear_error():
    with pytest.raises(ScenarioError, match="outside the pool|overlaps"):
        shifted(load_scenario("table3"), -0.6)  # the post would stand in the wall


def test_perturbed_is_valid_bounded_and_deterministic():
    s = load_scenario("case3_moving")
    a, b = perturbed(s, 3), perturbed(s, 3)
    assert a == b and a != perturbed(s, 4)
    for orig, new in zip(s.obstacles, a.obstacles, strict=True):
        move = np.asarray(new.center_m) - np.asarray(orig.center_m)
        assert np.linalg.norm(move[:2]) <= math.hypot(0.3, 0.15) + 1e-9 and move[2] == 0.0
        if orig.is_moving:  # start and end move together
            np.testing.assert_allclose(np.asarray(new.motion.to_m) - orig.motion.to_m, move,
                                       atol=1e-9)


def _layout(scenario) -> dict:
    data = scenario.to_dict()
    return {k: data[k] for k in ("robots", "obstacles")}


def test_with_current_sets_the_mean_water_velocity_and_nothing_else():
    from sur_gym.currents import D_MEAN_DIRECTION, D_MEAN_SPEED, disturbance_parameters

    base = load_scenario("case1_tracking")  # has a 0.03 m/s current with fluctuations
    v = with_current(base, 0.1, 180)
    par = disturbance_parameters(v.disturbance)
    water = par[D_MEAN_SPEED] * np.array([math.cos(par[D_MEAN_DIRECTION]),
                                          math.sin(par[D_MEAN_DIRECTION])])
    np.testing.assert_allclose(water, [-0.1, 0.0], atol=1e-9)  # towards -x
    assert v.disturbance.current.speed_std_mps == base.disturbance.current.speed_std_mps
    assert v.disturbance.force_noise == base.disturbance.force_noise
    assert _layout(v) == _layout(base) and v.bounds == base.bounds
    assert v.name == "case1_tracking~current0.10@180"
    # in a pool mirrored across its y mid-plane, a current towards +y flows towards -y
    m = mirrored(with_current(load_scenario("table3"), 0.05, 90))
    assert m.disturbance.current.direction_rad == pytest.approx(-math.pi / 2)
    with pytest.raises(ScenarioError, match="current"):
        with_current(base, 5.0, 0)  # beyond the schema's strongest current


def test_resized_pool_moves_the_four_walls_and_keeps_the_layout():
    base = load_scenario("table3")
    for offset in (-0.1, 0.25):
        v = resized_pool(base, offset)
        np.testing.assert_allclose(np.subtract(base.bounds.min_m, v.bounds.min_m),
                                   [offset, offset, 0.0], atol=1e-9)
        np.testing.assert_allclose(np.subtract(v.bounds.max_m, base.bounds.max_m),
                                   [offset, offset, 0.0], atol=1e-9)
        assert _layout(v) == _layout(base) and v.disturbance == base.disturbance
    # the start's hull stands 0.25 m from two walls: 0.3 m in would cut them
    with pytest.raises(ScenarioError, match="walls moved -0.3"):
        resized_pool(base, -0.3)
    with pytest.raises(ValueError, match="open water"):
        resized_pool(load_scenario("case2_static"), 0.2)
