"""hide_inputs: observation fields a learned agent's network never sees, in training
(train.vec_env.HiddenInputsWrapper) and when the exported agent acts."""

import json

import numpy as np
import pytest

from policies.agents import load_agent_file, read_card
from policies.loader import load_policy
from policies.mirror import COIN_OBSERVATIONS
from sur_gym.sb3 import SURVecEnv
from sur_gym.world import observation_columns, observation_layout
from tests.test_train import PPO_HYPER, SMALL
from train.cli import main as train_main
from train.config import ConfigError, load_config
from train.vec_env import HiddenInputsWrapper


def test_observation_columns_are_the_named_fields_slices_and_an_unknown_name_is_refused():
    layout = observation_layout(3)
    got = observation_columns(["progress", "target_body_m"], 3)
    want = sorted([*range(layout["target_body_m"].start, layout["target_body_m"].stop),
                   layout["progress"].start])
    assert got.tolist() == want == [20, 21, 22, 23]
    assert observation_columns(["sensor_range"], 3).tolist() == [27, 28, 29]
    with pytest.raises(ValueError, match=r"'target_m'.*target_body_m"):
        observation_columns(["target_m"])


def test_the_wrapper_zeroes_the_columns_in_observations_and_terminal_observations():
    """Full surge into the first layout's obstacle or time-out: every observation and
    every terminal observation has the hidden columns at 0 and the others as the env gave
    them (the env's own arrays are not written into)."""
    columns = observation_columns(["target_body_m"])
    raw = SURVecEnv(4, scenario="table3")
    env = HiddenInputsWrapper(raw, columns)
    obs = env.reset()
    assert np.all(obs[:, columns] == 0.0)
    ended = 0
    action = np.tile([1.0, 0.0, 0.0], (4, 1)).astype(np.float32)
    for _ in range(400):
        env.step_async(action)
        obs, _, dones, infos = env.step_wait()
        assert np.all(obs[:, columns] == 0.0)
        for i in np.flatnonzero(dones):
            terminal = infos[i]["terminal_observation"]
            assert np.all(terminal[columns] == 0.0)
            assert np.abs(terminal[:3]).max() > 0.0  # the rest is the robot's state
            ended += 1
        kept = np.setdiff1d(np.arange(obs.shape[1]), columns)
        assert np.abs(obs[:, kept]).max() > 0.0
    assert ended >= 4


def _config(tmp_path, extra: str):
    path = tmp_path / "ppo.yml"
    path.write_text(SMALL.replace("HYPER", PPO_HYPER).replace(
        "  n_envs: 4", extra + "  n_envs: 4"))
    return path


def test_a_bad_field_name_or_hiding_under_a_teacher_is_refused_naming_the_problem(tmp_path):
    with pytest.raises(ConfigError, match=r"hide_inputs.*'goal'"):
        load_config("ppo", _config(tmp_path, "  hide_inputs: [goal]\n"),
                    env_id="SUR-Obstacles-v1")
    with pytest.raises(ConfigError, match="pretrain and hide_inputs"):
        load_config("ppo", _config(tmp_path, "  hide_inputs: [target_body_m]\n"
                                   "  pretrain: {rounds: 0, steps_per_round: 64}\n"),
                    env_id="SUR-Obstacles-v1")


def test_an_agent_trained_with_hidden_inputs_never_reads_them(tmp_path):
    """A tiny mirror run with the target hidden: the exported agent's statistics saw only
    zeros in those columns (the training env hid them), its card and the run's zip say
    so, and its actions do not change when the target columns do, while they change with
    a column it sees (the check can fail)."""
    path = _config(tmp_path, "  mirror: true\n  tie_break: true\n"
                   "  hide_inputs: [target_body_m]\n")
    assert train_main(["--algo", "ppo", "--hyperparams", str(path), "--out",
                       str(tmp_path / "runs"), "--timesteps", "256", "--no-progress"]) == 0
    run = tmp_path / "runs" / "ppo" / "seed0"
    card = read_card(run / "export" / "card.json")
    assert card.setting("hide_inputs") == ["target_body_m"]
    assert json.loads((run / "agent_io.json").read_text())["hide_inputs"] == ["target_body_m"]
    hidden = observation_columns(["target_body_m"])
    for agent in (load_policy(str(run / "export")),
                  load_agent_file(run / "final_model.zip", trust=True)):
        assert agent.hidden_columns.tolist() == hidden.tolist()
        assert np.all(agent.obs_mean[hidden] == 0.0)
        rng = np.random.default_rng(3)
        obs = rng.normal(size=(32, agent.obs_dim)) * agent.obs_std[:-1] + agent.obs_mean[:-1]

        def action(o, agent=agent, first=obs):
            agent.reset(first)
            for _ in range(COIN_OBSERVATIONS):  # the coin, drawn from these, is then kept
                agent.act(first)
            return agent.act(o)

        base = action(obs)
        moved = obs.copy()
        moved[:, hidden] += rng.normal(size=(32, len(hidden))) * 5.0
        np.testing.assert_array_equal(action(moved), base)
        seen = obs.copy()
        seen[:, observation_layout(1)["cross_track_body_m"]] += 1.0
        assert np.abs(action(seen) - base).max() > 1e-6
