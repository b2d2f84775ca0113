"""SUR-Obstacles-v2's tracked path point (sur_gym.path.track): it follows the robot
along the path and round an obstacle, crosses to the next leg on the inside of a corner,
but neither jumps across a bend nor follows a robot that has left the path; and the
target counts only once that point is at the path's end."""

import gymnasium as gym
import numpy as np
import pytest
from test_path_gate import U_PATH, along, u_scenario

import baselines
import sur_gym  # noqa: F401  (registers the ids)
from sur_gym.path import (
    TRACK_AHEAD_M,
    TRACK_CAPTURE_M,
    TRACK_SPEED_MPS,
    cumulative_length,
    project,
    track,
)
from sur_gym.scenarios import load_scenario
from sur_gym.task import TaskConfig
from sur_gym.world import World

DT_S = 0.1
STEP_M = TRACK_SPEED_MPS * DT_S
LINE = np.array([(0.0, 0.0, -1.0), (10.0, 0.0, -1.0)])
CORNER = np.array([(0.0, 0.0, -1.0), (5.0, 0.0, -1.0), (5.0, 5.0, -1.0)])


def tracked(wps, positions, blocked=False, s_start=0.0):
    """Arc length of the tracked point after each position."""
    cum = cumulative_length(wps)
    out, s = np.empty(8), s_start
    arcs = []
    for p in positions:
        track(*p, wps, cum, len(wps), s, STEP_M, TRACK_AHEAD_M, TRACK_CAPTURE_M, blocked, out)
        s = out[6]
        arcs.append(s)
    return np.array(arcs), out


def test_the_tracked_point_follows_a_robot_along_the_path():
    positions = along(U_PATH, step_m=0.02)
    arcs, out = tracked(U_PATH, positions)
    exact = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(positions, axis=0),
                                                            axis=1))])
    np.testing.assert_allclose(arcs, exact, atol=1e-9)
    assert out[7] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(out[3:6], [-1.0, 0.0, 0.0])  # the last leg's tangent


def test_the_tracked_point_stays_on_the_first_leg_of_a_shortcut_across_a_u():
    shortcut = along(np.array([U_PATH[0], U_PATH[-1]]), step_m=0.02)
    arcs, _ = tracked(U_PATH, shortcut)
    assert arcs.max() < 0.05  # the nearest point of the first leg: its start
    # the nearest point in a window of segments (v0, v1) jumps to the last leg
    cum = cumulative_length(U_PATH)
    out = np.empty(8)
    seg = 0
    for p in shortcut:
        seg = project(*p, U_PATH, cum, len(U_PATH), seg, out)
    assert out[6] == pytest.approx(cum[-1])


@pytest.mark.parametrize("offset_m, blocked, follows", [
    (0.5 * TRACK_CAPTURE_M, False, True),  # near the path: followed
    (1.5 * TRACK_CAPTURE_M, False, False),  # left the path: the point waits
    (1.5 * TRACK_CAPTURE_M, True, True),  # avoiding an obstacle: followed
])
def test_the_tracked_point_follows_a_robot_beside_the_path_only_while_near_or_avoiding(
        offset_m, blocked, follows):
    # the robot steps sideways first (the point stays at 0), then swims along
    aside = np.array([(0.0, y, -1.0) for y in np.linspace(0.0, offset_m, 20)])
    beside = along(np.array([(0.0, offset_m, -1.0), (5.0, offset_m, -1.0)]), step_m=0.02)
    arcs, _ = tracked(LINE, np.concatenate([aside, beside]), blocked=blocked)
    assert arcs[-1] == pytest.approx(5.0 if follows else 0.0, abs=1e-9)


def test_the_tracked_point_crosses_to_the_next_leg_inside_a_corner():
    # 0.8 m inside a right-angle corner, level with the first leg's end: the nearest
    # points of the two legs lie 1.6 m of arc apart, the second nearer once past it
    inside = [(4.2 + 0.01 * k, 0.8 + 0.02 * k, -1.0) for k in range(10)]
    arcs, _ = tracked(CORNER, inside, s_start=4.2)
    assert arcs[-1] == pytest.approx(5.0 + 0.8 + 0.02 * 9, abs=1e-9)
    # the jump is bounded: a point nearer than that but further along is not reached
    far_corner = np.array([(0.0, 0.0, -1.0), (5.0, 0.0, -1.0), (5.0, 0.4, -1.0),
                           (5.0 + TRACK_AHEAD_M, 0.4, -1.0), (5.0 + TRACK_AHEAD_M, 0.8, -1.0),
                           (0.0, 0.8, -1.0)])
    arcs, _ = tracked(far_corner, [(2.0, 0.8, -1.0)] * 5, s_start=2.0)
    assert arcs[-1] == pytest.approx(2.0, abs=1e-9)


def _detour_scene(with_post: bool):
    """A straight 12 m path in open water; with a 1.5 m post on it at x = 5.5 m (its
    surface within R_s, 0.8 m, of the path points from x = 3.2 to 7.8 m)."""
    post = [{"type": "sphere", "name": "post", "center_m": [5.5, 0.0, -3.0],
             "radius_m": 1.5}]
    return load_scenario({
        "schema": "sur-scenario/1", "name": "detour", "time_limit_s": 100.0,
        "bounds": {"type": "open_water"}, "activation_radius_m": 0.8,
        "robots": [{"path_m": [[0.0, 0.0, -3.0], [12.0, 0.0, -3.0]], "heading_rad": 0.0}],
        "obstacles": post if with_post else []})


def test_the_world_lets_the_point_follow_a_wide_swerve_only_round_an_obstacle():
    # the robot, moved by hand: along the path to x = 3.5 m, 2.5 m out (beyond the capture
    # radius), on to x = 7.5 m, back to the path and along it to its end
    legs = [((0.0, 0.0), (3.5, 0.0)), ((3.5, 0.0), (3.5, 2.5)), ((3.5, 2.5), (7.5, 2.5)),
            ((7.5, 2.5), (7.5, 0.0)), ((7.5, 0.0), (12.0, 0.0))]
    route = along(np.array([(x, y, -3.0) for leg in legs for x, y in leg]), step_m=0.03)
    arcs = {}
    for with_post in (True, False):
        world = World(1, path_tracking="tracked")
        world.load([0], _detour_scene(with_post), np.random.default_rng(0))
        for p in route[1:]:
            world.state[0, 0:3] = p
            world.state[0, 6:12] = 0.0  # at rest where it is put
            world.step(np.zeros((1, 3)))
        arcs[with_post] = float(world.s_along[0])
    assert arcs[True] == pytest.approx(12.0, abs=0.05)  # blocked: it followed round
    assert arcs[False] == pytest.approx(3.5, abs=0.05)  # it waited where the robot left


def _episode(env_id, scenario, act):
    """(reached, terminated, steps) of one single-env episode."""
    env = gym.make(env_id, scenario=scenario)
    obs, info = env.reset(seed=5)
    policy_reset = getattr(act, "reset", None)
    if policy_reset:
        policy_reset(obs[None], [info], [env.unwrapped.scenario])
    reached, steps = False, 0
    while steps < 2000:
        obs, _, terminated, truncated, info = env.step(act(obs))
        reached |= info["reached"]
        steps += 1
        if terminated or truncated:
            break
    env.close()
    return reached, terminated, steps


def full_ahead(obs):
    return np.array([1.0, 0.0, 0.0], np.float32)


def test_a_robot_that_swims_straight_to_the_target_has_not_reached_it_in_v2():
    scenario = u_scenario(heading_at_target=True)
    reached_v1, terminated_v1, _ = _episode("SUR-Obstacles-v1", scenario, full_ahead)
    assert reached_v1 and terminated_v1
    reached_v2, _, _ = _episode("SUR-Obstacles-v2", scenario, full_ahead)
    assert not reached_v2  # it swam on through the target into the pool's wall


class _SmcApf:
    def __init__(self):
        self.policy = baselines.make_policy("smc-apf")

    def reset(self, obs, infos, scenarios):
        self.policy.reset(obs, infos, scenarios)

    def __call__(self, obs):
        return self.policy.act(obs[None])[0].astype(np.float32)


@pytest.mark.parametrize("env_id", ["SUR-Obstacles-v1", "SUR-Obstacles-v2"])
def test_a_robot_that_follows_the_path_reaches_the_target_in_both(env_id):
    reached, terminated, steps = _episode(env_id, u_scenario(heading_at_target=False),
                                          _SmcApf())
    assert reached and terminated and steps * DT_S < 60.0


def test_an_unknown_path_tracking_is_refused():
    with pytest.raises(ValueError, match="path_tracking: unknown path tracking 'jumpy'"):
        TaskConfig(path_tracking="jumpy")
