"""Aggregate statistics: mean, IQM, stratified percentile-bootstrap and Wilson intervals.

Choices (see ``docs/evaluation.md``, Statistics):
- IQM = ``scipy.stats.trim_mean(x, 0.25)``: the mean of the middle 50 % after dropping
  ``floor(n / 4)`` values at each end, exactly the estimator rliable uses.
- Confidence intervals are percentile bootstraps with :data:`N_RESAMPLES` resamples from
  a fixed generator (a report is reproducible). Over several scenarios the bootstrap is
  *stratified*: each scenario's values are resampled within that scenario (its count
  kept), then the statistic is taken of their union; this is rliable's stratified
  bootstrap, written here in a few lines of numpy rather than adding rliable (and its
  pandas/seaborn/arch dependencies). ``scipy.stats.bootstrap`` resamples independent
  samples too, but needs two values in every sample, while a scenario can have a single
  successful episode (for the length and time); the tests check that both agree on a
  single sample. Percentile rather than BCa: BCa returns NaN, with warnings, on the
  degenerate samples that are common here (no collision in any episode, equal times).
- The success rate gets a Wilson score interval (on the pooled count): unlike a
  bootstrap it does not collapse to [1, 1] when every episode succeeds.

NaN values (a metric undefined for an episode) are dropped before any statistic; a
statistic of no values is NaN, an interval of fewer than 2 values is (NaN, NaN).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy import stats as sps

CONFIDENCE = 0.95
N_RESAMPLES = 2000
BOOTSTRAP_SEED = 0


def _clean(x) -> np.ndarray:
    arr = np.asarray(x, dtype=float).ravel()
    return arr[np.isfinite(arr)]


def iqm(x, axis=None) -> float | np.ndarray:
    """Interquartile mean ``trim_mean(x, 0.25)``; with ``axis=None`` NaNs are dropped first
    (NaN for an empty sample)."""
    if axis is None:
        arr = _clean(x)
        return float(sps.trim_mean(arr, 0.25)) if arr.size else math.nan
    return sps.trim_mean(x, 0.25, axis=axis)


def mean(x, axis=None) -> float | np.ndarray:
    """Arithmetic mean; with ``axis=None`` NaNs are dropped first (NaN if empty)."""
    if axis is None:
        arr = _clean(x)
        return float(arr.mean()) if arr.size else math.nan
    return np.mean(x, axis=axis)


STATISTICS: dict[str, Callable] = {"mean": mean, "iqm": iqm}


def _strata(strata: Sequence) -> list[np.ndarray]:
    return [s for s in (_clean(x) for x in strata) if s.size]


def resample_statistic(strata: Sequence[np.ndarray], statistic: str, n_resamples: int,
                       rng: np.random.Generator) -> np.ndarray:
    """The statistic of ``n_resamples`` stratified resamples [n_resamples]: every stratum
    is resampled with replacement within itself, its size kept."""
    parts = [s[rng.integers(0, s.size, size=(n_resamples, s.size))] for s in strata]
    return STATISTICS[statistic](np.concatenate(parts, axis=1), axis=1)


def _percentiles(values: np.ndarray, confidence: float) -> tuple[float, float]:
    alpha = 1.0 - confidence
    lo, hi = np.quantile(values, [alpha / 2.0, 1.0 - alpha / 2.0])
    return float(lo), float(hi)


def bootstrap_ci(strata: Sequence, statistic: str = "iqm", confidence: float = CONFIDENCE,
                 n_resamples: int = N_RESAMPLES, seed: int = BOOTSTRAP_SEED
                 ) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic`` ("mean" or "iqm") of the union of
    ``strata`` (a list of samples, e.g. one per scenario; ``[x]`` for one sample). Empty
    strata are dropped; (NaN, NaN) if fewer than 2 values remain."""
    samples = _strata(strata)
    if sum(s.size for s in samples) < 2:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    return _percentiles(resample_statistic(samples, statistic, n_resamples, rng), confidence)


def difference_ci(a_strata: Sequence, b_strata: Sequence, statistic: str = "mean",
                  confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
                  seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """``statistic(B) - statistic(A)`` and its percentile bootstrap interval; A and B are
    resampled independently, each stratum within itself (pair the strata by scenario).
    Returns (difference, low, high); NaNs where a side is empty, an interval of NaNs where
    a side has fewer than 2 values."""
    a, b = _strata(a_strata), _strata(b_strata)
    if not a or not b:
        return math.nan, math.nan, math.nan
    fn = STATISTICS[statistic]
    diff = float(fn(np.concatenate(b)) - fn(np.concatenate(a)))
    if sum(s.size for s in a) < 2 or sum(s.size for s in b) < 2:
        return diff, math.nan, math.nan
    rng = np.random.default_rng(seed)
    va = resample_statistic(a, statistic, n_resamples, rng)
    vb = resample_statistic(b, statistic, n_resamples, rng)
    lo, hi = _percentiles(vb - va, confidence)
    return diff, lo, hi


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE
                    ) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ((NaN, NaN) for n = 0)."""
    if n <= 0:
        return math.nan, math.nan
    z = float(sps.norm.ppf(0.5 + confidence / 2.0))
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)
