"""How coarse the delay estimate's candidate lags can be: ``lqr-gentle`` on the estimate, candidates 1-5 ms apart.

::

    python research/experiments/lag_spacing.py [--episodes 30] > research/experiments/lag-spacing.txt

The estimate runs one observer per candidate lag, 131 per row at 1 ms apart
over 20-150 ms; they are most of the residual base's cost in training
(``benchmarks/training_throughput.py``). This scores ``lqr-gentle`` scheduled on
the estimate with its candidates 1, 2, 3, 4 and 5 ms apart
(``DelayScheduledLQR(lag_spacing=...)``) on the randomized-delay,
randomized-plant and jitter ids, on the episodes of ``lag_bias.py`` (from seed
400000: apart from training, validation and the held-out seeds).
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import sbw_gym  # noqa: F401  (registers the ids)
from agents.training.selection import SCENARIOS, scenario_score
from baselines.presets import preset_for
from baselines.scheduled_lqr import DelayScheduledLQR

SEED = 400_000
SPACINGS_MS = (1, 2, 3, 4, 5)


def main() -> None:
    """Print each spacing's mean and max error per scenario."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=30)
    args = parser.parse_args()
    seeds = list(range(SEED, SEED + args.episodes))
    gentle = preset_for("lqr-gentle", False).kwargs
    print(f"python research/experiments/lag_spacing.py --episodes {args.episodes}")
    for env_id in SCENARIOS:
        print(f"\n{env_id}")
        for ms in SPACINGS_MS:

            def spaced(env, spacing=ms / 1e3):
                return DelayScheduledLQR.from_env(env, schedule="estimate", lag_spacing=spacing, **gentle)

            mean, peak = scenario_score(spaced, dict(gym.spec(env_id).kwargs), seeds)
            count = len(spaced(gym.make(env_id)).lags)
            print(f"  candidates {ms} ms apart ({count:3d}): mean {1e3 * mean:.2f} mrad, max {1e3 * peak:.1f} mrad")


if __name__ == "__main__":
    main()
