"""How far past the estimated delay the residual base should run: ``lqr-gentle`` on the estimate, plus a bias.

::

    python research/delay_estimate/lag_bias.py [--episodes 30] > research/delay_estimate/lag-bias.txt

``lqr-gentle``'s error falls as its fixed lag grows past the true delay
(``jitter-lag.txt``). This scores ``lqr-gentle`` scheduled on the online delay
estimate with the lag it runs 0, 10, 20 and 30 ms past the estimate's choice
(``DelayScheduledLQR(lag_bias=...)``, candidates at every lag, 1 ms apart, as
when it was measured) on the randomized-delay, randomized-plant
and jitter ids, on episodes from seed 400000 (apart from training, validation
and the held-out seeds). ``baselines.factories.lqr_gentle_delay_estimate_ahead``
took 20 ms from it.
"""

from __future__ import annotations

import gymnasium as gym
from gentle_estimate import episodes, gentle_estimate, print_score  # (this folder's: the scripts run as files)

import sbw_gym  # noqa: F401  (registers the ids)
from agents.training.selection import SCENARIOS

BIASES_MS = (0, 10, 20, 30)


def sweep(script: str, doc: str, variants: dict[str, dict]) -> None:
    """A sweep's command line and output: each variant's mean and max error per scenario.

    ``variants`` maps each output line's label to the options of
    :func:`gentle_estimate.gentle_estimate`; ``script`` is the file's name,
    ``doc`` its docstring.
    """
    seeds = episodes(script, doc)
    for env_id in SCENARIOS:
        print(f"\n{env_id}")
        for label, options in variants.items():
            print_score(label, gentle_estimate(**options), dict(gym.spec(env_id).kwargs), seeds)


def main() -> None:
    """Print each bias's mean and max error per scenario."""
    variants = {f"lqr-gentle {ms:2d} ms past the estimate": {"lag_bias": ms / 1e3} for ms in BIASES_MS}
    sweep("lag_bias.py", __doc__, variants)


if __name__ == "__main__":
    main()
