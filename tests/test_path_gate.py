"""The training-only path gate (train/path_gate.py): a target reached without following
the path earns no ``reached`` bonus; a followed path, detours round obstacles included,
keeps it."""

import math

import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecMonitor

import baselines
from sur_gym.path import cumulative_length
from sur_gym.sb3 import SURVecEnv
from sur_gym.scenarios import load_scenario
from train.config import ConfigError, load_config
from train.path_gate import PathGate, advance_beads

U_PATH = np.array([(0.0, 0.0, -1.0), (3.0, 0.0, -1.0), (3.0, 1.4, -1.0), (0.0, 1.4, -1.0)])
LINE = np.array([(0.0, 0.0, -1.0), (10.0, 0.0, -1.0)])


def segments(wps):
    """One robot's path as advance_beads takes it: [1, S, 3] starts and ends, [1, S] arcs."""
    cum = cumulative_length(wps)
    return wps[None, :-1], wps[None, 1:], cum[None, :-1], cum[-1]


def bead_after(wps, positions, window_m=4.0, radius_m=1.0):
    start, end, arc0, _ = segments(wps)
    bead = np.zeros(1)
    for p in positions:
        bead = advance_beads(bead, np.asarray(p, float)[None], start, end, arc0, window_m,
                             radius_m)
    return float(bead[0])


def along(wps, step_m=0.05):
    out = []
    for a, b in zip(wps[:-1], wps[1:]):
        n = max(int(np.ceil(np.linalg.norm(b - a) / step_m)), 1)
        out += [a + (b - a) * k / n for k in range(n)]
    return np.array(out + [wps[-1]])


def test_the_bead_follows_the_path_but_not_a_shortcut_across_it():
    length = segments(U_PATH)[3]
    assert bead_after(U_PATH, along(U_PATH)) == pytest.approx(length)
    # straight up the open side of the U: the bead stays on the first arm, near its start
    shortcut = along(np.array([U_PATH[0], U_PATH[-1]]))
    assert bead_after(U_PATH, shortcut) < 1.0


def test_the_bead_waits_through_a_detour_shorter_than_its_window():
    def detour(x0, x1):
        pos = along(LINE)
        pos[(pos[:, 0] > x0) & (pos[:, 0] < x1), 1] = 2.0
        return pos

    assert bead_after(LINE, detour(4.0, 6.0)) == pytest.approx(10.0)
    # a 6 m stretch left out is more than the 4 m window: the bead stays where it left
    assert bead_after(LINE, detour(2.0, 8.0)) == pytest.approx(2.0, abs=0.1)
    assert bead_after(LINE, detour(2.0, 8.0), window_m=7.0) == pytest.approx(10.0)


def test_the_bead_never_moves_back():
    forth_and_back = np.concatenate([along(LINE)[:120], along(LINE)[:40][::-1]])
    assert bead_after(LINE, forth_and_back) == pytest.approx(along(LINE)[119, 0])


def u_scenario(heading_at_target: bool):
    """pool_tracking (a U whose target lies 1.4 m from the start), its robot started
    nose on the target (a full-surge robot then swims straight there) or along its path."""
    scenario = load_scenario("pool_tracking")
    robot = scenario.robots[0]
    (x0, y0, _), (x1, y1, _) = robot.path_m[0], robot.path_m[-1]
    heading = math.atan2(y1 - y0, x1 - x0) if heading_at_target else 0.0
    return scenario.model_copy(update={"robots": [robot.model_copy(
        update={"heading_rad": heading})]})


def _run(scenario, act, gate: bool, steps: int = 1200):
    """Total reward per robot of one episode each (2 robots), and the gate."""
    raw = SURVecEnv(2, scenario=scenario, env_id="SUR-Obstacles-v1")  # (v2 refuses it itself)
    venv = VecMonitor(raw)
    venv = PathGate(venv) if gate else venv
    venv.seed(3)
    obs = venv.reset()
    total, done = np.zeros(2), np.zeros(2, bool)
    for _ in range(steps):
        venv.step_async(act(obs))
        obs, rewards, dones, _ = venv.step_wait()
        total += np.where(done, 0.0, rewards)
        done |= dones
        if done.all():
            break
    assert done.all()
    return total, venv


def test_the_gate_takes_the_bonus_from_a_robot_that_swims_straight_to_the_target():
    def full_ahead(obs):
        a = np.zeros((len(obs), 3), np.float32)
        a[:, 0] = 1.0
        return a

    scenario = u_scenario(heading_at_target=True)
    plain, _ = _run(scenario, full_ahead, gate=False)
    gated, venv = _run(scenario, full_ahead, gate=True)
    assert plain.min() > 50.0  # it reached the target: the env paid the bonus
    assert venv.gated == 2 and venv.episodes >= 2
    # the reached term of v1: 50 plus the rest of the progress (none: the env's own
    # projection had jumped to the path's end)
    np.testing.assert_allclose(plain - gated, 50.0, atol=1e-3)


def _smc_apf():
    """SMC-APF as an action function for _run, reset on its first batch of observations."""
    policy, started = baselines.make_policy("smc-apf"), []

    def act(obs):
        if not started:
            policy.reset(obs)
            started.append(True)
        return policy.act(obs).astype(np.float32)

    return act


def test_the_gate_keeps_the_bonus_of_a_robot_that_follows_the_path():
    scenario = u_scenario(heading_at_target=False)
    plain, _ = _run(scenario, _smc_apf(), gate=False)
    gated, venv = _run(scenario, _smc_apf(), gate=True)
    assert plain.min() > 50.0 and venv.gated == 0
    np.testing.assert_allclose(gated, plain)


def test_path_gate_settings_are_checked(tmp_path):
    bad = tmp_path / "bad.yml"
    bad.write_text("SUR-Obstacles-v1: {n_timesteps: 10, shaping: {path_gate: {window_m: 0}}}\n")
    with pytest.raises(ConfigError, match="window_m"):
        load_config("ppo", bad)
    good = tmp_path / "good.yml"
    good.write_text("SUR-Obstacles-v1: {n_timesteps: 10, shaping: {path_gate: {}}}\n")
    assert load_config("ppo", good).shaping.path_gate.window_m == 4.0
    assert load_config("ppo").shaping.path_gate is None  # off unless asked for


def test_the_training_env_carries_the_gate_when_the_file_asks_for_it(tmp_path):
    from train.run import _shaped

    good = tmp_path / "good.yml"
    good.write_text("SUR-Obstacles-v1: {n_timesteps: 10, shaping: {path_gate: {radius_m: 0.7}}}\n")
    venv = _shaped(VecMonitor(SURVecEnv(2, scenario="table3")), load_config("ppo", good), 0.1)
    assert isinstance(venv, PathGate) and venv.radius_m == 0.7
    plain = _shaped(VecMonitor(SURVecEnv(2, scenario="table3")), load_config("ppo"), 0.1)
    assert not isinstance(plain, PathGate)
