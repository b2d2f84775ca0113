"""``sur-eval compare A.json B.json``: per-metric differences B - A with 95 % intervals.

Only the scenarios present in both files are compared (others are listed and skipped).
For each metric: the statistic (IQM by default, or the mean) of A and of B over those
scenarios and the percentile-bootstrap interval of the difference B - A, A and B
resampled independently, each scenario a stratum on both sides
(:func:`eval.stats.difference_ci`). Counts and flags (success, reached, collisions)
always compare means (rates). The verdict says whether the interval excludes 0, and
whether that is better or worse for B given the metric's direction.
"""

from __future__ import annotations

import dataclasses
import math

from eval import stats
from eval.aggregate import metric_strata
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


def compare(a: ResultsFile, b: ResultsFile, statistic: str = "iqm",
            n_resamples: int = stats.N_RESAMPLES) -> Comparison:
    if statistic not in stats.STATISTICS:
        raise ValueError(f"statistic must be one of {sorted(stats.STATISTICS)}")
    a_names, b_names = list(a.per_scenario), list(b.per_scenario)
    common = [n for n in a_names if n in b.per_scenario]
    if not common:
        raise ValueError(f"the two results files have no scenario in common (A: "
                         f"{', '.join(a_names)}; B: {', '.join(b_names)})")
    a_eps = [e for e in a.episodes if e.scenario in common]
    b_eps = [e for e in b.episodes if e.scenario in common]
    rows = []
    for metric in METRIC_SPECS:
        stat = statistic if METRIC_SPECS[metric].kind is float else "mean"
        sa, sb = metric_strata(a_eps, metric), metric_strata(b_eps, metric)
        diff, lo, hi = stats.difference_ci(sa, sb, stat, n_resamples=n_resamples)
        fn = stats.mean if stat == "mean" else stats.iqm
        va = fn([x for s in sa for x in s])
        vb = fn([x for s in sb for x in s])
        rows.append(MetricDiff(metric, stat, va, vb, diff, (lo, hi), _verdict(metric, lo, hi)))
    return Comparison(f"{a.policy} on {a.scenario}", f"{b.policy} on {b.scenario}", common,
                      [n for n in a_names if n not in common],
                      [n for n in b_names if n not in common], rows)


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
            "only_b": c.only_b,
            "metrics": {r.metric: {"statistic": r.statistic, "a": clean(r.a), "b": clean(r.b),
                                   "diff": clean(r.diff),
                                   "ci95": [clean(r.ci95[0]), clean(r.ci95[1])],
                                   "verdict": r.verdict} for r in c.rows}}
