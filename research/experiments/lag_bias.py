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


def sweep(script: str, doc: str, variants: dict[str, dict]) -> None:
    """A sweep's command line and output: each variant's mean and max error per scenario.

    ``variants`` maps each output line's label to the options of
    :class:`~baselines.scheduled_lqr.DelayScheduledLQR` on ``lqr-gentle``'s
    tuning (the estimate's candidates at every lag unless given);
    ``script`` is the file's name, ``doc`` its docstring.
    """
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=30)
    args = parser.parse_args()
    seeds = list(range(SEED, SEED + args.episodes))
    gentle = preset_for("lqr-gentle", False).kwargs
    print(f"python research/experiments/{script} --episodes {args.episodes}")
    for env_id in SCENARIOS:
        print(f"\n{env_id}")
        for label, options in variants.items():

            def variant(env, options=options):
                return DelayScheduledLQR.from_env(env, **{"lag_spacing": 0.001, **options}, **gentle)

            mean, peak = scenario_score(variant, dict(gym.spec(env_id).kwargs), seeds)
            print(f"  {label}: mean {1e3 * mean:.2f} mrad, max {1e3 * peak:.1f} mrad")


def main() -> None:
    """Print each bias's mean and max error per scenario."""
    variants = {f"lqr-gentle {ms:2d} ms past the estimate": {"lag_bias": ms / 1e3} for ms in BIASES_MS}
    sweep("lag_bias.py", __doc__, variants)


if __name__ == "__main__":
    main()
