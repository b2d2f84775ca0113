"""Scenario schema, loader, shipped layouts and the procedural generator."""

from __future__ import annotations

import copy
import functools
import json
import math
import random
from pathlib import Path

import numpy as np
import pydantic
import pytest
import yaml

from sur_gym.parameters import HULL_RADIUS_M
from sur_gym.scenarios import (
    PROCEDURAL_LEVELS,
    SHIPPED_SCENARIOS,
    CylinderObstacle,
    LinearMotion,
    PoolBounds,
    Scenario,
    ScenarioError,
    ScenarioSource,
    SphereObstacle,
    generate_procedural,
    load_scenario,
    scenario_source,
    shipped_scenario_path,
)
from sur_gym.scenarios.procedural import LEVELS, PASSAGE_GAP_M
from sur_gym.scenarios.schema import scenario_problems

R = HULL_RADIUS_M
MAX_SLOPE = 0.27  # rise / run the robot can follow (about 15 degrees)


@functools.cache
def _gen(level: str, seed: int, turns: str = "level") -> Scenario:
    """Cached generated scenario (frozen), shared by the tests below."""
    if turns == "level":
        return generate_procedural(level, seed)
    return generate_procedural(level, np.random.default_rng([seed, 31]), turns=turns)


def _minimal() -> dict:
    """A small valid user scenario written by hand (not a shipped one)."""
    return {
        "name": "user_box",
        "bounds": {"type": "pool", "min_m": [0, 0, -2], "max_m": [6, 4, 0]},
        "robots": [{"path_m": [[1, 1, -1], [5, 1, -1], [5, 3, -1.2]]}],
        "obstacles": [
            {"type": "sphere", "name": "ball", "center_m": [3, 1, -1], "radius_m": 0.3},
            {
                "type": "cylinder",
                "name": "post",
                "center_m": [5, 2, -1],
                "radius_m": 0.1,
                "height_m": 2.0,
                "motion": {"type": "shuttle", "to_m": [4, 2, -1], "speed_mps": 0.1},
            },
        ],
        "time_limit_s": 80,
    }


def _sample_path(s: Scenario, i: int = 0, step: float = 0.02) -> np.ndarray:
    path = s.path_array(i)
    pts = []
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, int(np.linalg.norm(b - a) / step) + 1)
        pts.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    return np.concatenate(pts)


def _slopes(s: Scenario, i: int = 0) -> np.ndarray:
    d = np.diff(s.path_array(i), axis=0)
    return np.abs(d[:, 2]) / np.hypot(d[:, 0], d[:, 1])


def _surface_dist_many(ob, pts: np.ndarray, t: float) -> np.ndarray:
    """Vectorised obstacle surface distance (checked against the model's own method)."""
    c = ob.center_at(t)
    if isinstance(ob, SphereObstacle):
        return np.linalg.norm(pts - c, axis=1) - ob.radius_m
    radial = np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) - ob.radius_m
    axial = np.abs(pts[:, 2] - c[2]) - ob.height_m / 2
    outside = np.hypot(np.maximum(radial, 0), np.maximum(axial, 0))
    return np.where((radial <= 0) & (axial <= 0), np.maximum(radial, axial), outside)


def _blocks_path(s: Scenario, ob, n_times: int = 400) -> bool:
    """Whether the obstacle, at some time, would hit a hull following the path exactly."""
    pts = _sample_path(s)
    times = [0.0] if not ob.is_moving else np.linspace(0.0, s.time_limit_s, n_times)
    return any(_surface_dist_many(ob, pts, t).min() < R for t in times)


def test_vectorised_distance_matches_model():
    s = load_scenario("case3_moving")
    pts = _sample_path(s)[::50]
    for ob in s.obstacles:
        for t in (0.0, 13.0):
            expected = [ob.surface_distance(p, t) for p in pts]
            np.testing.assert_allclose(_surface_dist_many(ob, pts, t), expected)


# ----------------------------------------------------------------------------------------
# shipped scenarios
# ----------------------------------------------------------------------------------------
def test_shipped_names_match_data_files():
    data = Path(shipped_scenario_path("table3")).parent
    assert sorted(p.stem for p in data.glob("*.yaml")) == sorted(SHIPPED_SCENARIOS)
    assert SHIPPED_SCENARIOS == (
        "table3",
        "case1_tracking",
        "case2_static",
        "case3_moving",
        "pool_tracking",
        "pool_obstacles",
    )


@pytest.mark.parametrize("name", SHIPPED_SCENARIOS)
def test_shipped_loads_and_is_feasible(name):
    s = load_scenario(name)
    assert isinstance(s, Scenario)
    assert s.name == name
    assert s.description and s.paper_ref
    assert scenario_problems(s) == []
    assert np.all(_slopes(s) <= MAX_SLOPE)
    # every obstacle is met by the reference path: avoidance is needed
    for ob in s.obstacles:
        assert _blocks_path(s, ob), f"{name}: {ob.name} never touches the path"
    # start and target clear of every obstacle at t=0 by more than the minimum
    for ob in s.obstacles:
        for p in (s.robot_start(0), s.target(0)):
            assert ob.surface_distance(p, 0.0) - R >= 0.05
    # generous time: at 0.1 m/s the whole path fits in the limit
    assert s.time_limit_s >= s.path_length_m() / 0.15


def test_table3_interpretation():
    s = load_scenario("table3")
    assert isinstance(s.bounds, PoolBounds)
    assert s.bounds.min_m == (0.0, 0.0, -1.0) and s.bounds.max_m == (3.54, 2.0, 0.0)
    np.testing.assert_allclose(s.robot_start(), [0.52, 0.52, -0.42])
    np.testing.assert_allclose(s.target(), [3.02, 0.52, -0.42])
    assert s.path_length_m() == pytest.approx(2.5)
    # 0.25 m between hull and the walls, 0.15 m between hull and the surface
    assert s.robot_start()[0] - R == pytest.approx(0.25)
    assert -s.robot_start()[2] - R == pytest.approx(0.15)
    assert s.bounds.max_m[0] - s.target()[0] - R == pytest.approx(0.25)
    (os1,) = s.obstacles
    assert isinstance(os1, CylinderObstacle) and os1.name == "OS1"
    assert os1.radius_m == pytest.approx(0.05) and os1.height_m == pytest.approx(1.0)
    np.testing.assert_allclose(os1.center_m, [1.77, 0.52, -0.5])
    assert s.disturbance.current.speed_mps == 0 and s.disturbance.force_noise.max_n == 0
    assert s.time_limit_s == 60


def test_case_study_layouts():
    c1, c2, c3 = (load_scenario(n) for n in ("case1_tracking", "case2_static", "case3_moving"))
    assert c1.robots[0].path_m == c2.robots[0].path_m == c3.robots[0].path_m
    assert len(c1.robots[0].path_m) == 8  # start, Waypoints 1-6, target
    assert 12.0 <= c1.path_length_m() <= 16.0
    z = c1.path_array()[:, 2]
    assert z[2] < z[1] and z[3] > z[2]  # dive WP1->WP2, ascent
    assert c1.obstacles == [] and c1.disturbance.current.speed_mps > 0
    assert c1.disturbance.force_noise.max_n > 0
    assert [o.name for o in c2.obstacles] == ["S1", "S2", "S3"]
    # S1 is under the path: its top lies between the hull bottom and the hull centre
    s1 = c2.obstacles[0]
    top = s1.center_m[2] + s1.height_m / 2
    assert -1.0 - R < top < -1.0
    d1 = next(o for o in c3.obstacles if o.name == "D1")
    assert isinstance(d1.motion, LinearMotion) and d1.radius_m == pytest.approx(R)
    assert {o.name for o in c3.obstacles} == {"D1", "S2", "S3"}


def test_pool_experiments():
    pt = load_scenario("pool_tracking")
    # the dive puts the hull top at the paper's 0.5 m depth; the level legs keep table3's
    # 0.15 m between the hull top and the surface
    assert min(pt.path_array()[:, 2]) + HULL_RADIUS_M == pytest.approx(-0.5)
    assert max(pt.path_array()[:, 2]) + HULL_RADIUS_M == pytest.approx(-0.15)
    assert 30 <= pt.path_length_m() / 0.18 <= 38  # about 34 s
    po = load_scenario("pool_obstacles")
    assert np.ptp(po.path_array()[:, 2]) == 0  # horizontal plane
    assert 35 <= po.path_length_m() / 0.18 <= 43  # about 39 s
    diam = {o.name: 2 * o.radius_m for o in po.obstacles}
    assert diam == pytest.approx({"OM1": 0.35, "OS1": 0.1, "OS2": 0.1})
    assert next(o for o in po.obstacles if o.name == "OM1").is_moving


# ----------------------------------------------------------------------------------------
# round trips and files
# ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", [*SHIPPED_SCENARIOS, "procedural-hard@3"])
def test_round_trips(name):
    s = load_scenario(name)
    d = s.to_dict()
    json.dumps(d)  # JSON-able
    assert d["schema"] == "sur-scenario/1"
    assert Scenario.model_validate(d) == s
    assert load_scenario(copy.deepcopy(d)) == s
    assert Scenario.model_validate(yaml.safe_load(s.to_yaml())) == s


def test_load_user_yaml_and_json_files(tmp_path):
    data = _minimal()
    y = tmp_path / "mine.yaml"
    y.write_text(yaml.safe_dump(data))
    s = load_scenario(str(y))
    assert s.name == "user_box" and len(s.obstacles) == 2
    assert load_scenario(y) == s  # a Path works too
    yml = tmp_path / "mine.yml"
    yml.write_text(yaml.safe_dump(data))
    assert load_scenario(str(yml)) == s
    j = tmp_path / "mine.json"
    j.write_text(json.dumps(data))
    assert load_scenario(str(j)) == s
    assert scenario_source(str(j)).sample(np.random.default_rng(0)) == s


def test_file_errors_name_the_file(tmp_path):
    missing = tmp_path / "absent.yaml"
    with pytest.raises(ScenarioError, match="absent.yaml"):
        load_scenario(str(missing))
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: x\nbounds: [unclosed\n")
    with pytest.raises(ScenarioError, match="broken.yaml") as e:
        load_scenario(bad)
    assert "parse" in str(e.value)
    bad_json = tmp_path / "broken.json"
    bad_json.write_text("{not json")
    with pytest.raises(ScenarioError, match="broken.json"):
        load_scenario(bad_json)
    listing = tmp_path / "list.yaml"
    listing.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="mapping"):
        load_scenario(listing)
    invalid = tmp_path / "invalid.yaml"
    d = _minimal()
    d["obstacles"][0]["radius_m"] = -1
    invalid.write_text(yaml.safe_dump(d))
    with pytest.raises(ScenarioError, match="invalid.yaml") as e:
        load_scenario(invalid)
    assert "obstacles[0].radius_m" in str(e.value)


def test_scenario_error_is_value_error():
    assert issubclass(ScenarioError, ValueError)


# ----------------------------------------------------------------------------------------
# validation errors
# ----------------------------------------------------------------------------------------
def _set(path, value):
    def mutate(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return mutate


ERROR_CASES = {
    "unknown key": (
        _set(["obstacles", 0, "colour"], "red"),
        ["obstacles[0].colour", "unknown key"],
    ),
    "unknown top key": (_set(["gravity"], 9.8), ["gravity", "unknown key"]),
    "wrong type": (_set(["obstacles", 0, "radius_m"], "big"), ["obstacles[0].radius_m", "number"]),
    "string number": (_set(["time_limit_s"], "80"), ["time_limit_s", "number"]),
    "negative radius": (
        _set(["obstacles", 0, "radius_m"], -0.2),
        ["obstacles[0].radius_m", "greater than 0"],
    ),
    "zero height": (
        _set(["obstacles", 1, "height_m"], 0),
        ["obstacles[1].height_m", "greater than 0"],
    ),
    "nan coordinate": (
        _set(["robots", 0, "path_m", 1], [float("nan"), 1, -1]),
        ["robots[0].path_m[1]", "finite"],
    ),
    "waypoint outside pool": (
        _set(["robots", 0, "path_m", 1], [6.5, 1, -1]),
        ["robots[0].path_m[1]", "outside the pool", "x max 6"],
    ),
    "waypoint too close to floor": (
        _set(["robots", 0, "path_m", 2], [5, 3, -1.9]),
        ["robots[0].path_m[2]", "0.27 m hull clearance", "floor"],
    ),
    "start above surface": (
        _set(["robots", 0, "start_m"], [1, 1, -0.1]),
        ["robots[0].start_m", "surface"],
    ),
    "obstacle overlapping start": (
        _set(["obstacles", 0, "center_m"], [1.5, 1, -1]),
        ["obstacles[0]", "ball", "overlaps the robot start", "robots[0].path_m[0]"],
    ),
    "obstacle overlapping target": (
        _set(["obstacles", 0, "center_m"], [5, 3.3, -1.2]),
        ["obstacles[0]", "overlaps the robot target", "robots[0].path_m[2]"],
    ),
    "moving obstacle overlapping target at t=0": (
        _set(["obstacles", 1, "center_m"], [5, 3.1, -1]),
        ["obstacles[1]", "post", "at t = 0", "target"],
    ),
    "duplicate obstacle names": (
        _set(["obstacles", 1, "name"], "ball"),
        ["obstacles[1].name", "duplicate name 'ball'"],
    ),
    "repeated waypoint": (
        _set(["robots", 0, "path_m", 1], [1, 1, -1]),
        ["robots[0].path_m[1]", "repeats the previous"],
    ),
    "one waypoint": (_set(["robots", 0, "path_m"], [[1, 1, -1]]), ["robots[0].path_m", "2"]),
    "unknown obstacle type": (_set(["obstacles", 0, "type"], "box"), ["obstacles[0]", "box"]),
    "bad bounds": (
        _set(["bounds", "max_m"], [6, 4, -2.5]),
        ["bounds", "min_m must be below max_m", "z"],
    ),
    "obstacle centre outside pool": (
        _set(["obstacles", 0, "center_m"], [3, 5, -1]),
        ["obstacles[0].center_m", "outside the pool box"],
    ),
    "motion leaves pool": (
        _set(["obstacles", 1, "motion", "to_m"], [7, 2, -1]),
        ["obstacles[1].motion", "outside the pool box"],
    ),
    "zero speed": (
        _set(["obstacles", 1, "motion", "speed_mps"], 0.0),
        ["obstacles[1].motion.speed_mps", "greater than 0"],
    ),
    "missing field": (lambda d: d.pop("time_limit_s"), ["time_limit_s", "missing"]),
    "bad schema id": (_set(["schema"], "sur-scenario/9"), ["schema", "sur-scenario/1"]),
    "drag scale too big": (
        _set(["disturbance"], {"uncertainty": {"drag_scale": 0.9}}),
        ["disturbance.uncertainty.drag_scale", "0.5"],
    ),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_validation_errors_name_field_and_problem(case):
    mutate, expected = ERROR_CASES[case]
    d = _minimal()
    load_scenario(copy.deepcopy(d))  # the base is valid
    mutate(d)
    with pytest.raises(ScenarioError) as e:
        load_scenario(d)
    msg = str(e.value)
    assert "user_box" in msg  # prefixed with the scenario name
    for part in expected:
        assert part in msg, f"{part!r} not in {msg!r}"


def test_all_problems_reported_at_once():
    d = _minimal()
    d["robots"][0]["path_m"][1] = [6.5, 1, -1]
    d["obstacles"][1]["name"] = "ball"
    with pytest.raises(ScenarioError) as e:
        load_scenario(d)
    assert len(e.value.errors) == 2
    assert any("path_m[1]" in x for x in e.value.errors)
    assert any("duplicate" in x for x in e.value.errors)


def test_open_water_only_bounds_the_surface():
    d = _minimal()
    d["bounds"] = {"type": "open_water"}
    d["robots"][0]["path_m"].append([50.0, -40.0, -30.0])  # far away is fine
    s = load_scenario(d)
    assert s.bounds.type == "open_water"
    d["robots"][0]["path_m"][1] = [5, 1, -0.2]
    with pytest.raises(ScenarioError, match=r"robots\[0\].path_m\[1\].*surface"):
        load_scenario(d)
    d = _minimal()
    d["bounds"] = {"type": "open_water"}
    d["obstacles"][0]["center_m"] = [3, 1, 0.5]
    with pytest.raises(ScenarioError, match=r"obstacles\[0\].center_m.*surface"):
        load_scenario(d)


def test_robot_rules_multi_robot():
    d = _minimal()
    d["robots"].append({"name": "sur1", "path_m": [[1, 3, -1], [3, 3, -1]]})
    s = load_scenario(d)
    assert s.n_robots == 2 and s.target(1).tolist() == [3.0, 3.0, -1.0]
    d["robots"][1]["path_m"][0] = [1.5, 1.0, -1.0]  # 0.5 m from sur0's start
    with pytest.raises(ScenarioError, match=r"robots\[1\].path_m\[0\].*0.64"):
        load_scenario(d)
    d["robots"][1]["path_m"][0] = [1, 3, -1]
    d["robots"][1]["name"] = "sur0"
    with pytest.raises(ScenarioError, match=r"robots\[1\].name: duplicate name 'sur0'"):
        load_scenario(d)


def test_linear_mover_parking_on_target_rejected():
    d = _minimal()
    d["obstacles"][1]["motion"] = {"type": "linear", "to_m": [5, 3, -1.2], "speed_mps": 0.1}
    with pytest.raises(ScenarioError, match="final position overlaps the robot target"):
        load_scenario(d)


def test_cylinder_clearance_uses_finite_solid():
    # a short cylinder below the start: overlaps only if its top comes near the hull
    d = _minimal()
    d["obstacles"][0] = {
        "type": "cylinder",
        "name": "stump",
        "center_m": [1, 1, -1.7],
        "radius_m": 0.5,
        "height_m": 0.4,
    }  # top at -1.5: hull bottom at -1.27, gap 0.23 m
    load_scenario(d)
    d["obstacles"][0]["height_m"] = 0.8  # top at -1.3: gap 0.03 m < 0.05 m
    with pytest.raises(ScenarioError, match="overlaps the robot start"):
        load_scenario(d)


def test_unknown_names_list_shipped_and_syntax():
    with pytest.raises(ScenarioError) as e:
        load_scenario("no_such_scenario")
    msg = str(e.value)
    assert "no_such_scenario" in msg
    for name in SHIPPED_SCENARIOS:
        assert name in msg
    assert "procedural-<level>@<seed>" in msg
    with pytest.raises(ScenarioError, match="easy, medium, hard"):
        load_scenario("procedural-insane@1")
    with pytest.raises(ScenarioError, match="seed"):
        load_scenario("procedural-easy@minus")
    with pytest.raises(ScenarioError, match="scenario_source"):
        load_scenario("procedural-easy")
    with pytest.raises(ScenarioError):
        load_scenario(42)  # type: ignore[arg-type]


def test_models_are_frozen():
    s = load_scenario("table3")
    with pytest.raises(pydantic.ValidationError):
        s.time_limit_s = 5.0  # type: ignore[misc]
    assert load_scenario(s) is s


# ----------------------------------------------------------------------------------------
# convenience methods and motion semantics
# ----------------------------------------------------------------------------------------
def test_convenience_methods():
    d = _minimal()
    s = load_scenario(d)
    np.testing.assert_allclose(s.robot_start(0), [1, 1, -1])
    assert s.robot_heading(0) == pytest.approx(0.0)
    np.testing.assert_allclose(s.target(0), [5, 3, -1.2])
    assert s.path_length_m(0) == pytest.approx(4.0 + math.hypot(2.0, 0.2))
    d["robots"][0]["path_m"] = [[1, 1, -1], [1, 1, -1.2], [2, 2, -1.2]]
    s = load_scenario(d)  # vertical first segment: heading from the next one
    assert s.robot_heading(0) == pytest.approx(math.pi / 4)
    d["robots"][0]["start_m"] = [1.5, 2.0, -0.8]
    d["robots"][0]["heading_rad"] = 2.0
    s = load_scenario(d)
    np.testing.assert_allclose(s.robot_start(0), [1.5, 2.0, -0.8])
    assert s.robot_heading(0) == 2.0


def test_motion_semantics():
    lin = SphereObstacle(
        name="a",
        center_m=(0, 0, -1),
        radius_m=0.2,
        motion={"type": "linear", "to_m": (3, 4, -1), "speed_mps": 0.5},
    )
    np.testing.assert_allclose(lin.center_at(0.0), [0, 0, -1])
    np.testing.assert_allclose(lin.center_at(2.0), [0.6, 0.8, -1])
    np.testing.assert_allclose(lin.center_at(100.0), [3, 4, -1])  # holds at R
    np.testing.assert_allclose(lin.velocity_at(2.0), [0.3, 0.4, 0])
    np.testing.assert_allclose(lin.velocity_at(100.0), [0, 0, 0])
    sh = SphereObstacle(
        name="b",
        center_m=(0, 0, -1),
        radius_m=0.2,
        motion={"type": "shuttle", "to_m": (2, 0, -1), "speed_mps": 1.0},
    )
    xs = [sh.center_at(t)[0] for t in (0.0, 1.0, 2.0, 3.0, 4.0, 5.5)]
    np.testing.assert_allclose(xs, [0, 1, 2, 1, 0, 1.5])
    assert sh.velocity_at(3.0)[0] == pytest.approx(-1.0)
    ci = SphereObstacle(
        name="c",
        center_m=(1, 0, -2),
        radius_m=0.2,
        motion={"type": "circle", "orbit_center_m": (0, 0, -5), "period_s": 8.0},
    )
    np.testing.assert_allclose(ci.center_at(2.0), [0, 1, -2], atol=1e-12)  # CCW, z kept
    np.testing.assert_allclose(ci.center_at(8.0), [1, 0, -2], atol=1e-12)
    np.testing.assert_allclose(ci.velocity_at(0.0), [0, 2 * math.pi / 8, 0], atol=1e-12)
    cyl = CylinderObstacle(name="d", center_m=(0, 0, -1), radius_m=0.5, height_m=1.0)
    assert cyl.surface_distance((2, 0, -1)) == pytest.approx(1.5)
    assert cyl.surface_distance((0, 0, 1)) == pytest.approx(1.5)
    assert cyl.surface_distance((3.5, 0, 3.5)) == pytest.approx(5.0)  # to the rim
    assert cyl.surface_distance((0, 0, -1)) == pytest.approx(-0.5)


# ----------------------------------------------------------------------------------------
# procedural scenarios
# ----------------------------------------------------------------------------------------
def test_procedural_same_seed_same_scenario():
    for level in PROCEDURAL_LEVELS:
        a, b = generate_procedural(level, 11), generate_procedural(level, 11)
        assert a.to_dict() == b.to_dict()
        assert a.name == f"procedural-{level}@11"
        assert load_scenario(f"procedural-{level}@11") == a
        assert load_scenario(a.name) == a  # the name reloads the same layout


def test_procedural_different_seeds_differ():
    for level in PROCEDURAL_LEVELS:
        dicts = [_gen(level, s).to_dict() for s in range(10)]
        paths = {json.dumps(d["robots"]) for d in dicts}
        assert len(paths) == 10


def _footprint_points(s: Scenario, ob) -> list[np.ndarray]:
    """Horizontal positions the obstacle occupies for good (statics; linear at R)."""
    if not ob.is_moving:
        return [np.asarray(ob.center_m[:2])]
    if isinstance(ob.motion, LinearMotion):
        return [np.asarray(ob.motion.to_m[:2])]
    return []


@pytest.mark.parametrize("level,turns,n_seeds", [
    *[(level, "level", 100) for level in PROCEDURAL_LEVELS],
    *[(level, "one-way", 30) for level in PROCEDURAL_LEVELS]])
def test_procedural_100_seeds_valid_and_feasible(level, turns, n_seeds):
    spec = LEVELS[level]
    for seed in range(n_seeds):
        s = _gen(level, seed, turns)
        assert Scenario.model_validate(s.to_dict()) == s
        assert scenario_problems(s) == []
        statics = [o for o in s.obstacles if not o.is_moving]
        movers = [o for o in s.obstacles if o.is_moving]
        assert spec.n_static[0] <= len(statics) <= spec.n_static[1]
        assert spec.n_moving[0] <= len(movers) <= spec.n_moving[1]
        n_seg = len(s.robots[0].path_m) - 1
        assert spec.n_segments[0] <= n_seg <= spec.n_segments[1]
        assert np.all(_slopes(s) <= MAX_SLOPE)
        assert s.time_limit_s >= s.path_length_m() / 0.1 + 30 - 1e-6
        cur = s.disturbance.current
        assert spec.current_mps[0] <= cur.speed_mps <= spec.current_mps[1] + 1e-9
        assert s.disturbance.force_noise.max_n <= spec.force_noise_n[1] + 1e-9
        for o in movers:
            speed = getattr(o.motion, "speed_mps", None)
            if speed is None:  # circle
                rho = o.motion.orbit_radius_m(np.asarray(o.center_m))
                speed = 2 * math.pi * rho / o.motion.period_s
            assert speed <= spec.mover_speed_mps[1] + 1e-3
        # passage: what stays in place is pairwise and wall-wise hull diameter + 0.3 apart
        parked = [(p, o.radius_m) for o in s.obstacles for p in _footprint_points(s, o)]
        for i in range(len(parked)):
            for j in range(i + 1, len(parked)):
                (p, rp), (q, rq) = parked[i], parked[j]
                assert np.linalg.norm(p - q) - rp - rq >= PASSAGE_GAP_M - 2e-3
        if isinstance(s.bounds, PoolBounds):
            lo, hi = np.array(s.bounds.min_m[:2]), np.array(s.bounds.max_m[:2])
            for p, r in parked:
                assert np.all(p - r - lo >= PASSAGE_GAP_M - 2e-3)
                assert np.all(hi - p - r >= PASSAGE_GAP_M - 2e-3)
            # moving obstacles stay in the box
            for o in movers:
                for t in np.linspace(0, 200, 41):
                    c = o.center_at(t)
                    assert np.all(c[:2] - o.radius_m >= lo - 1e-6)
                    assert np.all(c[:2] + o.radius_m <= hi + 1e-6)
        # start and target never touched, even by movers over the episode
        ends = np.stack([s.robot_start(), s.target()])
        for o in s.obstacles:
            times = np.linspace(0, s.time_limit_s, 60) if o.is_moving else [0.0]
            for t in times:
                assert _surface_dist_many(o, ends, t).min() - R >= 0.05
        # every static obstacle is actually in the way of the reference path
        for o in statics:
            assert _blocks_path(s, o), f"{level}@{seed}: {o.name} off the path"


def test_procedural_levels_differ():
    means = {}
    for level in PROCEDURAL_LEVELS:
        scen = [_gen(level, s) for s in range(30)]
        means[level] = (
            np.mean([len(x.obstacles) for x in scen]),
            np.mean([sum(o.is_moving for o in x.obstacles) for x in scen]),
            np.mean([x.disturbance.current.speed_mps for x in scen]),
            np.mean([x.path_length_m() for x in scen]),
        )
    e, m, h = means["easy"], means["medium"], means["hard"]
    assert e[0] < m[0] < h[0]  # obstacle count
    assert e[1] == 0 < m[1] < h[1]  # moving obstacles
    assert e[2] == 0 < m[2] < h[2]  # current
    assert e[3] < m[3] < h[3]  # path length
    hard = generate_procedural("hard", 5)
    assert hard.disturbance.uncertainty.drag_scale > 0 and hard.disturbance.force_noise.max_n > 0
    assert generate_procedural("easy", 5).disturbance.force_noise.max_n == 0


def test_medium_paths_dive_and_easy_paths_level():
    for seed in range(30):
        z = _gen("medium", seed).path_array()[:, 2]
        assert np.min(np.diff(z)) <= -0.2  # at least one real dive
        assert np.ptp(_gen("easy", seed).path_array()[:, 2]) == 0


def test_procedural_source_uses_only_the_rng():
    src = scenario_source("procedural-medium")
    assert isinstance(src, ScenarioSource) and src.is_procedural
    assert src.name == "procedural-medium"
    np.random.seed(1)  # noqa: NPY002 (the global state must stay unused)
    random.seed(1)
    a = src.sample(np.random.default_rng(123))
    state = np.random.get_state()[1].copy()  # noqa: NPY002
    py_state = random.getstate()
    np.random.seed(99)  # noqa: NPY002 (the global state must stay unused)
    random.seed(99)
    b = scenario_source("procedural-medium").sample(np.random.default_rng(123))
    assert a == b and a.to_dict() == b.to_dict()
    np.random.seed(1)  # noqa: NPY002 (the global state must stay unused)
    random.seed(1)
    src.sample(np.random.default_rng(7))
    assert np.array_equal(np.random.get_state()[1], state)  # noqa: NPY002
    assert random.getstate() == py_state
    rng = np.random.default_rng(5)
    first, second = src.sample(rng), src.sample(rng)
    assert first != second  # a new layout at every sample
    rng2 = np.random.default_rng(5)
    assert src.sample(rng2) == first and src.sample(rng2) == second


def test_fixed_sources():
    src = scenario_source("case2_static")
    assert not src.is_procedural and src.name == "case2_static"
    s1 = src.sample(np.random.default_rng(0))
    s2 = src.sample(np.random.default_rng(1))
    assert s1 is s2 and s1 == load_scenario("case2_static")
    fixed = scenario_source("procedural-easy@4")
    assert not fixed.is_procedural
    assert fixed.sample(np.random.default_rng(0)) == generate_procedural("easy", 4)
    assert scenario_source(src) is src
    assert scenario_source(_minimal()).sample(np.random.default_rng(0)).name == "user_box"


def _bends_deg(s: Scenario) -> np.ndarray:
    """Signed horizontal turn at each interior waypoint (deg, + = to port)."""
    d = np.diff(s.path_array()[:, :2], axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    return np.degrees((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi)


def _off_axis(s: Scenario) -> bool:
    """The target more than 60 deg off the direction of the first path segment."""
    p = s.path_array()
    first, to_target = p[1, :2] - p[0, :2], p[-1, :2] - p[0, :2]
    return first @ to_target / np.linalg.norm(first) / np.linalg.norm(to_target) < 0.5


def test_one_way_paths_bend_back_and_named_layouts_keep_their_turns():
    """turns='one-way' bends every corner 50-110 deg the same way, so the target lies far
    off the first segment's direction (where the level's own turns mostly keep it ahead);
    the level's turns (and so every frozen ``@seed`` layout) are what the default gives."""
    off_axis = []
    for seed in range(30):
        s = _gen("medium", seed, "one-way")
        assert s.name == "procedural-medium+one-way"
        bends = _bends_deg(s)
        assert np.all((np.abs(bends) >= 50 - 1e-6) & (np.abs(bends) <= 110 + 1e-6)), bends
        assert len(set(np.sign(bends))) == 1, bends
        off_axis.append(_off_axis(s))
    assert np.mean(off_axis) >= 0.8
    level = [_gen("medium", seed) for seed in range(30)]
    assert max(np.abs(_bends_deg(x)).max(initial=0) for x in level) <= 75 + 1e-6
    assert np.mean([_off_axis(x) for x in level]) <= 0.5
    rng_a, rng_b = np.random.default_rng(4), np.random.default_rng(4)
    assert generate_procedural("hard", rng_a) == generate_procedural("hard", rng_b,
                                                                      turns="level")


def test_generate_procedural_bad_arguments():
    with pytest.raises(ScenarioError, match="turn style"):
        generate_procedural("easy", 0, turns="spiral")
    with pytest.raises(ScenarioError, match="level"):
        generate_procedural("extreme", 0)
    with pytest.raises(TypeError):
        generate_procedural("easy", "seed")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        generate_procedural("easy", -1)


def test_docs_example_loads():
    doc = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"
    text = doc.read_text(encoding="utf-8")
    example = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    s = load_scenario(yaml.safe_load(example))
    assert s.name == "my_tank" and len(s.obstacles) == 2
