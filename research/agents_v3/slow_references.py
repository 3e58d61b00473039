r"""Where does the agent lose to the LQR? Sines by amplitude and frequency, on the paper's plant and the bench's.

::

    python -m research.agents_v3.slow_references [--policy ppo-residual-every] [--delay 0.045] \\
        > research/agents_v3/slow-references.md

On ``SteerByWire-v2`` (the paper's plant and friction) and ``SteerByWireBench-v1``
(the bench's plant and sensor), both at ``--delay``, with the reference a sine of
each amplitude and frequency of the grid: one episode each (held-out seed
500000: the bench's noise; the paper's plant draws nothing), the policy's mean
error over ``lqr-delay-estimate``'s. A ratio above 1 is where the policy is
worse. An agent that ships a network of its own for the bench's plant
(``agent.plants``, :mod:`agents.plants`) acts on the bench twice: as shipped,
and with the network (and settings) it has on every other plant. Prints the
markdown tables, rows the amplitudes, columns the frequencies.
"""

from __future__ import annotations

import argparse
import functools
import sys

import numpy as np

from agents.training.selection import episode_errors
from sbw_gym.references import Sine

AMPLITUDES = (0.02, 0.05, 0.1, 0.2, 0.3)
FREQUENCIES = (0.05, 0.1, 0.2, 0.5, 1.0, 1.5)
PLANTS = {
    "the paper's plant (`SteerByWire-v2`)": "SteerByWire-v2",
    "the bench (`SteerByWireBench-v1`)": "SteerByWireBench-v1",
}
BEST = "lqr-delay-estimate"
SEED = 500_000


def builder(policy: str, own: bool = False) -> object:
    """``env -> policy`` of a baselines name or a shipped agent; ``own``: the agent's own network on every plant."""
    import agents
    from agents.registry import load_own
    from baselines import POLICIES, make_policy

    if policy in POLICIES:
        return functools.partial(make_policy, policy)
    return functools.partial(load_own if own else agents.load, policy)


def ratios(build: object, env_id: str, delay: float) -> np.ndarray:
    """(amplitudes, frequencies): the mean error of ``build(env)`` over the LQR's, one episode per sine."""
    import gymnasium as gym

    from baselines import make_policy

    kwargs = dict(gym.spec(f"sbw_gym/{env_id}").kwargs)
    out = np.empty((len(AMPLITUDES), len(FREQUENCIES)))
    for i, amplitude in enumerate(AMPLITUDES):
        for j, frequency in enumerate(FREQUENCIES):
            case = {**kwargs, "delay": delay, "reference": Sine(amplitude=amplitude, frequency=frequency)}
            best = episode_errors(lambda env: make_policy(BEST, env), case, [SEED])[0, 0]
            out[i, j] = episode_errors(build, case, [SEED])[0, 0] / best
    return out


def main(argv: list[str] | None = None) -> int:
    """Print the tables."""
    import torch

    from agents.registry import read_metadata
    from baselines import POLICIES

    torch.set_num_threads(1)
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--policy", default="ppo-residual-every", help="a shipped agent or a baselines name")
    parser.add_argument("--delay", type=float, default=0.045, help="the delay (s), 0.02-0.15")
    args = parser.parse_args(argv)
    if not 0.02 <= args.delay <= 0.15:
        parser.error(f"--delay must be 0.02-0.15 s, got {args.delay}")
    print(f"`python -m research.agents_v3.slow_references {' '.join(argv)}`".replace(" `", "`"))
    print()
    delay = f"{1e3 * args.delay:g} ms"
    print(f"`{args.policy}`'s mean error over `{BEST}`'s on one episode of a sine reference, at {delay};")
    print("rows: amplitude (rad), columns: frequency (Hz). Above 1: the policy is worse.")
    cases = [(title, env_id, False) for title, env_id in PLANTS.items()]
    if args.policy not in POLICIES and (read_metadata(args.policy).get("agent") or {}).get("plants"):
        cases.append(("the bench, the agent's own network (as on every other plant)", "SteerByWireBench-v1", True))
    for title, env_id, own in cases:
        table = ratios(builder(args.policy, own), env_id, args.delay)
        print()
        print(f"On {title}:")
        print()
        print("| amplitude | " + " | ".join(f"{f:g} Hz" for f in FREQUENCIES) + " |")
        print("|---:|" + "---:|" * len(FREQUENCIES))
        for amplitude, row in zip(AMPLITUDES, table, strict=True):
            print(f"| {amplitude:g} | " + " | ".join(f"{r:.2f}" for r in row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
