"""How coarse the delay estimate's candidate lags can be: ``lqr-gentle`` on the estimate, candidates 1-5 ms apart.

::

    python research/delay_estimate/lag_spacing.py [--episodes 30] > research/delay_estimate/lag-spacing.txt

The estimate runs one observer per candidate lag, 131 per row at 1 ms apart
over 20-150 ms; in PPO training they took about half of what the residual
base added to the env's share (``agents/README.md``). This scores ``lqr-gentle`` scheduled on
the estimate with its candidates 1, 2, 3, 4 and 5 ms apart
(``DelayScheduledLQR(lag_spacing=...)``) on the randomized-delay,
randomized-plant and jitter ids, on the episodes of ``lag_bias.py`` (from seed
400000: apart from training, validation and the held-out seeds).
"""

from __future__ import annotations

import gymnasium as gym
from gentle_estimate import gentle_estimate  # (this folder's: the scripts run as files)
from lag_bias import sweep

import sbw_gym  # noqa: F401  (registers the ids)
from agents.training.selection import SCENARIOS

SPACINGS_MS = (1, 2, 3, 4, 5)


def main() -> None:
    """Print each spacing's mean and max error per scenario."""
    env = gym.make(SCENARIOS[0])
    variants = {}
    for ms in SPACINGS_MS:
        count = len(gentle_estimate(lag_spacing=ms / 1e3)(env).lags)
        variants[f"candidates {ms} ms apart ({count:3d})"] = {"lag_spacing": ms / 1e3}
    sweep("lag_spacing.py", __doc__, variants)


if __name__ == "__main__":
    main()
