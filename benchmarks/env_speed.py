"""Environment throughput, as ratios against Gymnasium's Pendulum-v1 measured in the same run.

Targets: the single env through ``gym.make`` at least 3x Pendulum-v1's steps/s;
the vector env at N = 4096 at least 200x Pendulum-v1's single-env steps/s. With
the network on (``SteerByWireNetwork-v1``: both links, the bus, burst losses),
the single env at least 3x and the vector env at N = 4096 at least 150x; the
line "horizon 10" sends horizon packets of ten commands.

    python benchmarks/env_speed.py [--steps N] [--rounds R]

Every rate is the best of R timed rounds (the median is printed beside it),
and every timed round of every env follows a round of Pendulum-v1; each ratio
is against Pendulum-v1's best round in the whole run. So load from other
processes on a shared machine slows both sides of a ratio alike instead of
whichever ran during it. A vector env's round is at least 100 batched steps
(50 x ``--steps`` env-steps, at most ``--steps`` batched steps): the first
steps after a Pendulum-v1 round cost more than the later ones (at N = 4096,
medians of 8 rounds: 833, 538 and 402 us for the first three against 365 us
from the tenth on), which rounds of 20 steps counted as a tenth of their time.

The vector env holds a constant action 0.1 (6 A), under which each wheel soon
sticks in its friction band; the line "random actions" draws each action
uniformly in [-1, 1] every step, a moving wheel that stops or reverses inside
about one control period in seven (the kernel's costliest case).

Performance
-----------
What the speed rests on, roughly in the order it matters:

- One compiled kernel per control step for the whole batch
  (:func:`sbw_gym.kernels.advance`): delay line, plant, sensor, metrics,
  reward and the next observation, no Python per row. The single env is the
  batch of one.
- The plant integrated exactly over spans of constant current, tabulated per
  span length (:mod:`sbw_gym.plant`): a control period is one span, or two
  where a delayed command arrives inside it, instead of ten physics steps;
  a span in which the velocity reaches zero is resolved by Newton's method
  on its Taylor series (rare, and the costliest path). A row keeps its last
  tanh with the angle it was taken at, so a stuck wheel takes none.
- The observation dominates what is left at N = 4096: 816 bytes written and
  800 bytes of command history read per env-step, a working set of about
  20 MB that lives in the shared L3 cache, not in a core's L2.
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
- Numba's cache checks only the kernel's own file (``kernels.py``), so the
  kernels are keyed on a hash of the modules they inline from, ``delay.py``,
  ``feedback.py``, ``plant.py`` and ``state.py`` (a closure value, which numba
  hashes into the cache key): editing the physics or the state's layout
  recompiles them.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import sbw_gym  # noqa: F401  (registers the ids)

ENV_ID = "sbw_gym/SteerByWire-v1"
NETWORK_ID = "sbw_gym/SteerByWireNetwork-v1"
REFERENCE_ID = "Pendulum-v1"


class _SingleEnvTimer:
    """One env made with gym.make, stepped with a constant action, resets included."""

    def __init__(self, env_id: str, **kwargs: object) -> None:
        self.env = gym.make(env_id, **kwargs)
        self.action = np.zeros(self.env.action_space.shape, dtype=np.float32) + 0.1
        self.env.reset(seed=0)
        for _ in range(200):  # warm up (compilation, caches)
            self.env.step(self.action)
        self.env.reset(seed=0)
        self.best = 0.0

    def rate(self, steps: int) -> float:
        """Steps per second over ``steps`` steps; the best so far is kept in :attr:`best`."""
        env, action = self.env, self.action
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        rate = steps / (time.perf_counter() - start)
        self.best = max(self.best, rate)
        return rate


class _VectorEnvTimer:
    """The batched env with ``num_envs`` plants, under a constant action or random ones."""

    def __init__(self, num_envs: int, random_actions: bool = False, env_id: str = ENV_ID, **kwargs: object) -> None:
        self.env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
        self.num_envs = num_envs
        rng = np.random.default_rng(0)
        shape = (64 if random_actions else 1, num_envs, self.env.single_action_space.shape[0])
        uniform = rng.uniform(-1, 1, shape).astype(np.float32)
        self.actions = uniform if random_actions else np.full(shape, 0.1, np.float32)
        self.env.reset(seed=0)
        for j in range(20):
            self.env.step(self.actions[j % shape[0]])
        self.rates: list[float] = []

    def rate(self, steps: int) -> float:
        """Env-steps per second over ``steps`` batched steps; every round's is kept in :attr:`rates`."""
        env, actions, pool = self.env, self.actions, self.actions.shape[0]
        start = time.perf_counter()
        for j in range(steps):
            env.step(actions[j % pool])
        rate = self.num_envs * steps / (time.perf_counter() - start)
        self.rates.append(rate)
        return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000, help="single-env steps per round")
    parser.add_argument("--rounds", type=int, default=5, help="timed rounds per rate; the best counts")
    args = parser.parse_args()
    pendulum = _SingleEnvTimer(REFERENCE_ID)
    singles = {ENV_ID: _SingleEnvTimer(ENV_ID), NETWORK_ID: _SingleEnvTimer(NETWORK_ID)}
    # name: (timer, target ratio or None)
    vectors = {f"N={n}": (_VectorEnvTimer(n), 200 if n == 4096 else None) for n in (1, 64, 1024, 4096)}
    vectors["N=4096 random actions"] = (_VectorEnvTimer(4096, random_actions=True), None)
    vectors["N=4096 network"] = (_VectorEnvTimer(4096, env_id=NETWORK_ID), 150)
    vectors["N=4096 network, horizon 10"] = (_VectorEnvTimer(4096, env_id=NETWORK_ID, horizon=10), None)
    for _ in range(args.rounds):
        pendulum.rate(args.steps)
        for timer in singles.values():
            timer.rate(args.steps)
        for timer, _ in vectors.values():
            pendulum.rate(args.steps // 4)
            timer.rate(min(args.steps, max(100, 50 * args.steps // timer.num_envs)))
    reference = pendulum.best
    print(f"{REFERENCE_ID} (gym.make)                   {reference:12,.0f} steps/s")
    for env_id, timer in singles.items():
        ratio = timer.best / reference
        print(f"{env_id + ' (gym.make)':<45}{timer.best:12,.0f} steps/s   {ratio:6.1f}x {REFERENCE_ID} (target >= 3x)")
    for name, (timer, target) in vectors.items():
        rate, median = max(timer.rates), float(np.median(timer.rates))
        line = f"vector env {name:<34}{rate:12,.0f} env-steps/s {rate / reference:6.1f}x {REFERENCE_ID}"
        line += f" (median {median / reference:5.1f}x)"
        if timer.num_envs == 4096:
            line += f"  {1e9 / rate:.0f} ns per env-step" + (f"; target >= {target}x" if target else "")
        print(line)


if __name__ == "__main__":
    main()
