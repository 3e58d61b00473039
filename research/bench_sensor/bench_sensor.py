"""The shipped agent on the bench plant with its sensor's noise and filter switched, beside the LQR.

::

    python research/bench_sensor/bench_sensor.py [--episodes 8] > research/bench_sensor/bench-sensor.txt

The bench (``SteerByWireBench-v1``: 45 ms of transport delay, an angle sensor
with 1 mrad of white noise behind a 35 ms first-order low-pass) is the one
plant of the leaderboard no training id has, and ``ppo-residual-all`` wavers
on it. This scores it and ``lqr`` on the bench's ramp and sine with the
plant's sensor as the preset has it, with a third of the noise, with none,
and with the noise but no filter. The controllers are told the bench's
nominal model every time (``nominal_params="bench"``), so each variant
changes the plant alone. Mean error over the episode and after its first
second, in mrad; episodes from seed 0 (the bench's references are fixed; the
seeds draw the noise).
"""

from __future__ import annotations

import argparse
import dataclasses

import gymnasium as gym
import numpy as np

import agents
from baselines import make_policy
from sbw_gym.evaluation import evaluate
from sbw_gym.params import PRESETS
from sbw_gym.vector_env import SteerByWireVectorEnv

BENCH = PRESETS["bench"]
BENCH_ENV = dict(gym.spec("sbw_gym/SteerByWireBench-v1").kwargs)  # its delay; params and reference set per row
SENSORS = {
    "as the preset (1 mrad noise, 35 ms filter)": BENCH,
    "a third of the noise": dataclasses.replace(BENCH, sensor_noise_std=BENCH.sensor_noise_std / 3),
    "no noise": dataclasses.replace(BENCH, sensor_noise_std=0.0),
    "no filter": dataclasses.replace(BENCH, sensor_filter_time_constant=0.0),
}
POLICIES = {
    "lqr": lambda env: make_policy("lqr", env),
    "ppo-residual-all": lambda env: agents.load("ppo-residual-all", env=env),
}


def main() -> None:
    """Print each policy's errors per reference and sensor (the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=8)
    args = parser.parse_args()
    print(f"python research/bench_sensor/bench_sensor.py --episodes {args.episodes}")
    seeds = list(range(args.episodes))
    for reference in ("bench-ramp", "bench-sine"):
        print(f"\n{reference}: mean error (mrad) over the episode / after its first second")
        for label, params in SENSORS.items():
            cells = []
            for name, factory in POLICIES.items():
                env = SteerByWireVectorEnv(
                    num_envs=len(seeds),
                    **{**BENCH_ENV, "params": params, "reference": reference},
                    nominal_params="bench",
                )
                results = evaluate(factory(env), env=env, seeds=seeds, record=True)
                whole = np.mean([r.metrics.mean_abs_error for r in results])
                late = np.mean([np.abs(r.trajectory.reference - r.trajectory.angle)[1000:].mean() for r in results])
                cells.append(f"{name} {1e3 * whole:5.2f} / {1e3 * late:5.2f}")
            print(f"  {label:44s}" + "   ".join(cells), flush=True)


if __name__ == "__main__":
    main()
