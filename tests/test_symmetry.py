"""The task's mirror symmetry, and the PPO policy that has it by construction."""

import gymnasium as gym
import numpy as np
import pytest

import sur_gym  # noqa: F401  (registers the envs)
from policies.agents import AgentLoadError, load_agent_dir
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
    # (echo_memory it takes: tests/test_mirror_memory.py)
    for extra in ("  residual: {base: pid, scale: 0.5}\n", "  frame_stack: 2\n"):
        bad = tmp_path / "bad.yml"
        bad.write_text(path.read_text().replace("  mirror: true\n", "  mirror: true\n" + extra))
        with pytest.raises(ConfigError, match="mirror needs"):
            load_config("ppo", str(bad), env_id="SUR-Obstacles-v1")
    with pytest.raises(ConfigError, match="mirror is a PPO policy"):
        start_config("sac", str(path), "SUR-Obstacles-v1", None)


@pytest.mark.parametrize("canonical", [False, True])
def test_the_coin_breaks_a_tie_and_the_policy_stays_mirror_equivariant(tmp_path, canonical):
    """tie_break: the network sees a per-episode coin after the observation. Trained (a
    tiny run) and exported, its action on the reflected observation with the other coin is
    the reflected action, exactly; on an exactly symmetric observation the two coins give
    mirror-image actions that differ (the tie is broken); the agent's coin is the same for
    the same first observation and takes both values. With canonical the same holds with
    one network pass per observation instead of two."""
    from policies.mirror import episode_coin

    path = tmp_path / "ppo.yml"
    path.write_text(SMALL.replace("HYPER", PPO_HYPER).replace(
        "  n_envs: 4", "  mirror: true\n  tie_break: true\n"
        + ("  canonical: true\n" if canonical else "") + "  n_envs: 4"))
    assert train_main(["--algo", "ppo", "--hyperparams", str(path), "--out",
                       str(tmp_path / "runs"), "--timesteps", "256", "--no-progress"]) == 0
    agent = load_agent_dir(tmp_path / "runs" / "ppo" / "seed0" / "export")
    assert agent.tie_break and agent.obs_mean.shape == (agent.obs_dim + 1,)
    signs = observation_reflection_signs(1)
    assert agent.obs_mean[-1] == 0.0 and np.all(agent.obs_mean[:-1][signs < 0] == 0.0)

    def mean_action(obs, coin):
        agent.reset(obs)
        agent._coin[:] = coin  # the coin episode_coin would draw, chosen here
        return agent.act(obs)

    rng = np.random.default_rng(5)
    obs = rng.normal(size=(64, agent.obs_dim)) * agent.obs_std[:-1] + agent.obs_mean[:-1]
    for coin in (1.0, -1.0):
        np.testing.assert_allclose(mean_action(obs * signs, -coin),
                                   mean_action(obs, coin) * ACTION_REFLECTION_SIGNS, atol=1e-6)
    symmetric = obs.copy()
    symmetric[:, signs < 0] = 0.0
    port, starboard = mean_action(symmetric, 1.0), mean_action(symmetric, -1.0)
    np.testing.assert_allclose(starboard, port * ACTION_REFLECTION_SIGNS, atol=1e-6)
    lateral = ACTION_REFLECTION_SIGNS < 0
    assert np.abs(port[:, lateral]).max() > 1e-4  # with a coin, a symmetric state turns
    # the exported agent's own coin: 0 for its first action, then drawn from the first
    # two observations; reproducible, and both sides occur
    later = obs + rng.normal(size=obs.shape) * 1e-6
    coins = episode_coin([obs, later])
    assert set(coins) == {-1.0, 1.0}
    assert np.array_equal(coins, episode_coin([obs.copy(), later.copy()]))
    agent.reset(obs)
    agent.act(obs)
    assert np.all(agent._coin == 0.0)
    agent.act(later)
    np.testing.assert_array_equal(agent._coin, coins)
    # the network's rows per observation: two passes (o and R o), or one
    rows = []
    hook = agent.sb3_policy.mlp_extractor.policy_net.register_forward_hook(
        lambda module, args, out: rows.append(args[0].shape[0]))
    agent.act(obs)
    hook.remove()
    assert rows == [len(obs) * (1 if canonical else 2)]
    bad = tmp_path / "bad.yml"
    bad.write_text(path.read_text().replace("  mirror: true\n", ""))
    with pytest.raises(ConfigError, match="tie_break .* needs mirror"):
        load_config("ppo", str(bad), env_id="SUR-Obstacles-v1")
    if canonical:
        bad.write_text(path.read_text().replace("  tie_break: true\n", ""))
        with pytest.raises(ConfigError, match="canonical .* needs tie_break"):
            load_config("ppo", str(bad), env_id="SUR-Obstacles-v1")
        # the same weights in a two-pass network are another policy: no warm start
        from stable_baselines3 import PPO

        from train.export import warm_start

        run = tmp_path / "runs" / "ppo" / "seed0"
        model = PPO.load(run / "final_model.zip", device="cpu")
        assert warm_start(model, None, run / "export")["from"]
        model.policy.canonical = False
        with pytest.raises(AgentLoadError, match="canonical True, the model's False"):
            warm_start(model, None, run / "export")


def test_the_agent_coin_differs_between_seeds_where_the_first_observation_does_not():
    """case1_tracking starts at rest with no echo: the first observation is the same for
    every seed, so a coin of it alone gives every episode the same side (the shipped mirror
    agent then failed 8 of 10 by always swimming to one side of the path). Drawn from the
    first two observations, the coin takes both values over 16 seeds, and the same seed
    gives the same coin."""
    from policies.loader import load_policy

    agent = load_policy("ppo")
    assert agent.tie_break
    env = gym.make("SUR-Obstacles-v2", scenario="case1_tracking")

    def coin(seed):
        obs, _ = env.reset(seed=seed)
        first = obs.copy()
        agent.reset(obs[None])
        action = agent.act(obs[None])[0]
        assert agent._coin[0] == 0.0
        obs, *_ = env.step(action)
        agent.act(obs[None])
        return first, float(agent._coin[0])

    firsts, coins = zip(*(coin(seed) for seed in range(16)))
    assert all(np.array_equal(f, firsts[0]) for f in firsts)
    assert set(coins) == {-1.0, 1.0}
    assert [coin(seed)[1] for seed in range(4)] == list(coins[:4])


def test_the_training_coin_is_kept_through_an_episode_and_drawn_anew_at_its_end():
    """train.mirror.coin_wrapper: each robot's coin is constant within an episode, the
    terminal observation carries the ended episode's coin, and over many episodes both
    values occur about equally."""
    from sur_gym.sb3 import SURVecEnv
    from train.mirror import coin_wrapper

    data = load_scenario("table3").to_dict()
    data["time_limit_s"] = 0.5  # five steps
    venv = coin_wrapper(SURVecEnv(8, scenario=Scenario.model_validate(data)), seed=0)
    obs = venv.reset()
    coins, ends, drawn = obs[:, -1].copy(), 0, list(obs[:, -1])
    for _ in range(40):
        venv.step_async(np.zeros((8, 3), dtype=np.float32))
        obs, _, dones, infos = venv.step_wait()
        for i in range(8):
            if dones[i]:
                assert infos[i]["terminal_observation"][-1] == coins[i]
                ends += 1
                drawn.append(obs[i, -1])
            else:
                assert obs[i, -1] == coins[i]
        coins = obs[:, -1].copy()
    assert ends >= 48 and set(np.unique(drawn)) == {-1.0, 1.0}
    assert abs(np.mean(drawn)) < 0.35
