"""The run logic of ``sur-train`` (its CLI is :mod:`train.cli`): one seed's training run.

:func:`train_one` trains (or resumes) one seed in ``runs/<algo>/seed<k>/``:
TensorBoard logs, checkpoints (model, VecNormalize statistics, SAC replay buffer) every
``--checkpoint-freq`` steps, held-out evaluation every ``--eval-freq`` steps,
``final_model.zip`` and ``export/`` (the safe agent folder, see ``policies/agents.py``).
``--resume`` continues a killed run from its newest checkpoint that loads, with the step
count going on; a fresh run refuses an earlier run's folder; checkpoints are atomic
(:mod:`train.checkpoints`) and Ctrl-C stops with a final one (:mod:`train.interrupt`).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from eval.atomic import atomic_write
from eval.meta import git_commit_sha
from policies.agents import CARD_INPUTS, read_card
from policies.algos import algorithm
from sur_gym.sb3 import SURVecEnv
from sur_gym.world import observation_columns
from train.checkpoints import (
    PREFIX,
    AtomicCheckpoint,
    CheckpointError,
    atomic_save,
    check_model_zip,
    checkpoint_files,
    saved_checkpoints,
)
from train.config import (
    BASE_DT_S,
    ENV_ID,
    ConfigError,
    TrainConfig,
    config_env_id,
    control_kwargs,
    load_config,
)
from train.curriculum import Curriculum, curriculum_callback, training_source
from train.export import agent_folder, export_agent, warm_start
from train.imitation import Dataset, FreezeActor, KeepImitating, pretrain
from train.interrupt import StopOnRequest, StopRequests, interrupted_summary, run_stoppable
from train.memory import EchoMemoryWrapper
from train.path_gate import PathGate
from train.progress import ProgressLines, held_out_line, say
from train.residual import ResidualWrapper
from train.shaping import HeadingShaping
from train.vec_env import HiddenInputsWrapper

EVAL_SCENARIO = "procedural-medium"  # held out: drawn from seeds the pool never uses
EVAL_SEED = 424242
EVAL_EPISODES = 10


def configure_threads(torch_threads: int) -> None:
    """One numba thread unless the user set NUMBA_NUM_THREADS, and ``torch_threads``
    torch threads (seeds in parallel each get one: oversubscription made training
    erratic). numba is already imported here, so its thread count is set, not its
    environment variable."""
    import numba
    import torch

    if "NUMBA_NUM_THREADS" not in os.environ:
        numba.set_num_threads(1)
    torch.set_num_threads(torch_threads)


def _shown_path(path: str | Path) -> str:
    """``path`` relative to the repository when inside it (cards name repo files so)."""
    resolved = Path(path).resolve()
    root = Path(__file__).resolve().parent.parent
    return str(resolved.relative_to(root)) if resolved.is_relative_to(root) else str(path)


def wrap_vec_env(venv, cfg, stats_file: Path | None = None):
    """The training env's wrappers, shared by single- and multi-robot training:
    ``VecNormalize`` (new from ``cfg.normalize``, or loaded from ``stats_file``), then, with
    ``cfg.frame_stack`` > 1, ``VecFrameStack`` on top (stacked after normalisation, as RL
    Zoo does). Returns (the env the model trains on, the ``VecNormalize`` to save)."""
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    if stats_file is not None:
        normalized = VecNormalize.load(str(stats_file), venv)
    else:
        normalized = VecNormalize(venv, **cfg.normalize.model_dump())
        if cfg.mirror:
            from train.mirror import reflect_statistics

            reflect_statistics(normalized, cfg.tie_break, cfg.echo_memory)
    if cfg.frame_stack > 1:
        return VecFrameStack(normalized, cfg.frame_stack), normalized
    return normalized, normalized


def _with_inputs(venv, cfg, seed: int):
    """The mirror policy's coin (train/mirror.py), then the obstacle memory
    (train/memory.py), then the base controller (train/residual.py), each appended after
    the inputs before it: the order of the extra inputs in
    :class:`policies.agents.SB3Policy` and :func:`policies.mirror.input_layout`."""
    if cfg.tie_break:
        from train.mirror import coin_wrapper

        venv = coin_wrapper(venv, seed)
    if cfg.echo_memory > 0:
        venv = EchoMemoryWrapper(venv, cfg.echo_memory)
    if cfg.residual is not None:
        venv = ResidualWrapper(venv, cfg.residual.base, cfg.residual.scale,
                               cfg.residual.config)
    return venv


def act_settings(cfg) -> dict[str, Any]:
    """What an agent of this run needs to act like the run (:data:`CARD_INPUTS`): the
    exported card's settings and the run's ``agent_io.json`` (read by load_agent_file)."""
    def value(name: str) -> Any:
        if name == "residual":
            return (cfg.residual.model_dump(exclude_none=True) if cfg.residual is not None
                    else None)
        return getattr(cfg, name)
    return {name: value(name) for name in CARD_INPUTS}


def _hidden(venv, cfg):
    """The config's ``hide_inputs`` zeroed, the last wrapper under ``VecNormalize``: the
    appended inputs and the shaping read the whole observation."""
    if not cfg.hide_inputs:
        return venv
    n_beams = int(cfg.env_kwargs.get("n_beams", 1))
    return HiddenInputsWrapper(venv, observation_columns(cfg.hide_inputs, n_beams))


def _shaped(venv, cfg, step_s: float):
    """Training-only shaping, after VecMonitor: logged episode returns stay the env's own."""
    if cfg.shaping.path_gate is not None:
        venv = PathGate(venv, **cfg.shaping.path_gate.model_dump())
    if cfg.shaping.heading_per_s > 0:
        return HeadingShaping(venv, cfg.shaping.heading_per_s, dt_s=step_s)
    return venv


def training_envs(cfg, n_envs: int, seed: int, env_id: str = ENV_ID, source=None):
    """The training env (``n_envs`` robots on ``source``, by default the config's layout
    pool or curriculum, :func:`train.curriculum.training_source`) and the held-out
    evaluation env, both before normalisation (:func:`wrap_vec_env`). The held-out env has
    the same wrapper chain (SB3 copies the VecNormalize statistics along matching chains)
    and control period; its success and VecMonitor returns are the env's own."""
    from stable_baselines3.common.vec_env import VecMonitor

    if source is None:
        source = training_source(cfg, seed)
    control = control_kwargs(cfg)  # the policy's control period (action_repeat)
    step_s = control.get("dt_s", cfg.env_kwargs.get("dt_s", BASE_DT_S))
    env = _hidden(_shaped(VecMonitor(_with_inputs(SURVecEnv(
        n_envs, scenario=source, env_id=env_id, **cfg.env_kwargs, **control), cfg, seed)), cfg,
        step_s), cfg)
    eval_env = _hidden(_shaped(VecMonitor(_with_inputs(SURVecEnv(
        EVAL_EPISODES, scenario=EVAL_SCENARIO, env_id=env_id, **control), cfg, seed + 1)), cfg,
        step_s), cfg)
    return env, eval_env


def new_model(algo: str, cfg, env, seed: int, tensorboard_log: str | None = None):
    """A fresh model of ``algo`` (:data:`policies.algos.ALGOS`) with the config's policy
    and hyperparameters, on CPU."""
    policy, hyperparams = cfg.policy, dict(cfg.hyperparams)
    if cfg.mirror:
        from policies.mirror import mirror_policy_class

        policy = mirror_policy_class()
        # the mirror network's inputs (policies.mirror.input_layout); only what is set, so
        # that the policy_kwargs of a run without them stay as they were
        extra = {**({"tie_break": True} if cfg.tie_break else {}),
                 **({"canonical": True} if cfg.canonical else {}),
                 **({"memory_points": cfg.echo_memory} if cfg.echo_memory else {})}
        if extra:
            hyperparams["policy_kwargs"] = {**hyperparams.get("policy_kwargs", {}), **extra}
    return algorithm(algo).model_class()(policy, env, seed=seed, verbose=0, device="cpu",
                                         tensorboard_log=tensorboard_log, **hyperparams)


class RunFolderError(ConfigError):
    """A run folder that a new run must not write into (it would mix two runs)."""


def run_folder(out: str | Path, algo: str, seed: int) -> Path:
    """Where one seed's run lives: ``<out>/<algo>/seed<seed>``."""
    return Path(out) / algo / f"seed{seed}"


def check_run_folder(run_dir: Path, resume: bool, overwrite: bool) -> None:
    """Refuse to start a fresh run over an earlier one (its final model, export, run.json
    and checkpoints would be overwritten or, worse, mixed in: a later --resume continued
    the old run) unless ``resume`` continues it or ``overwrite`` deletes it first; changes
    nothing (``sur-train`` checks every seed's folder before it starts one)."""
    if resume and overwrite:
        raise RunFolderError("--resume continues a run and --overwrite deletes it: choose one")
    if run_dir.exists() and not run_dir.is_dir():
        raise RunFolderError(f"{run_dir} is a file, not a run folder")
    if not (resume or overwrite) and run_dir.is_dir() and any(run_dir.iterdir()):
        raise RunFolderError(f"{run_dir} holds an earlier run: --resume --trust-model "
                             "continues it, --overwrite deletes it first, or choose another "
                             "--out")


def prepare_run_folder(run_dir: Path, resume: bool, overwrite: bool) -> None:
    """:func:`check_run_folder`, then (``overwrite``) delete the earlier run and make the
    folder."""
    check_run_folder(run_dir, resume, overwrite)
    if overwrite and run_dir.is_dir():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)


def start_config(algo: str, hyperparams: str | None, env_id: str, init_from) -> TrainConfig:
    """The run's config, checked against the way it starts (``sur-train`` calls this
    before any run begins)."""
    cfg = load_config(algo, hyperparams, env_id=env_id)
    if cfg.mirror and algo != "ppo":
        raise ConfigError(f"{hyperparams or algo}: mirror is a PPO policy, not {algo}'s")
    if init_from is not None and cfg.pretrain is not None:
        raise ConfigError(f"--init-from and the pretrain block of {hyperparams or algo} both "
                          "set the starting weights: choose one")
    aliases = getattr(algorithm(algo).model_class(), "policy_aliases", {})
    if cfg.policy not in aliases:  # e.g. MlpLstmPolicy for ppo: else SB3 refuses it mid-run
        raise ConfigError(f"{hyperparams or algo}: policy {cfg.policy!r} is not one of "
                          f"{algo}'s: {sorted(aliases)}")
    if init_from is not None:
        source = read_card(agent_folder(init_from) / "card.json").algo
        if source != algo:
            raise ConfigError(f"--init-from {init_from}: a {source} agent cannot start a "
                              f"{algo} run")
    return cfg


def _restore(cls, zip_path: Path, steps: int, run_dir: Path, raw_env, cfg, off_policy: bool):
    """(model, env, VecNormalize) from the checkpoint at ``steps``, or CheckpointError
    saying which of its files is bad."""
    check_model_zip(zip_path)
    files = checkpoint_files(zip_path.parent, steps)
    if not files["vecnormalize"].is_file():
        raise CheckpointError(f"{files['vecnormalize'].name} is missing")
    try:  # unpickles: the caller holds the user's trust (--trust-model)
        env, normalized = wrap_vec_env(raw_env, cfg, files["vecnormalize"])
    except Exception as err:
        raise CheckpointError(f"{files['vecnormalize'].name} does not load ({err})") from None
    try:
        model = cls.load(zip_path, env=env, device="cpu", tensorboard_log=str(run_dir / "tb"))
        if off_policy and files["replay_buffer"].is_file():
            model.load_replay_buffer(files["replay_buffer"])
    except Exception as err:  # SB3 and pickle raise many types for a torn file
        raise CheckpointError(f"{zip_path.name} or its replay buffer does not load "
                              f"({type(err).__name__}: {err})") from None
    return model, env, normalized


def train_one(algo: str, seed: int, out: Path, timesteps: int | None = None,
              hyperparams: str | None = None, resume: bool = False, eval_freq: int = 50_000,
              checkpoint_freq: int = 50_000, torch_threads: int = 1,
              progress_bar: bool = True, n_envs: int | None = None,
              init_from: str | Path | None = None, env_id: str | None = None,
              overwrite: bool = False, trust_model: bool = False,
              stop_event=None, progress_lines: bool = False) -> dict[str, Any]:
    """Train (or resume) one seed on ``env_id`` (its block of the hyperparameter file;
    None: :func:`train.config.config_env_id`);
    returns the run summary also written to run.json. ``progress_bar``: SB3's bar;
    ``progress_lines``: a line on stderr now and then, and one per held-out evaluation
    (:mod:`train.progress`, for seeds that share a terminal).
    ``init_from`` (an exported agent folder or a shipped name) warm-starts a fresh run's
    weights and observation statistics (:func:`train.export.warm_start`).

    A fresh run refuses a folder that holds an earlier one unless ``overwrite``
    (:func:`prepare_run_folder`); ``resume`` loads pickles and needs ``trust_model``, and
    skips a checkpoint that does not load for the one before it. Ctrl-C or SIGTERM stops
    training at the next step and writes a final checkpoint (:mod:`train.interrupt`);
    the summary then has ``interrupted`` and ``checkpoint`` and no final model (also when
    ``stop_event``, a multiprocessing Event of the parent process, is set)."""
    return run_stoppable(lambda stop: _train_one(
        algo, seed, Path(out), timesteps, hyperparams, resume, eval_freq, checkpoint_freq,
        torch_threads, progress_bar, n_envs, init_from, env_id, overwrite, trust_model, stop,
        progress_lines), algo, seed, stop_event)


def _train_one(algo, seed, out, timesteps, hyperparams, resume, eval_freq, checkpoint_freq,
               torch_threads, progress_bar, n_envs, init_from, env_id, overwrite,
               trust_model, stop: StopRequests, progress_lines: bool) -> dict[str, Any]:
    if resume and not trust_model:
        raise ConfigError("--resume loads the run's checkpoints, which unpickle code; pass "
                          "--trust-model if the run folder is yours")
    configure_threads(torch_threads)
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    env_id = config_env_id(algo, hyperparams, env_id)
    cfg = start_config(algo, hyperparams, env_id, init_from)
    total = int(timesteps or cfg.n_timesteps)
    n_envs = int(n_envs or cfg.n_envs)
    run_dir = run_folder(out, algo, seed)
    prepare_run_folder(run_dir, resume, overwrite)
    source = training_source(cfg, seed)
    raw_env, eval_env = training_envs(cfg, n_envs, seed, env_id, source=source)
    # what an SB3 zip of this run needs to act like the run (read by load_agent_file)
    atomic_write(run_dir / "agent_io.json",
                 json.dumps({"algo": algo, **act_settings(cfg)}) + "\n")
    entry = algorithm(algo)
    cls = entry.model_class()
    restored, done_steps = None, 0
    for zip_path, steps in saved_checkpoints(run_dir / "checkpoints") if resume else ():
        try:
            restored = _restore(cls, zip_path, steps, run_dir, raw_env, cfg,
                                not entry.on_policy)
            done_steps = steps
            break
        except CheckpointError as err:
            say(f"[{algo} seed {seed}] skipping checkpoint {zip_path}: {err}; trying the one "
                "before")
    if resume and restored is None:
        say(f"[{algo} seed {seed}] nothing to resume in {run_dir}, starting fresh")
    if restored is not None:
        model, env, normalized = restored
    else:
        env, normalized = wrap_vec_env(raw_env, cfg)
        model = new_model(algo, cfg, env, seed, str(run_dir / "tb"))
    # a resumed run keeps the record of the agent it was warm-started from
    warm_file = run_dir / "warm_start.json"
    warm = json.loads(warm_file.read_text()) if warm_file.is_file() else None
    if init_from is not None and restored is None:
        warm = warm_start(model, normalized, init_from)
        atomic_write(warm_file, json.dumps(warm, indent=2) + "\n")
    # likewise the record of the imitation a fresh run starts with (train/imitation.py)
    pretrain_file = run_dir / "pretrain.json"
    pretrained = json.loads(pretrain_file.read_text()) if pretrain_file.is_file() else None
    labels_file = run_dir / "pretrain_labels.npz"  # for keep_batches, also after --resume
    labels = None
    if cfg.pretrain is not None and restored is None:
        pretrained, labels = pretrain(model, env, cfg.pretrain, seed)
        atomic_write(pretrain_file, json.dumps(pretrained, indent=2) + "\n")
        if cfg.pretrain.keep_batches > 0:
            labels.save(labels_file)
    elif cfg.pretrain is not None and cfg.pretrain.keep_batches > 0:
        if not labels_file.is_file():
            raise ConfigError(f"{run_dir}: keep_batches needs the pretraining labels, and "
                              f"{labels_file.name} is missing")
        labels = Dataset.load(labels_file)
    eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                            clip_obs=cfg.normalize.clip_obs)
    if cfg.frame_stack > 1:
        eval_env = VecFrameStack(eval_env, cfg.frame_stack)
    checkpoints = AtomicCheckpoint(save_freq=max(checkpoint_freq // n_envs, 1),
                                   save_path=str(run_dir / "checkpoints"), name_prefix=PREFIX,
                                   save_replay_buffer=not entry.on_policy,
                                   save_vecnormalize=True)
    callbacks = CallbackList([
        StopOnRequest(stop),
        *([curriculum_callback(source, cfg.learning_rate_plan())]
          if isinstance(source, Curriculum) else []),
        *([FreezeActor(cfg.freeze_actor_steps)] if cfg.freeze_actor_steps > 0 else []),
        *([KeepImitating(labels, cfg.pretrain, seed)] if labels is not None else []),
        checkpoints,
        _HeldOutEval(eval_env, n_eval_episodes=EVAL_EPISODES,
                     eval_freq=max(eval_freq // n_envs, 1), log_path=str(run_dir / "eval"),
                     best_model_save_path=str(run_dir / "best"), deterministic=True,
                     verbose=0, report=(algo, seed) if progress_lines else None),
        *([ProgressLines(algo, seed, total)] if progress_lines else []),
    ])
    started = time.time()
    stop.armed = True  # from here a Ctrl-C stops at the next step and saves
    model.learn(total_timesteps=max(total - model.num_timesteps, 0), callback=callbacks,
                reset_num_timesteps=restored is None, progress_bar=progress_bar,
                tb_log_name="run")
    wall = time.time() - started
    if stop.requested:
        saved = checkpoints.save_now()
        env.close()
        eval_env.close()
        return interrupted_summary(algo, seed, str(saved), int(model.num_timesteps))
    summary = {
        "algo": algo, "env_id": env_id, "seed": seed, "timesteps": int(model.num_timesteps),
        "resumed_from_steps": done_steps, "wall_time_s": round(wall, 1), "n_envs": n_envs,
        "hyperparams_file": _shown_path(hyperparams) if hyperparams
        else f"train/hyperparams/{algo}.yml",
        "config": cfg.model_dump(), "commit": git_commit_sha(), "warm_start": warm,
        "pretrain": pretrained,
        "held_out_eval": {"scenario": EVAL_SCENARIO, "seed": EVAL_SEED,
                          "episodes": EVAL_EPISODES},
    }
    save_final(model, normalized, run_dir, summary, {
        "name": algo, "version": "0", "env_id": env_id, "seed": seed,
        "timesteps": int(model.num_timesteps),
        "train_wall_time_s": round(wall, 1), "commit": summary["commit"],
        **act_settings(cfg), "hyperparams": cfg.model_dump(), "warm_start": warm,
        "pretrain": pretrained})
    env.close()
    eval_env.close()
    return summary


def save_final(model, normalized, run_dir: Path, summary: dict[str, Any],
               card: dict[str, Any]) -> None:
    """A finished run's files, each atomic: ``final_model.zip``, ``vecnormalize.pkl``,
    ``export/`` and, last, ``run.json`` (its presence says the run finished)."""
    atomic_save(run_dir / "final_model.zip", model.save)
    atomic_save(run_dir / "vecnormalize.pkl", normalized.save)
    export_agent(model, normalized, run_dir / "export", card)
    atomic_write(run_dir / "run.json", json.dumps(summary, indent=2, default=str) + "\n")


class _HeldOutEval:
    """EvalCallback on the same held-out layouts every time (re-seeded before each); each
    evaluation also appends ``timesteps, wall_time_s, success_rate, mean_return`` to
    ``<log_path>/learning_curve.csv`` (wall time since this process started training), so
    that learning can be read against wall time and not only against steps, and with
    ``report=(algo, seed)`` prints it (:func:`train.progress.held_out_line`)."""

    def __new__(cls, eval_env, report: tuple[str, int] | None = None, **kwargs):
        from stable_baselines3.common.callbacks import EvalCallback

        class HeldOutEval(EvalCallback):
            def _init_callback(self) -> None:
                super()._init_callback()
                self._started = time.time()

            def _on_step(self) -> bool:
                due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
                if due:
                    self.eval_env.seed(EVAL_SEED)
                go_on = super()._on_step()
                if due and self.log_path is not None:
                    curve = Path(self.log_path).parent / "learning_curve.csv"
                    new = not curve.is_file()
                    with curve.open("a") as f:
                        if new:
                            f.write("timesteps,wall_time_s,success_rate,mean_return\n")
                        rate = float(np.mean(self._is_success_buffer)) \
                            if self._is_success_buffer else float("nan")
                        f.write(f"{self.num_timesteps},{time.time() - self._started:.1f},"
                                f"{rate:.4f},{self.last_mean_reward:.3f}\n")
                    if report is not None:
                        say(held_out_line(*report, self.num_timesteps, rate,
                                          self.last_mean_reward))
                return go_on

        return HeldOutEval(eval_env, **kwargs)
