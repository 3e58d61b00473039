"""The history features: the compiled path computes the array code's numbers bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from sbw_gym.features import HistoryFeatures
from sbw_gym.observation import ObservationLayout


@pytest.mark.parametrize(("history", "decision_period"), [(150, 10), (200, 10), (12, 3), (160, 20), (130, 130)])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_the_compiled_features_are_the_array_code_s_bit_for_bit(history, decision_period, dtype, monkeypatch):
    features = HistoryFeatures(history=history, decision_period=decision_period)
    size = ObservationLayout(history_length=history).size
    rng = np.random.default_rng(history + decision_period)
    obs = (rng.normal(size=(7, size)) * 10.0 ** rng.integers(-6, 3, size=(7, 1))).astype(dtype)
    obs[0] = -0.0  # signed zeros: numpy's sum of -0.0 is +0.0
    obs[1, 4:] = 1.0 / 3.0  # a block of equal values, where the order of the sum shows
    reference, angle = rng.normal(size=7), rng.normal(size=7).astype(np.float32)
    array = features.array_features(obs, reference, angle)
    if decision_period <= 128:  # compiled (longer blocks take the array code: numpy's sum splits them)
        monkeypatch.setattr(HistoryFeatures, "array_features", None)
    compiled = features(obs, reference, angle)
    assert compiled.dtype == array.dtype == np.float32 and compiled.shape == (7, features.size)
    np.testing.assert_array_equal(compiled, array)
    assert np.array_equal(np.signbit(compiled), np.signbit(array))
    assert np.abs(compiled).max() > 0


def test_a_single_observation_or_scalar_previous_values_take_the_array_code():
    features = HistoryFeatures(history=12, decision_period=3)
    obs = np.linspace(-1, 1, ObservationLayout(history_length=12).size, dtype=np.float32)[None, :]
    np.testing.assert_array_equal(features(obs, 0.1, 0.2), features.array_features(obs, 0.1, 0.2))


@pytest.mark.parametrize("past", [1, 4])
def test_the_compiled_features_with_longer_slopes_are_the_array_code_s_bit_for_bit(past, monkeypatch):
    features = HistoryFeatures(history=150, decision_period=10, past=past)
    size = ObservationLayout(history_length=150).size
    rng = np.random.default_rng(past)
    obs = rng.normal(size=(5, size)).astype(np.float32)
    reference, angle = rng.normal(size=(5, past + 1)), rng.normal(size=(5, past + 1))
    array = features.array_features(obs, reference, angle)
    monkeypatch.setattr(HistoryFeatures, "array_features", None)
    np.testing.assert_array_equal(features(obs, reference, angle), array)
    assert array.shape == (5, 6 + 15 + 2 * past)


def test_the_longer_slopes_are_the_mean_slopes_over_the_last_decisions():
    """past=2 after the blocks: the reference's slopes over 2 and 3 decisions, then the angle's."""
    features = HistoryFeatures(history=20, decision_period=10, past=2)
    obs = np.zeros((1, 204), np.float32)
    obs[0, :2] = [0.3, 0.12]
    reference = np.array([[0.25, 0.2, 0.0]])  # at the last decision, the one before, the one before that
    angle = np.array([[0.1, 0.06, 0.03]])
    out = features(obs, reference, angle)[0]
    period = 10 * 1e-3
    np.testing.assert_allclose(out[4:6], [0.05 / period / 3.0, 0.02 / period / 3.0], rtol=1e-6)
    slopes = [0.1 / (2 * period), 0.3 / (3 * period), 0.06 / (2 * period), 0.09 / (3 * period)]
    np.testing.assert_allclose(out[8:], np.array(slopes) / 3.0, rtol=1e-6)
    assert features.size == 12 and features.memory == 3


def test_bad_past_values_and_shapes_are_named():
    with pytest.raises(ValueError, match=r"past must be an integer >= 0, got -1"):
        HistoryFeatures(past=-1)
    with pytest.raises(ValueError, match=r"past must be an integer >= 0, got 1.5"):
        HistoryFeatures(past=1.5)
    features = HistoryFeatures(history=20, decision_period=10, past=2)
    obs = np.zeros((1, 204), np.float32)
    with pytest.raises(ValueError, match=r"previous_reference must have shape \(N, 3\) with past=2, got \(1,\)"):
        features(obs, np.zeros(1), np.zeros((1, 3)))
