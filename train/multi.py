"""Shared-parameter multi-robot training: one PPO policy drives every robot
(docs/multi.md).

:func:`train_multi` trains on :class:`sur_gym.sb3.MultiSURVecEnv` with the single-robot
pipeline's hyperparameters (``train/hyperparams/ppo.yml``) and export format
(:func:`train.export.export_agent`); evaluation is :mod:`eval.multi_rollout`.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from eval.meta import git_commit_sha
from sur_gym.envs.multi_v0_env import MultiRobotCore
from sur_gym.sb3 import DEFAULT_MULTI_SCENARIO, MultiSURVecEnv
from train.checkpoints import PREFIX, AtomicCheckpoint
from train.config import ConfigError, load_config
from train.export import warm_start
from train.interrupt import StopOnRequest, StopRequests, interrupted_summary, run_stoppable
from train.progress import ProgressLines
from train.run import configure_threads, prepare_run_folder, save_final, wrap_vec_env

MULTI_ENV_ID = "sur_multi_v0"  # a block of this id in a hyperparameter file wins


#: the hyperparameter blocks shared-parameter training reads, the first a file has: its
#: own, then the single-robot v0 block (the multi-robot env keeps v0's reward), then v1's
MULTI_CONFIG_BLOCKS = (MULTI_ENV_ID, "SUR-Obstacles-v0", "SUR-Obstacles-v1")


def multi_run_folder(out_dir: str | Path, seed: int) -> Path:
    """Where one seed's shared-parameter run lives: ``<out_dir>/ppo_multi/seed<seed>``."""
    return Path(out_dir) / "ppo_multi" / f"seed{seed}"


def multi_config(hyperparams: str | Path | None):
    """The hyperparameters of shared-parameter training (:data:`MULTI_CONFIG_BLOCKS`)."""
    for env_id in MULTI_CONFIG_BLOCKS:
        try:
            return load_config("ppo", hyperparams, env_id=env_id)
        except ConfigError as err:
            if f"no block for env id {env_id!r}" not in str(err):
                raise
    raise ConfigError(f"{hyperparams or 'train/hyperparams/ppo.yml'}: no block for any of "
                      f"{list(MULTI_CONFIG_BLOCKS)}")


def train_multi(seed: int, timesteps: int | None, out_dir: str | Path,
                scenario: Any = DEFAULT_MULTI_SCENARIO, n_worlds: int | None = None,
                hyperparams: str | Path | None = None, torch_threads: int = 1,
                progress_bar: bool = False, checkpoint_freq: int = 50_000,
                env_kwargs: dict[str, Any] | None = None,
                init_from: str | Path | None = None, overwrite: bool = False,
                stop_event=None, progress_lines: bool = False) -> dict[str, Any]:
    """Shared-parameter PPO on every robot of ``scenario``; writes
    ``<out_dir>/ppo_multi/seed<seed>/`` (TensorBoard logs, checkpoints,
    ``final_model.zip``, ``vecnormalize.pkl``, ``export/`` and ``run.json``) and returns
    the run summary.

    Hyperparameters: the ``sur_multi_v0`` block of ``hyperparams`` (default
    ``train/hyperparams/ppo.yml``) if it has one, else its ``SUR-Obstacles-v0`` block;
    ``n_envs`` there is the number of robots trained at once, so ``n_worlds`` defaults
    to ``ceil(n_envs / n_robots)``. ``frame_stack`` and ``env_kwargs`` mean what they
    mean for ``sur-train`` (``train.run.wrap_vec_env``: ``VecFrameStack`` after
    ``VecNormalize``; ``env_kwargs`` for the training env only); the ``env_kwargs``
    argument is merged over the file's. ``timesteps`` counts sub-env steps (parked ones
    included; ``run.json`` gives the parked share). ``init_from`` (an exported agent
    folder or a shipped name, e.g. ``ppo``) warm-starts the network and the observation
    statistics (:func:`train.export.warm_start`). The run folder, the checkpoints, the
    progress report and Ctrl-C are handled as in :func:`train.run.train_one` (no
    resume)."""
    return run_stoppable(lambda stop: _train_multi(
        seed, timesteps, out_dir, scenario, n_worlds, hyperparams, torch_threads, progress_bar,
        checkpoint_freq, env_kwargs, init_from, overwrite, stop, progress_lines), "ppo", seed,
        stop_event)


def _train_multi(seed, timesteps, out_dir, scenario, n_worlds, hyperparams, torch_threads,
                 progress_bar, checkpoint_freq, env_kwargs, init_from, overwrite,
                 stop: StopRequests, progress_lines: bool) -> dict[str, Any]:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList

    configure_threads(torch_threads)
    cfg = multi_config(hyperparams)
    unsupported = [name for name, on in (("action_repeat", cfg.action_repeat > 1),
                                         ("echo_memory", cfg.echo_memory > 0),
                                         ("hide_inputs", bool(cfg.hide_inputs)),
                                         # the network below is cfg.policy: a mirror
                                         # one (and its coin) would be dropped silently
                                         ("mirror", cfg.mirror),
                                         ("pretrain", cfg.pretrain is not None),
                                         ("residual", cfg.residual is not None)) if on]
    if unsupported:
        raise ConfigError(f"{', '.join(unsupported)} not supported by shared-parameter "
                          "(--multi) training")
    total = int(timesteps or cfg.n_timesteps)
    train_kwargs = {**cfg.env_kwargs, **(env_kwargs or {})}
    n_robots = MultiRobotCore(1, scenario, **train_kwargs).n_robots
    n_worlds = int(n_worlds or max(1, math.ceil(cfg.n_envs / n_robots)))
    run_dir = multi_run_folder(out_dir, seed)
    prepare_run_folder(run_dir, resume=False, overwrite=overwrite)
    raw = MultiSURVecEnv(n_worlds, scenario, **train_kwargs)
    raw.seed(seed)
    env, normalized = wrap_vec_env(raw, cfg)
    model = PPO(cfg.policy, env, seed=seed, verbose=0, device="cpu",
                tensorboard_log=str(run_dir / "tb"), **cfg.hyperparams)
    warm = warm_start(model, normalized, init_from) if init_from is not None else None
    checkpoints = AtomicCheckpoint(save_freq=max(checkpoint_freq // raw.num_envs, 1),
                                   save_path=str(run_dir / "checkpoints"), name_prefix=PREFIX,
                                   save_vecnormalize=True)
    started = time.time()
    stop.armed = True
    progress = [ProgressLines("ppo-multi", seed, total)] if progress_lines else []
    model.learn(total_timesteps=total,
                callback=CallbackList([StopOnRequest(stop), checkpoints, *progress]),
                progress_bar=progress_bar, tb_log_name="run")
    wall = time.time() - started
    if stop.requested:
        saved = checkpoints.save_now()
        env.close()
        return interrupted_summary("ppo", seed, str(saved), int(model.num_timesteps))
    scenario_name = raw.core.source.name
    summary = {
        "algo": "ppo", "multi_robot": True, "shared_parameters": True, "seed": seed,
        "scenario": scenario_name, "n_robots": n_robots, "n_worlds": n_worlds,
        "frame_stack": cfg.frame_stack, "env_kwargs": train_kwargs, "warm_start": warm,
        "timesteps": int(model.num_timesteps), "parked_fraction": round(raw.parked_fraction, 4),
        "wall_time_s": round(wall, 1),
        "hyperparams_file": str(hyperparams or "train/hyperparams/ppo.yml"),
        "config": cfg.model_dump(), "commit": git_commit_sha(), "run_dir": str(run_dir),
    }
    save_final(model, normalized, run_dir, summary, {
        "name": "ppo-multi", "version": "0", "seed": seed, "timesteps": int(model.num_timesteps),
        "train_wall_time_s": round(wall, 1), "commit": summary["commit"],
        "frame_stack": cfg.frame_stack,
        "multi_robot": {"scenario": scenario_name, "n_robots": n_robots, "n_worlds": n_worlds,
                        "shared_parameters": True, "env_kwargs": train_kwargs,
                        "warm_start": warm},
        "hyperparams": cfg.model_dump()})
    env.close()
    return summary


