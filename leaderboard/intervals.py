"""Confidence intervals as RL benchmarks report them: rliable's stratified bootstrap, none where runs are too few.

The interval of a mean over a group of episodes is the percentile interval of
the stratified bootstrap of Agarwal et al. (NeurIPS 2021), the estimator of
rliable's ``get_interval_estimates`` with ``aggregate_mean``: each scenario of
the group is a stratum (a *task* in rliable's words), its episodes (*runs*)
are resampled with replacement within it, and the group's mean is taken over
each resample. Unlike a Student-t interval it assumes nothing of the errors'
distribution (a mean tracking error is positive and skewed) and keeps each
scenario's weight fixed.

rliable computes it with one Python call per resample (0.57 ms each on the
project's 2-core machine, measured: 1.14 s for 2000 resamples of one 8 x 5
matrix), which for the leaderboard's 17 policies x 23 groups and scenarios x 5
metrics would be 35 minutes per table. :func:`stratified_interval` draws all
resamples at once with numpy: the same estimator, checked against rliable's in
``tests/leaderboard/test_intervals.py`` (the bounds agree within the bootstrap's
own noise). rliable's point aggregates (the interquartile mean, the
probability of improvement) are cheap and used as they are
(:func:`interquartile_mean`, :func:`probability_of_improvement`).

No interval where a stratum has fewer than :data:`MIN_RUNS` episodes: a
bootstrap of one to three values describes nothing (the paper's deterministic
ramps have one episode each; the quick suite, a smoke check, one or two).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "CONFIDENCE",
    "MIN_RUNS",
    "RESAMPLES",
    "Interval",
    "interquartile_mean",
    "probability_of_improvement",
    "ratio_interval",
    "stratified_interval",
]

CONFIDENCE = 0.95
#: Episodes a scenario needs for an interval.
MIN_RUNS = 4
#: Bootstrap resamples (rliable's examples use 2000 to 50000; the bounds move by about 1% of the width between).
RESAMPLES = 4000
_SEED = 20211206  # fixed: the same resamples for every policy, and the same table at every run


@dataclass(frozen=True)
class Interval:
    """A mean, its confidence interval (NaN bounds: none) and the number of episodes ``n`` it is over."""

    mean: float
    low: float
    high: float
    n: int

    @property
    def half_width(self) -> float:
        return 0.5 * (self.high - self.low)


def stratified_interval(
    strata: Sequence[Sequence[float]], confidence: float = CONFIDENCE, resamples: int = RESAMPLES
) -> Interval:
    """The mean over every value of ``strata`` with its stratified bootstrap percentile interval.

    Parameters
    ----------
    strata
        The values of each stratum (a scenario's episodes); every value weighs the same in the mean.
    confidence
        The interval's coverage, in (0, 1).
    resamples
        Bootstrap resamples.

    Examples
    --------
    >>> interval = stratified_interval([[1.0, 2.0, 3.0, 4.0], [10.0, 11.0, 12.0, 13.0]])
    >>> interval.mean, interval.n, interval.low < interval.mean < interval.high
    (7.0, 8, True)
    >>> math.isnan(stratified_interval([[1.0], [2.0, 3.0]]).low)  # too few episodes in a stratum
    True
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    arrays = [np.asarray(s, dtype=float) for s in strata]
    if not arrays or any(a.ndim != 1 or a.size == 0 for a in arrays):
        raise ValueError("strata must be a non-empty sequence of non-empty 1-D sequences of values")
    n = sum(a.size for a in arrays)
    mean = float(sum(a.sum() for a in arrays) / n)
    if min(a.size for a in arrays) < MIN_RUNS:
        return Interval(mean, math.nan, math.nan, n)
    rng = np.random.Generator(np.random.PCG64(_SEED))
    totals = np.zeros(resamples)
    for a in arrays:
        totals += a[rng.integers(0, a.size, size=(resamples, a.size))].sum(axis=1)
    low, high = np.percentile(totals / n, [50 * (1 - confidence), 50 * (1 + confidence)])
    return Interval(mean, float(low), float(high), n)


def ratio_interval(
    numerator: Sequence[float], denominator: Sequence[float], confidence: float = CONFIDENCE, resamples: int = RESAMPLES
) -> Interval:
    """``mean(numerator) / mean(denominator)`` over paired episodes, with its bootstrap percentile interval.

    Each resample draws episodes with replacement, the same ones for both (an
    agent's errors and a baseline's on the same episodes), from the same
    seeded generator as :func:`stratified_interval`.

    >>> ratio_interval([1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0]).low
    0.5
    """
    x, y = np.asarray(numerator, dtype=float), np.asarray(denominator, dtype=float)
    if x.shape != y.shape or x.ndim != 1 or x.size == 0:
        raise ValueError(f"numerator and denominator must be paired 1-D values of one shape, got {x.shape}, {y.shape}")
    ratio = float(x.mean() / y.mean())
    if x.size < MIN_RUNS:
        return Interval(ratio, math.nan, math.nan, int(x.size))
    draws = np.random.Generator(np.random.PCG64(_SEED)).integers(0, x.size, size=(resamples, x.size))
    low, high = np.percentile(
        x[draws].mean(axis=1) / y[draws].mean(axis=1), [50 * (1 - confidence), 50 * (1 + confidence)]
    )
    return Interval(ratio, float(low), float(high), int(x.size))


def interquartile_mean(values: Sequence[float]) -> float:
    """Rliable's interquartile mean (the mean of the middle half) of ``values``."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(values, dtype=float)[:, None]))


def probability_of_improvement(better: Sequence[float], than: Sequence[float]) -> float:
    """Rliable's probability of improvement: P(a run of ``better`` scores above a run of ``than``), ties halved.

    For errors, pass the negated errors (lower is better).
    """
    from rliable import metrics

    x, y = np.asarray(better, dtype=float)[:, None], np.asarray(than, dtype=float)[:, None]
    return float(metrics.probability_of_improvement(x, y))
