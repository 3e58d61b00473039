"""The stratified bootstrap against rliable's own, and the precision results carry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from leaderboard.intervals import MIN_RUNS, interquartile_mean, probability_of_improvement, stratified_interval
from leaderboard.precision import RANK_DIGITS, STORED_DIGITS, rank_key, stored


def test_the_interval_is_rliables_stratified_bootstrap():
    from rliable import library as rly
    from rliable import metrics

    scores = np.random.default_rng(3).gamma(2.0, 0.004, size=(8, 5))  # 8 episodes (runs) of 5 scenarios (tasks)
    ours = stratified_interval([scores[:, task] for task in range(scores.shape[1])])
    point, bounds = rly.get_interval_estimates(
        {"x": scores}, lambda s: np.array([metrics.aggregate_mean(s)]), reps=20000,
        random_state=np.random.RandomState(0),
    )  # fmt: skip
    width = bounds["x"][1, 0] - bounds["x"][0, 0]
    assert ours.mean == pytest.approx(point["x"][0], rel=1e-12) and ours.n == 40
    # the same estimator: the bounds agree within the bootstrap's own noise (a few % of the width at 4000 resamples)
    assert ours.low == pytest.approx(bounds["x"][0, 0], abs=0.05 * width)
    assert ours.high == pytest.approx(bounds["x"][1, 0], abs=0.05 * width)


def test_an_interval_covers_the_true_mean_about_as_often_as_it_says():
    rng = np.random.default_rng(7)
    hits = sum(
        (i := stratified_interval([rng.normal(1.0, 0.3, 16), rng.normal(2.0, 0.3, 16)], resamples=1000)).low
        <= 1.5
        <= i.high
        for _ in range(200)
    )
    assert 0.88 <= hits / 200 <= 0.99  # 95% nominal; the percentile bootstrap runs a little narrow at n = 32


def test_too_few_runs_give_no_interval_and_bad_input_is_refused():
    assert math.isnan(stratified_interval([[1.0] * (MIN_RUNS - 1), [2.0] * 8]).high)
    assert not math.isnan(stratified_interval([[1.0, 2.0] * MIN_RUNS]).high)
    with pytest.raises(ValueError, match="confidence must be in"):
        stratified_interval([[1.0] * 8], confidence=1.0)
    with pytest.raises(ValueError, match="non-empty"):
        stratified_interval([[]])


def test_rliables_point_aggregates():
    assert interquartile_mean([0.0, 1.0, 2.0, 3.0, 100.0, -100.0, 1.5, 1.5]) == pytest.approx(1.5)
    assert probability_of_improvement([2.0, 3.0], [1.0, 1.0]) == 1.0
    assert probability_of_improvement([1.0], [1.0]) == 0.5


def test_stored_and_rank_digits():
    assert stored(1 / 3) == float(f"{1 / 3:.{STORED_DIGITS - 1}e}") and stored(0.0) == 0.0
    a = 0.0019904123
    assert rank_key(a) == rank_key(a * (1 + 1e-6))  # a cross-CPU spread far smaller than the digits: tied
    assert rank_key(a) != rank_key(a * (1 + 10.0 ** (1 - RANK_DIGITS)))  # one unit of the last digit: not tied
