"""The hold supervisor's settings, chosen on validation episodes: ``python -m research.agents_v3.supervisor``.

::

    python -m research.agents_v3.supervisor [--agent runs/ppo-every-s1/selected-wide] [--episodes 50]
        > research/agents_v3/supervisor.md

Scores an agent without a supervisor and with each setting of a small grid
(:class:`agents.supervisor.HoldSupervisor`: arm, time constant, threshold) on
the validation episodes of six cases (seeds 100000 on, apart from the
training's, the leaderboard's and the held-out ones): the randomized-delay,
randomized-plant-and-everything, jitter, network and bench-random ids, and
long holds (``SteerByWireRandom-v1`` at 120-150 ms with the paper's Coulomb
friction under ramps and steps only, each of which ends in a hold). A
supervisor is a safety layer, so the choice first keeps the settings that
make no case worse (mean error at most :data:`TOLERANCE` times the
unsupervised agent's), then takes the least mean, over the cases, of the
ratio of the two; no leaderboard scenario or seed is used. Prints a
markdown table and the choice; the agent's metadata is not read for a
supervisor (the grid's settings replace it).
"""

from __future__ import annotations

import argparse
import itertools
import sys

import gymnasium as gym
import numpy as np

from agents.registry import load_own
from agents.training.selection import SELECTION_SEEDS
from sbw_gym.evaluation import evaluate
from sbw_gym.references import RandomReference
from sbw_gym.vector_env import SteerByWireVectorEnv

CASES = {
    "long holds": {
        **gym.spec("sbw_gym/SteerByWireRandom-v1").kwargs,
        "delay": (0.12, 0.15),
        "friction": "coulomb",
        "reference": RandomReference(kinds=("ramp", "step")),
    },
    **{
        name: dict(gym.spec(f"sbw_gym/SteerByWire{name}-v1").kwargs)
        for name in ("Random", "RandomAll", "Jitter", "Network", "BenchRandom")
    },
}
GRID = {"arm": (0.3, 0.6, 1.0, 1.5), "time_constant": (0.1, 0.2, 0.5), "threshold": (0.08, 0.12, 0.16)}
#: A supervisor must not make a case worse: its mean error at most this times the unsupervised agent's.
TOLERANCE = 1.005


def errors(agent: str, supervisor: dict | None, kwargs: dict, seeds: list[int]) -> np.ndarray:
    """Mean errors (mrad) of ``agent`` with ``supervisor`` (None: without one) on the episodes ``seeds``."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), **kwargs)
    policy = load_own(agent, env, supervisor=supervisor)
    return 1e3 * np.array([r.metrics.mean_abs_error for r in evaluate(policy, env=env, seeds=seeds)])


def main(argv: list[str] | None = None) -> int:
    """Print the table and the choice."""
    import torch

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agent", default="ppo-residual-every", help="a shipped model's name or a model folder")
    parser.add_argument("--episodes", type=int, default=50)
    args = parser.parse_args(argv)
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be in 1..{len(SELECTION_SEEDS)}, got {args.episodes}")
    seeds = list(SELECTION_SEEDS[: args.episodes])
    print(f"`python -m research.agents_v3.supervisor --agent {args.agent} --episodes {args.episodes}`\n")
    print(f"Mean error (mrad) over {args.episodes} validation episodes per case (seeds {seeds[0]}-{seeds[-1]}).\n")
    names = list(CASES)
    print("| arm (s) | time constant (s) | threshold | " + " | ".join(names) + " | mean ratio |")
    print("|---:|---:|---:|" + "---:|" * (len(names) + 1))
    alone = {name: errors(args.agent, None, CASES[name], seeds).mean() for name in names}
    print("| - | - | none | " + " | ".join(f"{alone[n]:.3f}" for n in names) + " | 1 |", flush=True)
    best = None
    for arm, tc, threshold in itertools.product(*GRID.values()):
        settings = {"arm": arm, "time_constant": tc, "threshold": threshold}
        means = {name: errors(args.agent, settings, CASES[name], seeds).mean() for name in names}
        ratio = float(np.mean([means[n] / alone[n] for n in names]))
        cells = " | ".join(f"{means[n]:.3f}" for n in names)
        print(f"| {arm:g} | {tc:g} | {threshold:g} | {cells} | {ratio:.4f} |", flush=True)
        harmless = all(means[n] <= TOLERANCE * alone[n] for n in names)
        if harmless and (best is None or ratio < best[0]):
            best = (ratio, settings, means)
    if best is None:
        print(f"\nNo setting leaves every case within {TOLERANCE} times the unsupervised agent's error.")
        return 0
    ratio, settings, means = best
    cases = ", ".join(f"{n} {means[n] / alone[n]:.3f}" for n in names)
    print(f"\nChosen (no case above {TOLERANCE} times, then the least mean ratio): {settings}, mean ratio {ratio:.4f}")
    print(f"(per case, supervised over alone: {cases}).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
