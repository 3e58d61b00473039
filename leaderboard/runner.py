"""Score the policies of a suite: batched, in parallel, only what changed, and never a stale score.

Each policy is scored in *jobs* (:mod:`leaderboard.jobs`): one policy on the
seeds of one scenario, as one batch. Everything a run executes of a policy's
own code is a task of :class:`leaderboard.workers.Workers`: in an isolated
run (every command-line run) the tasks run in worker processes, each within a
time limit, so that a policy that raises, exits, crashes or hangs becomes that
policy's failure and the others are scored.

A run, in named steps:

1. :func:`plan_policies`: each policy's file fingerprint and behaviour
   (:func:`leaderboard.behaviour.assess_entry`, a task per policy: built and
   probed on every family of the suite, every run) and, unless ``use_cache``
   is False, its complete results from the cache (:mod:`leaderboard.cache`),
   looked up under both. A policy that cannot be built or probed fails the run
   (exit 1 on the command line) and is never taken from the cache; a damaged
   cache record is reported and the policy scored again;
2. :func:`leaderboard.probes.probe_entry` for each policy to score (a task):
   a few timed control steps, the progress estimate's expected cost
   (:mod:`leaderboard.progress`); a policy that takes one observation at a
   time gets one job per seed. When every policy is to be scored (no cache)
   in worker processes, each policy's behaviour and timing probes are one
   task (:func:`assess_and_probe`), so that the timing probe reuses the
   designs the behaviour probe made in that process;
3. :func:`leaderboard.jobs.plan_jobs`, run as tasks
   (:func:`leaderboard.jobs.run_job`; on more than one worker the costliest
   policies first, :func:`costliest_first`); a job that fails (raises, NaN or
   wrongly shaped actions, exits, is killed, runs past the time limit) is
   recorded as a failure of that (policy, scenario) and the run goes on; a
   policy whose every job succeeded is stored in the cache;
4. :func:`results_document`, written atomically to ``results.json``.

``results.json`` is only ever replaced whole, by a finished run; an
interrupted run leaves it as it was, and the policies it finished are in
the cache, so running the same command again scores only the rest.

Determinism: episodes are sorted by (policy, scenario, seed) and contain no
timing, so the same command gives the same file whatever ``jobs`` is, and a
rerun that reproduces it leaves the file byte for byte as it was.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sbw_gym
from leaderboard.about import describe
from leaderboard.behaviour import assess_entry
from leaderboard.cache import ResultCache, default_folder, policy_fingerprint
from leaderboard.jobs import Job, JobOutcome, clear_designs, episode_steps, plan_jobs, run_job
from leaderboard.probes import (
    COMPILE_SECONDS,
    Probe,
    compile_notice,
    probe_entry,
    probe_policies,
    probe_scenario,
    uncompiled,
)
from leaderboard.progress import Progress
from leaderboard.results import SCHEMA_ID, SCHEMA_VERSION, write_results
from leaderboard.suite import Scenario, Suite
from leaderboard.workers import DEFAULT_TIMEOUT, TaskFailure, TaskTime, Workers
from sbw_gym.evaluation import Trajectory

__all__ = [
    "PHASES",
    "RESULTS_NAME",
    "PolicyPlan",
    "RunSummary",
    "assess_and_probe",
    "costliest_first",
    "plan_policies",
    "results_document",
    "run_suite",
]

RESULTS_NAME = "results.json"
RUN_RECORD_NAME = "last-run.json"
#: The steps of a run whose wall time :attr:`RunSummary.phases` gives.
PHASES = ("start", "behaviour probes", "timing probes", "jobs", "results.json")
#: On a first run the time limit of a task grows by this many times the kernels' expected compilation (measured:
#: up to 8 times :data:`leaderboard.probes.COMPILE_SECONDS` per kernel on a busy 2-core machine).
COMPILE_ALLOWANCE = 10


@dataclass(frozen=True)
class PolicyPlan:
    """A policy of the run: its entry, fingerprints, and its cached episodes or why it cannot be scored.

    ``fingerprint`` is that of its files, ``behaviour`` that of its actions
    (None when it could not be built or probed: ``reason`` says why), and
    ``batched`` whether it takes a batch of observations. ``problem`` names a
    damaged cache record that was set aside.
    """

    name: str
    entry: str
    fingerprint: str | None
    behaviour: str | None = None
    batched: bool = True
    cached: tuple[dict[str, Any], ...] | None = None
    reason: str | None = None
    problem: str | None = None
    #: Its timing probe, when it was probed in the same task as its behaviour (:func:`assess_and_probe`).
    probe: Probe | None = None


@dataclass(frozen=True)
class RunSummary:
    """The finished run: the document written, what was scored and what came from the cache, how long it took."""

    document: dict[str, Any]
    path: Path
    wall_time: float
    episodes_run: int
    episodes_cached: int = 0
    scored: tuple[str, ...] = ()
    cached: tuple[str, ...] = ()
    job_cpu_time: float = 0.0
    #: (policy, scenario) -> (seed, trajectory) recorded by the jobs: the tracking figures' episodes
    trajectories: Mapping[tuple[str, str], tuple[int, Trajectory]] = field(default_factory=dict)
    #: What the run set aside: damaged cache records, each naming its file.
    warnings: tuple[str, ...] = ()
    #: policy -> (files, behaviour) fingerprints, the keys of its cached trajectories
    fingerprints: Mapping[str, tuple[str | None, str | None]] = field(default_factory=dict)
    #: Where the run's wall time went: (step, seconds) in order (:data:`PHASES`); their sum is ``wall_time``.
    phases: tuple[tuple[str, float], ...] = ()
    #: Each task's own time where it ran (:class:`leaderboard.workers.TaskTime`), labelled with its policy
    #: (``assess_entry``, ``probe_entry``) or its policy and scenario (``run_job``: ``"name scenario"``).
    task_times: tuple[TaskTime, ...] = ()
    #: Seconds from the start of the run until the worker pool had started (None when not isolated).
    pool_ready: float | None = None

    @property
    def episodes_per_second(self) -> float:
        """Episodes scored per second of wall time (cached ones not counted)."""
        return self.episodes_run / self.wall_time if self.wall_time > 0 else 0.0


def plan_policies(
    suite: Suite,
    policies: Mapping[str, str],
    cache: ResultCache | None,
    use_cache: bool = True,
    workers: Workers | None = None,
    timing: Scenario | None = None,
) -> dict[str, PolicyPlan]:
    """Each policy's fingerprints and, when ``use_cache``, its complete cached episodes on ``suite``.

    The behaviour probes run as tasks of ``workers`` (in this process without);
    with a ``timing`` scenario, each task also runs the policy's timing probe
    on it (:func:`assess_and_probe`; the plan's ``probe``).
    """
    workers = workers or Workers(1, list(policies.values()), len(policies), isolate=False)
    names = list(policies)
    assessed: dict[str, tuple[str | None, bool, str | None]] = {}
    probes: dict[str, Probe | None] = dict.fromkeys(names)
    if timing is None:
        task, calls = assess_entry, [(policies[name], suite) for name in names]
    else:
        task, calls = assess_and_probe, [(policies[name], suite, timing) for name in names]
    for index, result in workers.run(task, calls, names):
        if isinstance(result, TaskFailure):
            assessed[names[index]] = (None, False, result.reason)
        elif timing is None:
            assessed[names[index]] = result
        else:
            assessed[names[index]], probes[names[index]] = result
    plans = {}
    for name in names:
        entry = policies[name]
        behaviour, batched, reason = assessed[name]
        fingerprint = policy_fingerprint(entry)
        read = cache.load(suite, fingerprint, behaviour, name) if cache is not None and use_cache else None
        cached = tuple(read.episodes) if read is not None and read.episodes is not None else None
        problem = read.problem if read is not None else None
        plans[name] = PolicyPlan(name, entry, fingerprint, behaviour, batched, cached, reason, problem, probes[name])
    return plans


def assess_and_probe(
    entry: str, suite: Suite, scenario: Scenario
) -> tuple[tuple[str | None, bool, str | None], Probe | None]:
    """One task of a run that scores every policy: its behaviour, then its timing probe.

    :func:`leaderboard.behaviour.assess_entry` of ``entry`` and, if it has a
    fingerprint, its :func:`leaderboard.probes.probe_entry` on ``scenario``
    (None without). In one process the timing probe reuses the designs the
    behaviour probe made (:func:`leaderboard.jobs.policy_for`), and the run
    waits for one round of tasks instead of two; the task's time limit
    covers both.
    """
    assessed = assess_entry(entry, suite)
    return assessed, (probe_entry(entry, scenario) if assessed[0] is not None else None)


def _package_version() -> str:
    return str(sbw_gym.__version__)


def results_document(
    suite: Suite,
    policies: Mapping[str, str],
    episodes: Mapping[tuple[str, str, int], dict[str, Any]],
    failures: Mapping[tuple[str, str | None], str],
) -> dict[str, Any]:
    """The results file's content (:mod:`leaderboard.results`): deterministic, no times, sorted."""
    return {
        "schema": SCHEMA_ID,
        "schema_version": SCHEMA_VERSION,
        "suite": suite.to_dict(),
        "package_version": _package_version(),
        "complete": True,
        "policies": dict(sorted(policies.items())),
        "episodes": [episodes[k] for k in sorted(episodes)],
        "failures": [
            {"policy": p, "scenario": s, "error": failures[(p, s)]}
            for p, s in sorted(failures, key=lambda key: (key[0], key[1] or ""))
        ],
        "about": {name: describe(name, entry) for name, entry in sorted(policies.items())},
    }


class _Collector:
    """Gathers job outcomes per policy; a policy complete without failure goes to the cache."""

    def __init__(
        self, suite: Suite, plans: Mapping[str, PolicyPlan], jobs: Sequence[Job], cache: ResultCache | None
    ) -> None:
        self.suite, self.plans, self.cache = suite, plans, cache
        self.pending = {name: sum(job.policy == name for job in jobs) for name in plans}
        self.seconds = dict.fromkeys(plans, 0.0)
        self.episodes: dict[tuple[str, str, int], dict[str, Any]] = {}
        self.trajectories: dict[tuple[str, str], tuple[int, Trajectory]] = {}
        self.failures: dict[tuple[str, str | None], str] = {}
        self.episodes_run = 0
        self.cpu_time = 0.0

    def add_cached(self, plan: PolicyPlan) -> None:
        for e in plan.cached or ():
            self.episodes[(e["policy"], e["scenario"], e["seed"])] = e

    def collect(self, outcome: JobOutcome, progress: Progress) -> None:
        self.cpu_time += outcome.cpu_time
        self.seconds[outcome.policy] += outcome.wall_time
        if outcome.error is None:
            for e in outcome.episodes:
                self.episodes[(e["policy"], e["scenario"], e["seed"])] = e
            self.episodes_run += len(outcome.episodes)
            if outcome.trajectory is not None:
                self.trajectories[(outcome.policy, outcome.scenario)] = outcome.trajectory
        else:
            self.failures[(outcome.policy, outcome.scenario)] = outcome.error
            progress.write(f"policy {outcome.policy!r} failed on {outcome.scenario}: {outcome.error}")
        progress.job_done((outcome.policy, outcome.index), outcome.wall_time)
        self.pending[outcome.policy] -= 1
        if self.pending[outcome.policy] == 0:
            self._finish(outcome.policy, progress)

    def _finish(self, name: str, progress: Progress) -> None:
        mine = [e for key, e in self.episodes.items() if key[0] == name]
        failed = any(p == name for p, _ in self.failures)
        if not failed and self.cache is not None:
            plan = self.plans[name]
            self.cache.store(self.suite, plan.fingerprint, plan.behaviour, plan.entry, mine)
            scenarios = {s.name: s for s in self.suite.scenarios}
            for (policy, scenario), (seed, trajectory) in self.trajectories.items():
                if policy == name:
                    self.cache.store_trajectory(
                        self.suite, plan.fingerprint, plan.behaviour, scenarios[scenario], seed, trajectory
                    )
        progress.policy_done(name, len(mine), self.seconds[name], failed=failed)


def run_suite(
    suite: Suite,
    policies: Mapping[str, str],
    out: str | os.PathLike,
    jobs: int = 1,
    progress: bool = True,
    on_outcome: Callable[[JobOutcome], None] | None = None,
    use_cache: bool = True,
    cache: str | os.PathLike | None = None,
    isolate: bool | None = None,
    timeout: float | None = DEFAULT_TIMEOUT,
) -> RunSummary:
    """Score ``policies`` (name -> entry) on ``suite``, those in the cache taken from it; write ``out/results.json``.

    Parameters
    ----------
    suite
        The scenarios to run.
    policies
        Name -> entry (``"module:factory"``, ``"agent:<name>"`` or ``"saved:<path>"``), in display order.
    out
        The output folder.
    jobs
        Worker processes.
    progress
        Write a line per finished policy and an estimate of the time left (on stderr).
    on_outcome
        Called in the main process after each job (tests use it to interrupt a run).
    use_cache
        Take complete results from the cache; False scores every policy (and refreshes the cache).
    cache
        The cache folder (default :func:`leaderboard.cache.default_folder`).
    isolate
        Run the policies' code in worker processes, each task within ``timeout`` (see
        :mod:`leaderboard.workers`); default: when ``jobs > 1``. False runs everything in this process.
    timeout
        A task's time limit (s) in worker processes, None for none; on a first run (kernels to compile,
        :func:`leaderboard.probes.uncompiled`) it grows by :data:`COMPILE_ALLOWANCE` times their expected
        compilation, which the run says as it starts.
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if not policies:
        raise ValueError("policies must not be empty")
    if timeout is not None and not (isinstance(timeout, (int, float)) and timeout > 0):
        raise ValueError(f"timeout must be a number of seconds > 0 or None, got {timeout!r}")
    out = Path(out)
    start = time.perf_counter()
    clear_designs()  # designed anew by each run: its code may have changed since the last
    store = ResultCache(cache if cache is not None else default_folder())
    isolate = jobs > 1 if isolate is None else isolate
    missing = uncompiled(policies)
    if missing:
        if progress:
            print(compile_notice(policies, missing), file=sys.stderr, flush=True)
        if timeout is not None:  # a first run's tasks compile kernels: a limit for the policy, not for numba
            timeout += COMPILE_ALLOWANCE * COMPILE_SECONDS * len(missing)
    workers = Workers(jobs, list(policies.values()), max(len(policies), 1) * len(suite.scenarios), isolate, timeout)
    marks = {"start": time.perf_counter()}
    try:
        timing = probe_scenario(suite) if isolate and not use_cache else None
        plans = plan_policies(suite, policies, store, use_cache, workers, timing)
        marks["behaviour probes"] = time.perf_counter()
        return _score(suite, policies, out, plans, workers, store, progress, on_outcome, start, marks)
    finally:
        workers.close()


def costliest_first(jobs: Sequence[Job], expected: Mapping[tuple[str, int], float]) -> list[Job]:
    """``jobs`` with the policies expected to cost the most (summed over their jobs) first.

    Run side by side in that order, the cheap policies' jobs fill in at the
    end and the workers finish nearer together than in the suite's order,
    which puts the agents last. Each policy's jobs stay together and in their
    order, so a policy is done (and cached) as early; policies that cost the
    same keep theirs. The results do not depend on the order.
    ``expected`` is (policy, job index) -> seconds.
    """
    totals: dict[str, float] = {}
    for job in jobs:
        totals[job.policy] = totals.get(job.policy, 0.0) + expected[(job.policy, job.index)]
    return sorted(jobs, key=lambda job: -totals[job.policy])


def _probes(suite: Suite, to_score: Mapping[str, str], workers: Workers) -> dict[str, Probe]:
    """The timing probe of each policy to score, as tasks (in this process: after a warm-up run)."""
    if not workers.isolate:
        return probe_policies(suite, to_score, notify=lambda message: None)  # run_suite gave the notice
    names = list(to_score)
    scenario = probe_scenario(suite)
    found = {}
    for index, result in workers.run(probe_entry, [(to_score[name], scenario) for name in names], names):
        found[names[index]] = Probe(result.reason) if isinstance(result, TaskFailure) else result
    return found


def _score(
    suite: Suite,
    policies: Mapping[str, str],
    out: Path,
    plans: Mapping[str, PolicyPlan],
    workers: Workers,
    store: ResultCache,
    progress: bool,
    on_outcome: Callable[[JobOutcome], None] | None,
    start: float,
    marks: dict[str, float],
) -> RunSummary:
    """:func:`run_suite` from the plans on: probe, plan the jobs, run, collect, write (``marks``: each step's end)."""
    cached = [p for p in plans.values() if p.cached is not None]
    failures = {(p.name, None): p.reason for p in plans.values() if p.reason is not None}
    to_score = {p.name: p.entry for p in plans.values() if p.cached is None and p.reason is None}
    probes = {name: plans[name].probe for name in to_score if plans[name].probe is not None}
    probes.update(_probes(suite, {name: e for name, e in to_score.items() if name not in probes}, workers))
    failures.update({(name, None): probe.reason for name, probe in probes.items() if probe.reason is not None})
    runnable = {name: entry for name, entry in to_score.items() if (name, None) not in failures}
    unbatched = frozenset(name for name in runnable if not (probes[name].batched and plans[name].batched))
    planned = plan_jobs(suite, runnable, unbatched)
    steps = {s.name: episode_steps(s) for s in suite.scenarios}
    expected = {(j.policy, j.index): probes[j.policy].expected(steps[j.scenario.name]) for j in planned}
    if workers.isolate and workers.size > 1:
        planned = costliest_first(planned, expected)
    report = Progress(expected, min(workers.size, max(1, len(planned))), enabled=progress, start=start)
    warnings = tuple(f"cache record {p.problem}; {p.name!r} is scored again" for p in plans.values() if p.problem)
    for warning in warnings:
        report.write(f"warning: {warning}")
    for (name, _), reason in failures.items():
        report.write(f"policy {name!r} ({policies[name]}) failed its check and is skipped: {reason}")
    for name in unbatched:
        report.write(f"policy {name!r} does not take a batch; its episodes run one at a time")
    collector = _Collector(suite, plans, planned, store)
    collector.failures.update(failures)
    report.started(len(runnable), sum(len(j.seeds) for j in planned), len(cached))
    for plan in cached:
        collector.add_cached(plan)
        report.policy_done(plan.name, len(plan.cached or ()), None)
    labels = [f"{job.policy} {job.scenario.name}" for job in planned]
    marks["timing probes"] = time.perf_counter()
    for index, result in workers.run(run_job, [(job,) for job in planned], labels):
        job = planned[index]
        if isinstance(result, TaskFailure):
            result = JobOutcome(job.policy, job.scenario.name, (), result.reason, 0.0, len(job.seeds), 0.0, job.index)
        collector.collect(result, report)
        if on_outcome is not None:
            on_outcome(result)
    marks["jobs"] = time.perf_counter()
    document = results_document(suite, policies, collector.episodes, collector.failures)
    write_results(out / RESULTS_NAME, document)
    marks["results.json"] = time.perf_counter()
    wall = marks["results.json"] - start
    ends = [start, *(marks[phase] for phase in PHASES)]
    phases = tuple((phase, ends[i + 1] - ends[i]) for i, phase in enumerate(PHASES))
    summary = RunSummary(
        document,
        out / RESULTS_NAME,
        wall,
        collector.episodes_run,
        sum(len(p.cached or ()) for p in cached),
        tuple(runnable),
        tuple(p.name for p in cached),
        collector.cpu_time,
        collector.trajectories,
        warnings,
        {p.name: (p.fingerprint, p.behaviour) for p in plans.values()},
        phases,
        tuple(workers.times),
        None if workers.ready_at is None else workers.ready_at - start,
    )
    _record_run(store, summary, max(1, workers.size))
    return summary


def _record_run(store: ResultCache, summary: RunSummary, jobs: int) -> None:
    """The run's times, beside the cache (never in a tracked file)."""
    record = {
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "wall_time_s": round(summary.wall_time, 3),
        "jobs": jobs,
        "episodes_run": summary.episodes_run,
        "episodes_cached": summary.episodes_cached,
        "job_cpu_time_s": round(summary.job_cpu_time, 3),
        "scored": list(summary.scored),
        "cached": list(summary.cached),
    }
    store.write_record(RUN_RECORD_NAME, json.dumps(record, indent=1) + "\n")
