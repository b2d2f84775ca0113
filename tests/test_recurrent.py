"""RecurrentPPO (``ppo_lstm``): training through the real pipeline, the held-out evaluation,
resume, and the exported agent's per-robot LSTM state in the batched Policy interface."""

import json
import re
import shutil

import numpy as np
import pytest
from test_eval_support import assert_act_alike

from policies.agents import SB3Policy, load_agent_dir, load_agent_file
from sur_gym.sb3 import SURVecEnv
from train.cli import main as train_main
from train.config import ConfigError, load_config
from train.run import EVAL_SCENARIO, EVAL_SEED, start_config

TINY = """
SUR-Obstacles-v1:
  policy: MlpLstmPolicy
  normalize: {norm_obs: true, norm_reward: true}
  distribution: {levels: {easy: 1.0}, pool_size: 3}
  n_envs: 4
  n_timesteps: 256
EXTRA  hyperparams: {n_steps: 32, batch_size: 64, n_epochs: 2,
                policy_kwargs: {net_arch: [16, 16], lstm_hidden_size: 8,
                                enable_critic_lstm: false}}
"""


def tiny_config(folder, extra: str = "") -> str:
    path = folder / "ppo_lstm.yml"
    path.write_text(TINY.replace("EXTRA", extra))
    return str(path)


def train(folder, *extra) -> int:
    return train_main(["--algo", "ppo_lstm", "--hyperparams", str(folder / "ppo_lstm.yml"),
                       "--out", str(folder / "runs"), "--eval-freq", "256",
                       "--checkpoint-freq", "128", "--no-progress", *extra])


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One tiny ppo_lstm run through ``sur-train``: 256 steps (two rollouts of 4 x 32),
    checkpoints at 128 and 256 steps, one held-out evaluation at 256."""
    folder = tmp_path_factory.mktemp("lstm")
    tiny_config(folder)
    assert train(folder, "--timesteps", "256") == 0
    return folder


def test_a_ppo_lstm_run_writes_a_recurrent_agent(run):
    seed0 = run / "runs" / "ppo_lstm" / "seed0"
    summary = json.loads((seed0 / "run.json").read_text())
    assert summary["algo"] == "ppo_lstm" and summary["timesteps"] == 256
    assert list((seed0 / "tb").iterdir())
    card = json.loads((seed0 / "export" / "card.json").read_text())
    assert card["algo"] == "ppo_lstm"
    assert card["policy_kwargs"]["lstm_hidden_size"] == 8
    assert card["policy_kwargs"]["n_lstm_layers"] == 1
    assert card["policy_kwargs"]["enable_critic_lstm"] is False
    assert json.loads((seed0 / "agent_io.json").read_text())["algo"] == "ppo_lstm"
    for agent in (load_agent_dir(seed0 / "export"),
                  load_agent_file(seed0 / "final_model.zip", trust=True)):
        assert agent.sb3_policy.lstm_actor.hidden_size == 8


def test_freeze_actor_holds_the_actors_lstm_too(run):
    from sb3_contrib import RecurrentPPO

    from train.imitation import _actor_parameters

    model = RecurrentPPO.load(run / "runs" / "ppo_lstm" / "seed0" / "final_model.zip",
                              device="cpu")
    frozen = {id(p) for p in _actor_parameters(model)}
    assert all(id(p) in frozen for p in model.policy.lstm_actor.parameters())
    assert not any(id(p) in frozen for p in model.policy.critic.parameters())


def _episode_returns(agent, n: int = 10) -> list[float]:
    """Each robot's first episode return on the held-out env, acting through the Policy
    interface (reset with a mask at every episode end, as the evaluation harness does)."""
    env = SURVecEnv(n, scenario=EVAL_SCENARIO, env_id="SUR-Obstacles-v1")
    env.seed(EVAL_SEED)
    obs = env.reset()
    agent.reset(obs)
    total, returns = np.zeros(n), [None] * n
    while any(r is None for r in returns):
        obs, rewards, dones, _ = env.step(agent.act(obs))
        total += rewards
        for i in np.flatnonzero(dones):
            returns[i] = total[i] if returns[i] is None else returns[i]
            total[i] = 0.0
        if dones.any():
            agent.reset(obs, mask=dones)
    return returns


def test_the_held_out_evaluation_is_what_the_agent_gets_with_its_state(run):
    """The training-time evaluation (SB3's evaluate_policy, which carries the LSTM state
    and episode starts) at 256 steps gives the returns that the checkpoint of that moment
    gets through the Policy interface; a stateless agent (state zeroed at every step)
    gets other returns, so the comparison sees the state."""
    seed0 = run / "runs" / "ppo_lstm" / "seed0"
    with np.load(seed0 / "eval" / "evaluations.npz") as npz:
        assert npz["timesteps"].tolist() == [256]
        logged = np.sort(npz["results"][0])
    agent = load_agent_file(seed0 / "checkpoints" / "model_256_steps.zip", trust=True)
    np.testing.assert_allclose(np.sort(_episode_returns(agent)), logged, rtol=1e-4, atol=1e-3)
    original = agent.sb3_policy.predict

    def stateless(obs, state, episode_start, deterministic):
        return original(obs, state, np.ones_like(episode_start), deterministic)

    agent.sb3_policy.predict = stateless
    assert not np.allclose(np.sort(_episode_returns(agent)), logged, rtol=1e-4, atol=1e-3)


def test_the_exported_agent_acts_as_the_model_predicts_with_state_and_episode_starts(run):
    """Two robots on table3 across one robot's reset (mask) and an env episode end: the
    exported folder's actions equal RecurrentPPO.predict's with the states it returns and
    episode_start set where an episode began, as in training. After a reset, the reset
    robot acts as a freshly loaded agent on the same observation, the other does not."""
    from sb3_contrib import RecurrentPPO

    seed0 = run / "runs" / "ppo_lstm" / "seed0"
    agent = load_agent_dir(seed0 / "export")
    model = RecurrentPPO.load(seed0 / "final_model.zip", device="cpu")
    env = SURVecEnv(2, scenario="table3", env_id="SUR-Obstacles-v1")
    env.seed(0)
    obs = env.reset()
    agent.reset(obs)
    state, starts = None, np.ones(2, dtype=bool)
    ended = reset_checked = False
    for step in range(700):  # table3 times out at 60 s: one episode end on the way
        if step == 40:  # robot 0 starts afresh (the harness may reset one robot alone)
            agent.reset(obs, mask=np.array([True, False]))
            starts = np.array([True, False])
            fresh = load_agent_dir(seed0 / "export")
            fresh.reset(obs)
            first = fresh.act(obs)
        action = agent.act(obs)
        want, state = model.predict(agent.normalise(obs), state=state, episode_start=starts,
                                    deterministic=True)
        np.testing.assert_allclose(action, want, atol=1e-6)
        if step == 40:
            np.testing.assert_allclose(action[0], first[0], atol=1e-6)
            assert not np.allclose(action[1], first[1], atol=1e-4)  # its state counts
            reset_checked = True
        obs, _, dones, _ = env.step(action)
        starts = dones.copy()
        if dones.any():
            ended = True
            agent.reset(obs, mask=dones)
    assert ended and reset_checked


def test_a_recurrent_agent_with_action_repeat_moves_its_state_only_when_it_chooses():
    """With action_repeat 2 the LSTM takes one pass per chosen action (one training env
    step), the action held in between: as predict called on every second observation of
    each robot, also when a reset of one robot puts the two out of step."""
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

    env = SURVecEnv(2, scenario="table3")
    net = RecurrentActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0,
                                     net_arch=[8], lstm_hidden_size=4)
    agent = SB3Policy(net, None, None, action_repeat=2)
    obs = np.random.default_rng(0).normal(size=(9, 2, agent.obs_dim))
    agent.reset(obs[0])
    state, start, want = [None, None], [True, True], np.zeros((2, 3))
    for k in range(9):
        if k == 3:  # robot 0 starts afresh: it chooses at 3, 5, 7, robot 1 at 0, 2, 4, ...
            agent.reset(obs[k], mask=np.array([True, False]))
            start[0] = True
        action = agent.act(obs[k])
        for i in range(2):
            if (k - (3 if i == 0 and k >= 3 else 0)) % 2 == 0:
                want[i], state[i] = net.predict(obs[k, i:i + 1].astype(np.float32),
                                                state=state[i], deterministic=True,
                                                episode_start=np.array([start[i]]))
                start[i] = False
        np.testing.assert_allclose(action, want, atol=1e-6)


def test_options_of_feed_forward_policies_are_refused_by_name(tmp_path, capsys):
    for extra, name in (("  mirror: true\n", "mirror"),
                        ("  mirror: true\n  tie_break: true\n", "tie_break"),
                        ("  frame_stack: 3\n", "frame_stack"),
                        ("  pretrain: {rounds: 0}\n", "pretrain")):
        with pytest.raises(ConfigError, match=rf"recurrent.*{name} \("):
            load_config("ppo_lstm", tiny_config(tmp_path, extra))
    # what only adds inputs or holds actions is kept
    assert load_config("ppo_lstm", tiny_config(tmp_path, "  echo_memory: 2\n")).echo_memory
    assert load_config("ppo_lstm", tiny_config(tmp_path, "  action_repeat: 2\n")).action_repeat
    # the algorithm and the file's policy must belong together
    with pytest.raises(ConfigError, match="policy 'MlpLstmPolicy' is not one of ppo's"):
        start_config("ppo", tiny_config(tmp_path), "SUR-Obstacles-v1", None)
    with pytest.raises(ConfigError, match="a ppo agent cannot start a ppo_lstm run"):
        start_config("ppo_lstm", tiny_config(tmp_path), "SUR-Obstacles-v1", "ppo")
    # on the command line: exit 2 before any run starts, one line naming the option
    tiny_config(tmp_path, "  frame_stack: 3\n")
    assert train(tmp_path, "--timesteps", "64") == 2
    assert re.search("recurrent.*frame_stack", capsys.readouterr().err)
    tiny_config(tmp_path)
    with pytest.raises(SystemExit) as stop:
        train(tmp_path, "--multi")
    assert stop.value.code == 2 and "--multi" in capsys.readouterr().err
    assert not (tmp_path / "runs" / "ppo_lstm").exists()  # no run began


def test_resume_continues_the_step_count_and_the_exported_agent_loads(run, tmp_path):
    shutil.copytree(run / "runs", tmp_path / "runs")
    tiny_config(tmp_path)
    seed0 = tmp_path / "runs" / "ppo_lstm" / "seed0"
    assert train(tmp_path, "--timesteps", "384", "--resume", "--trust-model") == 0
    summary = json.loads((seed0 / "run.json").read_text())
    assert summary["resumed_from_steps"] == 256 and summary["timesteps"] == 384
    assert (seed0 / "checkpoints" / "model_384_steps.zip").is_file()
    assert load_agent_dir(seed0 / "export").sb3_policy.lstm_actor.hidden_size == 8


def test_a_recurrent_run_with_memory_and_a_residual_exports_agents_that_agree(tmp_path):
    """echo_memory and residual only add inputs (and correct the action): a ppo_lstm run
    with both exports a folder and a trusted zip that rebuild them and act alike."""

    tiny_config(tmp_path, "  echo_memory: 2\n  residual: {base: pid, scale: 0.5}\n")
    assert train(tmp_path, "--timesteps", "128", "--eval-freq", "1000000") == 0
    seed0 = tmp_path / "runs" / "ppo_lstm" / "seed0"
    folder = load_agent_dir(seed0 / "export")
    zipped = load_agent_file(seed0 / "final_model.zip", trust=True)
    for agent in (folder, zipped):
        assert agent.memory.points == 2 and agent.residual is not None
    assert_act_alike(folder, zipped, "SUR-Obstacles-v1", 30)
