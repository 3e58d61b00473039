r"""Can the network beat the LQR on the bench when it trains on the bench alone? A diagnosis.

::

    python -m research.agents_v3.bench_specialist [--run runs/bench-s0+runs/bench-more-s0] [--episodes 8] \\
        > research/agents_v3/bench-specialist.md

``runs/bench-s0`` is ``bench_specialist.yml``: ``ppo-residual-every``'s network
trained on for 1M decisions on ``SteerByWireBenchRandom-v1`` alone (the
bench's plant and sensor under random references); ``runs/bench-more-s0`` the
same for 2M more from its network (``--init runs/bench-s0/model --decisions
2000000``). The stages are joined by ``+``; a later stage's checkpoints count
the decisions before it. Each checkpoint,
the shipped ``ppo-residual-every`` (supervised) and ``lqr-delay-estimate``
(the bench group's best classical controller) act on the bench's
three references at its 45 ms (``SteerByWireBench-v1`` with the reference
switched) on episodes of seeds 500000 on (the references are fixed; the seeds
draw the sensor's noise; apart from the leaderboard's seeds), and on the
first validation episodes of ``SteerByWireBenchRandom-v1``. Prints each one's
mean error in mrad and its ratio to the classical controller's. Nothing here is selected or
shipped: it says what the network can reach on the bench, not what to ship.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.training.selection import SELECTION_SEEDS, episode_errors
from research.agents_v3.learning_curves import staged_curve

HELD_OUT = 500_000
#: The bench group's best classical controller that reads nothing privileged (research/agents_v3/groups.md).
BEST = "lqr-delay-estimate"
BENCH = dict(gym.spec("sbw_gym/SteerByWireBench-v1").kwargs)
CASES = {
    **{reference: {**BENCH, "reference": reference} for reference in ("bench-ramp", "bench-sine", "bench-chirp")},
    "bench-random (validation)": dict(gym.spec("sbw_gym/SteerByWireBenchRandom-v1").kwargs),
}


def main(argv: list[str] | None = None) -> int:
    """Print the table."""
    import torch

    import agents
    from baselines import make_policy

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--run", default="runs/bench-s0+runs/bench-more-s0", help="the sbw-train log folders of the stages, joined by +"
    )
    parser.add_argument("--every", type=int, default=500_000)
    parser.add_argument("--episodes", type=int, default=8)
    args = parser.parse_args(argv)
    print(f"`python -m research.agents_v3.bench_specialist --run {args.run} --episodes {args.episodes}`\n")
    fixed = list(range(HELD_OUT, HELD_OUT + args.episodes))
    validation = list(SELECTION_SEEDS[: 4 * args.episodes])

    def seeds(case: str) -> list[int]:
        return validation if "validation" in case else fixed

    def row(build: object) -> dict[str, float]:
        return {case: float(episode_errors(build, kwargs, seeds(case))[0].mean()) for case, kwargs in CASES.items()}

    lqr = row(lambda env: make_policy(BEST, env))
    rows = {f"`{BEST}`": lqr, "`ppo-residual-every` (shipped, supervised)": row(
        lambda env: agents.load("ppo-residual-every", env=env))}  # fmt: skip
    stages = [Path(stage) for stage in args.run.split("+")]
    held = {case: kwargs for case, kwargs in CASES.items() if "validation" not in case}
    valid = {case: kwargs for case, kwargs in CASES.items() if "validation" in case}
    curves = (
        staged_curve(stages, args.every, held, tuple(fixed)),
        staged_curve(stages, args.every, valid, tuple(validation)),
    )
    for decisions in sorted(curves[0]):
        rows[f"bench alone, {decisions:,} decisions"] = {
            case: float(np.mean(errors)) for curve in curves for case, errors in curve[decisions].items()
        }
    print(f"Mean error in mrad (ratio to `{BEST}`); bench references on seeds {fixed[0]}-{fixed[-1]}, "
          f"bench-random on validation seeds {validation[0]}-{validation[-1]}.\n")  # fmt: skip
    print("| policy | " + " | ".join(CASES) + " | bench references' mean |")
    print("|---|" + "---:|" * (len(CASES) + 1))
    references = [c for c in CASES if "validation" not in c]
    for name, errors in rows.items():
        cells = [f"{1e3 * errors[c]:.3f} ({errors[c] / lqr[c]:.3f})" for c in CASES]
        mean = np.mean([errors[c] for c in references]) / np.mean([lqr[c] for c in references])
        print(f"| {name} | " + " | ".join(cells) + f" | {mean:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
