"""Train PPO for a few minutes, evaluate it, plot it and compare it with SMC-APF.

    .venv/bin/python examples/train_evaluate_compare.py [OUT_DIR]   # default out/examples
    SUR_EXAMPLE_TIMESTEPS=20000 .venv/bin/python examples/train_evaluate_compare.py

1. train: ``train.run.train_one`` (what ``sur-train`` runs per seed) from a small
   RL-Zoo-like hyperparameter file written here (docs/training.md: the format), with a
   progress line now and then; the run folder holds TensorBoard logs, checkpoints and
   ``export/``, the safe agent folder;
2. evaluate: the exported agent and the SMC-APF baseline on ``table3`` with the same
   episode seeds (``sur-eval run``);
3. plot: their trajectories and path errors overlaid (``sur-eval plot``);
4. compare: paired differences with 95 % intervals (``sur-eval compare``).

The ``sur-eval`` steps call the command's own ``main``: the same as typing them.
"""

import os
import sys
from pathlib import Path

from eval.cli import main as sur_eval
from train.run import train_one

TIMESTEPS = int(os.environ.get("SUR_EXAMPLE_TIMESTEPS", "2000000"))  # 94 s measured on 2 cores
EPISODES = int(os.environ.get("SUR_EXAMPLE_EPISODES", "5"))

# SB3's PPO arguments under `hyperparams`, the env and its training layouts beside them
CONFIG = """\
SUR-Obstacles-v2:
  policy: MlpPolicy
  n_envs: 64
  n_timesteps: 2000000
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  distribution: {levels: {easy: 1.0}, pool_size: 50, clear_fraction: 0.2}
  hyperparams:
    n_steps: 64
    batch_size: 1024
    n_epochs: 4
    gamma: 0.99
    learning_rate: 3.0e-4
    policy_kwargs: {net_arch: [64, 64]}
"""


def main(out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    config = out_dir / "ppo-small.yml"
    config.write_text(CONFIG)

    summary = train_one("ppo", seed=0, out=out_dir / "runs", timesteps=TIMESTEPS,
                        hyperparams=str(config), eval_freq=max(TIMESTEPS // 3, 64),
                        checkpoint_freq=max(TIMESTEPS // 3, 64), progress_bar=False,
                        progress_lines=True, overwrite=True)
    export = out_dir / "runs" / "ppo" / "seed0" / "export"
    print(f"trained {summary['timesteps']:,} steps in {summary['wall_time_s']} s: {export}")

    common = ["--scenario", "table3", "--episodes", str(EPISODES), "--seed", "0",
              "--no-progress"]
    for policy, name in ((str(export), "ppo"), ("smc-apf", "smc-apf")):
        code = sur_eval(["run", "--policy", policy, *common, "--out",
                         str(out_dir / f"{name}.json")])
        assert code == 0, f"sur-eval run {policy} failed ({code})"
    figure = out_dir / "ppo_vs_smc-apf.png"
    assert sur_eval(["plot", str(out_dir / "ppo.json"), str(out_dir / "smc-apf.json"),
                     "--out", str(figure)]) == 0
    # B - A: the trained agent against the baseline, episode for episode
    assert sur_eval(["compare", str(out_dir / "smc-apf.json"), str(out_dir / "ppo.json")]) == 0


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/examples"))
