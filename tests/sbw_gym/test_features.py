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
