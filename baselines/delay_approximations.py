"""Rational approximations of the delay e^{-tau s}, and their minimum-phase parts.

The paper (Table 3) designs the IMC filters Q_r, Q_d from the minimum-phase
part M_- of the delay-approximated model G_i(s) * approx(s). Each function
here returns a python-control transfer function and is named for it.

>>> approx = all_pole_approximation(0.09)
>>> approx.num[0][0].tolist(), approx.den[0][0].tolist()
([1.0], [0.09, 1.0])
"""

from __future__ import annotations

import math
from collections.abc import Callable

import control as ct
import numpy as np

__all__ = [
    "APPROXIMATIONS",
    "all_pole_approximation",
    "delay_approximation",
    "minimum_phase_part",
    "no_delay_approximation",
    "pade_approximation",
    "taylor_approximation",
]


def _delay(delay: float) -> float:
    if isinstance(delay, bool) or not isinstance(delay, (int, float, np.floating, np.integer)):
        raise ValueError(f"delay must be a finite number >= 0 s, got {delay!r}")
    if not math.isfinite(delay) or delay < 0:
        raise ValueError(f"delay must be a finite number >= 0 s, got {delay!r}")
    return float(delay)


def all_pole_approximation(delay: float) -> ct.TransferFunction:
    """1 / (1 + tau s): the first-order all-pole approximation, the paper's choice (IMC_d)."""
    tau = _delay(delay)
    return ct.tf([1.0], [tau, 1.0]) if tau > 0 else ct.tf([1.0], [1.0])


def pade_approximation(delay: float, order: int = 1) -> ct.TransferFunction:
    """The Pade approximation of the given order, (1 - tau s/2) / (1 + tau s/2) for order 1."""
    tau = _delay(delay)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise ValueError(f"order must be an integer >= 1, got {order!r}")
    return ct.tf(*ct.pade(tau, int(order)))


def taylor_approximation(delay: float) -> ct.TransferFunction:
    """1 - tau s: the first-order Taylor expansion of e^{-tau s} (improper alone; its zero is dropped in M_-)."""
    tau = _delay(delay)
    return ct.tf([-tau, 1.0], [1.0]) if tau > 0 else ct.tf([1.0], [1.0])


def no_delay_approximation(delay: float) -> ct.TransferFunction:
    """1: the nominal model ignores the delay (the paper's IMC_nd)."""
    _delay(delay)
    return ct.tf([1.0], [1.0])


#: Approximation name (as ``IMC2DOF(approximation=...)`` takes it) -> the function returning it.
APPROXIMATIONS: dict[str, Callable[[float], ct.TransferFunction]] = {
    "all-pole": all_pole_approximation,
    "pade": pade_approximation,
    "taylor": taylor_approximation,
    "none": no_delay_approximation,
}


def delay_approximation(name: str, delay: float) -> ct.TransferFunction:
    """The approximation called ``name`` (a key of :data:`APPROXIMATIONS`) of e^{-delay s}."""
    if name not in APPROXIMATIONS:
        raise ValueError(f"approximation must be one of {sorted(APPROXIMATIONS)}, got {name!r}")
    return APPROXIMATIONS[name](delay)


def minimum_phase_part(system: ct.TransferFunction) -> ct.TransferFunction:
    """``system`` with its right-half-plane zeros dropped, the DC gain kept (Table 3's M_-).

    This is the paper's factorization: for the Pade model it gives
    1/(1 + tau s/2) and for the Taylor model 1 (not an all-pass split).

    >>> part = minimum_phase_part(pade_approximation(0.1))
    >>> part.num[0][0].round(6).tolist(), part.den[0][0].round(6).tolist()
    ([20.0], [1.0, 20.0])
    """
    num = np.atleast_1d(np.squeeze(system.num[0][0])).astype(float)
    den = np.atleast_1d(np.squeeze(system.den[0][0])).astype(float)
    zeros = np.roots(num) if num.size > 1 else np.array([])
    kept = zeros[zeros.real <= 0]
    kept_num = np.real(np.poly(kept)) if kept.size else np.array([1.0])
    # Keep the DC gain: the dropped factors prod(1 - s/z) are 1 at s = 0.
    dropped = zeros[zeros.real > 0]
    scale = np.polyval(num, 0.0) / np.polyval(kept_num, 0.0) if dropped.size else num[0] / kept_num[0]
    return ct.tf(scale * kept_num, den)
