"""The precision results carry: what is stored, and what counts as a tie.

Measured across instruction sets (``research/cpu/README.md``: OpenBLAS's
kernels for other cores, torch's scalar dispatch and numba's generic target
standing in for other machines). Before the project's two fixes the scores
moved by up to 1.2e-6 (relative) for the LQRs and 1.9e-5 for the residual
agents on them on this project's machine, and by 5e-5 on a machine with
AVX-512; the IMCs and the PID by about 1e-15. After them (agents act through
a float64 copy of their network, the LQRs' designs are rounded to float32:
``agents/policy.py``, ``baselines/state_space.py``) the quick suite's results
are the same bits under every stand-in.

- :data:`STORED_DIGITS`: every metric of an episode is stored with this many
  significant digits (:func:`stored`), far above what any measured spread
  after the fixes reaches and far below what a rerun on another CPU could
  move, so such a rerun rewrites the same bytes.
- :data:`RANK_DIGITS`: scores equal to this many significant digits share a
  rank (:func:`rank_key`). It covers the largest spread measured before the
  fixes with room to spare, so float noise cannot reorder policies even on a
  machine where the fixes did not hold; two runs of one controller through
  two code paths (the LQR and the delay oracle on the bench, whose delay the
  oracle knows to be the nominal one) tie. It is a hundred times finer than
  the narrowest confidence interval of a group.
"""

from __future__ import annotations

import math

__all__ = ["RANK_DIGITS", "STORED_DIGITS", "rank_key", "stored"]

STORED_DIGITS = 9
RANK_DIGITS = 4


def _significant(value: float, digits: int) -> float:
    if value == 0 or not math.isfinite(value):
        return float(value)
    return float(f"{value:.{digits - 1}e}")


def stored(value: float) -> float:
    """``value`` with :data:`STORED_DIGITS` significant digits (how results files keep it).

    >>> stored(0.0123456789012)
    0.0123456789
    """
    return _significant(float(value), STORED_DIGITS)


def rank_key(value: float) -> float:
    """``value`` with :data:`RANK_DIGITS` significant digits: the key two scores tie on.

    >>> rank_key(1.99041) == rank_key(1.99037), rank_key(1.9904) == rank_key(1.9906)
    (True, False)
    """
    return _significant(float(value), RANK_DIGITS)
