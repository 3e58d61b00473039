"""Where the wall time of ``sbw-leaderboard --no-cache`` goes beside its simulation: the run's fixed cost.

Runs the command's own code (``leaderboard.cli``) in a fresh process, with
every shipped policy and nothing taken from the cache, into a temporary
folder (and a temporary cache), and prints a table of its steps: the
interpreter and imports, listing the policies, the worker pool's start, the
behaviour probes (each policy's), the timing probes, the jobs, results.json,
the tables and CSV, the figures, the web page and the exit. Wall times are
the main process's; CPU times are those of the tasks in the workers (each
task's own, :class:`leaderboard.workers.TaskTime`) or of the main process.

Two ratios are printed, measured in the same run. Against the jobs: the
wall time after the imports over the jobs' wall time (their episodes, the
policies' own actions included; everything else after the imports, the
listing, the workers' start-up, the probes and the outputs, is the fixed
cost). Against the simulation, the figure the target is set on:

    ratio = (total wall - interpreter and imports) / simulation   (target <= 5)

where *simulation* is the batched simulator alone on the same episodes with
zero actions held (``benchmarks/leaderboard_time.py``), the floor no policy
can go under; what lies between the two ratios is the policies' own work.
Not a test: the times depend on the machine and what else runs on it (the
load average is printed with them).

    python benchmarks/leaderboard_overhead.py [--quick] [--jobs N] [--no-plots] [--no-html]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

TARGET_RATIO = 5.0


def _child(argv: list[str], started: float) -> None:
    """In the fresh process: time the imports, run the command, print the timings as JSON (the last line)."""
    top = time.time()
    cpu_top = time.process_time()
    from leaderboard import cli

    imported, imported_at, cpu_imported = time.time(), time.perf_counter(), time.process_time()
    record: dict = {}
    status = cli._run(argv, record)
    summary = record["summary"]
    timings = {
        "status": status,
        "interpreter": top - started,
        "imports": imported - top,
        "imports_cpu": cpu_imported - cpu_top,
        "listing": record["run"] - imported_at,
        "phases": list(summary.phases),
        "pool_ready": summary.pool_ready,
        "pool close": record["scored"] - record["run"] - summary.wall_time,
        "outputs": record["outputs"],
        "main_cpu": time.process_time() - cpu_top,
        "tasks": [(t.function, t.label, t.wall_time, t.cpu_time) for t in summary.task_times],
        # the first task's start, in seconds after the run's start (the workers' start-up before it)
        "first_task": min((t.started for t in summary.task_times), default=float("nan"))
        - (time.time() - time.perf_counter() + record["run"]),
        "episodes": summary.episodes_run,
    }
    sys.stdout.flush()
    print("\n" + json.dumps(timings))


def _load() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def _row(name: str, wall: float | None, cpu: float | None = None, note: str = "") -> str:
    w = "" if wall is None else f"{wall:8.2f}"
    c = "" if cpu is None else f"{cpu:8.2f}"
    return f"| {name:<40} | {w:>8} | {c:>8} | {note}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--quick", action="store_true", help="the quick suite (what the target is set on)")
    parser.add_argument("--no-plots", action="store_true", help="pass --no-plots to the command")
    parser.add_argument("--no-html", action="store_true", help="pass --no-html to the command")
    parser.add_argument("--child", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    parser.add_argument("--started", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(args.child, args.started)
        return
    with tempfile.TemporaryDirectory() as folder:
        argv = ["--no-cache", "--no-progress", "--jobs", str(args.jobs), "--out", os.path.join(folder, "out")]
        argv += ["--cache", os.path.join(folder, "cache")]
        argv += ["--quick"] * args.quick + ["--no-plots"] * args.no_plots + ["--no-html"] * args.no_html
        load = _load()
        started = time.time()
        command = [sys.executable, __file__, "--started", repr(started), "--child", *argv]
        run = subprocess.run(command, capture_output=True, text=True, check=False)
        total = time.time() - started
    if run.returncode != 0 or not run.stdout.strip():
        sys.exit(f"the run failed (exit status {run.returncode}):\n{run.stderr[-3000:]}")
    t = json.loads(run.stdout.strip().splitlines()[-1])
    tasks = t["tasks"]
    by_function: dict[str, list] = {}
    for function, label, wall, cpu in tasks:
        by_function.setdefault(function, []).append((label, wall, cpu))
    phases = dict(t["phases"])
    jobs = by_function.get("run_job", [])
    jobs_time = sum(wall for _, wall, _ in jobs)
    imports = t["interpreter"] + t["imports"]
    after = total - imports
    ratio = after / phases["jobs"]
    lines = [
        f"sbw-leaderboard{' --quick' * args.quick} --no-cache --jobs {args.jobs}: exit status {t['status']}, "
        f"{t['episodes']} episodes; load average at start {load:.1f}",
        f"| {'step':<40} | wall (s) |  CPU (s) | CPU: the tasks' own in the workers, else the main process's",
        "|" + "-" * 42 + "|" + "-" * 10 + "|" + "-" * 10 + "|",
        _row("interpreter start", t["interpreter"]),
        _row("imports", t["imports"], t["imports_cpu"]),
        _row("server request, listing the policies", t["listing"]),
        _row("run start (kernel check, pool)", phases["start"]),
    ]
    if t["pool_ready"] is not None:
        lines.append(_row("  (pool made, from run start)", t["pool_ready"], None, "in the background"))
    lines.append(_row("  (first task started, from run start)", t["first_task"], None, "workers' start-up"))
    for functions, phase, title in (
        (("assess_entry", "assess_and_probe"), "behaviour probes", "behaviour (and timing) probes"),
        (("probe_entry",), "timing probes", "timing probes, job planning"),
    ):
        done = [task for function in functions for task in by_function.get(function, [])]
        lines.append(_row(title, phases[phase], sum(cpu for *_, cpu in done), f"{len(done)} tasks"))
        if phase == "behaviour probes":
            for label, wall, cpu in sorted(done, key=lambda d: -d[1]):
                lines.append(_row(f"  {label}", wall, cpu))
    lines += [
        _row("jobs", phases["jobs"], sum(cpu for *_, cpu in jobs), f"{len(jobs)} jobs"),
        _row("  the jobs' own time", jobs_time, None, "summed over the workers"),
        _row("results.json (aggregation)", phases["results.json"]),
        _row("closing the pool", t["pool close"]),
    ]
    lines += [_row(name, seconds) for name, seconds in t["outputs"].items()]
    lines += [
        _row("printing, exit", total - imports - _accounted(t)),
        _row("total", total, None, f"main process CPU {t['main_cpu']:.2f} s"),
        _row("total after imports", after),
        "",
        f"total after imports / the jobs' wall: {after:.2f} / {phases['jobs']:.2f} = {ratio:.2f}; "
        f"fixed cost (total after imports - jobs' wall): {after - phases['jobs']:.2f} s",
    ]
    print("\n".join(lines))
    from leaderboard_time import simulator_seconds

    from leaderboard.policies import registered_policies
    from leaderboard.suite import DEFAULT_SUITE, QUICK_SUITE

    suite = QUICK_SUITE if args.quick else DEFAULT_SUITE
    alone = simulator_seconds(suite, len(registered_policies()))
    print(
        f"simulation, the batched simulator alone on the same episodes with zero actions held: {alone:.2f} s (one "
        f"process); ratio (total after imports) / simulation: {after / alone:.0f} (target <= {TARGET_RATIO:g}: "
        f"{'met' if after / alone <= TARGET_RATIO else 'NOT met'}); load average now {_load():.1f}"
    )


def _accounted(t: dict) -> float:
    """The seconds after the imports that the steps above account for."""
    return t["listing"] + sum(seconds for _, seconds in t["phases"]) + t["pool close"] + sum(t["outputs"].values())


if __name__ == "__main__":
    main()
