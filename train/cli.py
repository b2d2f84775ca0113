"""sur-train: PPO / SAC training from YAML hyperparameters, with checkpoints and resume.

``sur-train --algo ppo --seeds 0 1 2`` trains one run per seed (parallel local processes
by default, ``--backend ray`` on a private local Ray or, with ``--address``, a Ray
cluster; ``--workers`` seeds at a time), each in ``runs/<algo>/seed<k>/``:
TensorBoard logs, checkpoints (model, VecNormalize statistics, SAC replay buffer) every
``--checkpoint-freq`` steps, held-out evaluation every ``--eval-freq`` steps,
``final_model.zip`` and ``export/`` (the safe agent folder, see ``policies/agents.py``).
``--resume --trust-model`` continues a killed run from its last checkpoint that loads,
with the step count going on; a fresh run refuses a folder that holds an earlier one
unless ``--overwrite``. Bad input ends before any run starts, with one line and exit
status 2; Ctrl-C or SIGTERM stops every run at its next step with a final checkpoint,
one line per seed and exit status 130 (docs/robustness.md). Progress: SB3's bar for one
seed on a terminal, else a line per seed now and then (:mod:`train.progress`); at the end
each run's folder and the ``sur-eval run`` command that evaluates its export. Every path
is made absolute before a run starts (a Ray worker runs in its own folder). The run
logic is :mod:`train.run`; the algorithms :data:`policies.algos.ALGOS`.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
from pathlib import Path
from typing import Any

from eval.backends import BackendError, ray_stream, usable_cores
from eval.cli_common import (
    ADDRESS_HELP,
    BACKEND_HELP,
    BACKEND_METAVAR,
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    OneLineParser,
    OutputPathError,
    at_least,
    backend_arg,
    check_output_folder,
)
from policies.agents import AgentLoadError, load_agent_dir
from policies.algos import ALGOS
from sur_gym.registration import ENV_IDS, LATEST_ENV_ID
from sur_gym.scenarios import ScenarioError, scenario_source
from train.config import ConfigError
from train.export import agent_folder
from train.interrupt import STOP_SIGNALS, interrupted_summary
from train.multi import multi_config, multi_run_folder, train_multi
from train.progress import TAG_REGEX
from train.run import (
    check_run_folder,
    configure_threads,
    run_folder,
    start_config,
    train_one,
)

MULTI_TRAIN_SCENARIO = "procedural-multi-medium"  # --multi without --scenario
#: set in pool workers (spawned) by _init_worker: the parent's request to stop
_STOP_EVENT = None


def _init_worker(stop_event) -> None:
    """A pool worker ignores SIGINT between jobs (a job it had not started must not be
    lost to a Ctrl-C: the pool would wait for it for ever); during a job
    :func:`train.run.train_one` handles it, and the parent's ``stop_event`` too."""
    global _STOP_EVENT
    _STOP_EVENT = stop_event
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_seed(args: tuple) -> dict[str, Any]:
    algo, seed, kwargs = args
    if _STOP_EVENT is not None and _STOP_EVENT.is_set():  # interrupted before it began
        return interrupted_summary(algo, seed)
    kwargs = dict(kwargs)
    multi = kwargs.pop("multi", None)
    if multi is not None:  # shared-parameter PPO on every robot (train/multi.py)
        configure_threads(kwargs["torch_threads"])
        return train_multi(seed, kwargs["timesteps"], kwargs["out"], scenario=multi["scenario"],
                           n_worlds=multi["n_worlds"], hyperparams=kwargs["hyperparams"],
                           torch_threads=kwargs["torch_threads"],
                           progress_bar=kwargs["progress_bar"],
                           checkpoint_freq=kwargs["checkpoint_freq"],
                           init_from=multi.get("init_from"), overwrite=kwargs["overwrite"],
                           stop_event=_STOP_EVENT, progress_lines=kwargs["progress_lines"])
    return train_one(algo, seed, **kwargs, stop_event=_STOP_EVENT)


def build_parser() -> OneLineParser:
    parser = OneLineParser(prog="sur-train", description=__doc__.splitlines()[0])
    whole, steps, robots, threads = (at_least(0), at_least(1, 10**12), at_least(1, 1 << 20),
                                     at_least(1, 1024))
    parser.add_argument("--algo", choices=sorted(ALGOS), required=True,
                        help="the algorithm (policies.algos.ALGOS)")
    parser.add_argument("--seeds", type=whole, nargs="+", default=None,
                        help="one run per seed (default: --seed alone)")
    parser.add_argument("--seed", type=whole, default=0, help="one seed (if --seeds not given)")
    parser.add_argument("--timesteps", type=steps, default=None,
                        help="steps per run (default: n_timesteps of the YAML)")
    parser.add_argument("--hyperparams", default=None,
                        help="YAML file (default: train/hyperparams/<algo>.yml)")
    parser.add_argument("--n-envs", type=robots, default=None,
                        help="training robots (default: n_envs of the YAML)")
    parser.add_argument("--out", default="runs",
                        help="runs go to OUT/<algo>/seed<k>/ (OUT/ppo_multi/ with --multi)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in the folder (needs --trust-model)")
    parser.add_argument("--overwrite", action="store_true",
                        help="delete an earlier run in the folder first")
    parser.add_argument("--trust-model", action="store_true",
                        help="allow loading the run's checkpoints, which unpickle code")
    parser.add_argument("--eval-freq", type=steps, default=50_000,
                        help="held-out evaluation every this many steps")
    parser.add_argument("--checkpoint-freq", type=steps, default=50_000,
                        help="checkpoint every this many steps")
    parser.add_argument("--torch-threads", type=threads, default=1,
                        help="torch threads per run (more were slower on 2 shared cores)")
    parser.add_argument("--workers", type=threads, default=None,
                        help="seeds trained at once (default: every seed, at most this "
                             "machine's cores / --torch-threads; with --address every seed)")
    parser.add_argument("--backend", type=backend_arg, default="local",
                        metavar=BACKEND_METAVAR, help=BACKEND_HELP)
    parser.add_argument("--address", default=None, help=ADDRESS_HELP)
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar or progress lines")
    parser.add_argument("--multi", action="store_true",
                        help="shared-parameter PPO on a multi-robot scenario (sur_gym.multi_v0)")
    parser.add_argument("--scenario", default=None, help="with --multi: the training "
                        f"scenario (default {MULTI_TRAIN_SCENARIO})")
    parser.add_argument("--n-worlds", type=robots, default=None,
                        help="with --multi: worlds at once (default: from n_envs)")
    parser.add_argument("--env-id", choices=ENV_IDS, default=None,
                        help="the env to train on, and the hyperparameter block read "
                        f"(default: {LATEST_ENV_ID} where the file has its block, else the "
                        "newest version it has one for)")
    parser.add_argument("--init-from", default=None, help="warm-start a fresh run from an "
                        "exported agent folder or a shipped name (e.g. ppo)")
    return parser


def _absolute(value: str | None) -> str | None:
    """An option that may name a file or folder, as an absolute path if it exists here;
    a name (``--init-from ppo``, a scenario name) stays as it is."""
    if value is None or not Path(value).exists():
        return value
    return str(Path(value).resolve())


def _check_arguments(parser: OneLineParser, args: argparse.Namespace, seeds: list[int]):
    if args.multi and args.algo != "ppo":
        parser.error("--multi trains shared-parameter PPO: use --algo ppo")
    if args.multi and args.resume:
        parser.error("--resume is not supported with --multi")
    if not args.multi and (args.scenario or args.n_worlds):
        parser.error("--scenario and --n-worlds go with --multi (single-robot training uses "
                     "the YAML's procedural distribution)")
    if args.address and args.backend != "ray":
        parser.error("--address is for --backend ray")
    twice = sorted({s for s in seeds if seeds.count(s) > 1})
    if twice:
        parser.error(f"--seeds: {twice} given more than once (two runs would share a folder)")
    if args.resume and not args.trust_model:
        parser.error("--resume loads the run's checkpoints, which unpickle code: add "
                     "--trust-model if the run folder is yours")
    if args.resume and args.overwrite:
        parser.error("--resume continues a run and --overwrite deletes it: choose one")


def _check_before_training(args: argparse.Namespace, seeds: list[int]) -> None:
    """Everything that can be checked before a run starts: the hyperparameter file, the
    warm-start agent, the multi-robot scenario and every seed's run folder (raises the
    error that names the problem)."""
    check_output_folder(args.out, "--out")
    if args.multi:
        multi_config(args.hyperparams)
        scenario_source(args.scenario or MULTI_TRAIN_SCENARIO)
    else:
        start_config(args.algo, args.hyperparams, args.env_id, args.init_from)
    if args.init_from:
        load_agent_dir(agent_folder(args.init_from))
    for seed in seeds:
        folder = (multi_run_folder(args.out, seed) if args.multi
                  else run_folder(args.out, args.algo, seed))
        check_run_folder(folder, args.resume, args.overwrite)


def _run_pool(jobs: list[tuple], workers: int) -> list[dict[str, Any]]:
    """The jobs on a spawn pool; a SIGINT or SIGTERM to this process asks every worker to
    stop at its next step and save (see :mod:`train.interrupt`), and waits for them."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    with ctx.Pool(min(workers, len(jobs)), initializer=_init_worker,
                  initargs=(stop,)) as pool:
        pending = pool.map_async(run_seed, jobs)
        previous = {s: signal.signal(s, lambda signum, frame: stop.set())
                    for s in STOP_SIGNALS}
        try:
            while True:
                try:
                    return pending.get(timeout=0.5)
                except mp.TimeoutError:
                    continue
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)


def _shown(path: Path) -> str:
    """``path`` relative to this folder when inside it, as a user would type it."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _report(results: list[dict[str, Any]], args: argparse.Namespace) -> int:
    """One line per run: where it is, and how to evaluate it (or, interrupted, how to
    continue it); exit status 130 if any was interrupted."""
    interrupted = False
    for r in sorted(results, key=lambda r: r["seed"]):
        if r.get("interrupted"):
            interrupted = True
            where = (f"final checkpoint {r['checkpoint']} ({r['timesteps']} steps): continue "
                     "with --resume --trust-model" if r.get("checkpoint")
                     else "nothing trained yet, no checkpoint")
            print(f"sur-train: interrupted: {r['algo']} seed {r['seed']}: {where}",
                  file=sys.stderr)
            continue
        folder = (multi_run_folder(args.out, r["seed"]) if args.multi
                  else run_folder(args.out, r["algo"], r["seed"]))
        export = folder / "export"
        print(f"{r['algo']} seed {r['seed']}: {r['timesteps']:,} steps in "
              f"{r['wall_time_s']:.1f} s; run folder {_shown(folder)}")
        command = ["sur-eval", "run", "--policy", _shown(export), "--scenario", "paper",
                   "--episodes", "10", "--out", _shown(folder / "paper.json")]
        print(f"  evaluate it: {shlex.join(command)}")
    return EXIT_INTERRUPTED if interrupted else 0


def _default_workers(args: argparse.Namespace, seeds: list[int]) -> int:
    if args.workers is not None:
        return args.workers
    if args.backend == "ray" and args.address:  # the cluster schedules them
        return len(seeds)
    return max(1, min(len(seeds), usable_cores() // args.torch_threads))


def _run_ray(jobs: list[tuple], args: argparse.Namespace, workers: int) -> list[dict]:
    """The seeds on Ray (:func:`eval.backends.ray_stream`): ``workers`` at a time, each
    asking for ``--torch-threads`` CPUs; their progress lines reach this terminal."""
    # read when Ray is imported (in ray_stream): every seed's progress lines shown
    os.environ.setdefault("RAY_DEDUP_LOGS_ALLOW_REGEX", TAG_REGEX)
    results = []
    env_vars = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": str(args.torch_threads),
                "MKL_NUM_THREADS": str(args.torch_threads)}
    for _, result in ray_stream(jobs, run_seed, workers, args.address,
                                describe=lambda j: f"{j[0]} seed {j[1]}",
                                num_cpus=args.torch_threads, env_vars=env_vars,
                                log_to_driver=True):
        results.append(result)
    return results


def _run_here(jobs: list[tuple]) -> list[dict]:
    """The seeds one after the other in this process; after an interrupted one the others
    do not start."""
    results = []
    for job in jobs:
        if results and results[-1].get("interrupted"):
            results.append(interrupted_summary(job[0], job[1]))
        else:
            results.append(run_seed(job))
    return results


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    seeds = args.seeds if args.seeds is not None else [args.seed]
    _check_arguments(parser, args, seeds)
    # a Ray worker runs in its own folder: every path the runs read or write is absolute
    args.out = str(Path(args.out).resolve())
    args.hyperparams = _absolute(args.hyperparams)
    args.init_from = _absolute(args.init_from)
    args.scenario = _absolute(args.scenario)
    try:
        _check_before_training(args, seeds)
    except (ConfigError, AgentLoadError, ScenarioError, OutputPathError) as err:
        print(f"sur-train: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    workers = _default_workers(args, seeds)
    in_process = args.backend == "local" and (len(seeds) == 1 or workers == 1)
    show = not args.no_progress
    # SB3's bar for one seed on a terminal; lines where several share it, or in a log
    bar = show and in_process and len(seeds) == 1 and sys.stderr.isatty()
    kwargs = dict(out=Path(args.out), timesteps=args.timesteps, hyperparams=args.hyperparams,
                  resume=args.resume, eval_freq=args.eval_freq,
                  checkpoint_freq=args.checkpoint_freq, torch_threads=args.torch_threads,
                  progress_bar=bar, progress_lines=show and not bar, n_envs=args.n_envs,
                  overwrite=args.overwrite)
    if not args.multi:
        kwargs.update(init_from=args.init_from, env_id=args.env_id,
                      trust_model=args.trust_model)
    if args.multi:
        kwargs["multi"] = {"scenario": args.scenario or MULTI_TRAIN_SCENARIO,
                           "n_worlds": args.n_worlds, "init_from": args.init_from}
    jobs = [(args.algo, s, dict(kwargs)) for s in seeds]
    try:
        if args.backend == "ray":
            results = _run_ray(jobs, args, workers)
        elif in_process:
            results = _run_here(jobs)
        else:
            results = _run_pool(jobs, workers)
    except (ConfigError, AgentLoadError, ScenarioError) as err:  # found by a run itself
        print(f"sur-train: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BackendError as err:
        print(f"sur-train: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # outside a run's own handling (e.g. Ray)
        print("sur-train: interrupted (runs on Ray were asked to stop; each saves a final "
              "checkpoint: continue with --resume --trust-model)" if args.backend == "ray"
              else "sur-train: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return _report(results, args)


if __name__ == "__main__":
    raise SystemExit(main())
