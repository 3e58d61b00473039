"""Score the policies of a suite: batched, in parallel, and only what changed.

Each policy is scored in *jobs* (:mod:`leaderboard.jobs`): one policy on the
seeds of one scenario, as one batch. With ``jobs > 1`` and more than one
policy to score, the jobs run in a pool of fresh processes
(:mod:`leaderboard.workers`).

A run, in named steps:

1. :func:`plan_policies`: each policy's fingerprint and, unless ``use_cache``
   is False, its complete results from the cache (:mod:`leaderboard.cache`);
2. :func:`leaderboard.probes.probe_entry` for each policy to score: import,
   build, one ``predict`` on a batch of two, then a few timed control steps
   (:data:`leaderboard.probes.PROBE_STEPS`); a policy that fails is recorded
   as a failure with the reason and skipped, unless it passes on a batch of
   one: then its episodes run one per job. The timing is the progress
   estimate's expected cost (:mod:`leaderboard.progress`);
3. :func:`leaderboard.jobs.plan_jobs`, run one by one or in the pool
   (:func:`leaderboard.jobs.run_job`); a job that raises (a crash in one
   policy, NaN or wrongly shaped actions mid-episode) is recorded as a
   failure of that (policy, scenario) and the run goes on; a policy whose
   every job succeeded is stored in the cache;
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
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sbw_gym
from leaderboard.about import describe
from leaderboard.cache import CACHE_NAME, ResultCache, policy_fingerprint
from leaderboard.jobs import Job, JobOutcome, clear_designs, episode_steps, plan_jobs
from leaderboard.probes import probe_policies
from leaderboard.progress import Progress
from leaderboard.results import SCHEMA_ID, SCHEMA_VERSION, write_results
from leaderboard.suite import Suite
from leaderboard.workers import Workers
from sbw_gym.evaluation import Trajectory

__all__ = ["RESULTS_NAME", "PolicyPlan", "RunSummary", "plan_policies", "results_document", "run_suite"]

RESULTS_NAME = "results.json"
RUN_RECORD_NAME = "last-run.json"


@dataclass(frozen=True)
class PolicyPlan:
    """A policy of the run: its entry, its fingerprint (None: cannot be cached) and its cached episodes."""

    name: str
    entry: str
    fingerprint: str | None
    cached: tuple[dict[str, Any], ...] | None = None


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

    @property
    def episodes_per_second(self) -> float:
        """Episodes scored per second of wall time (cached ones not counted)."""
        return self.episodes_run / self.wall_time if self.wall_time > 0 else 0.0


def plan_policies(
    suite: Suite, policies: Mapping[str, str], cache: ResultCache | None, use_cache: bool = True
) -> dict[str, PolicyPlan]:
    """Each policy's fingerprint and, when ``use_cache``, its complete cached episodes on ``suite``."""
    plans = {}
    for name, entry in policies.items():
        fingerprint = policy_fingerprint(entry)
        cached = cache.load(suite, fingerprint, name) if cache is not None and use_cache else None
        plans[name] = PolicyPlan(name, entry, fingerprint, tuple(cached) if cached is not None else None)
    return plans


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
            self.cache.store(self.suite, plan.fingerprint, plan.entry, mine)
            scenarios = {s.name: s for s in self.suite.scenarios}
            for (policy, scenario), (seed, trajectory) in self.trajectories.items():
                if policy == name:
                    self.cache.store_trajectory(self.suite, plan.fingerprint, scenarios[scenario], seed, trajectory)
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
) -> RunSummary:
    """Score ``policies`` (name -> entry) on ``suite``, those in the cache taken from it; write ``out/results.json``.

    Parameters
    ----------
    suite
        The scenarios to run.
    policies
        Name -> entry (``"module:factory"`` or ``"agent:<name>"``), in display order.
    out
        The output folder.
    jobs
        Worker processes; 1 runs in this process, as does a run that scores one policy.
    progress
        Write a line per finished policy and an estimate of the time left (on stderr).
    on_outcome
        Called in the main process after each job (tests use it to interrupt a run).
    use_cache
        Take complete results from the cache; False scores every policy (and refreshes the cache).
    cache
        The cache folder (default ``out/.cache``).
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if not policies:
        raise ValueError("policies must not be empty")
    out = Path(out)
    start = time.perf_counter()
    clear_designs()  # designed anew by each run: its code may have changed since the last
    store = ResultCache(cache if cache is not None else out / CACHE_NAME)
    plans = plan_policies(suite, policies, store, use_cache)
    to_score = {name: p.entry for name, p in plans.items() if p.cached is None}
    # one policy to score runs here: the workers' start-up would cost more than they save
    workers = Workers(jobs if len(to_score) > 1 else 1, list(to_score.values()), len(to_score) * len(suite.scenarios))
    try:
        return _score(suite, policies, out, plans, to_score, workers, store, progress, on_outcome, start)
    finally:
        workers.close()


def _score(
    suite: Suite,
    policies: Mapping[str, str],
    out: Path,
    plans: Mapping[str, PolicyPlan],
    to_score: Mapping[str, str],
    workers: Workers,
    store: ResultCache,
    progress: bool,
    on_outcome: Callable[[JobOutcome], None] | None,
    start: float,
) -> RunSummary:
    """:func:`run_suite` from the probes on: check, plan, run, collect, write."""
    cached = [p for p in plans.values() if p.cached is not None]
    probes = probe_policies(suite, to_score)
    failures = {(name, None): probe.reason for name, probe in probes.items() if probe.reason is not None}
    runnable = {name: entry for name, entry in to_score.items() if (name, None) not in failures}
    unbatched = frozenset(name for name in runnable if not probes[name].batched)
    planned = plan_jobs(suite, runnable, unbatched)
    steps = {s.name: episode_steps(s) for s in suite.scenarios}
    expected = {(j.policy, j.index): probes[j.policy].expected(steps[j.scenario.name]) for j in planned}
    report = Progress(expected, min(workers.size, max(1, len(planned))), enabled=progress)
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
    for outcome in workers.outcomes(planned):
        collector.collect(outcome, report)
        if on_outcome is not None:
            on_outcome(outcome)
    document = results_document(suite, policies, collector.episodes, collector.failures)
    write_results(out / RESULTS_NAME, document)
    wall = time.perf_counter() - start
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
