"""What per-command jitter costs each controller, over the delay its acting command effectively has.

::

    python research/delay_estimate/jitter_cost.py [--episodes 30] > research/delay_estimate/jitter-cost.txt

Under 90 +- 30 ms of jitter the command acting at any time is the newest that
has arrived, and its age is 69 ms in the median (5-95%: 63-78 ms;
``jitter-lag.txt``). This prints each policy's mean and max error on the
jitter id, on the same scenario with a fixed 69 ms delay (what the acting
command's median age would be without its spread) and with a fixed 90 ms (the
base delay without jitter), and the cost of the jitter: the error on the
jitter id over the error at a fixed 69 ms; and, on the jitter id, how far the
current acting on the plant strays from the command issued 69 ms before (the
rms of their difference: the perturbation the jitter's spread adds to the
input) and how fast the commands move (the mean of |u_k - u_k-1|). The agents are the shipped
``ppo-residual-all`` (on the delay estimate's base,
``baselines.factories:lqr_gentle_delay_estimate``, also scored alone) and
``ppo-residual-long`` (on the IMC, trained without jitter). Episodes from
seed 400000 on, apart from training, validation and the held-out seeds.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gentle_estimate import episodes  # (this folder's: the scripts run as files)

import agents
from agents.training.selection import scenario_score
from baselines import make_policy
from sbw_gym.entry_points import load
from sbw_gym.evaluation import evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

JITTER = dict(gym.spec("sbw_gym/SteerByWireJitter-v1").kwargs)
SCENARIOS = {
    "jitter, 90 +- 30 ms": JITTER,
    "fixed 69 ms": {**JITTER, "delay": 0.069, "delay_jitter": 0.0},
    "fixed 90 ms": {**JITTER, "delay_jitter": 0.0},
}
POLICIES = {
    "imc-allpole": lambda env: make_policy("imc-allpole", env),
    "lqr": lambda env: make_policy("lqr", env),
    "lqr-gentle": lambda env: make_policy("lqr-gentle", env),
    "lqr-delay-estimate": lambda env: make_policy("lqr-delay-estimate", env),
    "lqr-gentle on the delay estimate": lambda env: load("baselines.factories:lqr_gentle_delay_estimate")(env),
    "ppo-residual-all": lambda env: agents.load("ppo-residual-all", env=env),
    "ppo-residual-long": lambda env: agents.load("ppo-residual-long", env=env),
}


AGE_STEPS = 69  # the acting command's median age under 90 +- 30 ms, in 1 ms control periods


def on_jitter(factory, seeds: list[int]) -> tuple[tuple[float, float], float, float]:
    """On the jitter id, from one recorded run: the score, as :func:`scenario_score`'s, and the input's spread.

    The spread is the rms of (acting current - the command AGE_STEPS before) (A) and the mean |u_k - u_k-1| (A).
    """
    env = SteerByWireVectorEnv(num_envs=len(seeds), **JITTER)
    results = evaluate(factory(env), env=env, seeds=seeds, record=True)
    spread, rate = [], []
    for result in results:
        command, current = result.trajectory.command, result.trajectory.current[:-1]  # both at t_k, k < N
        spread.append(np.sqrt(np.mean((current[AGE_STEPS:] - command[:-AGE_STEPS]) ** 2)))
        rate.append(np.mean(np.abs(np.diff(command))))
    score = (
        float(np.mean([r.metrics.mean_abs_error for r in results])),
        float(np.mean([r.metrics.max_abs_error for r in results])),
    )
    return score, float(np.mean(spread)), float(np.mean(rate))


def main() -> None:
    """Print each policy's errors per scenario and its jitter cost (the module docstring)."""
    seeds = episodes("jitter_cost.py", __doc__)
    names = list(SCENARIOS)
    print(f"\nmean error (mrad) on {len(seeds)} episodes; max error in brackets; cost = jitter / fixed 69 ms")
    print("on the jitter id: rms(current - command 69 ms before) and mean |u_k - u_k-1|, in A")
    header = "".join(f"{n:>22s}" for n in names)
    print(f"{'policy':34s}{header}{'cost':>8s}{'rms':>8s}{'|du|':>8s}")
    for label, factory in POLICIES.items():
        jitter, spread, rate = on_jitter(factory, seeds)
        scores = [jitter, *(scenario_score(factory, kwargs, seeds) for kwargs in list(SCENARIOS.values())[1:])]
        cells = "".join(f"{1e3 * mean:>13.2f} ({1e3 * peak:5.1f})" for mean, peak in scores)
        print(f"{label:34s}{cells}{scores[0][0] / scores[1][0]:>8.3f}{spread:>8.2f}{rate:>8.3f}", flush=True)


if __name__ == "__main__":
    main()
