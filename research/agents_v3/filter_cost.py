r"""What a correction filter does to the every-condition network on each plant: validation episodes only.

::

    python -m research.agents_v3.filter_cost [--episodes 24] > research/agents_v3/filter-cost.md

The shipped ``ppo-residual-every``'s own network (supervised, as shipped on
the paper's plant) with its decisions low-passed at each time constant of
``--filters`` (:mod:`agents.smoothing`; 0: none), on the first ``--episodes``
validation episodes (``agents.training.selection.SELECTION_SEEDS``) of the
randomized-delay, jitter, network and bench-random ids, as a ratio to
``lqr-delay-estimate``'s mean error on the same episodes. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import functools
import sys

import gymnasium as gym

from agents.registry import load_own
from agents.smoothing import CorrectionFilter
from agents.training.selection import SELECTION_SEEDS, episode_errors

IDS = ("SteerByWireRandom-v1", "SteerByWireJitter-v1", "SteerByWireNetwork-v1", "SteerByWireBenchRandom-v1")
BEST = "lqr-delay-estimate"
AGENT = "ppo-residual-every"


def main(argv: list[str] | None = None) -> int:
    """Print the table."""
    import torch

    from baselines import make_policy

    torch.set_num_threads(1)
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=24)
    parser.add_argument("--filters", default="0,0.02,0.05,0.1", help="time constants (s), comma-separated")
    args = parser.parse_args(argv)
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be 1-{len(SELECTION_SEEDS)}, got {args.episodes}")
    seeds = list(SELECTION_SEEDS[: args.episodes])
    lags = [float(f) for f in args.filters.split(",")]
    print(f"`python -m research.agents_v3.filter_cost {' '.join(argv)}`".replace(" `", "`"))
    print()
    print(f"`{AGENT}`'s own network's mean error over `{BEST}`'s on {len(seeds)} validation episodes per id")
    print(f"(seeds {seeds[0]}-{seeds[-1]}), its decisions low-passed at each time constant.")
    print()
    print("| id | " + " | ".join("no filter" if lag == 0 else f"{1e3 * lag:g} ms" for lag in lags) + " |")
    print("|---|" + "---:|" * len(lags))
    for env_id in IDS:
        kwargs = dict(gym.spec(f"sbw_gym/{env_id}").kwargs)
        best = episode_errors(lambda env: make_policy(BEST, env), kwargs, seeds)[0].mean()
        cells = []
        for lag in lags:
            smoothing = CorrectionFilter(lag).to_dict() if lag > 0 else None
            build = functools.partial(load_own, AGENT, correction_filter=smoothing)
            cells.append(f"{episode_errors(build, kwargs, seeds)[0].mean() / best:.3f}")
        print(f"| `{env_id}` | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
