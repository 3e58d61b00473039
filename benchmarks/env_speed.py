"""Environment throughput, as ratios against Gymnasium's Pendulum-v1 measured in the same run.

Targets: the single env through ``gym.make`` at least 3x Pendulum-v1's steps/s;
the vector env at N = 4096 at least 100x Pendulum-v1's single-env steps/s.

    python benchmarks/env_speed.py [--steps N] [--rounds R]

Every rate is the best of R timed rounds, and the rounds of Pendulum-v1 and of
the single env alternate, so that load from other processes on a shared
machine slows both sides of a ratio alike instead of whichever ran during it.

Performance
-----------
What the speed rests on, roughly in the order it matters:

- One compiled kernel per control step for the whole batch
  (:func:`sbw_gym.simulator.advance`): delay line, physics substeps, sensor,
  metrics, reward and the next observation, no Python per row. The single
  env is the batch of one.
- No reference counting in the kernels (numba's ``_nrt=False``). Numba
  increments and decrements an atomic count for every array handed to an
  inlined helper; inside the row loop those pairs cost more than the physics
  (about 100 ns per row). The kernels allocate nothing, so they need no
  runtime, and an allocation added later fails to compile rather than leak.
- Per-row state in local variables, read once and written once per row. The
  state arrays are views into shared buffers, so the compiler must assume
  they alias and reloads array-held state after every store; the delay-line
  helpers therefore take and return the queue's head and length.
- The command history is a float32 ring written twice, so the newest-first
  window is one contiguous slice; it is copied into the observation through
  row slices, whose indices are provably non-negative, so the copy vectorizes
  (indexing with ``pos + j`` made numba's negative-index wraparound turn it
  into gathers).
- Few kernel arguments: dispatching a compiled call costs about 0.1 us per
  array argument, so the state lives in one float64 and one int64 buffer
  (the named arrays are views) and a step passes four arrays.
- Memory at N = 4096 (several MB of state per step, more than a core's L2):
  each delay line is a ring of (current, arrival) pairs, so a command and its
  arrival time share a cache line; what a step reports (angle, current,
  delay, reference, reward, step) is an outcome block with a row per field.
- The vector env's kernel writes the observations into a fresh array that is
  returned without a copy; rewards and infos are rows of one copy of the
  outcome block, and the actions are validated in one pass. The single env
  reads what it reports with one ``tolist()``.
- Numba's cache checks only the kernel's own file, so the kernels are keyed
  on a hash of ``delay.py`` and ``plant.py`` (a closure value, which numba
  hashes into the cache key): editing the physics recompiles them.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import sbw_gym  # noqa: F401  (registers the ids)

ENV_ID = "sbw_gym/SteerByWire-v1"
REFERENCE_ID = "Pendulum-v1"


class _SingleEnvTimer:
    """One env made with gym.make, stepped with a constant action, resets included."""

    def __init__(self, env_id: str) -> None:
        self.env = gym.make(env_id)
        self.action = np.zeros(self.env.action_space.shape, dtype=np.float32) + 0.1
        self.env.reset(seed=0)
        for _ in range(200):  # warm up (compilation, caches)
            self.env.step(self.action)
        self.env.reset(seed=0)

    def rate(self, steps: int) -> float:
        env, action = self.env, self.action
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return steps / (time.perf_counter() - start)


def single_env_rates(env_ids: list[str], steps: int, rounds: int) -> list[float]:
    """Best steps per second of each env over ``rounds`` alternating rounds of ``steps`` steps."""
    timers = [_SingleEnvTimer(env_id) for env_id in env_ids]
    best = [0.0] * len(timers)
    for _ in range(rounds):
        for j, timer in enumerate(timers):
            best[j] = max(best[j], timer.rate(steps))
    for timer in timers:
        timer.env.close()
    return best


def vector_env_rate(num_envs: int, steps: int, rounds: int) -> float:
    """Best env-steps per second of the batched env with ``num_envs`` plants over ``rounds`` rounds."""
    env = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point")
    actions = np.full((num_envs, 1), 0.1, dtype=np.float32)
    env.reset(seed=0)
    for _ in range(20):
        env.step(actions)
    best = 0.0
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(steps):
            env.step(actions)
        best = max(best, num_envs * steps / (time.perf_counter() - start))
    env.close()
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000, help="single-env steps per round")
    parser.add_argument("--rounds", type=int, default=5, help="timed rounds per rate; the best counts")
    args = parser.parse_args()
    pendulum, ours = single_env_rates([REFERENCE_ID, ENV_ID], args.steps, args.rounds)
    print(f"{REFERENCE_ID} (gym.make)            {pendulum:12,.0f} steps/s")
    print(f"{ENV_ID} (gym.make) {ours:12,.0f} steps/s   {ours / pendulum:6.1f}x {REFERENCE_ID} (target >= 3x)")
    for n in (1, 64, 1024, 4096):
        steps = max(20, args.steps // max(1, n // 4) // 4)
        rate = vector_env_rate(n, steps, args.rounds)
        line = f"vector env N={n:<5}                 {rate:12,.0f} env-steps/s {rate / pendulum:6.1f}x {REFERENCE_ID}"
        if n == 4096:
            line += f"  ({1e9 / rate:.0f} ns per env-step; target >= 100x)"
        print(line)


if __name__ == "__main__":
    main()
