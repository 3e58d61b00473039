"""Environment throughput, as ratios against Gymnasium's Pendulum-v1 measured in the same run.

Targets: the single env through ``gym.make`` at least 3x Pendulum-v1's steps/s;
the vector env at N = 4096 at least 100x Pendulum-v1's single-env steps/s.

    python benchmarks/env_speed.py [--steps N]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import sbw_gym  # noqa: F401  (registers the ids)

ENV_ID = "sbw_gym/SteerByWire-v0"


def single_env_rate(env_id: str, steps: int) -> float:
    """Steps per second of one env made with gym.make, a constant action, resets included."""
    env = gym.make(env_id)
    action = np.zeros(env.action_space.shape, dtype=np.float32) + 0.1
    env.reset(seed=0)
    for _ in range(200):  # warm up (compilation, caches)
        env.step(action)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def vector_env_rate(num_envs: int, steps: int) -> float:
    """Env-steps per second of the batched env with ``num_envs`` plants."""
    env = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point")
    actions = np.full((num_envs, 1), 0.1, dtype=np.float32)
    env.reset(seed=0)
    for _ in range(20):
        env.step(actions)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(actions)
    rate = num_envs * steps / (time.perf_counter() - start)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000, help="single-env steps per measurement")
    args = parser.parse_args()
    pendulum = single_env_rate("Pendulum-v1", args.steps)
    ours = single_env_rate(ENV_ID, args.steps)
    print(f"Pendulum-v1 (gym.make)            {pendulum:12,.0f} steps/s")
    print(f"{ENV_ID} (gym.make) {ours:12,.0f} steps/s   {ours / pendulum:6.1f}x Pendulum-v1 (target >= 3x)")
    for n in (1, 64, 1024, 4096):
        steps = max(20, args.steps // max(1, n // 4) // 4)
        rate = vector_env_rate(n, steps)
        line = f"vector env N={n:<5}                 {rate:12,.0f} env-steps/s {rate / pendulum:6.1f}x Pendulum-v1"
        if n == 4096:
            line += f"  ({1e9 / rate:.0f} ns per env-step; target >= 100x)"
        print(line)


if __name__ == "__main__":
    main()
