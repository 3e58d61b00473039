"""The paper's tracking-error metrics, and the effort measures beside them.

The paper scores a run by the maximum and the mean of ``|delta_ref - delta|``
over all samples of the run (section 4). Samples are taken every control
period, from t = 0 to the end of the episode inclusive.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["EpisodeMetrics", "tracking_metrics"]


class EpisodeMetrics(NamedTuple):
    """Metrics of one episode.

    Attributes
    ----------
    max_abs_error
        max |r - delta| over the samples (rad), the paper's maximum tracking error.
    mean_abs_error
        mean |r - delta| over the samples (rad), the paper's average tracking error.
    rms_error
        root mean square of r - delta (rad).
    rms_current
        root mean square of the commanded current (A), the control effort.
    saturation_fraction
        fraction of steps whose command was at the current limit.
    steps
        number of control steps (the samples are steps + 1, t = 0 included).
    packets_sent
        command packets the controller sent (one per step).
    packets_lost
        command packets the network lost (``packet_loss``).
    packets_stale
        command packets that arrived after a newer one and were dropped.
    """

    max_abs_error: float
    mean_abs_error: float
    rms_error: float
    rms_current: float
    saturation_fraction: float
    steps: int
    packets_sent: int = 0
    packets_lost: int = 0
    packets_stale: int = 0


def tracking_metrics(reference: np.ndarray, angle: np.ndarray) -> tuple[float, float, float]:
    """(max, mean, rms) of ``|reference - angle|`` over paired samples.

    >>> tracking_metrics(np.array([0.0, 1.0, 2.0]), np.array([0.0, 0.5, 2.0]))
    (0.5, 0.16666666666666666, 0.28867513459481287)
    """
    reference = np.asarray(reference, dtype=float)
    angle = np.asarray(angle, dtype=float)
    if reference.shape != angle.shape or reference.size == 0:
        raise ValueError(
            f"reference and angle must have the same non-empty shape, got {reference.shape}, {angle.shape}"
        )
    error = np.abs(reference - angle)
    return float(error.max()), float(error.mean()), float(np.sqrt(np.mean(error**2)))
