"""sur-bench, the whole command: the env and policy rows of :mod:`eval.bench`, and with
``--train`` the training throughput of the shipped configurations.

Training throughput (``train_steps_per_s``) is env steps per second of wall time while
SB3 trains, updates included: the model is built exactly as ``sur-train`` builds it
(:func:`train.run.training_envs`, :func:`train.run.new_model`), trains through a warm-up
(the first rollouts; for an off-policy algorithm also past ``learning_starts``), and is
then timed from one rollout start to the first rollout start at least ``seconds`` later,
so every timed step carries its share of the gradient updates. The rows:

- ``ppo``: the configuration of the shipped PPO agent (``ppo-v5``:
  ``train/hyperparams/ppo-coin-e4.yml``, the ``SUR-Obstacles-v1`` block; a test checks it
  against the agent's card), a mirror-equivariant network with a coin input, two passes
  per forward, 4 epochs per update;
- ``ppo-plain``: the same batches with a plain network and 8 epochs
  (``train/hyperparams/ppo.yml``, ``SUR-Obstacles-v1``; ``ppo-v1``'s configuration);
- ``ppo-16env``: the earlier v0 configuration (16 envs, n_steps 256, batch 512, 10 epochs:
  the ``SUR-Obstacles-v0`` block of ``ppo.yml``);
- ``sac``: the SAC configuration for v1 (``train/hyperparams/sac.yml``, ``SUR-Obstacles-v1``).

This module sits on the top floor because it needs the training configurations; the rest
of the benchmark lives in :mod:`eval.bench`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from eval import bench as env_bench
from policies.algos import algorithm
from train.config import HYPERPARAMS_DIR, load_config
from train.run import configure_threads, new_model, training_envs, wrap_vec_env

#: name -> (algorithm, env id block, hyperparameter file)
TRAIN_ROWS = {"ppo": ("ppo", "SUR-Obstacles-v2", HYPERPARAMS_DIR / "ppo-coin-e4-v2-paper50.yml"),
              "ppo-plain": ("ppo", "SUR-Obstacles-v1", HYPERPARAMS_DIR / "ppo.yml"),
              "ppo-16env": ("ppo", "SUR-Obstacles-v0", HYPERPARAMS_DIR / "ppo.yml"),
              "sac": ("sac", "SUR-Obstacles-v1", HYPERPARAMS_DIR / "sac.yml")}
#: layouts per level in the benchmark's pool (training uses the config's; generating them
#: is set-up, not throughput)
BENCH_POOL_SIZE = 20


def _timing_callback(warmup_rollouts: int, learning_starts: int, seconds: float):
    from stable_baselines3.common.callbacks import BaseCallback

    class RolloutTimer(BaseCallback):
        """Marks (time, steps) at rollout starts after the warm-up; stops training at the
        first rollout start ``seconds`` after the first mark."""

        def __init__(self):
            super().__init__()
            self.rollouts = 0
            self.start: tuple[float, int] | None = None
            self.end: tuple[float, int] | None = None

        def _on_rollout_start(self) -> None:
            self.rollouts += 1
            now, steps = time.perf_counter(), self.model.num_timesteps
            warm = self.rollouts > warmup_rollouts and steps > learning_starts
            if self.start is None and warm:
                self.start = (now, steps)
            elif self.start is not None and now - self.start[0] >= seconds:
                self.end = (now, steps)

        def _on_step(self) -> bool:
            return self.end is None

    return RolloutTimer()


def train_rate(algo: str, env_id: str, seconds: float, seed: int = 0,
               hyperparams: str | Path | None = None) -> float:
    """Env steps per second while ``algo`` trains on the ``env_id`` block of its
    configuration (see the module docstring)."""
    cfg = load_config(algo, hyperparams, env_id=env_id)
    cfg = cfg.with_pool_size(BENCH_POOL_SIZE)
    env, eval_env = training_envs(cfg, cfg.n_envs, seed, env_id)
    eval_env.close()
    env, _ = wrap_vec_env(env, cfg)
    model = new_model(algo, cfg, env, seed)
    learning_starts = 0 if algorithm(algo).on_policy else int(model.learning_starts)
    timer = _timing_callback(warmup_rollouts=1, learning_starts=learning_starts,
                             seconds=seconds)
    model.learn(total_timesteps=10**12, callback=timer)
    env.close()
    (t0, s0), (t1, s1) = timer.start, timer.end
    return (s1 - s0) / (t1 - t0)


def measure_training(seconds: float, rows: dict[str, tuple[str, str, Any]] = TRAIN_ROWS
                     ) -> dict[str, float]:
    return {name: train_rate(algo, env_id, seconds, hyperparams=path)
            for name, (algo, env_id, path) in rows.items()}


def main(argv: list[str] | None = None) -> int:
    parser = env_bench.build_parser()
    parser.add_argument("--train", action="store_true",
                        help="add train_steps_per_s: " + ", ".join(TRAIN_ROWS))
    parser.add_argument("--train-seconds", type=float, default=20.0,
                        help="timed training per --train row, after its warm-up")
    parser.add_argument("--torch-threads", type=int, default=1,
                        help="torch threads while timing training (2 spin and crawl when "
                        "the other core is busy)")
    args = parser.parse_args(argv)
    result: dict[str, Any] = env_bench.run(args)
    if args.train:
        configure_threads(args.torch_threads)
        started = time.time()
        result["train_steps_per_s"] = measure_training(args.train_seconds)
        result["meta"]["train_wall_time_s"] = round(time.time() - started, 1)
        result["meta"]["torch_threads"] = args.torch_threads
        vector = result["steps_per_s"].get("SUR vector x1024")
        if vector:
            result["train_ratios"] = {
                "ppo / ppo-16env": result["train_steps_per_s"]["ppo"]
                / result["train_steps_per_s"]["ppo-16env"],
                "ppo-plain / ppo-16env": result["train_steps_per_s"]["ppo-plain"]
                / result["train_steps_per_s"]["ppo-16env"],
                "ppo / SUR vector x1024": result["train_steps_per_s"]["ppo"] / vector}
    env_bench.print_result(result, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
