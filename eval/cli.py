"""``sur-eval``: evaluate policies, build the leaderboard, compare results files.

    sur-eval run --policy NAME_OR_PATH --scenario NAME_OR_PATH --episodes N --seed S \\
                 [--seeds K] --out FILE.json [--workers 2] [--backend process|ray] \\
                 [--address ADDR] [--video DIR]
    sur-eval leaderboard [--full] [--out-dir reports] [--policies a,b] [--suites s,t]
    sur-eval leaderboard --from reports/leaderboard.json     # re-render only
    sur-eval compare A.json B.json [--statistic iqm|mean] [--json]
    sur-eval list                                            # suites, scenarios, policies

Runnable as ``python -m eval.cli``. Exit status: 0 on success, 2 on bad input (unknown
policy or scenario, malformed file), 1 on a failure while running. See
``docs/evaluation.md``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from eval import meta, stats, tables
from eval.backends import BackendError, execute
from eval.cli_common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    OneLineParser,
    OutputPathError,
    at_least,
    check_output_file,
    check_output_folder,
    sigterm_as_interrupt,
)
from eval.compare import as_json, as_table_rows, compare
from eval.evaluate import assemble, plan
from eval.leaderboard import PROTOCOLS, run_leaderboard
from eval.report import write_reports
from eval.results import ResultsError, read_leaderboard, read_results, write_results
from eval.suites import STANDARD_SUITES, SuiteError, available_suites, load_suite, resolve
from eval.video import record_episode
from policies import PolicyError, agents_status, discover_baselines, load_policy
from sur_gym.registration import ENV_IDS, LATEST_ENV_ID
from sur_gym.scenarios import PROCEDURAL_LEVELS, SHIPPED_SCENARIOS

log = logging.getLogger("sur-eval")


class UsageError(Exception):
    """Bad input: reported without a traceback, exit status 2."""


_non_negative = at_least(0)  # seeds
# upper bounds that keep a plan in memory (a typo of 10**9 episodes is not a plan)
_workers = at_least(1, 1024)
_episodes = at_least(1, 100_000)
_seed_groups = at_least(1, 1_000)
_resamples = at_least(1, 1_000_000)
_frames = at_least(1, 10_000)


def _csv(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _add_backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=_workers, default=2,
                   help="parallel worker processes (default 2; 1 runs in this process)")
    p.add_argument("--backend", choices=("process", "ray"), default="process",
                   help="local process pool (default) or a Ray cluster (extra [ray])")
    p.add_argument("--address", default=None,
                   help="Ray cluster address (e.g. auto, ray://host:10001); default: a "
                        "local Ray with --workers CPUs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--env-id", choices=ENV_IDS, default=LATEST_ENV_ID,
                   help=f"the env the episodes run on (default {LATEST_ENV_ID}; episode "
                        "metrics are the same on every version, which differ in reward only)")
    p.add_argument("--resamples", type=_resamples, default=stats.N_RESAMPLES,
                   help=f"bootstrap resamples (default {stats.N_RESAMPLES})")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="sur-eval", description="Evaluate SUR policies (Table 3 metrics and more).")
    parser.add_argument("-v", "--verbose", action="store_true", help="log more")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="evaluate one policy on a scenario or a suite")
    run.add_argument("--policy", required=True,
                     help="baseline name, shipped agent, model file/folder, or module:Class")
    run.add_argument("--scenario", required=True,
                     help="suite name (paper, procedural-easy, ...), suite file, scenario "
                          "name or scenario file")
    run.add_argument("--episodes", type=_episodes, default=10,
                     help="episodes per scenario and seed group (default 10)")
    run.add_argument("--seed", type=_non_negative, default=None,
                     help="first episode seed (default: the suite's own, 90000 for the dev "
                          "set, else 0)")
    run.add_argument("--seeds", type=_seed_groups, default=1,
                     help="seed groups K: group g uses seeds SEED + 1000 g + 0..N-1 "
                          "(default 1)")
    run.add_argument("--out", type=Path, default=None, help="results JSON (sur-eval/1)")
    run.add_argument("--trajectories", choices=("none", "first", "all"), default="first",
                     help="trajectories kept in the file for figures (default: the first "
                          "episode of each scenario)")
    run.add_argument("--trust-model", action="store_true",
                     help="allow model files that unpickle code (SB3 .zip)")
    run.add_argument("--video", type=Path, default=None, metavar="DIR",
                     help="also write an animation of every episode into DIR")
    run.add_argument("--video-format", choices=("gif", "mp4"), default="gif",
                     help="gif (Pillow, default) or mp4 (needs ffmpeg)")
    run.add_argument("--video-frames", type=_frames, default=100,
                     help="at most this many frames per animation (default 100)")
    _add_backend_args(run)

    lb = sub.add_parser("leaderboard", help="every baseline and shipped agent on the "
                                            "standard suites")
    lb.add_argument("--full", action="store_true",
                    help="full protocol: 5 seed groups x 10 episodes, 2 per layout on the "
                         "procedural suites (default: reduced, 2 x 5, 1 per layout)")
    lb.add_argument("--seeds", type=_seed_groups, default=None,
                    help="override the seed groups")
    lb.add_argument("--episodes", type=_episodes, default=None,
                    help="override the episodes per seed group (on every suite)")
    lb.add_argument("--policies", type=_csv, default=None,
                    help="comma-separated subset (default: all baselines and agents)")
    lb.add_argument("--suites", type=_csv, default=None,
                    help="comma-separated suites (default: paper, table3-variants and "
                         "procedural-*)")
    lb.add_argument("--out-dir", type=Path, default=Path("reports"),
                    help="where leaderboard.{md,json,html} go (default reports/)")
    lb.add_argument("--from", dest="from_file", type=Path, default=None,
                    help="re-render the reports from an existing leaderboard.json")
    lb.add_argument("--no-figures", action="store_true", help="HTML without figures")
    _add_backend_args(lb)

    cmp_ = sub.add_parser("compare", help="differences B - A per metric with 95 %% CIs")
    cmp_.add_argument("a", type=Path, help="results file A (sur-eval/1)")
    cmp_.add_argument("b", type=Path, help="results file B (sur-eval/1)")
    cmp_.add_argument("--statistic", choices=("iqm", "mean"), default="iqm",
                      help="compare IQMs (default) or means; success always as rates")
    cmp_.add_argument("--json", action="store_true", help="print JSON instead of a table")
    cmp_.add_argument("--resamples", type=_resamples, default=stats.N_RESAMPLES)

    sub.add_parser("list", help="suites, scenarios, policies and agents")
    return parser


# ----- output helpers --------------------------------------------------------------------
def print_results_table(console: Console, results) -> None:
    """Per-scenario and overall aggregates of a results file."""
    t = Table(title=f"{results.policy} on {results.scenario}", title_justify="left")
    t.add_column("scenario")
    t.add_column("eps", justify="right")
    for c in tables.COLUMNS:
        t.add_column(tables.header(c), justify="right")
    rows = list(results.per_scenario.items())
    if len(rows) > 1:
        rows.append(("all scenarios", results.aggregate))
    for name, agg in rows:
        t.add_row(name, str(agg.episodes), *[tables.cell(agg, c) for c in tables.COLUMNS])
    console.print(t)
    console.print("cells: IQM [95 % bootstrap CI] (collisions: mean); success: % [95 % CI]; "
                  "a scenario's intervals resample its episodes (success: Wilson), 'all "
                  "scenarios' resamples scenarios, then episodes; length, time and max error "
                  "over successful episodes", style="dim")


# ----- commands --------------------------------------------------------------------------
def _check_backend(args: argparse.Namespace) -> None:
    if args.address and args.backend != "ray":
        raise UsageError("--address is for --backend ray")


def cmd_run(args: argparse.Namespace, console: Console) -> int:

    _check_backend(args)
    try:
        suite = resolve(args.scenario)
        if args.seed is None:
            args.seed = suite.episode_seed or 0
        load_policy(args.policy, trust=args.trust_model)  # fail fast on a bad name or file
        jobs = plan(args.policy, suite, args.episodes, args.seed, args.seeds,
                    args.trust_model, args.trajectories, min_jobs=args.workers,
                    env_id=args.env_id)
        # every output path is checked before the evaluation, not after it
        if args.out:
            check_output_file(args.out, "--out")
        if args.video:
            check_output_folder(args.video, "--video")
    except (SuiteError, PolicyError, ValueError) as e:
        raise UsageError(str(e)) from None
    start = time.perf_counter()
    results = list(execute(jobs, args.backend, args.workers, args.address,
                           not args.no_progress, desc=f"{args.policy} on {suite.name}"))
    wall = time.perf_counter() - start
    settings = {"policy": args.policy, "scenario": args.scenario, "episodes": args.episodes,
                "seed": args.seed, "seed_groups": args.seeds, "workers": args.workers,
                "backend": args.backend, "address": args.address,
                "trajectories": args.trajectories, "n_resamples": args.resamples,
                "env_id": args.env_id, "command": meta.command_line()}
    extra = {"ray": "ray"} if args.backend == "ray" else None
    out = assemble(args.policy, suite, results,
                   meta.collect(settings, wall_time_s=wall, extra_versions=extra),
                   args.resamples)
    print_results_table(console, out)
    n_eps = len(out.episodes)
    console.print(f"{n_eps} episodes in {wall:.1f} s ({args.workers} workers, "
                  f"{args.backend})", style="dim")
    if args.out:
        write_results(args.out, out)
        console.print(f"wrote {args.out}")
    if args.video:
        write_videos(args, out, console)
    return 0


def write_videos(args: argparse.Namespace, results, console: Console) -> None:
    """One animation per episode of ``results`` (re-run on a single env)."""

    suite = resolve(args.scenario)
    spec_of = dict(zip(suite.names, suite.specs))
    policy = load_policy(args.policy, trust=args.trust_model)
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in Path(args.policy).name)
    for ep in results.episodes:
        spec = spec_of.get(ep.scenario, ep.scenario)
        path = args.video / f"{safe}_{ep.scenario.replace('@', '-')}_seed{ep.seed}." \
                            f"{args.video_format}"
        m = record_episode(policy, spec, ep.seed, path, args.video_frames, args.video_format)
        if m["time_s"] != ep.time_s or m["success"] != ep.success:
            log.warning("the video episode of %s seed %d differs from the batched one "
                        "(time %.1f vs %.1f s): the policy is not deterministic per robot",
                        ep.scenario, ep.seed, m["time_s"], ep.time_s)
        console.print(f"wrote {path}")


def cmd_leaderboard(args: argparse.Namespace, console: Console) -> int:
    import dataclasses


    _check_backend(args)
    try:
        check_output_folder(args.out_dir, "--out-dir")
    except OutputPathError as e:
        raise UsageError(str(e)) from None
    if args.from_file:
        try:
            lb = read_leaderboard(args.from_file)
        except ResultsError as e:
            raise UsageError(str(e)) from None
    else:
        protocol = PROTOCOLS["full" if args.full else "reduced"]
        if args.seeds or args.episodes:
            # --episodes sets every suite's count, the many-layout suites' too
            protocol = dataclasses.replace(
                protocol, name=f"{protocol.name} (modified)",
                seed_groups=args.seeds or protocol.seed_groups,
                episodes=args.episodes or protocol.episodes,
                layout_episodes=None if args.episodes else protocol.layout_episodes)
        try:
            lb = run_leaderboard(protocol, args.policies, args.suites or STANDARD_SUITES,
                                 args.workers, args.backend, args.address,
                                 not args.no_progress, args.resamples,
                                 settings={"env_id": args.env_id}, env_id=args.env_id)
        except (SuiteError, PolicyError, ValueError) as e:
            raise UsageError(str(e)) from None
    paths = write_reports(lb, args.out_dir, figures=not args.no_figures)
    for suite in lb.suites:
        for r in lb.results:
            if r.scenario == suite:
                console.print(f"{suite:18s} {r.policy:10s} success "
                              f"{tables.cell(r.aggregate, 'success')} %")
    for p in paths.values():
        console.print(f"wrote {p}")
    if lb.meta.wall_time_s is not None:
        console.print(f"evaluation wall time {lb.meta.wall_time_s:.0f} s", style="dim")
    return 0


def cmd_compare(args: argparse.Namespace, console: Console) -> int:

    try:
        a, b = read_results(args.a), read_results(args.b)
        c = compare(a, b, args.statistic, args.resamples)
    except (ResultsError, ValueError) as e:
        raise UsageError(str(e)) from None
    if args.json:
        print(json.dumps(as_json(c), indent=1))
        return 0
    t = Table(title=f"B - A   A: {c.a_label}   B: {c.b_label}", title_justify="left")
    for col in ("metric", "stat", "A", "B", "B - A", "95 % CI", "verdict"):
        t.add_column(col, justify="left" if col in ("metric", "verdict") else "right")
    for row in as_table_rows(c):
        style = {"B better": "green", "B worse": "red"}.get(row[-1])
        t.add_row(*row, style=style)
    console.print(t)
    console.print(f"scenarios compared: {', '.join(c.scenarios)}", style="dim")
    for label, names in (("only in A", c.only_a), ("only in B", c.only_b)):
        if names:
            console.print(f"{label} (skipped): {', '.join(names)}", style="yellow")
    return 0


def cmd_list(args: argparse.Namespace, console: Console) -> int:

    for name in available_suites():
        s = load_suite(name)
        console.print(f"suite {name}: {len(s.names)} scenarios ({', '.join(s.names[:3])}"
                      f"{', ...' if len(s.names) > 3 else ''})")
    console.print(f"scenarios: {', '.join(SHIPPED_SCENARIOS)}; procedural-<level>@<seed> "
                  f"with level {', '.join(PROCEDURAL_LEVELS)}; or a scenario file")
    console.print(f"baselines: {', '.join(discover_baselines()) or '(none)'}")
    console.print(agents_status())
    return 0


COMMANDS = {"run": cmd_run, "leaderboard": cmd_leaderboard, "compare": cmd_compare,
            "list": cmd_list}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    console = Console() if sys.stdout.isatty() else Console(width=200)
    try:
        with sigterm_as_interrupt():  # kill unwinds like Ctrl-C: worker pools end
            return COMMANDS[args.command](args, console)
    except UsageError as e:
        print(f"sur-eval {args.command}: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("sur-eval: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BackendError as e:
        print(f"sur-eval {args.command}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
