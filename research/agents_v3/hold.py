"""Does a policy hold the paper's ramp still at long delays, or cycle? ``python -m research.agents_v3.hold``.

::

    python -m research.agents_v3.hold [--policies NAME,...] [--delays 0.12,0.15]

On ``SteerByWire-v2`` (the paper's ramp: 0.175 rad/s for 1 s, then held) at
each delay, one episode per policy (the ramp is deterministic): the mean
tracking error, and over the hold's last 3 s the standard deviation of the
command (A) and of the error (mrad). A policy that settles has both near 0; a
limit cycle shows as a command that keeps swinging. Policies are shipped
agents, ``baselines`` names or ``module:factory`` strings (an agent's base alone). Prints a markdown table.
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

from sbw_gym.features import LEADING

_ERROR = LEADING[2]


def hold(name: str, delay: float) -> tuple[float, float, float]:
    """(mean |error| in mrad, std of the command in A and of the error in mrad over t > 2 s) of ``name``."""
    import agents
    from baselines import POLICIES, make_policy

    env = gym.make("sbw_gym/SteerByWire-v2", delay=delay)
    if ":" in name:  # a module:factory, e.g. an agent's base alone
        from sbw_gym.entry_points import load

        policy = load(name)(env)
    else:
        policy = make_policy(name, env) if name in POLICIES else agents.load(name, env)
    obs, _ = env.reset(seed=0)
    if hasattr(policy, "reset"):
        policy.reset()
    errors, currents, done = [], [], False
    period = env.unwrapped.config.control_period
    while not done:
        out = policy.predict(obs[None])
        action = np.asarray(out[0] if isinstance(out, tuple) else out).reshape(env.action_space.shape)
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(float(obs[_ERROR]))
        currents.append(float(info["current"]))
        done = terminated or truncated
    errors, currents = np.array(errors), np.array(currents)
    late = np.arange(len(errors)) * period > 2.0
    return 1e3 * float(np.abs(errors).mean()), float(currents[late].std()), 1e3 * float(errors[late].std())


def main(argv: list[str] | None = None) -> int:
    """Print the table."""
    import torch

    torch.set_num_threads(1)
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="python -m research.agents_v3.hold", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--policies",
        default="lqr,baselines.factories:lqr_gentle_delay_estimate,baselines.factories:lqr_gentle_delay_estimate_wide,"
        "ppo-residual-all,ppo-residual-every,ppo-residual-network",
        help="comma-separated: agents, baselines names or module:factory strings",
    )
    parser.add_argument("--delays", default="0.12,0.15", help="comma-separated delays (s)")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.policies.split(",") if n.strip()]
    delays = [float(d) for d in args.delays.split(",")]
    print(f"`python -m research.agents_v3.hold {' '.join(argv)}`".replace(" `", "`"))
    print()
    print("| policy | delay (ms) | mean error (mrad) | command std over t > 2 s | error std over t > 2 s (mrad) |")
    print("|---|---:|---:|---:|---:|")
    for name in names:
        for delay in delays:
            mean, current, error = hold(name, delay)
            print(f"| `{name}` | {1e3 * delay:g} | {mean:.2f} | {current:.4g} | {error:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
