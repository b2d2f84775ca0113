"""Re-draw the frozen procedural suites and the dev set, with the oracle as a filter.

    python -m eval.freeze procedural-hard        # eval/suites/procedural-hard.yaml
    python -m eval.freeze dev                    # eval/suites/dev.yaml

A suite ``procedural-<level>`` holds :data:`SUITE_LAYOUTS` layouts: candidate layout seeds
are drawn once, in order, from ``numpy.random.default_rng([DRAW_SEED, level index])`` in
:data:`SUITE_SEED_RANGE` (never the old suites' 1000-99999 nor the dev range). The dev set
takes the seeds of :data:`eval.suites.DEV_LAYOUT_SEEDS` in order, :data:`DEV_LAYOUTS` per
level, and runs with its own episode seeds (:data:`eval.suites.DEV_EPISODE_SEED` on). A
candidate is kept when its ideal avoidance trajectory exists
(:func:`sur_gym.ideal.ideal_path` complete, so its ideal-error metrics are defined) and
the privileged oracle (:mod:`baselines.oracle`) succeeds in every episode of
:data:`FILTER_EPISODE_SEEDS` (seeds no leaderboard or dev run uses): the layout is then
shown to be reliably solvable, and a layout that a controller knowing every obstacle's
motion cannot solve, or solves only sometimes, says little about a sensor-only one's
failure. The cost: the suites lean toward what the oracle finds reliable (the rejected
lists and the oracle's rate on unfiltered layouts, docs/evaluation.md, show how much).
Candidates drawn before the last kept one and not kept are written to the file's
``rejected`` list, so that the filter's effect can be read off the suite itself.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

from baselines.oracle import OraclePolicy
from eval.atomic import atomic_write
from eval.rollout import run_mixed
from eval.suites import DEV_EPISODE_SEED, DEV_LAYOUT_SEEDS, DEV_SUITE, SUITES_DIR
from sur_gym.ideal import ideal_path
from sur_gym.scenarios import PROCEDURAL_LEVELS, load_scenario

DRAW_SEED = 2027
SUITE_SEED_RANGE = (100_000, 500_000)
SUITE_LAYOUTS = 50
DEV_LAYOUTS = 50
FILTER_EPISODE_SEEDS = (80_000, 80_001, 80_002)
FILTER_MIN_SOLVED = 3  # of the filter's episodes the oracle must solve: all of them
BATCH_LAYOUTS = 64  # candidates the oracle runs at once (x the filter seeds)


def suite_candidates(level: str, count: int) -> list[int]:
    """The first ``count`` candidate layout seeds of suite ``procedural-<level>``, in draw
    order (a shuffle of the whole range: fewer candidates are a prefix of more)."""
    rng = np.random.default_rng([DRAW_SEED, list(PROCEDURAL_LEVELS).index(level)])
    low, high = SUITE_SEED_RANGE
    return [int(s) for s in rng.permutation(np.arange(low, high))[:count]]


def filter_layouts(level: str, candidates: Sequence[int], count: int,
                   episode_seeds: Sequence[int] = FILTER_EPISODE_SEEDS, progress: bool = True,
                   min_solved: int = FILTER_MIN_SOLVED) -> tuple[list[str], list[str]]:
    """(kept, rejected) layout names: the first ``count`` candidates (in order) that have
    an ideal trajectory and that the oracle solves in ``min_solved`` episodes of
    ``episode_seeds``, and the candidates before the last kept one that fail either."""
    oracle = OraclePolicy()
    kept: list[str] = []
    rejected: list[str] = []
    for start in range(0, len(candidates), BATCH_LAYOUTS):
        names = [f"procedural-{level}@{s}" for s in candidates[start:start + BATCH_LAYOUTS]]
        with warnings.catch_warnings():  # an incomplete ideal path warns: it is rejected
            warnings.simplefilter("ignore")
            defined = {n: ideal_path(load_scenario(n)).complete for n in names}
        rows = run_mixed(oracle, [(n, e) for n in names if defined[n] for e in episode_seeds],
                         max_batch=128, keep_trajectory=lambda k: False)
        solved = {n: 0 for n in names}
        for row in rows:
            solved[row["scenario"]] += bool(row["metrics"]["success"])
        for name in names:
            if len(kept) == count:
                break
            (kept if defined[name] and solved[name] >= min_solved else rejected).append(name)
        if progress:
            print(f"{level}: {len(kept)} kept, {len(rejected)} rejected", file=sys.stderr)
        if len(kept) == count:
            return kept, rejected
    raise RuntimeError(f"only {len(kept)} of {count} {level} layouts passed the oracle; "
                       f"draw more candidates")


def suite_text(name: str, header: str, description: str, scenarios: Sequence[str],
               rejected: Sequence[str], episode_seed: int | None = None) -> str:
    """A ``sur-suite/1`` file: a comment header, then the fields."""
    data: dict = {"schema": "sur-suite/1", "name": name, "description": description}
    if episode_seed is not None:
        data["episode_seed"] = episode_seed
    data["scenarios"] = list(scenarios)
    data["rejected"] = list(rejected)
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    return comment + yaml.safe_dump(data, sort_keys=False, width=86)


def suite_header(level: str) -> str:
    """The comment at the top of a frozen suite file: how it was drawn."""
    return textwrap.fill(
        f"Held-out procedural layouts, frozen by their seeds (python -m eval.freeze "
        f"procedural-{level}): candidates from numpy.random.default_rng([{DRAW_SEED}, "
        f"{list(PROCEDURAL_LEVELS).index(level)}]) in {SUITE_SEED_RANGE[0]}-"
        f"{SUITE_SEED_RANGE[1] - 1}, kept when the ideal path exists and the oracle solves "
        f"all of the episode seeds {', '.join(map(str, FILTER_EPISODE_SEEDS))}. Never used "
        f"to tune a baseline or to select an agent: that is the dev set's job.", 86,
        break_on_hyphens=False)


def dev_header() -> str:
    return textwrap.fill(
        f"The dev set: tune and select models here, never on a leaderboard suite (python -m "
        f"eval.freeze dev): layout seeds {DEV_LAYOUT_SEEDS[0]}-{DEV_LAYOUT_SEEDS[-1]} in "
        f"order, the first {DEV_LAYOUTS} per level that have an ideal path and that the "
        f"oracle solves in all of the episode seeds "
        f"{', '.join(map(str, FILTER_EPISODE_SEEDS))}; runs use episode seeds from "
        f"{DEV_EPISODE_SEED}.", 86, break_on_hyphens=False)


def freeze_suite(level: str) -> str:
    kept, rejected = filter_layouts(level, suite_candidates(level, 4 * SUITE_LAYOUTS),
                                    SUITE_LAYOUTS)
    description = (f"{SUITE_LAYOUTS} frozen layouts of the '{level}' procedural generator "
                   f"that the privileged oracle solves (docs/scenarios.md, Procedural "
                   f"scenarios; docs/evaluation.md, Suites).")
    return suite_text(f"procedural-{level}", suite_header(level), description, kept,
                      rejected)


def freeze_dev() -> str:
    kept, rejected = [], []
    for level in PROCEDURAL_LEVELS:
        k, r = filter_layouts(level, list(DEV_LAYOUT_SEEDS), DEV_LAYOUTS)
        kept += k
        rejected += r
    description = (f"Dev set for tuning and model selection: {DEV_LAYOUTS} layouts per "
                   f"procedural level, layout seeds {DEV_LAYOUT_SEEDS[0]}-"
                   f"{DEV_LAYOUT_SEEDS[-1]}, episode seeds from {DEV_EPISODE_SEED}; shares "
                   f"no layout and no seed with the leaderboard's suites.")
    return suite_text(DEV_SUITE, dev_header(), description, kept, rejected, DEV_EPISODE_SEED)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m eval.freeze", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("suite", choices=[*(f"procedural-{lv}" for lv in PROCEDURAL_LEVELS),
                                          DEV_SUITE])
    parser.add_argument("--out", type=Path, default=None,
                        help="where to write (default eval/suites/<suite>.yaml)")
    args = parser.parse_args(argv)
    text = (freeze_dev() if args.suite == DEV_SUITE
            else freeze_suite(args.suite.removeprefix("procedural-")))
    out = args.out or SUITES_DIR / f"{args.suite}.yaml"
    atomic_write(out, text)
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
