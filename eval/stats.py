"""Aggregate statistics: mean, IQM, a two-stage (hierarchical) percentile bootstrap, Wilson.

What varies between the episodes of a suite is first the scenario and then the episode
(its seed), so intervals resample both (see ``docs/evaluation.md``, Statistics):

- IQM = ``scipy.stats.trim_mean(x, 0.25)``: the mean of the middle 50 % after dropping
  ``floor(n / 4)`` values at each end, exactly the estimator rliable uses.
- :class:`Bootstrap`: a percentile bootstrap with :data:`N_RESAMPLES` resamples from a
  fixed generator (a report is reproducible). Each resample first draws as many scenarios
  as there are, with replacement, then, within every drawn scenario, as many of its
  episodes as it has, with replacement; the statistic is taken of the union. With one
  scenario this is the ordinary bootstrap of its episodes (the tests check it against
  ``scipy.stats.bootstrap``). The draws are made once per aggregate and shared by every
  metric, and by both sides of a paired comparison (:meth:`Bootstrap.difference_interval`:
  the same scenarios and the same seeds for A and B). Two-stage resampling with
  replacement at both stages counts the within-scenario spread a little more than once,
  so with few episodes per scenario the interval is slightly conservative.
- Why numpy and not a library: ``scipy.stats.bootstrap`` resamples independent samples
  (or pairs) in one stage and has no hierarchical mode; rliable's stratified bootstrap
  resamples within fixed strata (it cannot move which scenarios are drawn, which is what
  makes a suite's interval honest) and would add its pandas/seaborn/arch dependencies.
  Here the draws are an index array [resamples, slots] (-1 for padding where scenarios
  hold different numbers of episodes) and the statistics are computed row-wise in numpy.
- Percentile rather than BCa: BCa returns NaN, with warnings, on the degenerate samples
  that are common here (no collision in any episode, equal times).
- Undefined values (NaN: a metric not defined for an episode, or the length of a failed
  episode for the metrics aggregated over successes) stay in the resampled episodes and
  are left out of each resample's statistic, so the number of successes varies between
  resamples as it would between evaluations. A resample with no value is dropped.
- Success rates: :meth:`Bootstrap.rate_interval`. Within one scenario the Wilson score interval
  (episodes are then independent Bernoulli trials, and unlike a bootstrap it does not
  collapse to [1, 1] when every episode succeeds); over several scenarios the two-stage
  bootstrap of the pooled rate, widened where needed to contain the pooled Wilson
  interval (so that it cannot collapse to a point either).

A statistic of no values is NaN; an interval of fewer than 2 values is (NaN, NaN).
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


def _row_mean(rows: np.ndarray) -> np.ndarray:
    """Mean of every row [B, n] over its finite values (NaN for none)."""
    finite = np.isfinite(rows)
    count = finite.sum(axis=1)
    total = np.where(finite, rows, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def _row_iqm(rows: np.ndarray) -> np.ndarray:
    """``trim_mean(., 0.25)`` of every row [B, n] over its finite values (NaN for none):
    each row sorted (NaN last), ``floor(n_b / 4)`` trimmed at each end of its n_b values,
    the middle summed from a cumulative sum."""
    ordered = np.sort(np.where(np.isfinite(rows), rows, np.nan), axis=1)
    count = np.isfinite(ordered).sum(axis=1)
    trim = count // 4
    cum = np.concatenate([np.zeros((len(rows), 1)),
                          np.cumsum(np.nan_to_num(ordered, nan=0.0), axis=1)], axis=1)
    hi = np.take_along_axis(cum, (count - trim)[:, None], axis=1)[:, 0]
    lo = np.take_along_axis(cum, trim[:, None], axis=1)[:, 0]
    kept = count - 2 * trim
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(kept > 0, (hi - lo) / kept, np.nan)


_ROW_STATISTICS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "mean": _row_mean, "iqm": _row_iqm}


def resample_index(group_sizes: Sequence[int], n_resamples: int, rng: np.random.Generator
                   ) -> np.ndarray:
    """Two-stage bootstrap draws [n_resamples, groups * largest group]: indices into the
    concatenated groups, -1 for padding. Each row draws ``len(group_sizes)`` groups with
    replacement, then, for each drawn group, as many of its members as it has, with
    replacement. One group: the ordinary bootstrap."""
    sizes = np.asarray(group_sizes, dtype=int)
    if not sizes.size or sizes.max() == 0:
        return np.full((n_resamples, 0), -1, dtype=int)
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    groups = (np.zeros((n_resamples, 1), dtype=int) if len(sizes) == 1
              else rng.integers(0, len(sizes), size=(n_resamples, len(sizes))))
    drawn = sizes[groups][..., None]  # [B, G, 1]
    width = int(sizes.max())
    member = (rng.random((n_resamples, groups.shape[1], width)) * drawn).astype(int)
    index = offsets[groups][..., None] + member
    index[np.arange(width) >= drawn] = -1
    return index.reshape(n_resamples, -1)


def _percentiles(values: np.ndarray, confidence: float) -> tuple[float, float]:
    values = values[np.isfinite(values)]
    if not values.size:
        return math.nan, math.nan
    alpha = 1.0 - confidence
    lo, hi = np.quantile(values, [alpha / 2.0, 1.0 - alpha / 2.0])
    return float(lo), float(hi)


class Bootstrap:
    """Two-stage resamples of episodes grouped by scenario (:func:`resample_index`),
    drawn once: every metric's interval and both sides of a paired difference use the same
    draws. Values are passed flat, in group order (group 0's episodes first), NaN where a
    metric is undefined."""

    def __init__(self, group_sizes: Sequence[int], n_resamples: int = N_RESAMPLES,
                 seed: int = BOOTSTRAP_SEED):
        self.group_sizes = tuple(int(n) for n in group_sizes)
        self.index = resample_index(self.group_sizes, n_resamples,
                                    np.random.default_rng(seed))

    @property
    def groups(self) -> int:
        return len(self.group_sizes)

    def _check(self, values) -> np.ndarray:
        values = np.asarray(values, dtype=float).ravel()
        if values.size != sum(self.group_sizes):
            raise ValueError(f"{values.size} values for groups of {self.group_sizes}")
        return values

    def replicates(self, values, statistic: str) -> np.ndarray:
        """``statistic`` ("mean" or "iqm") of every resample [n_resamples]."""
        values = self._check(values)
        padded = np.append(values, np.nan)  # index -1 reads the NaN
        return _ROW_STATISTICS[statistic](padded[self.index])

    def interval(self, values, statistic: str = "iqm", confidence: float = CONFIDENCE
                 ) -> tuple[float, float]:
        """Percentile interval of ``statistic`` of the values ((NaN, NaN) if fewer than
        2 are finite)."""
        values = self._check(values)
        if np.isfinite(values).sum() < 2:
            return math.nan, math.nan
        return _percentiles(self.replicates(values, statistic), confidence)

    def difference_interval(self, a_values, b_values, statistic: str = "mean",
                            confidence: float = CONFIDENCE) -> tuple[float, float]:
        """Percentile interval of ``statistic(B) - statistic(A)`` with A and B paired
        (``a_values[i]`` and ``b_values[i]`` the same scenario and seed) and resampled
        together; (NaN, NaN) if a side has fewer than 2 finite values."""
        a_values, b_values = self._check(a_values), self._check(b_values)
        if np.isfinite(a_values).sum() < 2 or np.isfinite(b_values).sum() < 2:
            return math.nan, math.nan
        return _percentiles(self.replicates(b_values, statistic)
                            - self.replicates(a_values, statistic), confidence)

    def rate_interval(self, flags, confidence: float = CONFIDENCE) -> tuple[float, float]:
        """Interval of the rate of 0/1 ``flags``: Wilson within one scenario; over
        several, the two-stage bootstrap of the pooled rate widened to contain the pooled
        Wilson interval (module docstring)."""
        flags = self._check(flags)
        wins, n = int(flags.sum()), flags.size
        wilson = wilson_interval(wins, n, confidence)
        if self.groups <= 1 or n < 2:
            return wilson
        lo, hi = _percentiles(self.replicates(flags, "mean"), confidence)
        return min(lo, wilson[0]), max(hi, wilson[1])


def _flat(groups: Sequence) -> tuple[list[int], np.ndarray]:
    arrays = [np.asarray(g, dtype=float).ravel() for g in groups]
    return [a.size for a in arrays], (np.concatenate(arrays) if arrays else np.empty(0))


def bootstrap_ci(groups: Sequence, statistic: str = "iqm", confidence: float = CONFIDENCE,
                 n_resamples: int = N_RESAMPLES, seed: int = BOOTSTRAP_SEED
                 ) -> tuple[float, float]:
    """Two-stage percentile bootstrap interval of ``statistic`` ("mean" or "iqm") of the
    union of ``groups`` (one sample per scenario; ``[x]`` for one sample)."""
    sizes, values = _flat(groups)
    return Bootstrap(sizes, n_resamples, seed).interval(values, statistic, confidence)


def across_seeds_text(rates: Sequence[float]) -> str:
    """``mean [lo, hi]`` of per-seed rates, the interval a bootstrap over seeds (one seed:
    no interval): how a training recipe, not one shipped seed, does."""
    mean = float(np.mean(rates))
    if len(rates) < 2:
        return f"{mean:.2f} (one seed)"
    lo, hi = bootstrap_ci([np.asarray(rates, dtype=float)], "mean")
    return f"{mean:.2f} [{lo:.2f}, {hi:.2f}]"


def paired_difference_ci(a_groups: Sequence, b_groups: Sequence, statistic: str = "mean",
                         confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
                         seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """``statistic(B) - statistic(A)`` and its paired two-stage interval: group g of A and
    of B hold the same scenario's episodes in the same seed order. Returns (difference,
    low, high); NaN where a side has no value."""
    a_sizes, a = _flat(a_groups)
    b_sizes, b = _flat(b_groups)
    if a_sizes != b_sizes:
        raise ValueError(f"unpaired groups: A {a_sizes}, B {b_sizes}")
    fn = STATISTICS[statistic]
    diff = fn(b) - fn(a)
    lo, hi = Bootstrap(a_sizes, n_resamples, seed).difference_interval(a, b, statistic,
                                                                       confidence)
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
