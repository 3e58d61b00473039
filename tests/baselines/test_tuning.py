"""The tuning procedure: its score is the evaluation's, its search finds a known optimum, bad input is named."""

from __future__ import annotations

import numpy as np
import pytest

import baselines.tuning as tuning
from baselines.smith import SmithPID
from sbw_gym.evaluation import evaluate

TINY = tuning.Objective("sim", {"params": "sim", "delay": 0.09, "reference": "random", "episode_duration": 0.3}, (1, 2))


def test_score_is_the_mean_of_each_candidates_own_episodes():
    """Two candidates batched side by side score as each run alone through evaluate."""
    candidates = [{"P": 400.0, "I": 8000.0, "D": 1.0}, {"P": 40.0, "I": 800.0, "D": 0.1}]
    scores = tuning.score("baselines.smith:SmithPID", candidates, TINY)
    for kwargs, got in zip(candidates, scores, strict=True):
        alone = [r.metrics for r in evaluate(SmithPID(**kwargs), seeds=TINY.seeds, env_kwargs=dict(TINY.env_kwargs))]
        assert got.mean_error == pytest.approx(np.mean([m.mean_abs_error for m in alone]), rel=1e-12)
        assert got.max_error == pytest.approx(np.mean([m.max_abs_error for m in alone]), rel=1e-12)
        assert got.saturation == pytest.approx(np.mean([m.saturation_fraction for m in alone]), abs=1e-12)
    assert scores[0] != scores[1]


def test_tune_finds_the_minimum_of_a_known_bowl(monkeypatch):
    """On a synthetic objective with its minimum at P = 50, I = 2000, D = 3 the procedure lands there, interior."""
    optimum = np.log10([50.0, 2000.0, 3.0])

    def bowl(controller, candidates, objective):
        logs = np.log10([[c["P"], c["I"], c["D"]] for c in candidates])
        return [tuning.Score(0.01 + float(np.sum((x - optimum) ** 2)), 0.0, 0.0) for x in logs]

    monkeypatch.setattr(tuning, "score", bowl)
    result = tuning.tune("smith-pid", "sim", max_evaluations=150, log=lambda message: None)
    found = np.log10([result.gains[k] for k in ("P", "I", "D")])
    np.testing.assert_allclose(found, optimum, atol=0.02)
    assert result.interior
    assert result.score.mean_error < result.start_score.mean_error
    assert "interior" in tuning.report(result)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("mpc", "sim"), "name must be one of"),
        (("lqr", "road"), "objective must be one of"),
        (("lqr", "sim", 0), "max_evaluations must be an integer >= 1"),
    ],
)
def test_bad_input(args, message):
    with pytest.raises(ValueError, match=message):
        tuning.tune(*args)


def test_objectives_are_held_out():
    """Tuning and validation seeds are disjoint from each other and from the leaderboard's 0 .. n-1 (n <= 16)."""
    for objective in tuning.OBJECTIVES.values():
        assert not set(objective.seeds) & set(tuning.VALIDATION_SEEDS)
        assert min(objective.seeds + tuning.VALIDATION_SEEDS) >= 1000
        assert objective.env_kwargs["reference"] == "random"
