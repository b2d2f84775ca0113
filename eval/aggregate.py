"""Aggregates of episode metrics: over one scenario, and over a suite (two-stage bootstrap).

Every metric of :data:`eval.metrics.METRIC_SPECS` except the rates
(:data:`eval.metrics.RATE_METRICS`: ``success`` and ``on_path``) gets a
:class:`eval.results.MetricSummary` (mean, IQM, 95 % bootstrap intervals of both, n); a
rate gives ``<name>_rate`` and its interval ``<name>_ci95`` (:meth:`eval.stats.Bootstrap.
rate_interval`: Wilson within one scenario, scenario-resampled over several), None for
both where an episode lacks the flag (a file written before it existed). Metrics
marked ``over="success"`` (the Table 3 metrics: length, time and maximum error) use only
the successful episodes. Over several scenarios the intervals resample the scenarios,
then the episodes within each (:class:`eval.stats.Bootstrap`); one draw of resamples
serves every metric of an aggregate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from eval import stats
from eval.metrics import METRIC_SPECS, RATE_METRICS
from eval.results import Aggregate, MetricSummary


def _value(episode: Any, name: str) -> float:
    # absent: a metric added after the episode was written (eval.results.ADDED_METRICS)
    v = episode.get(name) if isinstance(episode, Mapping) else getattr(episode, name, None)
    return np.nan if v is None else float(v)


def by_scenario(episodes: Sequence[Any]) -> dict[str, list[Any]]:
    """Episodes grouped by scenario name, in the order scenarios first appear."""
    groups: dict[str, list[Any]] = {}
    for ep in episodes:
        name = ep["scenario"] if isinstance(ep, Mapping) else ep.scenario
        groups.setdefault(name, []).append(ep)
    return groups


def metric_values(episodes: Sequence[Any], name: str) -> np.ndarray:
    """Metric ``name`` of every episode [n]; NaN where it is undefined, and for the
    unsuccessful episodes of a metric aggregated over successes."""
    values = np.array([_value(e, name) for e in episodes], dtype=float)
    if METRIC_SPECS[name].over == "success":
        values[[not _value(e, "success") > 0 for e in episodes]] = np.nan
    return values


def metric_groups(episodes: Sequence[Any], name: str) -> list[np.ndarray]:
    """:func:`metric_values` per scenario."""
    return [metric_values(eps, name) for eps in by_scenario(episodes).values()]


def summarise(values: np.ndarray, boot: stats.Bootstrap) -> MetricSummary:
    """MetricSummary of ``values`` (flat, in the order of ``boot``'s groups)."""
    finite = values[np.isfinite(values)]
    return MetricSummary(mean=stats.mean(finite), iqm=stats.iqm(finite),
                         ci95=boot.interval(values, "iqm"),
                         mean_ci95=boot.interval(values, "mean"), n=int(finite.size))


def aggregate(episodes: Sequence[Any], n_resamples: int = stats.N_RESAMPLES) -> Aggregate:
    """Aggregate of episodes (dicts or :class:`eval.results.Episode`) of one or several
    scenarios."""
    groups = list(by_scenario(episodes).values())
    ordered = [e for g in groups for e in g]
    boot = stats.Bootstrap([len(g) for g in groups], n_resamples)
    n = len(ordered)
    fields: dict[str, Any] = {"episodes": n}
    for name in RATE_METRICS:
        flags = metric_values(ordered, name)
        known = bool(np.isfinite(flags).all())
        fields[f"{name}_rate"] = float(flags.mean()) if n and known else None
        fields[f"{name}_ci95"] = boot.rate_interval(flags) if known else None
    for name in METRIC_SPECS:
        if name not in RATE_METRICS:
            fields[name] = summarise(metric_values(ordered, name), boot)
    return Aggregate(**fields)


def per_scenario(episodes: Sequence[Any], n_resamples: int = stats.N_RESAMPLES
                 ) -> dict[str, Aggregate]:
    """One Aggregate per scenario, in the order scenarios first appear."""
    return {name: aggregate(eps, n_resamples) for name, eps in by_scenario(episodes).items()}
