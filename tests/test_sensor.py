"""Ultrasonic cone sensor against hand-computed geometry and its noise model."""

import math

import numpy as np
import pytest

from sur_gym import obstacles, sensor
from sur_gym.scenarios import Scenario
from sur_gym.world import World, observation_layout

HALF = math.radians(22.5)
UNBOUNDED = np.array([-np.inf, -np.inf, -np.inf, np.inf, np.inf, np.inf])
NO_PEERS = np.zeros((0, 3))


def sphere_row(center, radius):
    row = np.zeros(obstacles.OBSTACLE_FIELDS)
    row[obstacles.O_KIND] = obstacles.KIND_SPHERE
    row[obstacles.O_RADIUS] = radius
    row[obstacles.O_Q:obstacles.O_Q + 3] = center
    return row


def cylinder_row(center, radius, height):
    row = sphere_row(center, radius)
    row[obstacles.O_KIND] = obstacles.KIND_CYLINDER
    row[obstacles.O_HALF_HEIGHT] = height / 2
    return row


def cone_range(rows, apex=(0.0, 0.0, -5.0), axis=(1.0, 0.0, 0.0), bounds=UNBOUNDED,
               peers=NO_PEERS, min_range=0.0):
    rows = np.atleast_2d(np.array(rows, dtype=float)) if len(rows) else np.zeros((0, 12))
    centers = rows[:, obstacles.O_Q:obstacles.O_Q + 3].copy() if len(rows) else np.zeros((1, 3))
    return sensor.true_range(*apex, *axis, HALF, min_range, rows, centers, len(rows), peers,
                             len(peers), 0.27, bounds)


def test_sphere_straight_ahead_reads_centre_distance_minus_radius():
    assert cone_range([sphere_row((2.0, 0.0, -5.0), 0.3)]) == pytest.approx(1.7)


def test_sphere_off_axis_inside_cone_reads_nearest_surface_point():
    ang = math.radians(15)
    c = (2.0 * math.cos(ang), 2.0 * math.sin(ang), -5.0)
    assert cone_range([sphere_row(c, 0.1)]) == pytest.approx(1.9)


def test_sphere_just_outside_the_cone_is_invisible_and_just_inside_hits_the_edge():
    d, r = 2.0, 0.1
    limit = HALF + math.asin(r / d)  # the sphere touches the cone boundary at this angle
    for ang, visible in ((limit + 1e-3, False), (limit - 0.02, True)):
        c = (d * math.cos(ang), d * math.sin(ang), -5.0)
        got = cone_range([sphere_row(c, r)])
        if not visible:
            assert math.isinf(got)
        else:
            gamma = ang - HALF  # nearest boundary ray to the centre direction
            expected = d * math.cos(gamma) - math.sqrt(r * r - (d * math.sin(gamma)) ** 2)
            assert got == pytest.approx(expected)
            assert got > d - r  # farther than the true nearest point, which is off-cone


def test_sphere_behind_is_invisible():
    assert math.isinf(cone_range([sphere_row((-2.0, 0.0, -5.0), 0.3)]))


def test_nearest_of_several_echoes_wins():
    rows = [sphere_row((3.0, 0.0, -5.0), 0.2), sphere_row((1.5, 0.2, -5.0), 0.1)]
    expected = math.hypot(1.5, 0.2) - 0.1
    assert cone_range(rows) == pytest.approx(expected)


def test_an_echo_inside_the_blind_zone_does_not_hide_a_farther_one():
    rows = [sphere_row((0.2, 0.0, -5.0), 0.1), sphere_row((2.0, 0.0, -5.0), 0.1)]
    assert cone_range(rows) == pytest.approx(0.1)
    assert cone_range(rows, min_range=0.2) == pytest.approx(1.9)


def test_level_beam_on_vertical_cylinder_reads_horizontal_distance():
    row = cylinder_row((1.2, 0.0, -0.5), 0.05, 1.0)
    assert cone_range([row], apex=(0.0, 0.0, -0.4)) == pytest.approx(1.15)
    # passing 0.3 m above a wide mound (top at z = -0.7, radius 0.5, 1.5 m away): the
    # nearest top-rim point (1.0, 0, -0.7) is 16.7 deg under the axis, inside the cone
    mound = cylinder_row((1.5, 0.0, -1.2), 0.5, 1.0)
    got = cone_range([mound], apex=(0.0, 0.0, -0.4))
    assert got == pytest.approx(math.hypot(1.0, 0.3), abs=2e-3)
    # 0.6 m above it the rim is 31 deg under the axis: outside the 22.5 deg half cone
    assert math.isinf(cone_range([mound], apex=(0.0, 0.0, -0.1)))


def test_wall_ahead_and_oblique_wall():
    pool = np.array([0.0, 0.0, -3.0, 4.0, 5.0, 0.0])
    apex = (1.0, 2.5, -1.5)
    assert cone_range([], apex=apex, bounds=pool) == pytest.approx(3.0)  # x max wall
    ang = math.radians(15)  # wall normal inside the cone: specular echo at the normal
    got = cone_range([], apex=apex, axis=(math.cos(ang), math.sin(ang), 0.0), bounds=pool)
    assert got == pytest.approx(3.0)
    ang = math.radians(40)  # normal outside the cone: a smooth wall reflects the ping away
    got = cone_range([], apex=apex, axis=(math.cos(ang), math.sin(ang), 0.0), bounds=pool)
    assert math.isinf(got)


def test_surface_is_seen_only_near_normal_incidence():
    surface_only = np.array([-np.inf, -np.inf, -np.inf, np.inf, np.inf, 0.0])
    apex = (0.0, 0.0, -1.0)
    for elevation_deg, expected in ((70.0, 1.0), (60.0, math.inf), (0.0, math.inf)):
        ang = math.radians(elevation_deg)
        got = cone_range([], apex=apex, axis=(math.cos(ang), 0.0, math.sin(ang)),
                         bounds=surface_only)
        assert got == pytest.approx(expected)


def test_other_robot_is_an_obstacle():
    peers = np.array([[1.5, 0.0, -5.0]])
    assert cone_range([], peers=peers) == pytest.approx(1.5 - 0.27)


# ----- end to end through the World: blind zone, max range, quantisation, noise ---------
def one_obstacle_scene(distance_ahead_m, radius=0.1):
    """Robot at x = 0 facing +x; the sensor apex is on the hull front (x = 0.27)."""
    x = 0.27 + distance_ahead_m + radius
    return Scenario.model_validate({
        "name": "sensor-test", "time_limit_s": 10.0, "bounds": {"type": "open_water"},
        "robots": [{"path_m": [[0.0, 0.0, -3.0], [-5.0, 0.0, -3.0]], "heading_rad": 0.0}],
        "obstacles": [{"type": "sphere", "name": "s", "center_m": [x, 0.0, -3.0],
                       "radius_m": radius}],
    })


def reading(scene, **cfg):
    cfg = {"noise_std_m": 0.0, "dropout_probability": 0.0, **cfg}
    world = World(1, sensor_config=sensor.SensorConfig(**cfg))
    world.load([0], scene, np.random.default_rng(0))
    return float(world.sensor_hold[0, 0])


def test_blind_zone_and_max_range_read_as_no_echo():
    cfg = sensor.SensorConfig()
    assert reading(one_obstacle_scene(0.1)) == cfg.max_range_m  # inside the blind zone
    assert reading(one_obstacle_scene(1.0)) == pytest.approx(1.0)
    assert reading(one_obstacle_scene(cfg.max_range_m + 0.2)) == cfg.max_range_m


def test_reading_is_quantised_to_the_resolution():
    got = reading(one_obstacle_scene(1.2345))
    assert got == pytest.approx(round(1.2345 / 0.005) * 0.005, abs=1e-12)


def test_noise_and_dropout_statistics():
    scene = one_obstacle_scene(1.0)
    world = World(2000, sensor_config=sensor.SensorConfig(noise_std_m=0.02, resolution_m=0.0,
                                                          dropout_probability=0.25))
    for i in range(world.n):
        world.load([i], scene, np.random.default_rng(i))
    values = world.sensor_hold[:, 0]
    dropped = values == world.sensor.max_range_m
    assert 0.22 < dropped.mean() < 0.28
    assert np.mean(values[~dropped]) == pytest.approx(1.0, abs=0.003)
    assert np.std(values[~dropped]) == pytest.approx(0.02, rel=0.1)


def test_sample_and_hold_at_the_sensor_rate():
    scene = one_obstacle_scene(1.0)
    world = World(1, sensor_config=sensor.SensorConfig(rate_hz=2.0, noise_std_m=0.05,
                                                       resolution_m=0.0))
    world.load([0], scene, np.random.default_rng(0))
    values = []
    for _ in range(10):
        world.step(np.zeros((1, 3)))
        values.append(float(world.sensor_hold[0, 0]))
    # 0.1 s steps at 2 Hz: a new sample every 5 steps, held in between
    changes = sum(a != b for a, b in zip(values, values[1:]))
    assert changes <= 2
    assert values[0] == values[3]


def test_observation_carries_the_normalised_reading():
    world = World(1, sensor_config=sensor.SensorConfig(noise_std_m=0.0, dropout_probability=0))
    world.load([0], one_obstacle_scene(2.0), np.random.default_rng(0))
    sl = observation_layout(1)["sensor_range"]
    assert world.obs[0, sl][0] == pytest.approx(2.0 / 4.5, rel=1e-6)


def test_several_beams_are_configurable():
    cfg = sensor.SensorConfig(directions=((1, 0, 0), (0, 1, 0), (0, -1, 0)), noise_std_m=0,
                              dropout_probability=0)
    world = World(1, sensor_config=cfg)
    world.load([0], one_obstacle_scene(2.0), np.random.default_rng(0))
    assert world.obs.shape[1] == observation_layout(3)["sensor_range"].stop
    assert world.sensor_hold[0, 0] == pytest.approx(2.0)
    assert world.sensor_hold[0, 1] == cfg.max_range_m


def test_invalid_sensor_config_names_the_field():
    with pytest.raises(ValueError, match="cone_angle_rad"):
        sensor.SensorConfig(cone_angle_rad=4.0)
    with pytest.raises(ValueError, match="directions"):
        sensor.SensorConfig(directions=((0, 0, 0),))
