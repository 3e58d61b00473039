"""The delay approximations of the paper's Table 3 against their literature forms."""

from __future__ import annotations

import pytest

from baselines.delay_approximations import (
    APPROXIMATIONS,
    all_pole_approximation,
    minimum_phase_part,
    pade_approximation,
    taylor_approximation,
)


def test_delay_approximations_against_literature():
    w = 3.0
    # First-order Pade (1 - tau s/2) / (1 + tau s/2): an all-pass.
    pade = pade_approximation(0.1)
    assert complex(pade(1j * w)) == pytest.approx((1 - 0.05j * w) / (1 + 0.05j * w))
    assert abs(complex(pade(1j * w))) == pytest.approx(1.0)
    assert complex(all_pole_approximation(0.1)(1j * w)) == pytest.approx(1 / (1 + 0.1j * w))
    assert complex(taylor_approximation(0.1)(1j * w)) == pytest.approx(1 - 0.1j * w)
    # The minimum-phase parts are Table 3's.
    assert complex(minimum_phase_part(pade)(1j * w)) == pytest.approx(1 / (1 + 0.05j * w))
    assert complex(minimum_phase_part(taylor_approximation(0.1))(1j * w)) == pytest.approx(1.0)
    assert complex(minimum_phase_part(all_pole_approximation(0.1))(1j * w)) == pytest.approx(1 / (1 + 0.1j * w))


def test_delay_approximation_rejects_negative_delay():
    for function in APPROXIMATIONS.values():
        with pytest.raises(ValueError, match="delay must be a finite number >= 0"):
            function(-0.1)
