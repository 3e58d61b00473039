"""How far past the estimated delay the residual base should run: ``lqr-gentle`` on the estimate, plus a bias.

::

    python research/experiments/lag_bias.py [--episodes 30] > research/experiments/lag-bias.txt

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

import argparse

import gymnasium as gym

import sbw_gym  # noqa: F401  (registers the ids)
from agents.training.selection import SCENARIOS, scenario_score
from baselines.presets import preset_for
from baselines.scheduled_lqr import DelayScheduledLQR

SEED = 400_000
BIASES_MS = (0, 10, 20, 30)


def main() -> None:
    """Print each bias's mean and max error per scenario."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=30)
    args = parser.parse_args()
    seeds = list(range(SEED, SEED + args.episodes))
    gentle = preset_for("lqr-gentle", False).kwargs
    print(f"python research/experiments/lag_bias.py --episodes {args.episodes}")
    for env_id in SCENARIOS:
        print(f"\n{env_id}")
        for ms in BIASES_MS:

            def biased(env, bias=ms / 1e3):
                return DelayScheduledLQR.from_env(env, lag_bias=bias, lag_spacing=0.001, **gentle)

            mean, peak = scenario_score(biased, dict(gym.spec(env_id).kwargs), seeds)
            print(f"  lqr-gentle {ms:2d} ms past the estimate: mean {1e3 * mean:.2f} mrad, max {1e3 * peak:.1f} mrad")


if __name__ == "__main__":
    main()
