"""``sur-eval compare A.json B.json``: paired per-metric differences B - A with 95 % intervals.

The two files are compared on the episodes they share: the same scenario and the same
seed (scenarios in only one file are listed and skipped, as are episodes whose seed the
other file lacks). For each metric: the statistic (IQM by default, or the mean) of A and
of B over those episodes, their difference B - A, and a paired two-stage percentile
bootstrap interval of it (:meth:`eval.stats.Bootstrap.difference_interval`): each resample
draws the scenarios with replacement, the same draw for both sides, then within each drawn
scenario the seeds with replacement, again the same for both sides, and takes the
difference of the two statistics. So a policy that is better on some scenarios and worse
on others gets an interval that shows it, and with one scenario this is the paired
bootstrap of its episodes. Counts and flags (success, on_path, reached, collisions) always
compare means (rates). Metrics aggregated over successes (length, time, maximum error) take each
side's statistic over that side's successful episodes among the drawn pairs. The verdict
says whether the interval excludes 0, and whether that is better or worse for B given the
metric's direction.
"""

from __future__ import annotations

import dataclasses
import math

from eval import stats
from eval.aggregate import by_scenario, metric_values
from eval.metrics import METRIC_SPECS
from eval.results import ResultsFile
from eval.tables import format_value, header


@dataclasses.dataclass(frozen=True)
class MetricDiff:
    metric: str
    statistic: str
    a: float
    b: float
    diff: float
    ci95: tuple[float, float]
    verdict: str  # "B better", "B worse", "different", "no clear difference", "n/a"


@dataclasses.dataclass(frozen=True)
class Comparison:
    a_label: str
    b_label: str
    scenarios: list[str]
    only_a: list[str]
    only_b: list[str]
    rows: list[MetricDiff]
    pairs: int = 0  # episodes compared (same scenario and seed on both sides)
    unpaired_a: int = 0  # episodes of the common scenarios whose seed B lacks
    unpaired_b: int = 0


def _verdict(metric: str, lo: float, hi: float) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "n/a"
    if lo <= 0.0 <= hi:
        return "no clear difference"
    better = METRIC_SPECS[metric].better
    if better not in ("higher", "lower"):
        return "different"
    up = lo > 0.0
    return "B better" if up == (better == "higher") else "B worse"


def paired_episodes(a: ResultsFile, b: ResultsFile, scenarios: list[str]
                    ) -> tuple[list[list], list[list]]:
    """Per common scenario, A's and B's episodes with the same seeds, in A's order."""
    a_groups, b_groups = by_scenario(a.episodes), by_scenario(b.episodes)
    a_out, b_out = [], []
    for name in scenarios:
        b_by_seed = {e.seed: e for e in b_groups[name]}
        a_eps = [e for e in a_groups[name] if e.seed in b_by_seed]
        if a_eps:
            a_out.append(a_eps)
            b_out.append([b_by_seed[e.seed] for e in a_eps])
    return a_out, b_out


def _repeated_episode(results: ResultsFile) -> tuple[str, int] | None:
    seen: set[tuple[str, int]] = set()
    for e in results.episodes:
        key = (e.scenario, e.seed)
        if key in seen:
            return key
        seen.add(key)
    return None


def compare(a: ResultsFile, b: ResultsFile, statistic: str = "iqm",
            n_resamples: int = stats.N_RESAMPLES) -> Comparison:
    if statistic not in stats.STATISTICS:
        raise ValueError(f"statistic must be one of {sorted(stats.STATISTICS)}")
    for label, results in (("A", a), ("B", b)):
        twice = _repeated_episode(results)
        if twice is not None:  # pairing by (scenario, seed) would drop one silently
            raise ValueError(f"results file {label} ({results.policy} on {results.scenario}) "
                             f"has the episode (scenario {twice[0]!r}, seed {twice[1]}) "
                             f"more than once: its episodes cannot be paired")
    a_names, b_names = list(a.per_scenario), list(b.per_scenario)
    common = [n for n in a_names if n in b.per_scenario]
    if not common:
        raise ValueError(f"the two results files have no scenario in common (A: "
                         f"{', '.join(a_names)}; B: {', '.join(b_names)})")
    a_groups, b_groups = paired_episodes(a, b, common)
    if not a_groups:
        raise ValueError(f"the two results files share scenarios ({', '.join(common)}) but "
                         f"no seed: run both with the same --seed, --seeds and --episodes")
    a_eps = [e for g in a_groups for e in g]
    b_eps = [e for g in b_groups for e in g]
    boot = stats.Bootstrap([len(g) for g in a_groups], n_resamples)
    rows = []
    for metric in METRIC_SPECS:
        stat = statistic if METRIC_SPECS[metric].kind is float else "mean"
        fn = stats.STATISTICS[stat]
        av, bv = metric_values(a_eps, metric), metric_values(b_eps, metric)
        va, vb = fn(av), fn(bv)
        lo, hi = boot.difference_interval(av, bv, stat)
        rows.append(MetricDiff(metric, stat, va, vb, vb - va, (lo, hi),
                               _verdict(metric, lo, hi)))
    in_common = sum(len(g) for name, g in by_scenario(a.episodes).items() if name in common)
    b_in_common = sum(len(g) for name, g in by_scenario(b.episodes).items() if name in common)
    return Comparison(f"{a.policy} on {a.scenario}", f"{b.policy} on {b.scenario}", common,
                      [n for n in a_names if n not in common],
                      [n for n in b_names if n not in common], rows, pairs=len(a_eps),
                      unpaired_a=in_common - len(a_eps), unpaired_b=b_in_common - len(b_eps))


def _fmt(metric: str, v: float) -> str:
    return format_value(metric, None if not math.isfinite(v) else v)


def as_table_rows(c: Comparison) -> list[list[str]]:
    """Rows of strings: metric, statistic, A, B, B - A, 95 % CI, verdict."""
    out = []
    for r in c.rows:
        lo, hi = r.ci95
        ci = "–" if not math.isfinite(lo) else f"[{_fmt(r.metric, lo)}, {_fmt(r.metric, hi)}]"
        out.append([header(r.metric), r.statistic, _fmt(r.metric, r.a), _fmt(r.metric, r.b),
                    _fmt(r.metric, r.diff), ci, r.verdict])
    return out


def as_json(c: Comparison) -> dict:
    def clean(v: float) -> float | None:
        return v if math.isfinite(v) else None

    return {"a": c.a_label, "b": c.b_label, "scenarios": c.scenarios, "only_a": c.only_a,
            "only_b": c.only_b, "pairs": c.pairs, "unpaired_a": c.unpaired_a,
            "unpaired_b": c.unpaired_b,
            "metrics": {r.metric: {"statistic": r.statistic, "a": clean(r.a), "b": clean(r.b),
                                   "diff": clean(r.diff),
                                   "ci95": [clean(r.ci95[0]), clean(r.ci95[1])],
                                   "verdict": r.verdict} for r in c.rows}}
