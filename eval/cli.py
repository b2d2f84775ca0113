"""``sur-eval``: evaluate policies, build the leaderboard, compare results files.

    sur-eval run --policy NAME_OR_PATH --scenario NAME_OR_PATH --episodes N --seed S \\
                 [--seeds K] --out FILE.json [--json] [--workers N] [--backend local|ray] \\
                 [--address ADDR] [--video DIR]
    sur-eval leaderboard [--full] [--out-dir reports] [--policies a,b] [--suites s,t]
    sur-eval leaderboard --from reports/leaderboard.json     # re-render only
    sur-eval compare A.json B.json [--statistic iqm|mean] [--json]
    sur-eval plot A.json [B.json ...] --out FIG.png [--scenario NAME]
    sur-eval list                                            # suites, scenarios, policies

Runnable as ``python -m eval.cli``. Exit status: 0 on success, 2 on bad input (unknown
policy or scenario, malformed file), 1 on a failure while running, 130 interrupted. See
``docs/evaluation.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from eval import meta, plots, stats, tables
from eval.atomic import atomic_open
from eval.backends import BackendError, auto_workers, execute, ray_session, usable_cores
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
    check_output_file,
    check_output_folder,
    sigterm_as_interrupt,
)
from eval.compare import as_json, as_table_rows, compare
from eval.evaluate import assemble, plan
from eval.leaderboard import PROTOCOLS, run_leaderboard
from eval.report import write_reports
from eval.results import (
    ResultsError,
    dumps,
    read_leaderboard,
    read_results,
    write_results,
)
from eval.suites import STANDARD_SUITES, SuiteError, available_suites, load_suite, resolve
from eval.video import VIDEO_FORMATS, VideoError, record_episode
from policies import PolicyError, agents_status, discover_baselines, known_names, load_policy
from sur_gym.registration import ENV_IDS, LATEST_ENV_ID
from sur_gym.scenarios import (
    MULTI_LEVELS,
    PROCEDURAL_LEVELS,
    SHIPPED_MULTI_SCENARIOS,
    SHIPPED_SCENARIOS,
    ScenarioError,
)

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


def _add_backend_args(p: argparse.ArgumentParser, jobs: str) -> None:
    p.add_argument("--workers", type=_workers, default=None,
                   help=f"{jobs} in parallel (1 runs in this process); default: 1 for a "
                        "small run, where starting workers would cost more than it saves, "
                        "else this machine's cores (with --address: the cluster's CPUs)")
    p.add_argument("--backend", type=backend_arg, default="local", metavar=BACKEND_METAVAR,
                   help=BACKEND_HELP)
    p.add_argument("--address", default=None, help=ADDRESS_HELP)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--env-id", choices=ENV_IDS, default=LATEST_ENV_ID,
                   help="the env the episodes run on (episode metrics are the same on "
                        "every version, which differ in reward only)")
    p.add_argument("--resamples", type=_resamples, default=stats.N_RESAMPLES,
                   help="bootstrap resamples")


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
                     help="episodes per scenario and seed group")
    run.add_argument("--seed", type=_non_negative, default=None,
                     help="first episode seed (None: the suite's own, 90000 for the "
                          "dev set, else 0)")
    run.add_argument("--seeds", type=_seed_groups, default=1,
                     help="seed groups K: group g uses seeds SEED + 1000 g + 0..N-1")
    run.add_argument("--out", type=Path, default=None, help="results JSON (sur-eval/1)")
    run.add_argument("--json", action="store_true",
                     help="write the results JSON to stdout, and nothing else (tables and "
                          "messages go to stderr)")
    run.add_argument("--trajectories", choices=("none", "first", "all"), default="first",
                     help="trajectories kept in the file for figures (first: the first "
                          "episode of each scenario)")
    run.add_argument("--trust-model", action="store_true",
                     help="allow model files that unpickle code (SB3 .zip)")
    run.add_argument("--video", type=Path, default=None, metavar="DIR",
                     help="also write an animation of every episode into DIR")
    run.add_argument("--video-format", choices=VIDEO_FORMATS, default="gif",
                     help="gif (Pillow) or mp4 (H.264 through imageio-ffmpeg's ffmpeg)")
    run.add_argument("--video-frames", type=_frames, default=100,
                     help="at most this many frames per animation")
    _add_backend_args(run, "jobs")

    lb = sub.add_parser("leaderboard", help="every baseline and shipped agent on the "
                                            "standard suites")
    lb.add_argument("--full", action="store_true",
                    help="full protocol: 5 seed groups x 10 episodes, 2 per layout on the "
                         "procedural suites (else reduced, 2 x 5, 1 per layout)")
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
                    help="where leaderboard.{md,json,html} go")
    lb.add_argument("--from", dest="from_file", type=Path, default=None,
                    help="re-render the reports from an existing leaderboard.json")
    lb.add_argument("--no-figures", action="store_true", help="HTML without figures")
    _add_backend_args(lb, "jobs")

    cmp_ = sub.add_parser("compare", help="differences B - A per metric with 95 %% CIs")
    cmp_.add_argument("a", type=Path, help="results file A (sur-eval/1)")
    cmp_.add_argument("b", type=Path, help="results file B (sur-eval/1)")
    cmp_.add_argument("--statistic", choices=("iqm", "mean"), default="iqm",
                      help="compare IQMs or means; success always as rates")
    cmp_.add_argument("--json", action="store_true", help="print JSON instead of a table")
    cmp_.add_argument("--resamples", type=_resamples, default=stats.N_RESAMPLES,
                      help="bootstrap resamples")

    plot = sub.add_parser("plot", help="trajectories (3-D, top and side views) and path "
                                       "error over time of several results files, overlaid")
    plot.add_argument("results", type=Path, nargs="+", metavar="RESULTS.json",
                      help="results files (sur-eval/1) with recorded trajectories")
    plot.add_argument("--out", type=Path, required=True, metavar="FIG.png",
                      help="the figure (PNG)")
    plot.add_argument("--scenario", default=None,
                      help="the scenario drawn (default: the first one recorded in every "
                           "file)")
    plot.add_argument("--dpi", type=at_least(20, 600), default=100, help="PNG resolution")

    sub.add_parser("list", help="suites, scenarios, policies and agents")
    return parser


# ----- output helpers --------------------------------------------------------------------
_COLUMN_EXTRA = 3  # a rich column's padding and its border


def results_tables(results, width: int) -> list[Table]:
    """Per-scenario and overall aggregates of a results file, one row per metric and one
    column per scenario (each cell its value over its interval), split into as many
    tables as it takes to fit ``width`` characters: no header or interval is cut."""
    columns = list(results.per_scenario.items())
    if len(columns) > 1:
        columns.append(("all", results.aggregate))
    labels = ["episodes", *[tables.header(c) for c in tables.COLUMNS]]
    cells = {name: [str(agg.episodes), *["\n".join(p for p in tables.cell_parts(agg, c) if p)
                                         for c in tables.COLUMNS]]
             for name, agg in columns}

    def col_width(name: str) -> int:
        return max(len(line) for text in [name, *cells[name]] for line in text.split("\n"))

    room = width - (max(map(len, labels)) + _COLUMN_EXTRA + 1)
    groups: list[list[str]] = [[]]
    used = 0
    for name, _ in columns:
        need = col_width(name) + _COLUMN_EXTRA
        if groups[-1] and used + need > room:
            groups.append([])
            used = 0
        groups[-1].append(name)
        used += need
    out = []
    for k, names in enumerate(groups):
        title = f"{results.policy} on {results.scenario}"
        if len(groups) > 1:
            title += f" ({k + 1}/{len(groups)})"
        t = Table(title=title, title_justify="left")
        t.add_column("metric", no_wrap=True)
        for name in names:
            t.add_column(name, justify="right", no_wrap=True)
        for i, label in enumerate(labels):
            t.add_row(label, *[cells[name][i] for name in names])
        out.append(t)
    return out


def print_results_table(console: Console, results) -> None:
    """Per-scenario and overall aggregates of a results file (:func:`results_tables`)."""
    for t in results_tables(results, console.width):
        console.print(t)
    console.print("cells: IQM over [95 % CI] (collisions: mean); success: % [95 % CI: "
                  "Wilson within a scenario; over several (all), scenarios then episodes "
                  "resampled]; length, time and max error over successful episodes",
                  style="dim")


# ----- commands --------------------------------------------------------------------------
def _check_backend(args: argparse.Namespace) -> None:
    if args.address and args.backend != "ray":
        raise UsageError("--address is for --backend ray")


def driver_side(spec: str) -> str:
    """A ``--policy`` that names a file or folder, as an absolute path: the workers (Ray's
    above all) run in other folders. Names and import specs are left as they are."""
    if spec not in known_names() and Path(spec).exists():
        return str(Path(spec).resolve())
    return spec


@contextlib.contextmanager
def backend_session(args: argparse.Namespace):
    """With ``--backend ray --address``: the cluster, joined once for the whole command,
    and its CPU count (the default ``--workers``); otherwise nothing (yields None)."""
    if args.backend != "ray" or not args.address:
        yield None
        return
    with ray_session(1, args.address) as ray:
        yield max(1, int(ray.cluster_resources().get("CPU", 1)))


def cmd_run(args: argparse.Namespace, console: Console) -> int:
    _check_backend(args)
    with backend_session(args) as cluster_cpus:
        return _run(args, console, cluster_cpus)


def _run(args: argparse.Namespace, console: Console, cluster_cpus: int | None) -> int:
    policy_spec = driver_side(args.policy)
    try:
        suite = resolve(args.scenario)
        if args.seed is None:
            args.seed = suite.episode_seed or 0
        load_policy(policy_spec, trust=args.trust_model)  # fail fast on a bad name or file

        def jobs_for(workers: int):
            return plan(policy_spec, suite, args.episodes, args.seed, args.seeds,
                        args.trust_model, args.trajectories, min_jobs=workers,
                        env_id=args.env_id)

        workers = args.workers or cluster_cpus
        if workers is None:  # as many as the work is worth (eval.backends.auto_workers)
            workers = auto_workers(sum(job.cost for job in jobs_for(1)))
        jobs = jobs_for(workers)
        # every output path is checked before the evaluation, not after it
        if args.out:
            check_output_file(args.out, "--out")
        if args.video:
            check_output_folder(args.video, "--video")
    except (SuiteError, PolicyError, ValueError) as e:
        raise UsageError(str(e)) from None
    start = time.perf_counter()
    results = list(execute(jobs, args.backend, workers, args.address,
                           not args.no_progress, desc=f"{args.policy} on {suite.name}"))
    wall = time.perf_counter() - start
    settings = {"policy": args.policy, "scenario": args.scenario, "episodes": args.episodes,
                "seed": args.seed, "seed_groups": args.seeds, "workers": workers,
                "backend": args.backend, "address": args.address,
                "trajectories": args.trajectories, "n_resamples": args.resamples,
                "env_id": args.env_id, "command": meta.command_line()}
    extra = {"ray": "ray"} if args.backend == "ray" else None
    out = assemble(args.policy, suite, results,
                   meta.collect(settings, wall_time_s=wall, extra_versions=extra),
                   args.resamples)
    print_results_table(console, out)
    n_eps = len(out.episodes)
    console.print(f"{n_eps} episodes in {wall:.1f} s ({workers} "
                  f"worker{'s' if workers > 1 else ''}, {args.backend})", style="dim")
    if args.out:
        write_results(args.out, out)
        console.print(f"wrote {args.out}")
    if args.json:
        sys.stdout.write(dumps(out))
        sys.stdout.flush()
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
        try:
            m = record_episode(policy, spec, ep.seed, path, args.video_frames,
                               args.video_format)
        except VideoError as e:
            raise UsageError(str(e)) from None
        if m["time_s"] != ep.time_s or m["success"] != ep.success:
            log.warning("the video episode of %s seed %d differs from the batched one "
                        "(time %.1f vs %.1f s): the policy is not deterministic per robot",
                        ep.scenario, ep.seed, m["time_s"], ep.time_s)
        console.print(f"wrote {path}")


def cmd_leaderboard(args: argparse.Namespace, console: Console) -> int:
    _check_backend(args)
    with backend_session(args) as cluster_cpus:
        return _leaderboard(args, console, cluster_cpus)


def _leaderboard(args: argparse.Namespace, console: Console, cluster_cpus: int | None) -> int:
    import dataclasses

    # the leaderboard is never a small run: every core (or the cluster's CPUs)
    workers = args.workers or cluster_cpus or usable_cores()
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
                                 workers, args.backend, args.address,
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
    t = Table(title=f"B - A   A: {c.a_label}   B: {c.b_label}", title_justify="left",
              show_edge=False)  # 100 columns hold it whole
    for col in ("metric", "stat", "A", "B", "B - A", "95 % CI", "verdict"):
        t.add_column(col, justify="left" if col in ("metric", "verdict") else "right",
                     no_wrap=True)
    for row in as_table_rows(c):
        style = {"B better": "green", "B worse": "red"}.get(row[-1])
        t.add_row(*row, style=style)
    console.print(t)
    console.print(f"scenarios compared: {', '.join(c.scenarios)}", style="dim")
    for label, names in (("only in A", c.only_a), ("only in B", c.only_b)):
        if names:
            console.print(f"{label} (skipped): {', '.join(names)}", style="yellow")
    return 0


def cmd_plot(args: argparse.Namespace, console: Console) -> int:
    try:
        check_output_file(args.out, "--out")
        loaded = plots.labelled([(str(p), read_results(p)) for p in args.results])
        fig, scenario = plots.results_figure(loaded, args.scenario)
    except (ResultsError, OutputPathError, plots.PlotError, ScenarioError) as e:
        raise UsageError(str(e)) from None
    with atomic_open(args.out, "wb") as f:  # no half-written figure
        f.write(plots.png_bytes(fig, dpi=args.dpi))
    console.print(f"wrote {args.out} ({scenario}: {', '.join(loaded)})")
    return 0


def cmd_list(args: argparse.Namespace, console: Console) -> int:
    for name in available_suites():
        s = load_suite(name)
        console.print(f"suite {name}: {len(s.names)} scenarios ({', '.join(s.names[:3])}"
                      f"{', ...' if len(s.names) > 3 else ''})")
    console.print(f"scenarios: {', '.join(SHIPPED_SCENARIOS)}; procedural-<level>@<seed> "
                  f"with level {', '.join(PROCEDURAL_LEVELS)}; or a scenario file")
    console.print(f"multi-robot scenarios (the PettingZoo env, docs/multi.md; not for "
                  f"sur-eval run): {', '.join(SHIPPED_MULTI_SCENARIOS)}; "
                  f"procedural-multi[<robots>]-<level>[@<seed>] with level "
                  f"{', '.join(MULTI_LEVELS)}")
    console.print(f"baselines: {', '.join(discover_baselines()) or '(none)'}")
    console.print(agents_status())
    return 0


COMMANDS = {"run": cmd_run, "leaderboard": cmd_leaderboard, "compare": cmd_compare,
            "plot": cmd_plot, "list": cmd_list}


def main(argv: list[str] | None = None) -> int:
    # before parsing: --backend's deprecated alias warns while it is parsed
    logging.basicConfig(level=logging.INFO if argv_verbose(argv) else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    args = build_parser().parse_args(argv)
    # --json: stdout holds the results alone; the width: COLUMNS, else the terminal's,
    # else (a pipe) wide enough for one table
    to_stderr = bool(getattr(args, "json", False))
    stream = sys.stderr if to_stderr else sys.stdout
    wide = not stream.isatty() and "COLUMNS" not in os.environ
    console = Console(stderr=to_stderr, width=200 if wide else None)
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


def argv_verbose(argv: list[str] | None) -> bool:
    return any(a in ("-v", "--verbose") for a in (sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
