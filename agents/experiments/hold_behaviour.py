"""How policies end the paper's ramp: error by 0.5 s window, and the current's spread over the last 0.5 s.

::

    python agents/experiments/hold_behaviour.py [--seeds 200000 ...] [--policies lqr ppo-residual-robust runs/...]

The scenario is ``random-delay/paper-ramp`` of :mod:`agents.compare` (the
ramp to 0.25 rad in 1 s, then 4 s of hold, delay drawn per seed). A policy
is a baselines name, a shipped model name or a model folder. A current that
swings by several A while the reference holds still is a limit cycle, not a
wheel stuck in friction (which holds the current still).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import agents
from agents.compare import SCENARIOS
from baselines import POLICIES, make_policy


def _policy(name: str, env: gym.Env) -> object:
    if name in POLICIES:
        return make_policy(name, env)
    return agents.make(env, name=name)


def main() -> None:
    """Print one row per seed and policy."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[200000, 200001, 200002, 200003])
    parser.add_argument("--policies", nargs="+", default=["imc-allpole", "lqr", "ppo-residual-robust"])
    args = parser.parse_args()
    kwargs = SCENARIOS["random-delay/paper-ramp"]()
    env = gym.make("sbw_gym/SteerByWire-v0", **kwargs)
    print("seed delay policy | mean |e| (mrad) per 0.5 s window | final e (mrad), current over the last 0.5 s (A)")
    for seed in args.seeds:
        for name in args.policies:
            policy = _policy(name, env)
            obs, _ = env.reset(seed=seed)
            errors, currents, start, done = [], [], True, False
            while not done:
                action, _ = policy.predict(obs[None], episode_start=np.array([start]), deterministic=True)
                start = False
                obs, _, terminated, truncated, info = env.step(action[0])
                errors.append(info["reference"] - info["angle"])
                currents.append(info["current"])
                done = terminated or truncated
            e, c = 1e3 * np.array(errors), np.array(currents)
            windows = " ".join(f"{np.abs(w).mean():5.1f}" for w in np.array_split(e, 10))
            print(
                f"{seed} {1e3 * info['delay']:3.0f} ms {name:36s} | {windows} | "
                f"{e[-1]:+6.2f}, {c[-500:].mean():+6.2f} +- {c[-500:].std():5.2f}"
            )


if __name__ == "__main__":
    main()
