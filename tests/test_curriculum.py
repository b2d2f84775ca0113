"""The curriculum block of the training YAML: validation, stage switching, learning rates."""

import json

import numpy as np
import pytest

from train.cli import main as train_main
from train.config import ConfigError, load_config
from train.curriculum import Curriculum, training_source
from train.distribution import LayoutPool

CURRICULUM = """
SUR-Obstacles-v1:
  policy: MlpPolicy
  n_envs: 4
  n_timesteps: 256
  curriculum:
    - timesteps: 192
      learning_rate: 3.0e-4
      distribution: {levels: {easy: 1.0}, pool_size: 3, clear_fraction: 1.0}
    - learning_rate: 1.0e-4
      distribution: {levels: {medium: 1.0}, pool_size: 3}
  hyperparams: {n_steps: 32, batch_size: 64, n_epochs: 1, learning_rate: 5.0e-4,
                policy_kwargs: {net_arch: [16, 16]}}
"""


def write(tmp_path, text):
    path = tmp_path / "ppo.yml"
    path.write_text(text)
    return path


def test_stages_start_where_the_earlier_ones_end_and_draw_from_their_own_pool(tmp_path):
    cfg = load_config("ppo", write(tmp_path, CURRICULUM))
    assert [(start, rate) for start, _, rate in cfg.stages()] == [(0, 3e-4), (192, 1e-4)]
    source = training_source(cfg, seed=0)
    assert isinstance(source, Curriculum)
    assert [source.stage_at(s) for s in (0, 191, 192, 10**9)] == [0, 0, 1, 1]
    rng = np.random.default_rng(0)
    # stage 0 is the cleared pool, stage 1 has obstacles
    assert all(not source.sample(rng).obstacles for _ in range(20))
    source.stage = 1
    drawn = [source.sample(rng) for _ in range(20)]
    assert all(any(s is p for p in source.pools[1].pools[0]) for s in drawn)
    assert all(s.obstacles for s in drawn)


def test_a_config_without_curriculum_trains_on_its_one_pool_as_before(tmp_path):
    cfg = load_config("ppo", env_id="SUR-Obstacles-v0")
    source = training_source(cfg, seed=3)
    assert isinstance(source, LayoutPool) and cfg.stages()[0][0] == 0


@pytest.mark.parametrize("change, message", [
    (("  n_envs: 4\n", "  n_envs: 4\n  distribution: {levels: {easy: 1.0}}\n"),
     "either distribution or curriculum"),
    (("    - timesteps: 192\n", "    -\n"), "every stage but the last needs timesteps"),
    (("    - learning_rate: 1.0e-4\n", "    - timesteps: 10\n      learning_rate: 1.0e-4\n"),
     "the last stage runs until n_timesteps"),
    (("timesteps: 192", "timesteps: 256"), "not fewer than n_timesteps"),
    (("learning_rate: 5.0e-4", "learning_rate: lin_3e-4"), "numeric hyperparams learning_rate"),
])
def test_curriculum_errors_name_the_problem(tmp_path, change, message):
    with pytest.raises(ConfigError, match=message):
        load_config("ppo", write(tmp_path, CURRICULUM.replace(*change)))


def test_a_run_switches_stage_and_learning_rate_at_the_boundary_and_on_resume(tmp_path):
    from stable_baselines3 import PPO

    args = ["--algo", "ppo", "--hyperparams", str(write(tmp_path, CURRICULUM)), "--out",
            str(tmp_path / "runs"), "--eval-freq", "1000", "--checkpoint-freq", "128",
            "--no-progress"]
    assert train_main([*args, "--timesteps", "128"]) == 0  # stage 0 only (one rollout)
    run = tmp_path / "runs" / "ppo" / "seed0"
    first = PPO.load(run / "final_model.zip", device="cpu")
    assert first.policy.optimizer.param_groups[0]["lr"] == pytest.approx(3e-4)
    assert train_main([*args, "--resume", "--trust-model"]) == 0  # on to 256: stage 1
    last = PPO.load(run / "final_model.zip", device="cpu")
    assert last.num_timesteps >= 256
    assert last.policy.optimizer.param_groups[0]["lr"] == pytest.approx(1e-4)
    summary = json.loads((run / "run.json").read_text())
    assert [s["learning_rate"] for s in summary["config"]["curriculum"]] == [3e-4, 1e-4]


def test_a_stage_lowers_its_learning_rate_linearly_to_its_final_rate(tmp_path):
    """final_learning_rate: the stage's rate falls linearly from its learning_rate at its
    first step to the final rate at its last (the last stage: n_timesteps of the YAML);
    SB3 uses the rate set after each rollout for the update that follows."""
    from stable_baselines3 import PPO

    text = (CURRICULUM.replace("n_timesteps: 256", "n_timesteps: 512")
            .replace("timesteps: 192", "timesteps: 128")
            .replace("    - learning_rate: 1.0e-4\n",
                     "    - learning_rate: 1.0e-4\n      final_learning_rate: 2.0e-5\n"))
    args = ["--algo", "ppo", "--hyperparams", str(write(tmp_path, text)), "--eval-freq",
            "1000", "--checkpoint-freq", "1000", "--no-progress"]

    def last_rate(timesteps: int) -> float:
        out = tmp_path / f"runs{timesteps}"
        assert train_main([*args, "--out", str(out), "--timesteps", str(timesteps)]) == 0
        model = PPO.load(out / "ppo" / "seed0" / "final_model.zip", device="cpu")
        return model.policy.optimizer.param_groups[0]["lr"]

    # rollouts of 4 x 32 = 128 steps; the update after the one ending at step s uses the
    # rate at s: stage 1 starts at 128 with its learning_rate
    assert last_rate(128) == pytest.approx(1e-4)
    assert last_rate(256) == pytest.approx(1e-4 - 8e-5 * (256 - 128) / 384)
    assert last_rate(512) == pytest.approx(2e-5)
    with pytest.raises(ConfigError, match="numeric hyperparams learning_rate"):
        load_config("ppo", write(tmp_path, text
                                 .replace("    - learning_rate: 1.0e-4\n      final", "    - final")
                                 .replace("      learning_rate: 3.0e-4\n", "")
                                 .replace("learning_rate: 5.0e-4", "learning_rate: lin_3e-4")))
