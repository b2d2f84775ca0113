"""The task's mirror symmetry, and the PPO policy that has it by construction."""

import gymnasium as gym
import numpy as np
import pytest

import sur_gym  # noqa: F401  (registers the envs)
from policies.agents import load_agent_dir
from sur_gym.scenarios import Scenario, load_scenario
from sur_gym.scenarios.variants import mirrored
from sur_gym.symmetry import ACTION_REFLECTION_SIGNS, observation_reflection_signs
from tests.test_train import PPO_HYPER, SMALL
from train.cli import main as train_main
from train.config import ConfigError, load_config
from train.run import start_config


def test_the_mirror_image_of_an_episode_is_the_episode_with_lateral_signs_flipped():
    """pool_obstacles (a pool: the mirror plane's normal is world y; a shuttling mover)
    without its random disturbance, driven by random actions and, mirrored, by the
    mirrored actions: every observation of the mirror image is the original's with the
    lateral entries negated, to the last bit (the kernel's arithmetic is symmetric)."""
    data = load_scenario("pool_obstacles").to_dict()
    data.pop("disturbance", None)
    data["name"] = "symmetric"
    scenario = Scenario.model_validate(data)
    env, image = (gym.make("SUR-Obstacles-v1", scenario=s)
                  for s in (scenario, mirrored(scenario)))
    obs, _ = env.reset(seed=1)
    obs_m, _ = image.reset(seed=1)
    signs = observation_reflection_signs(1)
    rng = np.random.default_rng(0)
    moved = 0.0
    for _ in range(200):
        assert np.array_equal(obs_m, signs * obs)
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        obs, _, term, trunc, _ = env.step(action)
        obs_m, _, term_m, trunc_m, _ = image.step(action * ACTION_REFLECTION_SIGNS
                                                  .astype(np.float32))
        assert (term, trunc) == (term_m, trunc_m)
        moved = max(moved, abs(float(obs[1])))  # a lateral speed that the check can see
        if term or trunc:
            break
    assert moved > 0.01
    # the signs are not trivial: the lateral entries (v, p, r, roll, sin psi, the body-y
    # of the path vectors and of the target, the last yaw command) and only those
    assert int((signs < 0).sum()) == 10


def _tiny_mirror_run(tmp_path):
    path = tmp_path / "ppo.yml"
    path.write_text(SMALL.replace("HYPER", PPO_HYPER).replace(
        "  n_envs: 4", "  mirror: true\n  n_envs: 4"))
    assert train_main(["--algo", "ppo", "--hyperparams", str(path), "--out",
                       str(tmp_path / "runs"), "--timesteps", "256", "--eval-freq", "128",
                       "--checkpoint-freq", "128", "--no-progress"]) == 0
    return path, tmp_path / "runs" / "ppo" / "seed0"


def test_a_mirror_agent_acts_as_the_mirror_image_of_itself(tmp_path):
    """Trained (a tiny run) and exported, the agent's action on a reflected observation
    is the reflected action, exactly; its statistics keep a zero mean where the reflection
    negates; the config refuses what the reflection is not defined for."""
    path, run = _tiny_mirror_run(tmp_path)
    agent = load_agent_dir(run / "export")
    signs = observation_reflection_signs(1)
    assert np.all(agent.obs_mean[signs < 0] == 0.0) and np.any(agent.obs_mean != 0.0)
    rng = np.random.default_rng(3)
    obs = rng.normal(size=(64, agent.obs_dim)) * agent.obs_std + agent.obs_mean
    acts, acts_m = agent.act(obs), agent.act(obs * signs)
    assert np.abs(acts).max() > 1e-3  # not a policy that outputs nothing
    np.testing.assert_allclose(acts_m, acts * ACTION_REFLECTION_SIGNS, atol=1e-6)
    # sin and cos of the heading are not inputs: rotating the world changes nothing
    turned = obs.copy()
    turned[:, 8:10] = rng.normal(size=(64, 2))
    np.testing.assert_allclose(agent.act(turned), acts, atol=1e-6)
    # a plain agent is no such thing (the check above is not vacuous)
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "ppo.yml").write_text(SMALL.replace("HYPER", PPO_HYPER))
    assert train_main(["--algo", "ppo", "--hyperparams", str(plain / "ppo.yml"), "--out",
                       str(plain / "runs"), "--timesteps", "128", "--no-progress"]) == 0
    other = load_agent_dir(plain / "runs" / "ppo" / "seed0" / "export")
    assert not np.allclose(other.act(obs * signs), other.act(obs) * ACTION_REFLECTION_SIGNS,
                           atol=1e-4)
    for extra in ("  echo_memory: 4\n", "  frame_stack: 2\n"):
        bad = tmp_path / "bad.yml"
        bad.write_text(path.read_text().replace("  mirror: true\n", "  mirror: true\n" + extra))
        with pytest.raises(ConfigError, match="mirror needs"):
            load_config("ppo", str(bad), env_id="SUR-Obstacles-v1")
    with pytest.raises(ConfigError, match="mirror is a PPO policy"):
        start_config("sac", str(path), "SUR-Obstacles-v1", None)
