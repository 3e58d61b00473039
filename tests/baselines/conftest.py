"""Shared helpers: the linear design plant as the env simulates it."""

from __future__ import annotations

import numpy as np
import pytest

#: The env restricted to the paper's linear design model: no friction, tanh(d) = d.
LINEAR = {"friction": False, "aligning": "linear"}


@pytest.fixture
def linear_kwargs() -> dict:
    # A current limit far above what the references need, so no saturation.
    return {**LINEAR, "max_current": 1e4}


def first_order_power(lam: float, order: int) -> np.ndarray:
    """Coefficients of (lam s + 1)^order."""
    den = np.array([1.0])
    for _ in range(order):
        den = np.polymul(den, [lam, 1.0])
    return den
