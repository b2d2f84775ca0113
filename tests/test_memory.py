"""The obstacle memory of learned agents (train/memory.py): geometry and consistency."""

import numpy as np
import torch
from test_eval_support import assert_act_alike

from policies.memory import FEATURES_PER_POINT, EchoMemoryFeatures
from sur_gym.sb3 import SURVecEnv
from sur_gym.sensor import SensorConfig
from sur_gym.world import observation_layout
from train.memory import EchoMemoryWrapper

LAYOUT = observation_layout(1)


def _table3_start():
    env = SURVecEnv(1, scenario="table3")
    env.seed(0)
    return env.reset()


def test_remembered_points_lie_on_the_echo_arc_inside_the_cone():
    obs = _table3_start()
    reading_m = obs[0, LAYOUT["sensor_range"]][0] * SensorConfig().max_range_m
    assert reading_m < 0.9 * SensorConfig().max_range_m  # the pole on the path is seen
    memory = EchoMemoryFeatures(points=3)
    points = memory.update(obs).reshape(3, FEATURES_PER_POINT)
    assert np.all(points[:, 3] == 1.0)
    from_mount = points[:, :3] - np.asarray(SensorConfig().mount_m)
    np.testing.assert_allclose(np.linalg.norm(from_mount, axis=1), reading_m, atol=0.01)
    off_axis = np.arccos(from_mount[:, 0] / np.linalg.norm(from_mount, axis=1))
    assert np.all(off_axis <= 0.5 * SensorConfig().cone_angle_rad + 1e-6)


def test_an_empty_map_gives_zero_features_and_flags():
    obs = _table3_start()
    obs[:, LAYOUT["sensor_range"]] = 1.0  # no echo
    features = EchoMemoryFeatures(points=2).update(obs)
    np.testing.assert_array_equal(features, 0.0)


def test_features_are_body_frame_offsets_whatever_the_world_heading():
    """Turn the whole world about the vertical: the body-frame observation is the same
    except the heading, so the body-frame offsets of the remembered points must be too."""
    env = SURVecEnv(1, scenario="table3")
    env.seed(0)
    obs = env.reset()
    att = LAYOUT["attitude"]
    every = 64  # the whole map (no cut-off between two points at the same distance)
    plain, turned = EchoMemoryFeatures(points=every), EchoMemoryFeatures(points=every)
    for step in range(30):
        rotated = obs.copy()
        psi = np.arctan2(obs[0, att.start + 2], obs[0, att.start + 3]) + 1.1
        rotated[0, att.start + 2], rotated[0, att.start + 3] = np.sin(psi), np.cos(psi)
        a, b = (f.reshape(every, FEATURES_PER_POINT) for f in (plain.update(obs),
                                                                turned.update(rotated)))
        # as sets of points: two points at equal distance may swap places on rounding
        by_y = [x[np.lexsort((np.round(x[:, 0], 3), np.round(x[:, 1], 3)))] for x in (a, b)]
        np.testing.assert_allclose(*by_y, atol=1e-5)
        obs, *_ = env.step(np.array([[0.3, 0.4 * np.sin(step / 5), 0.0]]))


def test_the_exported_agent_sees_the_features_the_training_wrapper_gave():
    """SB3Policy with echo_memory builds the network input the wrapper built in training,
    step for step, across an episode end (autoreset) and a reset of that robot."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    from policies.agents import SB3Policy

    scenario = "table3"
    base = SURVecEnv(2, scenario=scenario)
    env = EchoMemoryWrapper(base, points=2)
    net = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                            net_arch=[8])
    agent = SB3Policy(net, None, None, echo_memory=2)
    seen = []
    agent._predict = lambda net_input: seen.append(net_input.copy()) or np.zeros((2, 3))
    env.seed(3)
    wrapped = env.reset()
    raw = wrapped[:, :base.observation_space.shape[0]]
    agent.reset(raw)
    rng = np.random.default_rng(0)
    ended = False
    for _ in range(300):
        agent.act(raw)
        np.testing.assert_allclose(seen[-1], wrapped, atol=1e-6)
        actions = np.column_stack([np.full(2, 0.8), rng.uniform(-1, 1, 2), np.zeros(2)])
        wrapped, _, dones, _ = env.step(actions)
        raw = wrapped[:, :base.observation_space.shape[0]]
        if dones.any():
            ended = True
            agent.reset(raw, mask=dones)
    assert ended  # the loop crossed an episode boundary
    assert torch.is_tensor(next(net.parameters()))


def test_a_run_with_echo_memory_exports_agents_that_keep_their_map(tmp_path):
    """Through the CLI: the exported folder and the trusted zip both rebuild the memory
    (card / agent_io.json) and give the same actions on an episode."""
    import json

    from policies.agents import load_agent_dir, load_agent_file
    from train.cli import main as train_main

    config = tmp_path / "ppo.yml"
    config.write_text("""
SUR-Obstacles-v1:
  n_envs: 4
  n_timesteps: 128
  echo_memory: 2
  distribution: {levels: {easy: 1.0}, pool_size: 3}
  hyperparams: {n_steps: 32, batch_size: 64, n_epochs: 1, policy_kwargs: {net_arch: [16]}}
""")
    assert train_main(["--algo", "ppo", "--hyperparams", str(config), "--out",
                       str(tmp_path / "runs"), "--no-progress", "--eval-freq", "128"]) == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    assert json.loads((run / "export" / "card.json").read_text())["echo_memory"] == 2
    folder = load_agent_dir(run / "export")
    zipped = load_agent_file(run / "final_model.zip", trust=True)
    assert folder.memory.points == zipped.memory.points == 2
    assert_act_alike(folder, zipped, "SUR-Obstacles-v0", 50)


def test_multi_robot_training_refuses_what_it_does_not_support(tmp_path):
    import pytest

    from train.config import ConfigError
    from train.multi import train_multi

    config = tmp_path / "ppo.yml"
    config.write_text("SUR-Obstacles-v1:\n  n_timesteps: 64\n  echo_memory: 2\n"
                      "  pretrain: {rounds: 0}\n")
    with pytest.raises(ConfigError, match="echo_memory, pretrain not supported"):
        train_multi(0, 64, tmp_path / "runs", hyperparams=config)


def test_an_agent_with_memory_and_a_frame_stack_is_refused_by_name():
    import pytest
    from gymnasium import spaces
    from stable_baselines3.common.policies import ActorCriticPolicy

    from policies.agents import AgentLoadError, SB3Policy

    env = EchoMemoryWrapper(SURVecEnv(1, scenario="table3"), points=2)
    space = env.observation_space
    stacked = spaces.Box(np.tile(space.low, 2), np.tile(space.high, 2), dtype=np.float32)
    net = ActorCriticPolicy(stacked, env.action_space, lambda _: 0.0, net_arch=[8])
    with pytest.raises(AgentLoadError, match="residual cannot be combined with frame_stack"):
        SB3Policy(net, None, None, echo_memory=2, frame_stack=2)
