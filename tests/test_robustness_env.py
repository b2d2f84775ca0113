"""Bad input to the simulator is refused at the boundary, naming field, value and range
(issue 16; docs/robustness.md): sensor and task settings, env arguments, actions, reset
options, scenario values and scenario files."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sur_gym  # noqa: F401  (registers the ids)
from sur_gym import multi_v0
from sur_gym.scenarios import ScenarioError, load_scenario, shipped_scenario_path
from sur_gym.sensor import SensorConfig
from sur_gym.task import TaskConfig

ENV_ID = "SUR-Obstacles-v0"
INF, NAN = math.inf, math.nan


@pytest.mark.parametrize("field, value", [
    ("rate_hz", INF),  # the sample clock never advanced: reset hung
    ("rate_hz", 1e6), ("rate_hz", NAN), ("rate_hz", True),
    ("noise_std_m", NAN),  # a NaN reading clamped to the blind zone: a phantom 0.2 m echo
    ("noise_std_m", INF), ("noise_std_m", -0.1),
    ("max_range_m", INF),  # never echoed (range / max range = 0)
    ("max_range_m", 1e4), ("min_range_m", NAN), ("min_range_m", 5.0),
    ("resolution_m", NAN), ("resolution_m", 2.0), ("dropout_probability", NAN),
    ("cone_angle_rad", "wide"), ("mount_m", (0.27, 0.0, INF)), ("mount_m", (5.0, 0.0, 0.0)),
    ("directions", ((1.0, 0.0, 0.0),) * 65), ("directions", ((True, 0, 0),)),
])
def test_sensor_settings_out_of_range_name_field_and_range(field, value):
    with pytest.raises(ValueError, match=field.split("_m")[0]) as err:
        SensorConfig(**{field: value})
    assert "SensorConfig" in str(err.value)


def test_an_infinite_sensor_rate_is_refused_by_make_not_a_hang():
    with pytest.raises(ValueError, match=r"rate_hz: must be a finite number in \(0, 1000\] Hz"):
        gym.make(ENV_ID, sensor={"rate_hz": INF})


@pytest.mark.parametrize("field, value", [
    ("dt_s", 100.0), ("dt_s", -0.1), ("dt_s", 1e-9), ("dt_s", True), ("substeps", 2.7),
    ("substeps", 10**6),
    ("lookahead_m", -1.0), ("lookahead_m", 1e9), ("safety_band_m", -0.1),
    ("safety_band_m", NAN), ("cost_margin_m", -1.0), ("cost_margin_m", NAN),
    ("cost_margin_m", 1e3),
])
def test_task_settings_out_of_range_name_field_value_and_range(field, value):
    with pytest.raises(ValueError, match=f"{field}: must be .* in [\\[(].*, got") as err:
        gym.make(ENV_ID, **{field: value})
    assert repr(value) in str(err.value)


def test_the_integration_step_is_bounded_and_the_message_says_how_to_fix_it():
    with pytest.raises(ValueError, match="use substeps >= 5"):
        TaskConfig(dt_s=1.0)
    assert TaskConfig(dt_s=1.0, substeps=5).substeps == 5


@pytest.mark.parametrize("weights", [{"time": NAN}, {"time": INF}, {"collision": 1e300},
                                     {"time": "0.5"}, {"time": None}])
def test_reward_weights_must_be_finite_numbers_within_range(weights):
    with pytest.raises(ValueError, match="time|collision"):
        TaskConfig(reward_weights=weights)


@pytest.mark.parametrize("num_envs", [2.5, True, "4", 0, -1, 2**40])
def test_vector_env_counts_are_whole_numbers_in_range(num_envs):
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point")


@pytest.mark.parametrize("kwargs", [{"max_cycles": 2.5}, {"max_cycles": 0},
                                    {"num_threads": 1.5}])
def test_multi_robot_counts_are_whole_numbers(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        multi_v0.parallel_env(**kwargs)


@pytest.fixture(scope="module")
def vec_env():
    env = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    yield env
    env.close()


@pytest.mark.parametrize("mask", [[0, 2], [1, 0, 1], np.array([True, False]), "all"])
def test_reset_mask_must_be_a_bool_mask_not_indices(vec_env, mask):
    # [0, 2] read as a mask reset sub-env 1 only (the probe); now it is refused
    with pytest.raises(ValueError, match="reset_mask must be a bool array of shape"):
        vec_env.reset(options={"reset_mask": mask})


def test_a_bool_reset_mask_resets_exactly_its_sub_envs(vec_env):
    vec_env.reset(seed=0)
    vec_env.step(np.zeros((3, 3)))
    vec_env.reset(options={"reset_mask": np.array([True, False, True])})
    np.testing.assert_allclose(vec_env.unwrapped.world.t, [0.0, 0.1, 0.0])


@pytest.mark.parametrize("seed", [-5, 1.5, True, [0, 1, -1]])
def test_vector_reset_seeds_are_non_negative_whole_numbers(vec_env, seed):
    with pytest.raises(ValueError, match="seed"):
        vec_env.reset(seed=seed)


@pytest.fixture()
def single_env():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    return env


@pytest.mark.parametrize("action, problem", [
    (np.zeros((1, 3)), "shape"),  # a batch of one is not a single env's action
    (np.array([True, False, True]), "dtype bool"),
    (np.array([1 + 1j, 0, 0]), "dtype complex"),
    (["0.1", "0", "0"], "dtype <U"),
    ([np.zeros(2), np.zeros(3)], "not an array of numbers"),
    (None, "dtype object"),
])
def test_single_env_refuses_actions_that_are_not_three_real_numbers(single_env, action,
                                                                     problem):
    with pytest.raises(ValueError, match=problem):
        single_env.step(action)


def test_stepping_a_finished_episode_raises_instead_of_moving_on(single_env):
    for _ in range(2000):
        *_, terminated, truncated, info = single_env.step(np.array([1.0, 0.0, 0.0]))
        if terminated or truncated:
            break
    assert terminated or truncated
    with pytest.raises(RuntimeError, match="episode is over"):
        single_env.step(np.zeros(3))
    single_env.reset(seed=0)
    single_env.step(np.zeros(3))  # a reset starts the next one


@pytest.mark.parametrize("bad, problem", [(np.zeros((1, 3)), "shape"),
                                          (np.array([True, True, False]), "dtype bool"),
                                          ([0.0, NAN, 0.0], "non-finite")])
def test_multi_robot_bad_action_names_the_agent(bad, problem):
    env = multi_v0.parallel_env()
    env.reset(seed=0)
    actions = {a: np.zeros(3) for a in env.agents}
    actions[env.agents[1]] = bad
    with pytest.raises(ValueError, match=f"agent '{env.agents[1]}': .*{problem}"):
        env.step(actions)


# ----- scenarios -----------------------------------------------------------------------
def table3(**changes) -> dict:
    data = load_scenario("table3").to_dict()
    data.update(changes)
    return data


@pytest.mark.parametrize("changes, field", [
    ({"disturbance": {"current": {"speed_mps": 1e10}}}, "current.speed_mps"),  # was a
    # path_length_m of 1.6e74 in the results
    ({"disturbance": {"current": {"speed_std_mps": 50.0}}}, "speed_std_mps"),
    ({"disturbance": {"force_noise": {"max_n": 1e6}}}, "max_n"),
    ({"disturbance": {"uncertainty": {"g_r_max": 1e3}}}, "g_r_max"),
    ({"disturbance": {"current": {"correlation_time_s": 1e12}}}, "correlation_time_s"),
    ({"time_limit_s": 1e300}, "time_limit_s"),  # holding still never ended
    ({"target_radius_m": 1e6}, "target_radius_m"),
    ({"activation_radius_m": 1e6}, "activation_radius_m"),
    ({"bounds": {"type": "pool", "min_m": [0, 0, -1], "max_m": [1e9, 2, 0]}}, "max_m"),
])
def test_scenario_numbers_have_physical_upper_bounds(changes, field):
    with pytest.raises(ScenarioError, match=field):
        load_scenario(table3(**changes))


def test_moving_obstacles_are_bounded_in_speed_also_on_a_circle():
    base = table3()
    ob = dict(base["obstacles"][0])
    fast_line = {**ob, "motion": {"type": "linear", "to_m": [2.0, 1.0, -0.5],
                                  "speed_mps": 100.0}}
    with pytest.raises(ScenarioError, match="speed_mps"):
        load_scenario({**base, "obstacles": [fast_line]})
    centre = ob["center_m"]
    fast_circle = {**ob, "motion": {"type": "circle", "period_s": 0.01,
                                    "orbit_center_m": [centre[0], centre[1] + 0.2, centre[2]]}}
    with pytest.raises(ScenarioError, match="orbits at .* m/s"):
        load_scenario({**base, "obstacles": [fast_circle]})


def _shipped_text() -> str:
    return shipped_scenario_path("table3").read_text()


@pytest.mark.parametrize("name, content, problem", [
    ("latin1.yaml", _shipped_text().replace("#", "# caf\xe9", 1).encode("latin-1"),
     "not UTF-8"),
    ("binary.yaml", bytes(range(256)) * 4, "not UTF-8"),
    ("deep.json", b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    ("deep.yaml", b"a: " + b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    ("duplicate.yaml", (_shipped_text() + "\ntime_limit_s: 5.0\n").encode(),
     "duplicate key 'time_limit_s'"),
    ("aliases.yaml", ("a: &a [1, 2]\nb: &b [" + ", ".join(["*a"] * 50) + "]\n"
                      + "".join(f"c{i}: [{', '.join(['*b'] * 50)}]\n" for i in range(30))
                      ).encode(), "alias uses"),
])
def test_unreadable_scenario_files_are_scenario_errors_naming_the_file(tmp_path, name,
                                                                         content, problem):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(ScenarioError, match=problem) as err:
        load_scenario(path)
    assert name in str(err.value)


@pytest.mark.parametrize("field, value", [("mass_kg", 7.9e9), ("hull_radius_m", -0.27),
                                          ("drag_coefficient", float("nan")),
                                          ("appendage_count", 2.5),
                                          ("core_radius_m", 0.5)])
def test_robot_parameters_out_of_range_name_the_field(field, value):
    """``params=`` is a number a user sets too: out of its physical range it is an error
    naming the field, not a robot that flies off."""
    from sur_gym.parameters import SURParams

    with pytest.raises(ValueError, match=field):
        SURParams(**{field: value})
