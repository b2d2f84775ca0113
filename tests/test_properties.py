"""Property-based tests (hypothesis) at the boundaries (issue 16; docs/robustness.md):
random and adversarial scenarios, scenario files, actions, env arguments and results files
never hang, never crash with anything but the documented error, and are never accepted
silently: what is accepted is inside the documented ranges.

Derandomized (the same examples on every run, no example database written), few
examples each and deadlines, so that the suite stays fast and reproducible.
"""

from __future__ import annotations

import copy
import json
import math

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from test_eval_support import synthetic_results

import sur_gym  # noqa: F401  (registers the ids)
from eval.results import ResultsError, ResultsFile, parse
from sur_gym.scenarios import Scenario, ScenarioError, load_scenario
from sur_gym.scenarios import schema as limits

FAST = settings(max_examples=60, deadline=2000, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
ENV_ID = "SUR-Obstacles-v0"

# ----- adversarial values ----------------------------------------------------------------
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e10, -1.0, 2**63, -2**63]),
    st.integers(min_value=-10**30, max_value=10**30),
)
JUNK = st.one_of(st.none(), st.booleans(), st.text(max_size=8), st.binary(max_size=4),
                 st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=3),
                                                                      st.integers(), max_size=2))
VALUES = st.one_of(NUMBERS, JUNK)


def _paths(tree, prefix=()):
    """Every (path, leaf) of a JSON-like tree."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _paths(v, (*prefix, i))
    yield prefix, tree


def _set(tree, path, value):
    tree = copy.deepcopy(tree)
    if not path:
        return value
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return tree


def mutations(base, values=VALUES):
    """``base`` with one node (a leaf or a whole branch) replaced by an adversarial value."""
    paths = [p for p, _ in _paths(base)]
    return st.tuples(st.sampled_from(paths), values).map(lambda pv: (pv[0], _set(base, *pv)))


# ----- scenarios -------------------------------------------------------------------------
def _within_limits(s: Scenario) -> None:
    """What an accepted scenario promises: every number finite and inside its range."""
    leaves = [(p, v) for p, v in _paths(s.to_dict()) if isinstance(v, float | int)
              and not isinstance(v, bool)]
    assert all(math.isfinite(v) for _, v in leaves)
    points = {"center_m", "path_m", "start_m", "min_m", "max_m", "to_m", "orbit_center_m"}
    assert all(abs(v) <= limits.MAX_EXTENT_M for p, v in leaves if points & set(map(str, p)))
    assert 0 < s.time_limit_s <= limits.MAX_TIME_S
    c = s.disturbance.current
    assert c.speed_mps <= limits.MAX_CURRENT_MPS and c.speed_std_mps <= limits.MAX_CURRENT_MPS
    assert s.disturbance.force_noise.max_n <= limits.MAX_FORCE_N
    for ob in s.obstacles:
        assert 0 < ob.radius_m <= limits.MAX_OBSTACLE_SIZE_M
        assert getattr(ob.motion, "speed_mps", 0.0) <= limits.MAX_SPEED_MPS


TABLE3 = load_scenario("table3").to_dict()
CASE3 = load_scenario("case3_moving").to_dict()


@FAST
@given(st.one_of(mutations(TABLE3), mutations(CASE3)))
def test_a_mutated_scenario_is_refused_or_within_its_ranges(mutated):
    path, data = mutated
    try:
        scenario = load_scenario(data)
    except ScenarioError as err:
        assert str(err)  # names the problem
        return
    _within_limits(scenario)


@FAST
@given(st.one_of(st.binary(max_size=300),
                 st.text(max_size=300).map(str.encode),
                 st.recursive(st.sampled_from([b"1", b"a: 1", b"[]", b"{}", b"*x", b"&x 1"]),
                              lambda inner: st.tuples(inner, inner).map(
                                  lambda ab: b"{k: " + ab[0] + b", j: [" + ab[1] + b"]}"),
                              max_leaves=40)),
       st.sampled_from([".yaml", ".json"]))
def test_any_bytes_as_a_scenario_file_are_a_scenario_error(tmp_path_factory, content, suffix):
    path = tmp_path_factory.mktemp("scen") / f"random{suffix}"
    path.write_bytes(content)
    with pytest.raises(ScenarioError, match="random"):
        load_scenario(path)


# ----- env actions and arguments ---------------------------------------------------------
@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV_ID).unwrapped
    e.reset(seed=0)
    return e


ACTIONS = st.one_of(
    hnp.arrays(st.sampled_from([np.float64, np.float32, np.int64, np.bool_, np.complex128,
                                np.uint8]),
               st.sampled_from([(3,), (1, 3), (3, 1), (2,), (4,), (), (0,), (2, 3)])),
    st.lists(VALUES, max_size=4),
    VALUES,
)


def _three_finite_reals(action) -> bool:
    """The env's contract for a single env's action, stated independently of its code."""
    try:
        arr = np.asarray(action)
    except ValueError:  # ragged
        return False
    return (arr.dtype.kind in "fiu" and arr.shape == (3,)
            and bool(np.isfinite(arr.astype(float)).all()))


@FAST
@given(ACTIONS)
def test_an_action_is_stepped_exactly_when_it_is_three_finite_real_numbers(env, action):
    if not _three_finite_reals(action):
        with pytest.raises(ValueError):
            env.step(action)
        return
    env.reset(seed=0)
    obs, reward, *_ = env.step(action)
    assert np.isfinite(obs).all() and math.isfinite(reward)


TASK_RANGES = {"dt_s": (1e-3, 2.0), "substeps": (1, 1000), "lookahead_m": (0.0, 100.0),
               "safety_band_m": (0.0, 10.0), "cost_margin_m": (0.0, 10.0)}
SENSOR_RANGES = {"rate_hz": (0.0, 1000.0), "noise_std_m": (0.0, 10.0),
                 "max_range_m": (0.0, 100.0), "min_range_m": (0.0, 100.0),
                 "resolution_m": (0.0, 1.0), "dropout_probability": (0.0, 1.0)}


@FAST
@given(st.sampled_from(sorted(TASK_RANGES) + [f"sensor.{k}" for k in sorted(SENSOR_RANGES)]),
       VALUES)
def test_an_env_argument_is_refused_or_the_env_runs_finite(name, value):
    kwargs = ({"sensor": {name.split(".", 1)[1]: value}} if name.startswith("sensor.")
              else {name: value})
    try:
        env = gym.make(ENV_ID, **kwargs).unwrapped
    except (ValueError, TypeError) as err:
        assert name.rsplit(".", 1)[-1] in str(err) or "substeps" in str(err)
        return
    low, high = (SENSOR_RANGES if name.startswith("sensor.") else TASK_RANGES)[
        name.rsplit(".", 1)[-1]]
    assert isinstance(value, int | float) and not isinstance(value, bool)
    assert low <= value <= high  # accepted means inside the documented range
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, reward, terminated, truncated, _ = env.step(np.array([0.5, 0.1, 0.0]))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        if terminated or truncated:
            break


# ----- results files ---------------------------------------------------------------------
RESULTS = json.loads(synthetic_results("A", ("table3", "pool_tracking"), episodes=3)
                     .model_dump_json(by_alias=True))
CHECKED = [p for p, v in _paths(RESULTS) if len(p) >= 2 and (
    p[0] == "aggregate" or (p[0] == "per_scenario" and len(p) >= 3))
    and p[-1] in ("episodes", "success_rate", "mean", "n") and isinstance(v, int | float)]


@FAST
@given(mutations(RESULTS))
def test_a_mutated_results_file_is_a_results_error_or_still_consistent(mutated):
    path, data = mutated
    try:
        results = parse(data, ResultsFile, "sur-eval/1", "mutated.json")
    except ResultsError as err:
        assert "mutated.json" in str(err)
        return
    assert results.episodes  # a file that validates has episodes and ...
    assert results.aggregate.episodes == len(results.episodes)  # ... agrees with them


@FAST
@given(st.sampled_from(CHECKED), NUMBERS)
def test_an_aggregate_that_contradicts_the_episodes_is_refused(path, value):
    old = RESULTS
    for key in path:
        old = old[key]
    data = _set(RESULTS, path, value)
    if isinstance(value, float) and math.isnan(value) and old is None:
        return  # NaN is how null is written: no change
    if value == old or (old is not None and isinstance(value, float) and math.isfinite(value)
                        and abs(value - old) <= 1e-9 * max(1.0, abs(old))):
        return  # no contradiction
    with pytest.raises(ResultsError):
        parse(data, ResultsFile, "sur-eval/1", "mutated.json")
