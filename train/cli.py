"""sur-train: PPO / SAC training from YAML hyperparameters, with checkpoints and resume.

``sur-train --algo ppo --seeds 0 1 2`` trains one run per seed (parallel local processes
by default, ``--backend ray`` on a Ray cluster), each in ``runs/<algo>/seed<k>/``:
TensorBoard logs, checkpoints (model, VecNormalize statistics, SAC replay buffer) every
``--checkpoint-freq`` steps, held-out evaluation every ``--eval-freq`` steps,
``final_model.zip`` and ``export/`` (the safe agent folder, see ``policies/agents.py``).
``--resume --trust-model`` continues a killed run from its last checkpoint that loads,
with the step count going on; a fresh run refuses a folder that holds an earlier one
unless ``--overwrite``. Bad input ends before any run starts, with one line and exit
status 2; Ctrl-C or SIGTERM stops every run at its next step with a final checkpoint,
one line per seed and exit status 130 (docs/robustness.md). The run logic is
:mod:`train.run`; the algorithms :data:`policies.algos.ALGOS`.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import Any

from eval.cli_common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    OneLineParser,
    OutputPathError,
    at_least,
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
    multi = kwargs.pop("multi", None)
    if multi is not None:  # shared-parameter PPO on every robot (train/multi.py)
        configure_threads(kwargs["torch_threads"])
        return train_multi(seed, kwargs["timesteps"], kwargs["out"], scenario=multi["scenario"],
                           n_worlds=multi["n_worlds"], hyperparams=kwargs["hyperparams"],
                           torch_threads=kwargs["torch_threads"],
                           progress_bar=kwargs["progress_bar"],
                           checkpoint_freq=kwargs["checkpoint_freq"],
                           init_from=multi.get("init_from"), overwrite=kwargs["overwrite"],
                           stop_event=_STOP_EVENT)
    return train_one(algo, seed, **kwargs, stop_event=_STOP_EVENT)


def build_parser() -> OneLineParser:
    parser = OneLineParser(prog="sur-train", description=__doc__.splitlines()[0])
    whole, steps, robots, threads = (at_least(0), at_least(1, 10**12), at_least(1, 1 << 20),
                                     at_least(1, 1024))
    parser.add_argument("--algo", choices=sorted(ALGOS), required=True)
    parser.add_argument("--seeds", type=whole, nargs="+", default=None)
    parser.add_argument("--seed", type=whole, default=0, help="one seed (if --seeds not given)")
    parser.add_argument("--timesteps", type=steps, default=None,
                        help="default: from the YAML")
    parser.add_argument("--hyperparams", default=None, help="YAML file (default: shipped)")
    parser.add_argument("--n-envs", type=robots, default=None)
    parser.add_argument("--out", default="runs")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in the folder (needs --trust-model)")
    parser.add_argument("--overwrite", action="store_true",
                        help="delete an earlier run in the folder first")
    parser.add_argument("--trust-model", action="store_true",
                        help="allow loading the run's checkpoints, which unpickle code")
    parser.add_argument("--eval-freq", type=steps, default=50_000)
    parser.add_argument("--checkpoint-freq", type=steps, default=50_000)
    parser.add_argument("--torch-threads", type=threads, default=1)
    parser.add_argument("--workers", type=threads, default=2, help="parallel local seeds")
    parser.add_argument("--backend", choices=("local", "ray"), default="local")
    parser.add_argument("--address", default=None, help="Ray cluster address")
    parser.add_argument("--no-progress", action="store_true")
    parser.add_argument("--multi", action="store_true",
                        help="shared-parameter PPO on a multi-robot scenario (sur_gym.multi_v0)")
    parser.add_argument("--scenario", default=None, help="with --multi: the training "
                        "scenario (default procedural-multi-medium)")
    parser.add_argument("--n-worlds", type=robots, default=None, help="with --multi")
    parser.add_argument("--env-id", choices=ENV_IDS, default=LATEST_ENV_ID,
                        help="the env to train on, and the hyperparameter block read")
    parser.add_argument("--init-from", default=None, help="warm-start a fresh run from an "
                        "exported agent folder or a shipped name (e.g. ppo)")
    return parser


def _check_arguments(parser: OneLineParser, args: argparse.Namespace, seeds: list[int]):
    if args.multi and args.algo != "ppo":
        parser.error("--multi trains shared-parameter PPO: use --algo ppo")
    if args.multi and args.resume:
        parser.error("--resume is not supported with --multi")
    if not args.multi and (args.scenario or args.n_worlds):
        parser.error("--scenario and --n-worlds go with --multi (single-robot training uses "
                     "the YAML's procedural distribution)")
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


def _report(results: list[dict[str, Any]]) -> int:
    """One line per run (JSON for a finished one); exit status 130 if any was interrupted."""
    interrupted = False
    for r in results:
        if r.get("interrupted"):
            interrupted = True
            where = (f"final checkpoint {r['checkpoint']} ({r['timesteps']} steps): continue "
                     "with --resume --trust-model" if r.get("checkpoint")
                     else "nothing trained yet, no checkpoint")
            print(f"sur-train: interrupted: {r['algo']} seed {r['seed']}: {where}",
                  file=sys.stderr)
        else:
            print(json.dumps({k: r.get(k) for k in ("algo", "seed", "timesteps",
                                                    "wall_time_s")}))
    return EXIT_INTERRUPTED if interrupted else 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    seeds = args.seeds if args.seeds is not None else [args.seed]
    _check_arguments(parser, args, seeds)
    try:
        _check_before_training(args, seeds)
    except (ConfigError, AgentLoadError, ScenarioError, OutputPathError) as err:
        print(f"sur-train: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    kwargs = dict(out=Path(args.out), timesteps=args.timesteps, hyperparams=args.hyperparams,
                  resume=args.resume, eval_freq=args.eval_freq,
                  checkpoint_freq=args.checkpoint_freq, torch_threads=args.torch_threads,
                  progress_bar=not args.no_progress and len(seeds) == 1, n_envs=args.n_envs,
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
            try:
                import ray
            except ImportError:
                parser.error("--backend ray needs the optional extra: pip install "
                             "'sur-gym[ray]'")
            ray.init(address=args.address, ignore_reinit_error=True)
            remote = ray.remote(num_cpus=1)(run_seed)
            results = ray.get([remote.remote(j) for j in jobs])
        elif len(jobs) == 1:
            results = [run_seed(jobs[0])]
        else:
            results = _run_pool(jobs, args.workers)
    except (ConfigError, AgentLoadError, ScenarioError) as err:  # found by a run itself
        print(f"sur-train: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # outside a run's own handling (e.g. Ray)
        print("sur-train: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return _report(results)


if __name__ == "__main__":
    raise SystemExit(main())
