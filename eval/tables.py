"""The columns of every results table (console, Markdown, HTML), defined once.

A cell shows the IQM and its 95 % bootstrap interval in the report unit of the metric
(:data:`eval.metrics.METRIC_SPECS`: lengths in cm); counts and flags (``collisions``)
show the mean (a rate) and its interval instead, since the IQM of 0/1 values hides any
minority; the rates (:data:`eval.metrics.RATE_METRICS`: success and on path) are
percentages with their intervals (Wilson within a scenario); a metric a file does not
hold (written before it existed) shows "–". ``best_cells`` marks
the best IQM of a column (ties included) so that a table says plainly who wins.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from eval.metrics import METRIC_SPECS, RATE_METRICS, aggregate_keys

# Table 3 first (Length, Time, Max error), then safety, tracking and effort
COLUMNS = ("success", "on_path", "path_length_m", "time_s", "max_error_m", "collisions",
           "min_clearance_m", "max_tracking_error_m", "control_effort", "chattering")
DIGITS = {"cm": 1, "s": 1, "": 3}


def header(name: str) -> str:
    """Column title with its unit, e.g. ``Length (cm)``; a rate is in %, ``Success (%)``."""
    spec = METRIC_SPECS[name]
    if name in RATE_METRICS:
        return f"{spec.label} (%)"
    return f"{spec.label} ({spec.report_unit})" if spec.report_unit else spec.label


def _num(v: float | None, digits: int) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def scaled(name: str, value: float | None) -> float | None:
    """``value`` of metric ``name`` in its report unit (rates in %)."""
    if value is None:
        return None
    return value * (100.0 if name in RATE_METRICS else METRIC_SPECS[name].report_scale)


def format_value(name: str, value: float | None) -> str:
    digits = 0 if name in RATE_METRICS else DIGITS.get(METRIC_SPECS[name].report_unit, 3)
    return _num(scaled(name, value), digits)


def headline(name: str) -> str:
    """The statistic a table shows for metric ``name``: "iqm" for continuous metrics,
    "mean" for counts and flags."""
    return "iqm" if METRIC_SPECS[name].kind is float else "mean"


def point_and_ci(agg, name: str, statistic: str | None = None
                 ) -> tuple[float | None, tuple[float | None, float | None]]:
    """The headline value of metric ``name`` in an Aggregate and its 95 % interval
    (``statistic`` "iqm" or "mean" instead of the headline); None where the aggregate
    lacks the metric (a file written before it existed)."""
    if name in RATE_METRICS:
        rate, ci = (getattr(agg, key) for key in aggregate_keys(name))
        return (None, (None, None)) if rate is None else (rate, ci)
    summary = getattr(agg, name)
    if summary is None:
        return None, (None, None)
    if (statistic or headline(name)) == "iqm":
        return summary.iqm, summary.ci95
    return summary.mean, summary.mean_ci95


def cell_parts(agg, name: str, statistic: str | None = None) -> tuple[str, str]:
    """(point value, "[lo, hi]") strings of one aggregate cell (the headline statistic,
    or ``statistic``)."""
    point, (lo, hi) = point_and_ci(agg, name, statistic)
    if point is None:
        return "–", ""
    ci = "" if lo is None else f"[{format_value(name, lo)}, {format_value(name, hi)}]"
    return format_value(name, point), ci


def cell(agg, name: str) -> str:
    point, ci = cell_parts(agg, name)
    return f"{point} {ci}".strip()


def point(agg, name: str) -> float | None:
    """The number a cell ranks by (its headline value)."""
    return point_and_ci(agg, name)[0]


def best_cells(aggs: Sequence, name: str, summary: bool = False) -> set[int]:
    """Indices of ``aggs`` with the best point value in column ``name``. In a ``summary``
    over several scenarios the metrics aggregated over successes are not ranked: each
    policy's successes come from a different mix of scenarios."""
    if summary and METRIC_SPECS[name].over == "success":
        return set()
    better = METRIC_SPECS[name].better
    vals = [point(a, name) for a in aggs]
    finite = [v for v in vals if v is not None and math.isfinite(v)]
    if not finite or better not in ("higher", "lower") or len(aggs) < 2:
        return set()
    best = max(finite) if better == "higher" else min(finite)
    return {i for i, v in enumerate(vals) if v is not None and abs(v - best) <= 1e-12}


def protocol_summary(protocol: dict) -> str:
    """"<name> protocol: G seed groups x E episodes per scenario (episode seeds a..b, ...)",
    and the many-layout suites' own count if they have one; shared by the single- and
    multi-robot sections."""
    p = protocol

    def seeds(episodes: int) -> str:
        return ", ".join(f"{s}..{s + episodes - 1}" if episodes > 1 else f"{s}"
                         for s in p.get("group_seeds", []))

    text = (f"{p.get('name', '?')} protocol: {p['seed_groups']} seed groups x "
            f"{p['episodes']} episodes per scenario (episode seeds {seeds(p['episodes'])})")
    own = {suite: n for suite, n in p.get("episodes_per_suite", {}).items()
           if n != p["episodes"]}
    for n in sorted(set(own.values())):
        names = ", ".join(f"`{suite}`" for suite, m in own.items() if m == n)
        text += (f"; {p['seed_groups']} x {n} episode{'s' if n > 1 else ''} per layout on "
                 f"{names} (seeds {seeds(n)})")
    return text


def beat_verdict(agent, baseline) -> str:
    """How an agent's success compares with the best baseline's (aggregates with
    ``success_rate`` and ``success_ci95``): "beats" only when its interval lies above."""
    a_lo, a_hi = agent.success_ci95
    b_lo, b_hi = baseline.success_ci95
    if agent.success_rate > baseline.success_rate and a_lo > b_hi:
        return "beats"
    if a_hi < b_lo:
        return "does not beat (worse than)"
    return "does not clearly beat (intervals overlap)"
