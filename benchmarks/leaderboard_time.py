"""Wall time of ``sbw-leaderboard`` with every shipped policy, nothing cached, against the simulator alone.

Targets on 2 cores: the quick suite under 20 s, the default suite under 60 s.
Runs the command itself (a fresh process: imports, worker start-up, scoring,
tables and figures) into a temporary folder, so that no result comes from
the cache, and prints its wall time, its first estimate of the time and each
policy's seconds of work. Then times the batched simulator alone
on the same episodes: every scenario's episodes for every policy in one
vector env, stepped with zero actions in one held call (``step_held``), and
prints the ratio of the two. Not a test: the times depend on the machine and
on what else runs on it (the load average is printed with them).

    python benchmarks/leaderboard_time.py [--quick] [--jobs N] [--no-plots]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from leaderboard.policies import registered_policies
from leaderboard.suite import DEFAULT_SUITE, QUICK_SUITE, Suite
from sbw_gym.vector_env import SteerByWireVectorEnv

TARGET_SECONDS = {"sbw-suite": 60.0, "sbw-suite-quick": 20.0}


def simulator_seconds(suite: Suite, copies: int) -> float:
    """Seconds the batched simulator takes for ``copies`` times every episode of ``suite``, zero actions held."""
    total = 0.0
    for scenario in suite.scenarios:
        seeds = list(scenario.seeds) * copies
        env = SteerByWireVectorEnv(num_envs=len(seeds), **scenario.env_kwargs())
        env.reset(seed=seeds)
        start = time.perf_counter()
        env.step_held(np.zeros(len(seeds)), env.episode_steps)
        total += time.perf_counter() - start
    return total


def _load() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--quick", action="store_true", help="time the quick suite instead")
    parser.add_argument("--no-plots", action="store_true", help="pass --no-plots to the command")
    args = parser.parse_args()
    suite = QUICK_SUITE if args.quick else DEFAULT_SUITE
    policies = registered_policies()
    episodes = suite.episodes * len(policies)
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "leaderboard.cli", "--out", out, "--jobs", str(args.jobs)]
        command += ["--quick"] if args.quick else []
        command += ["--no-plots"] if args.no_plots else []
        load = _load()
        start = time.perf_counter()
        run = subprocess.run(command, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - start
        lines = run.stderr.strip().splitlines()
        figures = sorted(p.name for p in Path(out).glob("*.png"))
    print(f"sbw-leaderboard{' --quick' if args.quick else ''} --jobs {args.jobs}: exit status {run.returncode}")
    # its progress: the first estimate, then each policy's seconds of work (summed over its jobs)
    print("\n".join(f"  {line}" for line in lines if line.startswith("scoring ") or ", scored" in line))
    print(f"  {lines[-1] if lines else '(no output)'}")
    if run.returncode != 0:
        print("\n".join(f"  {line}" for line in lines if "FAILED" in line or "Error" in line))
    target = TARGET_SECONDS[suite.name]
    print(
        f"{suite.name}: {len(policies)} policies x {suite.episodes} episodes = {episodes} episodes; "
        f"wall time {wall:.1f} s with --jobs {args.jobs} (figures: {len(figures)}); target < {target:.0f} s: "
        f"{'met' if wall < target else 'NOT met'}; load average at start {load:.1f}"
    )
    simulator = simulator_seconds(suite, len(policies))
    print(
        f"the batched simulator alone, the same {episodes} episodes with zero actions held: {simulator:.2f} s "
        f"(one process); the leaderboard takes {wall / simulator:.0f}x that; load average now {_load():.1f}"
    )


if __name__ == "__main__":
    main()
