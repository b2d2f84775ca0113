"""The mirror-equivariant PPO policy (policies/mirror.py) with the obstacle memory
(policies/memory.py) among its inputs: the reflection of the point map's features, the
layout [observation | coin | memory], training and the exported agent."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

import sur_gym  # noqa: F401  (registers the envs)
from policies.agents import AgentLoadError, SB3Policy, load_agent_dir, load_agent_file
from policies.memory import FEATURES_PER_POINT, EchoMemoryFeatures
from policies.mirror import input_layout, input_reflection_signs, mirror_policy_class
from sur_gym.scenarios import Scenario, load_scenario
from sur_gym.scenarios.variants import mirrored
from sur_gym.symmetry import ACTION_REFLECTION_SIGNS, observation_reflection_signs
from sur_gym.world import observation_size
from tests.test_train import PPO_HYPER, SMALL
from train.cli import main as train_main
from train.config import ConfigError, load_config

OBS = observation_size(1)
POINTS = 3


def _expected_signs(tie_break: bool, points: int) -> np.ndarray:
    """The reflection written out here, not taken from policies.mirror: the observation's
    lateral entries, the coin, and each point's y (body port offset) negated."""
    return np.concatenate([observation_reflection_signs(1), [-1.0] * int(tie_break),
                           np.tile([1.0, -1.0, 1.0, 1.0], points)])


def test_the_input_layout_is_observation_coin_memory():
    layout = input_layout(OBS + 1 + FEATURES_PER_POINT * POINTS, True, POINTS)
    assert (layout["observation"], layout["coin"], layout["memory"]) == (
        slice(0, OBS), slice(OBS, OBS + 1), slice(OBS + 1, OBS + 1 + 4 * POINTS))
    for tie_break in (False, True):
        size = OBS + int(tie_break) + 4 * POINTS
        np.testing.assert_array_equal(input_reflection_signs(size, tie_break, POINTS),
                                      _expected_signs(tie_break, POINTS))
    # the number of points is given, never guessed from the size: the same size is also
    # an observation of 13 beams and a coin
    with pytest.raises(ValueError, match="3 memory points .* got 37 inputs"):
        input_layout(OBS + 1 + 4 * 2, True, POINTS)
    assert input_layout(OBS + 1 + 4 * POINTS, True)["n_beams"] == 1 + 4 * POINTS


@pytest.mark.parametrize("tie_break,canonical", [(False, False), (True, False), (True, True)])
def test_the_mirror_network_with_memory_points_is_equivariant(tie_break, canonical):
    """For random inputs x: mean(R x) = S mean(x) and value(R x) = value(x), with R the
    reflection written out in this test; a network built without memory_points, or with
    the coin read at the wrong place (the last input), is not equivariant (the check can
    fail)."""
    size = OBS + int(tie_break) + FEATURES_PER_POINT * POINTS
    obs_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
    cls = mirror_policy_class()
    th.manual_seed(0)
    policy = cls(obs_space, act_space, lambda _: 0.0, net_arch=[32, 32], tie_break=tie_break,
                 canonical=canonical, memory_points=POINTS)
    assert policy._get_constructor_parameters()["memory_points"] == POINTS
    rng = np.random.default_rng(1)
    x = th.as_tensor(rng.normal(size=(256, size)), dtype=th.float32)
    signs = th.as_tensor(_expected_signs(tie_break, POINTS), dtype=th.float32)
    act_signs = th.as_tensor(ACTION_REFLECTION_SIGNS, dtype=th.float32)
    with th.no_grad():
        mean, value = policy._mean_and_value(x)
        mean_r, value_r = policy._mean_and_value(x * signs)
    assert mean.abs().max() > 1e-3 and (mean[:, 1]).abs().max() > 1e-3
    th.testing.assert_close(mean_r, mean * act_signs, atol=1e-5, rtol=0)
    th.testing.assert_close(value_r, value, atol=1e-5, rtol=0)
    # without memory_points the same size reads as more beams, which the reflection keeps:
    # that network is not equivariant under the memory's reflection
    th.manual_seed(0)
    blind = cls(obs_space, act_space, lambda _: 0.0, net_arch=[32, 32], tie_break=tie_break,
                canonical=canonical)
    with th.no_grad():
        plain, plain_r = (blind._mean_and_value(v)[0] for v in (x, x * signs))
    assert (plain_r - plain * act_signs).abs().max() > 1e-3
    if canonical:
        policy.coin_index = size - 1  # the old place of the coin: now a memory flag
        with th.no_grad():
            wrong, wrong_r = (policy._mean_and_value(v)[0] for v in (x, x * signs))
        assert (wrong_r - wrong * act_signs).abs().max() > 1e-3


def _symmetric(name: str) -> Scenario:
    """``name`` without its random disturbance (as tests/test_symmetry.py: the episode and
    its mirror image driven by mirrored actions are then mirror images to the last bit)."""
    data = load_scenario(name).to_dict()
    data.pop("disturbance", None)
    data["name"] = "symmetric"
    return Scenario.model_validate(data)


def _canonical_rows(points: np.ndarray) -> np.ndarray:
    rounded = np.round(points.astype(np.float64), 5)
    return rounded[np.lexsort(rounded.T[::-1])]


def _check_reflected(features: np.ndarray, image: np.ndarray, points: int) -> bool:
    """The image's features are the reflection of ``features`` (y of each point negated),
    slot for slot, except that points at the same distance from the robot may trade
    slots (two points of one echo arc, symmetric about the beam, are mirror partners: no
    order of a set is the same in a state and its mirror image when the set is itself
    symmetric). Returns whether every slot matched."""
    signs = np.tile([1.0, -1.0, 1.0, 1.0], points)
    a = (features * signs).reshape(points, FEATURES_PER_POINT)
    b = image.reshape(points, FEATURES_PER_POINT)
    # the same points (as a set: the map itself is the mirror image of the other)
    np.testing.assert_allclose(_canonical_rows(b), _canonical_rows(a), atol=2e-5)
    bad = np.flatnonzero(np.abs(b - a).max(axis=1) > 1e-6)
    dist = np.linalg.norm(a[:, :3], axis=1)
    for i in bad:  # only a trade between equidistant points
        partners = np.flatnonzero(np.abs(a - b[i]).max(axis=1) <= 1e-6)
        assert any(j != i and abs(dist[j] - dist[i]) < 1e-6 for j in partners), (i, a, b)
    return len(bad) == 0


@pytest.mark.parametrize("name", ["pool_obstacles", "table3"])
def test_the_point_map_of_the_mirror_image_is_the_reflected_point_map(name):
    """A pool scenario (mirror plane normal to world y) without disturbance and its mirror
    image (sur_gym.scenarios.variants.mirrored), driven by random yawing actions and the
    mirrored ones: the echo features EchoMemoryFeatures computes from each rollout's
    observations are the reflection of the other's (each point's y negated, x, z and the
    flag kept), and the mirror network's whole input [observation | coin | memory] of the
    image is input_reflection_signs times the original's with the coin negated. The
    points are not symmetric themselves (the check can fail)."""
    scenario = _symmetric(name)
    env, image = (gym.make("SUR-Obstacles-v1", scenario=s)
                  for s in (scenario, mirrored(scenario)))
    obs, _ = env.reset(seed=1)
    obs_m, _ = image.reset(seed=1)
    points = 8
    memory, memory_m = EchoMemoryFeatures(points), EchoMemoryFeatures(points)
    signs = input_reflection_signs(OBS + 1 + FEATURES_PER_POINT * points, True, points)
    rng = np.random.default_rng(0)
    steps = exact = asymmetric = 0
    largest_y = 0.0
    for _ in range(300):
        np.testing.assert_array_equal(obs_m, observation_reflection_signs(1) * obs)
        features, features_m = memory.update(obs[None])[0], memory_m.update(obs_m[None])[0]
        if _check_reflected(features, features_m, points):
            exact += 1
            net_input = np.concatenate([obs, [1.0], features])
            np.testing.assert_allclose(np.concatenate([obs_m, [-1.0], features_m]),
                                       signs * net_input, atol=1e-6)
        pts = features.reshape(points, FEATURES_PER_POINT)
        largest_y = max(largest_y, float(np.abs(pts[pts[:, 3] > 0, 1]).max(initial=0.0)))
        asymmetric += not np.allclose(_canonical_rows(features_m.reshape(points, -1)),
                                      _canonical_rows(pts), atol=1e-3)
        steps += 1
        action = np.array([0.6, rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)], np.float32)
        obs, _, term, trunc, _ = env.step(action)
        obs_m, _, term_m, trunc_m, _ = image.step(action * ACTION_REFLECTION_SIGNS
                                                  .astype(np.float32))
        assert (term, trunc) == (term_m, trunc_m)
        if term or trunc:
            break
    assert steps >= 50 and largest_y > 0.2  # points were remembered, off the beam's axis
    assert asymmetric >= steps // 2  # the identity would not pass as the reflection
    assert exact >= 0.9 * steps  # slot for slot but for the rare equidistant ties


def test_the_agent_builds_the_training_envs_input_order(tmp_path):
    """SB3Policy with tie_break and echo_memory builds [observation | coin | memory] as the
    training env (train/run.py: the coin wrapper, then EchoMemoryWrapper) appends them,
    step for step, across episode ends."""
    from sur_gym.sb3 import SURVecEnv
    from train.memory import EchoMemoryWrapper
    from train.mirror import coin_wrapper

    data = load_scenario("table3").to_dict()
    data["time_limit_s"] = 3.0
    base = SURVecEnv(2, scenario=Scenario.model_validate(data))
    env = EchoMemoryWrapper(coin_wrapper(base, seed=0), points=2)
    net = mirror_policy_class()(env.observation_space, env.action_space, lambda _: 0.0,
                                net_arch=[8], tie_break=True, memory_points=2)
    agent = SB3Policy(net, None, None, echo_memory=2, tie_break=True)
    seen = []
    agent._predict = lambda net_input: seen.append(net_input.copy()) or np.zeros((2, 3))
    env.seed(3)
    wrapped = env.reset()
    raw = wrapped[:, :OBS]
    agent.reset(raw)
    agent._coin[:] = wrapped[:, OBS]  # the training env's coin (the agent draws its own)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(80):
        agent.act(raw)
        np.testing.assert_allclose(seen[-1], wrapped, atol=1e-6)
        actions = np.column_stack([np.full(2, 0.8), rng.uniform(-1, 1, 2), np.zeros(2)])
        wrapped, _, dones, _ = env.step(actions)
        raw = wrapped[:, :OBS]
        if dones.any():
            ended += 1
            agent.reset(raw, mask=dones)
            agent._coin[dones] = wrapped[dones, OBS]
    assert ended and np.any(seen[-1][:, OBS + 1 + 3::4] == 1.0)  # a remembered point


def _config(tmp_path, extra: str):
    path = tmp_path / "ppo.yml"
    path.write_text(SMALL.replace("HYPER", PPO_HYPER).replace("  n_envs: 4",
                                                              extra + "  n_envs: 4"))
    return path


@pytest.mark.parametrize("canonical", [False, True])
def test_a_mirror_run_with_memory_exports_an_agent_that_acts_as_in_training(tmp_path,
                                                                          canonical):
    """A tiny run with mirror, tie_break and echo_memory: its card and agent_io.json say
    so; the statistics keep a zero mean on the coin and on every point's y; the exported
    folder, the trusted zip and the training-time model (the training env's wrappers,
    its VecNormalize) give the same actions on the same episode; and on a layout and its
    mirror image, with opposite coins, the agent's actions are mirror images of each
    other (but for the steps where two remembered points tie in distance)."""
    import json

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from policies.loader import load_policy
    from sur_gym.sb3 import SURVecEnv
    from train.memory import EchoMemoryWrapper
    from train.mirror import coin_wrapper

    points = 2
    path = _config(tmp_path, "  mirror: true\n  tie_break: true\n"
                   + ("  canonical: true\n" if canonical else "")
                   + f"  echo_memory: {points}\n")
    assert train_main(["--algo", "ppo", "--hyperparams", str(path), "--out",
                       str(tmp_path / "runs"), "--timesteps", "4096", "--eval-freq", "2048",
                       "--no-progress"]) == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    card = json.loads((run / "export" / "card.json").read_text())
    assert (card["mirror"], card["tie_break"], card["echo_memory"]) == (True, True, points)
    assert card["policy_kwargs"]["memory_points"] == points
    assert card["obs_dim"] == OBS + 1 + FEATURES_PER_POINT * points
    io = json.loads((run / "agent_io.json").read_text())
    assert (io["mirror"], io["tie_break"], io["echo_memory"]) == (True, True, points)
    folder = load_agent_dir(run / "export")
    zipped = load_agent_file(run / "final_model.zip", trust=True)
    by_path = load_policy(str(run / "export"))
    assert folder.sb3_policy.canonical == canonical and folder.memory.points == points
    odd = _expected_signs(True, points) < 0
    assert np.all(folder.obs_mean[odd] == 0.0)
    memory_y = slice(OBS + 1 + 1, None, FEATURES_PER_POINT)
    assert np.any(folder.obs_std[memory_y] > 1e-3)  # points were seen in training

    # the training-time policy on the training env's inputs, and the agents on the raw
    # observations, the coin set to the training env's
    model = PPO.load(run / "final_model.zip", device="cpu")
    venv = VecNormalize.load(str(run / "vecnormalize.pkl"), EchoMemoryWrapper(
        coin_wrapper(SURVecEnv(2, scenario="table3"), seed=7), points))
    venv.training, venv.norm_reward = False, False
    venv.seed(0)
    normed = venv.reset()
    wrapped = venv.get_original_obs()
    agents = (folder, zipped, by_path)
    for agent in agents:
        agent.reset(wrapped[:, :OBS])
        agent._coin[:] = wrapped[:, OBS]
    for _ in range(60):
        trained, _ = model.predict(normed, deterministic=True)
        for agent in agents:
            np.testing.assert_allclose(agent.act(wrapped[:, :OBS]), trained, atol=1e-5)
        normed, _, dones, _ = venv.step(trained)
        wrapped = venv.get_original_obs()
        for agent in agents:
            if dones.any():
                agent.reset(wrapped[:, :OBS], mask=dones)
                agent._coin[dones] = wrapped[dones, OBS]

    # the mirror image of an episode, with the other coin, gets the mirrored actions
    scenario = _symmetric("pool_obstacles")
    env, image = (gym.make("SUR-Obstacles-v1", scenario=s)
                  for s in (scenario, mirrored(scenario)))
    obs, _ = env.reset(seed=2)
    obs_m, _ = image.reset(seed=2)
    agent, agent_m = load_agent_dir(run / "export"), load_agent_dir(run / "export")
    memory, memory_m = EchoMemoryFeatures(points), EchoMemoryFeatures(points)
    for coin in (1.0, -1.0):
        agent.reset(obs[None])
        agent_m.reset(obs_m[None])
        agent._coin[:], agent_m._coin[:] = coin, -coin
        memory.reset(n=1)
        memory_m.reset(n=1)
        exact = steps = 0
        for _ in range(120):
            steps += 1
            action, action_m = agent.act(obs[None])[0], agent_m.act(obs_m[None])[0]
            if _check_reflected(memory.update(obs[None])[0], memory_m.update(obs_m[None])[0],
                                points):
                exact += 1
                np.testing.assert_allclose(action_m, action * ACTION_REFLECTION_SIGNS,
                                           atol=1e-5)
            obs, _, term, trunc, _ = env.step(action.astype(np.float32))
            obs_m, *_ = image.step((action * ACTION_REFLECTION_SIGNS).astype(np.float32))
            if term or trunc:
                break
        assert steps >= 30 and exact >= 0.9 * steps
        obs, _ = env.reset(seed=3)
        obs_m, _ = image.reset(seed=3)

    # a card whose network reflects another number of points than the agent feeds it
    bad = tmp_path / "bad"
    bad.mkdir()
    for name in ("policy.pt", "normalization.npz"):
        (bad / name).write_bytes((run / "export" / name).read_bytes())
    card["policy_kwargs"]["memory_points"] = 1
    (bad / "card.json").write_text(json.dumps(card))
    with pytest.raises(AgentLoadError, match="memory_points 1 and echo_memory 2 differ"):
        load_agent_dir(bad)


def test_the_config_takes_mirror_with_memory_and_refuses_the_rest(tmp_path):
    """mirror (with tie_break, canonical) and echo_memory combine; residual and
    frame_stack still cannot be used with mirror; shared-parameter (--multi) training,
    which builds a plain network, refuses mirror and echo_memory by name."""
    from train.multi import train_multi

    both = "  mirror: true\n  tie_break: true\n  canonical: true\n  echo_memory: 4\n"
    cfg = load_config("ppo", _config(tmp_path, both), env_id="SUR-Obstacles-v1")
    assert cfg.mirror and cfg.tie_break and cfg.canonical and cfg.echo_memory == 4
    assert load_config("ppo", _config(tmp_path, "  mirror: true\n  echo_memory: 2\n"),
                       env_id="SUR-Obstacles-v1").echo_memory == 2
    for extra in ("  residual: {base: pid, scale: 0.5}\n", "  frame_stack: 2\n"):
        with pytest.raises(ConfigError, match="mirror needs .* no residual, frame_stack"):
            load_config("ppo", _config(tmp_path, "  mirror: true\n" + extra),
                        env_id="SUR-Obstacles-v1")
    with pytest.raises(ConfigError, match="echo_memory, mirror not supported by "
                                          "shared-parameter"):
        train_multi(0, 64, tmp_path / "runs", hyperparams=_config(tmp_path, both))
    with pytest.raises(ConfigError, match="^mirror not supported by shared-parameter"):
        train_multi(0, 64, tmp_path / "runs",
                    hyperparams=_config(tmp_path, "  mirror: true\n  tie_break: true\n"))
    # the agent refuses what the config refuses
    from stable_baselines3.common.policies import ActorCriticPolicy

    net = ActorCriticPolicy(spaces.Box(-np.inf, np.inf, (OBS + 1 + 4 + 3,), np.float32),
                            spaces.Box(-1.0, 1.0, (3,), np.float32), lambda _: 0.0,
                            net_arch=[8])
    with pytest.raises(AgentLoadError, match="no residual, frame_stack or action_repeat"):
        SB3Policy(net, None, None, echo_memory=1, tie_break=True,
                  residual={"base": "pid", "scale": 0.5})
