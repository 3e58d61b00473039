"""What the experiments on ``lqr-gentle`` scheduled on the delay estimate share.

``jitter_lag.py``, ``lag_bias.py`` and ``lag_spacing.py`` score their
variants of :class:`~baselines.scheduled_lqr.DelayScheduledLQR` on the same
episodes, from seed 400000 (apart from training, validation and the held-out
seeds), and print the same lines.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from agents.training.selection import scenario_score
from baselines.presets import preset_for
from baselines.scheduled_lqr import DelayScheduledLQR

SEED = 400_000


def episodes(script: str, doc: str) -> list[int]:
    """The seeds ``--episodes`` asks for (default 30), once ``script``'s command line is printed (``doc``: its help)."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=30)
    args = parser.parse_args()
    print(f"python research/delay_estimate/{script} --episodes {args.episodes}")
    return list(range(SEED, SEED + args.episodes))


def gentle_estimate(**options: object) -> Callable[[object], DelayScheduledLQR]:
    """A factory of ``lqr-gentle`` on the delay estimate with ``options``, a candidate at every lag (1 ms) unless given.

    1 ms is the spacing these experiments were first measured at.
    """
    gentle = preset_for("lqr-gentle", False).kwargs

    def factory(env):
        return DelayScheduledLQR.from_env(env, **{"lag_spacing": 0.001, **options}, **gentle)

    return factory


def print_score(label: str, factory: Callable, env_kwargs: dict, seeds: list[int]) -> None:
    """One line: ``factory``'s mean and max error on the episodes of ``env_kwargs`` and ``seeds``."""
    mean, peak = scenario_score(factory, env_kwargs, seeds)
    print(f"  {label}: mean {1e3 * mean:.2f} mrad, max {1e3 * peak:.1f} mrad")
