"""SUR-Obstacles-v1: a reward that ranks outcomes (success > time-out > collision).

The ranking is shown on behaviours, as a user would try them: SMC-APF with N(0, 0.6)
action noise (about PPO's initial exploration) that still reaches the target, the
privileged oracle (a success wherever the layout allows one, so that the test does not
hang on a noisy run's luck), holding still (a time-out), and ramming the nearest
obstacle at full surge (a collision), in every
paper scenario and in procedural layouts. The bound it rests on is checked too: with the
default weights no time-out can return more than any success, and no collision more than
any time-out (docs/environment.md, Rewards).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sur_gym  # noqa: F401
from policies import load_policy
from sur_gym import reward as reward_mod
from sur_gym.scenarios import load_scenario

PAPER = ("table3", "case1_tracking", "case2_static", "case3_moving", "pool_tracking",
         "pool_obstacles")
# dev-range layouts (never a leaderboard suite's) that the oracle solves
PROCEDURAL = ("procedural-easy@500000", "procedural-medium@500000", "procedural-medium@500008")
ENV_ID = "SUR-Obstacles-v1"


def episode(scenario, act, seed: int = 0, reset_policy=None):
    """(return, outcome) of one episode; ``act(obs, info) -> action``."""
    env = gym.make(ENV_ID, scenario=scenario)
    obs, info = env.reset(seed=seed)
    if reset_policy is not None:
        reset_policy(obs, info, env.unwrapped.scenario)
    total = 0.0
    while True:
        obs, r, terminated, truncated, info = env.step(act(obs, info))
        total += r
        assert sum(info["reward_terms"].values()) == pytest.approx(r, abs=1e-12)
        if terminated or truncated:
            break
    env.close()
    outcome = "success" if info["reached"] else "collision" if info["collision"] else "timeout"
    return total, outcome


def controller(sigma: float = 0.0, surge_scale: float = 1.0, seed: int = 0,
               name: str = "smc-apf"):
    """(reset, act) of SMC-APF (or the controller ``name``) with N(0, sigma) action noise
    and its surge command scaled by ``surge_scale`` (a dawdling controller that runs out
    of time)."""
    policy = load_policy(name)
    rng = np.random.default_rng(seed)

    def reset(obs, info, scene):
        policy.reset(obs[None], [info], [scene])

    def act(obs, info):
        a = policy.act(obs[None])[0] + rng.normal(0.0, sigma, 3) * (sigma > 0)
        a[0] *= surge_scale
        return np.clip(a, -1.0, 1.0)

    return reset, act


def hold_still(obs, info):
    """No command at all: the robot drifts with the current (into a wall or, buoyant, up
    to the surface) or, in still water, times out."""
    return np.zeros(3)


def ram(obs, info):
    """Full surge, no steering: straight into whatever lies ahead (a post, a wall)."""
    return np.array([1.0, 0.0, 0.0])


def pirouette(obs, info):
    """Slow surge, full yaw: circling on the spot (ppo-v0's habit)."""
    return np.array([0.3, 1.0, 0.0])


def outcomes(scenario) -> dict[str, list[float]]:
    """Returns by outcome of: SMC-APF with N(0, 0.6) action noise (about PPO's first
    exploration; a few noise seeds), SMC-APF alone and dawdling at 1/4 down to 1/50 of its
    surge, the oracle, holding still, circling and ramming."""
    out: dict[str, list[float]] = {"success": [], "timeout": [], "collision": []}
    runs = [(controller(sigma=0.6, seed=k), k) for k in range(4)]
    runs += [(controller(surge_scale=f), 0) for f in (1.0, 0.25, 0.1, 0.05, 0.02)]
    # a success wherever the layout allows one, whatever SMC-APF's noisy runs draw: the
    # privileged oracle, which knows every obstacle
    runs += [(controller(name="oracle"), 0)]
    for (reset, act), seed in runs:
        ret, outcome = episode(scenario, act, seed=seed, reset_policy=reset)
        out[outcome].append(ret)
    for act in (hold_still, pirouette, ram):
        ret, outcome = episode(scenario, act)
        out[outcome].append(ret)
    return out


@pytest.mark.parametrize("scenario", PAPER + PROCEDURAL)
def test_success_beats_timeout_beats_collision(scenario):
    got = outcomes(scenario)
    assert all(got.values()), f"{scenario}: no example of some outcome: {got}"
    assert min(got["success"]) > max(got["timeout"]), (scenario, got)
    assert min(got["timeout"]) > max(got["collision"]), (scenario, got)


def test_timeout_far_along_returns_more_than_one_at_the_start():
    short = load_scenario("table3").to_dict()
    short.update(name="table3_short", time_limit_s=9.0)  # SMC-APF gets about half way
    reset, act = controller()
    far, far_outcome = episode(short, act, reset_policy=reset)
    still, still_outcome = episode(short, hold_still)
    assert far_outcome == still_outcome == "timeout"
    assert far > still + 1.0


def test_default_weights_rank_every_outcome():
    """The bound of docs/environment.md: per-step costs over a whole time limit sum to at
    most ``cost_budget``; progress over an episode lies in [-P, P] and completes to P on
    success. Success > time-out needs reached > budget - time; time-out > collision needs
    collision > progress + budget."""
    w = reward_mod.RANKED_WEIGHTS
    budget = reward_mod.cost_budget(w, dt_s=0.1, time_limit_s=20.0)
    assert w["reached"] > budget - w["time"]
    assert w["collision"] > w["progress"] + budget


def test_path_error_is_not_charged_while_an_obstacle_is_active():
    """SMC-APF leaves the path around table3's post: no path error while the post is
    within the activation radius, path error again once it is behind."""
    env = gym.make(ENV_ID, scenario="table3")
    obs, info = env.reset(seed=0)
    reset, act = controller()
    reset(obs, info, env.unwrapped.scenario)
    active, inactive = [], []
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs, info))
        if info["path_distance_m"] > 0.05:
            (active if info["obstacle_active"] else inactive).append(
                info["reward_terms"]["path_error"])
        if terminated or truncated:
            break
    env.close()
    assert active and inactive, "SMC-APF should leave the path both near and past the post"
    assert all(v == 0.0 for v in active)
    assert all(v < 0.0 for v in inactive)


def test_v1_has_v0s_dynamics_and_observations():
    a = gym.make("SUR-Obstacles-v0", scenario="case3_moving")
    b = gym.make(ENV_ID, scenario="case3_moving")
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(100):
        act = rng.uniform(-1, 1, 3)
        oa, ra, ta, tra, ia = a.step(act)
        ob, rb, tb, trb, ib = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ia["position"], ib["position"])
        assert (ta, tra) == (tb, trb)
        if ta or tra:
            break
