"""Residual agents (train/residual.py): a correction on top of a classical controller."""

import json

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.policies import ActorCriticPolicy

from policies import load_policy
from policies.agents import SB3Policy, load_agent_dir, load_agent_file
from policies.residual import ResidualBase
from sur_gym.sb3 import SURVecEnv
from train.cli import main as train_main
from train.config import ConfigError, load_config
from train.multi import train_multi
from train.residual import ResidualWrapper

OBS_DIM = SURVecEnv(1, scenario="table3").observation_space.shape[0]


def test_the_correction_is_clipped_scaled_and_added():
    base = ResidualBase("smc-apf", scale=0.5)
    base_action = np.array([[0.8, -0.2, 0.0]])
    np.testing.assert_allclose(base.combine(base_action, [[1.0, -1.0, 0.4]]),
                               [[1.0, -0.7, 0.2]])
    # an out-of-range correction counts as +-1 (SAC squashes, PPO's Gaussian does not)
    np.testing.assert_allclose(base.combine(base_action, [[-7.0, 3.0, 0.0]]),
                               [[0.3, 0.3, 0.0]])


def test_a_zero_correction_drives_exactly_as_the_controller_across_episode_ends():
    """Two robots on table3 (an obstacle on the path) for 450 steps: the wrapper's actions
    with a zero correction are SMC-APF's own, step for step, through autoresets; its
    observations end with the controller's action."""
    plain, wrapped = SURVecEnv(2, scenario="table3"), SURVecEnv(2, scenario="table3")
    env = ResidualWrapper(wrapped, "smc-apf", scale=0.5)
    controller = load_policy("smc-apf")
    for e in (plain, env):
        e.seed(5)
    obs_plain, obs = plain.reset(), env.reset()
    controller.reset(obs_plain)
    ended = 0
    for _ in range(450):
        action = controller.act(obs_plain)
        np.testing.assert_array_equal(obs[:, :OBS_DIM], obs_plain)
        np.testing.assert_allclose(obs[:, OBS_DIM:], np.clip(action, -1, 1), atol=1e-6)
        obs_plain, _, dones, _ = plain.step(action)
        obs, _, dones_w, infos = env.step(np.zeros((2, 3)))
        np.testing.assert_array_equal(dones, dones_w)
        if dones.any():
            ended += int(dones.sum())
            controller.reset(obs_plain, mask=dones)
            for i in np.flatnonzero(dones):
                assert infos[i]["terminal_observation"].shape == (OBS_DIM + 3,)
    assert ended >= 2  # both robots crossed an episode boundary


def test_the_agent_builds_the_inputs_and_actions_of_the_training_wrapper():
    """SB3Policy with a residual: the network input is the wrapper's observation and the
    action sent to the env the wrapper's, step for step, across an episode end."""
    base_env = SURVecEnv(2, scenario="table3")
    env = ResidualWrapper(base_env, "smc-apf", scale=0.5)
    net = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                            net_arch=[8])
    agent = SB3Policy(net, None, None, residual={"base": "smc-apf", "scale": 0.5})
    rng = np.random.default_rng(1)
    seen = []

    def correction(net_input):  # a known correction in place of the network's
        seen.append(net_input.copy())
        return rng.uniform(-1, 1, (len(net_input), 3))

    agent._predict = correction
    env.seed(2)
    sent = []
    inner_step = base_env.step_async
    base_env.step_async = lambda actions: sent.append(actions.copy()) or inner_step(actions)
    obs = env.reset()
    agent.reset(obs[:, :OBS_DIM])
    ended = False
    for _ in range(300):
        action = agent.act(obs[:, :OBS_DIM])
        np.testing.assert_allclose(seen[-1], obs, atol=1e-6)
        # the correction the agent applied, recovered from its action, given to the wrapper
        base_action = obs[:, OBS_DIM:].astype(np.float64)
        obs, _, dones, _ = env.step((action - base_action) / 0.5)
        np.testing.assert_allclose(sent[-1], action, atol=1e-5)
        if dones.any():
            ended = True
            agent.reset(obs[:, :OBS_DIM], mask=dones)
    assert ended


def test_a_residual_run_exports_agents_that_run_their_controller(tmp_path):
    """Through the CLI: the card and agent_io.json record the residual; the exported
    folder and the trusted zip act alike on an episode; a near-zero correction (an
    untrained network) completes table3 as SMC-APF does."""
    config = tmp_path / "ppo.yml"
    config.write_text("""
SUR-Obstacles-v1:
  n_envs: 4
  n_timesteps: 128
  residual: {base: smc-apf, scale: 0.3}
  distribution: {levels: {easy: 1.0}, pool_size: 3}
  hyperparams: {n_steps: 32, batch_size: 64, n_epochs: 1, learning_rate: 1.0e-6,
                policy_kwargs: {net_arch: [16], log_std_init: -3.0}}
""")
    assert train_main(["--algo", "ppo", "--hyperparams", str(config), "--out",
                       str(tmp_path / "runs"), "--no-progress", "--eval-freq", "128"]) == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    recorded = {"base": "smc-apf", "scale": 0.3}
    assert json.loads((run / "export" / "card.json").read_text())["residual"] == recorded
    assert json.loads((run / "agent_io.json").read_text())["residual"] == recorded
    folder = load_agent_dir(run / "export")
    zipped = load_agent_file(run / "final_model.zip", trust=True)
    assert folder.residual.spec() == zipped.residual.spec() == recorded
    env = gym.make("SUR-Obstacles-v0", scenario="table3")
    obs, _ = env.reset(seed=0)
    folder.reset(obs[None])
    zipped.reset(obs[None])
    while True:
        action = folder.act(obs[None])
        np.testing.assert_allclose(action, zipped.act(obs[None]), atol=1e-5)
        obs, _, terminated, truncated, info = env.step(action[0])
        if terminated or truncated:
            break
    assert info["reached"] and not info["collision"]


@pytest.mark.parametrize("block, message", [
    ("residual: {base: smc-apf}\n  pretrain: {rounds: 0}",
     "pretrain and residual cannot be combined"),
    ("residual: {base: smc-apf}\n  frame_stack: 4", "residual and frame_stack cannot"),
    ("residual: {base: ppo}", "residual.base must be a classical controller"),
    ("residual: {base: aco}", "'aco' needs each robot's scenario"),
    ("residual: {base: smc-apf, scale: 0}", "residual.scale"),
    ("residual: {base: smc-apf, config: {avoidance.side.wide: true}}", "no config field 'wide'"),
])
def test_residual_settings_that_cannot_work_are_refused_by_name(tmp_path, block, message):
    config = tmp_path / "ppo.yml"
    config.write_text(f"SUR-Obstacles-v1:\n  n_timesteps: 64\n  {block}\n")
    with pytest.raises(ConfigError, match=message):
        load_config("ppo", config)


def test_multi_robot_training_refuses_a_residual(tmp_path):
    config = tmp_path / "ppo.yml"
    config.write_text("SUR-Obstacles-v1:\n  n_timesteps: 64\n  residual: {base: pid}\n")
    with pytest.raises(ConfigError, match="residual not supported"):
        train_multi(0, 64, tmp_path / "runs", hyperparams=config)


def test_a_planner_that_needs_the_map_cannot_be_a_residual_base():
    with pytest.raises(ValueError, match="'aco' needs each robot's scenario"):
        ResidualBase("aco", scale=0.5)


def test_a_card_with_a_bad_residual_is_a_load_error(tmp_path):
    from policies.agents import AgentLoadError

    env = ResidualWrapper(SURVecEnv(1, scenario="table3"), "pid", scale=0.5)
    net = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                            net_arch=[8])
    with pytest.raises(AgentLoadError, match="bad residual setting"):
        SB3Policy(net, None, None, residual={"base": "nonsense", "scale": 0.5})


def test_a_pinned_base_config_is_the_controller_the_agent_acts_with():
    """``residual.config``: the base controller with its config changed at dotted paths
    (a shipped agent keeps the controller it was trained with when a default changes)."""
    from policies.agents import AgentLoadError

    pinned = ResidualBase("smc-apf", 0.5, {"avoidance.side.whole_echo": False})
    assert pinned.policy.cfg.avoidance.side.whole_echo is False
    assert ResidualBase("smc-apf", 0.5).policy.cfg.avoidance.side.whole_echo is True
    assert pinned.spec() == {"base": "smc-apf", "scale": 0.5,
                             "config": {"avoidance.side.whole_echo": False}}
    env = ResidualWrapper(SURVecEnv(1, scenario="table3"), "smc-apf", scale=0.5)
    net = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                            net_arch=[8])
    agent = SB3Policy(net, None, None, residual=pinned.spec())
    assert agent.residual.policy.cfg.avoidance.side.whole_echo is False
    with pytest.raises(AgentLoadError, match="no config field 'whole'"):
        SB3Policy(net, None, None,
                  residual={"base": "smc-apf", "scale": 0.5, "config": {"avoidance.whole": 1}})
