"""How policies end the paper's ramp: error by 0.5 s window, and the current's spread over the last 0.5 s.

::

    python research/archive/hold_behaviour/hold_behaviour.py [--seeds 200000 ...] \
        [--policies lqr ppo-residual-robust runs/...]

The scenario is ``random-delay/paper-ramp`` of :mod:`research.compare` (the
ramp to 0.25 rad in 1 s, then 4 s of hold, delay drawn per seed). A policy
is a baselines name, a shipped model name or a model folder. A current that
swings by several A while the reference holds still is a limit cycle, not a
wheel stuck in friction (which holds the current still).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

from baselines import POLICIES
from research.compare import SCENARIOS, policy_factories
from sbw_gym.evaluation import evaluate


def main() -> None:
    """Print one row per seed and policy."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[200000, 200001, 200002, 200003])
    parser.add_argument("--policies", nargs="+", default=["imc-allpole", "lqr", "ppo-residual-robust"])
    args = parser.parse_args()
    kwargs = SCENARIOS["random-delay/paper-ramp"]()
    factories = policy_factories([name for name in args.policies if name not in POLICIES])
    runs = {}
    for name in args.policies:
        env = gym.make("sbw_gym/SteerByWire-v1", **kwargs)
        runs[name] = evaluate(factories[name](env), seeds=args.seeds, env_kwargs=kwargs, record=True)
    print("seed delay policy | mean |e| (mrad) per 0.5 s window | final e (mrad), current over the last 0.5 s (A)")
    for row, seed in enumerate(args.seeds):
        for name, results in runs.items():
            result = results[row]
            trajectory = result.trajectory
            # The samples after each control step (t = 0 left out).
            e = 1e3 * (trajectory.reference - trajectory.angle)[1:]
            c = trajectory.current[1:]
            windows = " ".join(f"{np.abs(w).mean():5.1f}" for w in np.array_split(e, 10))
            print(
                f"{seed} {1e3 * result.delay:3.0f} ms {name:36s} | {windows} | "
                f"{e[-1]:+6.2f}, {c[-500:].mean():+6.2f} +- {c[-500:].std():5.2f}"
            )


if __name__ == "__main__":
    main()
