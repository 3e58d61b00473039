"""``sbw-leaderboard``: score every policy on the benchmark suite and write the leaderboard.

Usage::

    sbw-leaderboard [--quick] [--jobs N] [--out DIR] [--policy [NAME=]module:factory|PATH ...]
                    [--only NAME ...] [--no-cache] [--cache DIR] [--timeout S] [--no-plots] [--no-html]
                    [--no-progress]
    sbw-leaderboard html [--out DIR]
    sbw-leaderboard readme [--out DIR] [--readme README.md]
    sbw-leaderboard list [--quick]
    sbw-leaderboard schema

The run scores every shipped baseline and SB3 model (and each ``--policy``)
on ``sbw-suite`` (``--quick``: ``sbw-suite-quick``), then writes into
``--out`` (default ``results/leaderboard``, or ``results/leaderboard/quick``
with ``--quick``): ``results.json``, ``results.csv`` (one row per episode),
``summary.csv`` (per policy and group/scenario: means and 95% intervals),
``leaderboard.md``, ``results.schema.json`` (the JSON Schema results.json
follows), the PNG figures and the web page (``index.html`` and
``policies/<name>.html``, :mod:`leaderboard.html`; ``sbw-leaderboard html``
rewrites them from ``results.json`` alone); it prints the Markdown table sorted by rank,
the total time and episodes/s. The current folder is importable for ``--policy``, as with
``python -m``. ``--jobs`` defaults to 2 (1 on a single CPU); results do not
depend on it.

Only what changed is scored: each policy's complete results are kept in one
cache per user (``--cache``, default the platform's cache folder or
``$SBW_GYM_CACHE``; :mod:`leaderboard.cache`), under the suite's, the
simulator's and the policy's fingerprints, the last one what the policy does
on probe observations, computed at every run, so ``sbw-leaderboard --policy
mine=my_pkg.controllers:make`` scores ``mine`` and ranks it against the cached
shipped policies from any folder; a policy that does anything differently (a
retrained model, a changed data file) is scored again, and one that cannot be
built never gets a cached score. ``--no-cache`` scores everything (and
refreshes the cache). Every policy's code runs in worker processes, each task
(a policy's probe, or one of its jobs) within ``--timeout`` seconds: a policy
that hangs, exits or crashes is that policy's failure. Progress: one line per
policy as it finishes (episodes, seconds, cached or scored) with an estimate
of the time left, on stderr.

Exit status: 0, or 1 if any policy failed (the others are still scored),
130 on Ctrl-C (the policies finished so far are cached: run the same command
again), 2 on bad usage.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import leaderboard.exiting  # noqa: F401  (the process's exit skips the garbage collection)
from leaderboard.cache import CacheError, ResultCache, default_folder
from leaderboard.html import INDEX_NAME, POLICY_DIR, write_html
from leaderboard.policies import parse_policy_argument, registered_policies, unknown_policy_message
from leaderboard.results import SCHEMA, atomic_write_text, episodes_csv, read_results
from leaderboard.runner import RESULTS_NAME, run_suite
from leaderboard.suite import DEFAULT_SUITE, QUICK_SUITE, Suite
from leaderboard.table import leaderboard_markdown, readme_block, standings, summary_csv, update_readme
from leaderboard.trajectories import tracking_trajectories
from leaderboard.workers import DEFAULT_TIMEOUT, start_server

__all__ = ["DEFAULT_OUT", "QUICK_OUT", "main", "write_outputs"]

DEFAULT_OUT = Path("results") / "leaderboard"
QUICK_OUT = DEFAULT_OUT / "quick"
TABLE_NAME = "leaderboard.md"
DEFAULT_JOBS = min(2, os.cpu_count() or 1)
CSV_NAME = "results.csv"
SUMMARY_NAME = "summary.csv"
SCHEMA_NAME = "results.schema.json"
#: Policies drawn in the tracking figures.
TRACKED = 3


def _run_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbw-leaderboard",
        description="Score every policy on the sbw-gym benchmark suite and write the leaderboard. "
        "Other commands: 'sbw-leaderboard html' (rewrite the web page from results.json), "
        "'sbw-leaderboard readme' (regenerate the README's leaderboard block), "
        "'sbw-leaderboard list' (policies and scenarios), 'sbw-leaderboard schema' (results.json's JSON Schema).",
    )
    parser.add_argument("--quick", action="store_true", help="the small sbw-suite-quick (CI, a first look)")
    parser.add_argument(
        "--jobs",
        type=int,
        default=DEFAULT_JOBS,
        metavar="N",
        help="worker processes (default: 2, or 1 on a single CPU), each running torch on one thread, which measured "
        "fastest for these small networks; results do not depend on it",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"output folder (default {DEFAULT_OUT}, or {QUICK_OUT} with --quick)",
    )
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="[NAME=]module:factory|PATH",
        help="add a policy: a module:factory whose factory(env) returns a PolicyPredictor, or the PATH of a saved "
        "model (an SB3/sb3-contrib .zip, an sbw-train model folder or an rl-baselines3-zoo run folder) (repeatable)",
    )
    parser.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="NAME",
        help="score only these shipped policies (repeatable; --policy ones are always scored)",
    )
    parser.add_argument(
        "--no-cache", action="store_true", help="score every policy, none taken from the cache (which is refreshed)"
    )
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"the result cache, shared by every --out (default {default_folder()}; or set $SBW_GYM_CACHE)",
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        metavar="S",
        help=f"time limit in seconds of each task: a policy's probe, or one of its jobs (default {DEFAULT_TIMEOUT:g})",
    )
    parser.add_argument("--no-plots", action="store_true", help="do not draw the PNG figures")
    parser.add_argument("--no-html", action="store_true", help=f"do not write the web page (DIR/{INDEX_NAME})")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _policies(args: argparse.Namespace, parser: argparse.ArgumentParser) -> dict[str, str]:
    shipped = registered_policies()
    for name in args.only:
        if name not in shipped:
            parser.error(f"--only: {unknown_policy_message(name, sorted(shipped))}")
    policies = {name: entry for name, entry in shipped.items() if not args.only or name in args.only}
    for text in args.policy:
        try:
            name, entry = parse_policy_argument(text)
        except ValueError as error:
            parser.error(str(error))
        if name in policies and policies[name] != entry:
            parser.error(f"--policy: the name {name!r} is taken by {policies[name]!r}; give yours a NAME=")
        policies[name] = entry
    if not policies:
        parser.error("no policies to score: no baselines or agents are installed and no --policy was given")
    return policies


def write_outputs(
    document: dict,
    out: Path,
    plots: bool = True,
    cache: ResultCache | None = None,
    recorded: dict | None = None,
    fingerprints: dict | None = None,
    html: bool = True,
    times: dict[str, float] | None = None,
) -> list[str]:
    """results.csv, summary.csv, leaderboard.md, the schema, the figures and the web page of a run; returns warnings.

    The tracking figures' trajectories come from what the run's jobs
    ``recorded``, else from ``cache`` under the run's ``fingerprints``, else
    are recorded (and kept in ``cache``). ``times``, if given, gets the wall
    seconds of each of "tables", "figures" and "html" (benchmarks/leaderboard_overhead.py).
    """
    times = {} if times is None else times
    start = time.perf_counter()
    atomic_write_text(out / CSV_NAME, episodes_csv(document["episodes"]))
    atomic_write_text(out / TABLE_NAME, leaderboard_markdown(document))
    atomic_write_text(out / SUMMARY_NAME, summary_csv(document))
    atomic_write_text(out / SCHEMA_NAME, json.dumps(SCHEMA, indent=1) + "\n")
    warnings: list[str] = []
    times["tables"] = time.perf_counter() - start
    start = time.perf_counter()
    if plots:
        from leaderboard.plots import write_figures

        order = [s.policy for s in standings(document) if s.rank is not None]
        order += [s.policy for s in standings(document) if s.rank is None and s.groups]
        trajectories = tracking_trajectories(document, order[:TRACKED], cache, recorded, fingerprints)
        _, warnings = write_figures(document, out, order, top=TRACKED, trajectories=trajectories)
    times["figures"] = time.perf_counter() - start
    start = time.perf_counter()
    if html:
        write_html(document, out, tracked=TRACKED)
    times["html"] = time.perf_counter() - start
    return warnings


def _run(argv: Sequence[str], record: dict | None = None) -> int:
    """The run command; ``record``, if given, gets the run's summary and its steps' wall times (a benchmark's)."""
    record = {} if record is None else record
    parser = _run_parser()
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    if not args.timeout > 0:
        parser.error(f"--timeout must be a number of seconds > 0, got {args.timeout:g}")
    cache_folder = args.cache if args.cache is not None else default_folder()
    try:
        ResultCache(cache_folder)
    except CacheError as error:
        parser.error(f"--cache: {error}")
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    suite: Suite = QUICK_SUITE if args.quick else DEFAULT_SUITE
    out = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    if args.jobs > 1:  # the workers' server imports the packages while this process lists and checks the policies
        start_server(agents=importlib.util.find_spec("agents") is not None)
    policies = _policies(args, parser)
    record["listed"] = time.perf_counter()
    print(
        f"{suite.name} v{suite.version}: {len(suite.scenarios)} scenarios, {suite.episodes} episodes per policy; "
        f"{len(policies)} policies: {', '.join(policies)}",
        file=sys.stderr,
    )
    record["run"] = time.perf_counter()
    try:
        summary = run_suite(
            suite,
            policies,
            out,
            jobs=args.jobs,
            progress=not args.no_progress,
            use_cache=not args.no_cache,
            cache=cache_folder,
            isolate=True,
            timeout=args.timeout,
        )
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: {out / RESULTS_NAME} is untouched; the policies finished so far are cached in "
            f"{cache_folder}. Run the same command again to score the rest.",
            file=sys.stderr,
        )
        return 130
    record["summary"], record["scored"] = summary, time.perf_counter()
    document = summary.document
    cache = None if args.no_cache else ResultCache(cache_folder)
    warnings = write_outputs(
        document,
        out,
        plots=not args.no_plots,
        cache=cache,
        recorded=summary.trajectories,
        fingerprints=dict(summary.fingerprints),
        html=not args.no_html,
        times=record.setdefault("outputs", {}),
    )
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(leaderboard_markdown(document))
    for failure in document["failures"]:
        where = failure["scenario"] or "check"
        print(f"FAILED {failure['policy']} ({where}): {failure['error']}", file=sys.stderr)
    print(
        f"{summary.episodes_run} episodes scored in {summary.wall_time:.1f} s "
        f"({summary.episodes_per_second:.1f} episodes/s, --jobs {args.jobs}), {summary.episodes_cached} cached "
        f"({len(summary.cached)} of {len(policies)} policies); results in {out}/",
        file=sys.stderr,
    )
    return 1 if document["failures"] else 0


def _readme(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="sbw-leaderboard readme", description="Rewrite the README's leaderboard block from results.json."
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR", help=f"results folder ({DEFAULT_OUT})")
    parser.add_argument("--readme", type=Path, default=Path("README.md"), metavar="PATH", help="README to update")
    args = parser.parse_args(argv)
    try:
        document = read_results(args.out / RESULTS_NAME)
    except (OSError, ValueError) as error:
        print(f"sbw-leaderboard readme: cannot read {args.out / RESULTS_NAME}: {error}", file=sys.stderr)
        return 2
    block = readme_block(document, args.out, args.readme.parent)
    try:
        changed = update_readme(args.readme, block)
    except ValueError as error:
        print(f"sbw-leaderboard readme: {error}", file=sys.stderr)
        return 2
    print(f"{args.readme}: leaderboard block {'updated' if changed else 'already up to date'}", file=sys.stderr)
    return 0


def _html(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="sbw-leaderboard html",
        description=f"Rewrite the web page ({INDEX_NAME} and {POLICY_DIR}/<name>.html) from results.json alone.",
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR", help=f"results folder ({DEFAULT_OUT})")
    args = parser.parse_args(argv)
    try:
        document = read_results(args.out / RESULTS_NAME)
    except (OSError, ValueError) as error:
        reason = " ".join(str(error).split())
        print(f"sbw-leaderboard html: cannot read {args.out / RESULTS_NAME}: {reason}", file=sys.stderr)
        return 2
    written = write_html(document, args.out, tracked=TRACKED)
    print(f"sbw-leaderboard html: wrote {args.out / INDEX_NAME} and {len(written) - 1} policy pages", file=sys.stderr)
    return 0


def _list(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="sbw-leaderboard list", description="Policies and scenarios.")
    parser.add_argument("--quick", action="store_true", help="the quick suite")
    args = parser.parse_args(argv)
    suite = QUICK_SUITE if args.quick else DEFAULT_SUITE
    print("policies:")
    for name, entry in registered_policies().items():
        print(f"  {name:<20} {entry}")
    print(f"suite {suite.name} v{suite.version} (fingerprint {suite.fingerprint()}), groups {', '.join(suite.groups)}:")
    for s in suite.scenarios:
        print(f"  {s.name:<40} {len(s.seeds):>3} seed(s)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sbw-leaderboard`` console script (``argv`` None: the process's own arguments)."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    commands = {"readme": _readme, "html": _html, "list": _list, "schema": _schema}
    try:
        if arguments and arguments[0] in commands:
            return commands[arguments[0]](arguments[1:])
        return _run(arguments)
    except BrokenPipeError:
        # the reader went away (``sbw-leaderboard list | head``): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def _schema(argv: Sequence[str]) -> int:
    argparse.ArgumentParser(prog="sbw-leaderboard schema", description="Print results.json's JSON Schema.").parse_args(
        argv
    )
    print(json.dumps(SCHEMA, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
