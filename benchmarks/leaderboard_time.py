"""Wall time of the default leaderboard run with every baseline (target: under 2 minutes on 2 cores).

Runs ``sbw-suite`` with all of ``baselines.POLICIES`` (no SB3 models, no
plots) into a temporary folder and prints the time and episodes/s. Not a
test: the time depends on the machine and on what else runs on it.

    python benchmarks/leaderboard_time.py [--jobs N] [--quick]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from leaderboard.runner import run_suite
from leaderboard.suite import DEFAULT_SUITE, QUICK_SUITE

TARGET_SECONDS = 120.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--quick", action="store_true", help="time the quick suite instead")
    args = parser.parse_args()
    import baselines

    suite = QUICK_SUITE if args.quick else DEFAULT_SUITE
    policies = dict(baselines.POLICIES)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        summary = run_suite(suite, policies, out, jobs=args.jobs, progress=False)
        wall = time.perf_counter() - start
    failures = summary.document["failures"]
    jobs = len(suite.scenarios) * len(policies)
    print(
        f"{suite.name} v{suite.version}: {len(policies)} baselines x {len(suite.scenarios)} scenarios = {jobs} jobs, "
        f"{summary.episodes_run} episodes of {suite.scenarios[0].episode_duration:g} s"
    )
    print(
        f"wall time {wall:.1f} s with --jobs {args.jobs} ({summary.episodes_run / wall:.1f} episodes/s, "
        f"{wall / jobs * args.jobs:.2f} s per job per worker); target < {TARGET_SECONDS:.0f} s: "
        f"{'met' if wall < TARGET_SECONDS else 'NOT met'}; load average at start {load:.1f}"
    )
    cpu = summary.document["run"]["job_cpu_time_s"]
    print(
        f"CPU time of the jobs {cpu:.1f} s ({cpu / jobs:.2f} s per job): on an otherwise idle machine about "
        f"{cpu / args.jobs:.0f} s of wall time plus worker start-up"
    )
    for f in failures:
        print(f"FAILED {f['policy']} ({f['scenario'] or 'check'}): {f['error']}")


if __name__ == "__main__":
    main()
