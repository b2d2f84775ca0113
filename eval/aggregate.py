"""Aggregates of episode metrics: over one scenario, and over a suite (stratified).

Every metric of :data:`eval.metrics.METRIC_SPECS` except ``success`` gets a
:class:`eval.results.MetricSummary` (mean, IQM, 95 % bootstrap intervals of both, n);
``success`` gives the success rate with a Wilson interval. Metrics marked
``over="success"`` (the Table 3 metrics: length, time and maximum error) use only the
successful episodes. Over several scenarios each scenario is one stratum of the bootstrap.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from eval import stats
from eval.metrics import METRIC_SPECS
from eval.results import Aggregate, MetricSummary


def _value(episode: Any, name: str) -> float:
    v = episode[name] if isinstance(episode, Mapping) else getattr(episode, name)
    return np.nan if v is None else float(v)


def _strata(episodes: Sequence[Any]) -> dict[str, list[Any]]:
    groups: dict[str, list[Any]] = {}
    for ep in episodes:
        name = ep["scenario"] if isinstance(ep, Mapping) else ep.scenario
        groups.setdefault(name, []).append(ep)
    return groups


def summarise(strata: Iterable[np.ndarray], n_resamples: int = stats.N_RESAMPLES
              ) -> MetricSummary:
    """MetricSummary of the union of ``strata`` (one array of values per scenario)."""
    strata = [np.asarray(s, dtype=float) for s in strata]
    pooled = np.concatenate(strata) if strata else np.empty(0)
    finite = pooled[np.isfinite(pooled)]
    return MetricSummary(
        mean=stats.mean(finite), iqm=stats.iqm(finite),
        ci95=stats.bootstrap_ci(strata, "iqm", n_resamples=n_resamples),
        mean_ci95=stats.bootstrap_ci(strata, "mean", n_resamples=n_resamples),
        n=int(finite.size))


def metric_strata(episodes: Sequence[Any], name: str) -> list[np.ndarray]:
    """Values of metric ``name`` per scenario (successful episodes only for the metrics
    aggregated over successes); NaN for undefined values."""
    over_success = METRIC_SPECS[name].over == "success"
    out = []
    for eps in _strata(episodes).values():
        vals = [_value(e, name) for e in eps if not over_success or _value(e, "success") > 0]
        out.append(np.asarray(vals, dtype=float))
    return out


def aggregate(episodes: Sequence[Any], n_resamples: int = stats.N_RESAMPLES) -> Aggregate:
    """Aggregate of episodes (dicts or :class:`eval.results.Episode`), stratified by
    scenario."""
    wins = int(sum(_value(e, "success") > 0 for e in episodes))
    n = len(episodes)
    fields: dict[str, Any] = {
        "episodes": n,
        "success_rate": wins / n if n else None,
        "success_ci95": stats.wilson_interval(wins, n),
    }
    for name in METRIC_SPECS:
        if name != "success":
            fields[name] = summarise(metric_strata(episodes, name), n_resamples)
    return Aggregate(**fields)


def per_scenario(episodes: Sequence[Any], n_resamples: int = stats.N_RESAMPLES
                 ) -> dict[str, Aggregate]:
    """One Aggregate per scenario, in the order scenarios first appear."""
    return {name: aggregate(eps, n_resamples) for name, eps in _strata(episodes).items()}
