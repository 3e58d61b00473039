"""Score the policies of a suite: batched, in parallel, and only what changed.

A *job* is one policy on one scenario: all the scenario's seeds as one batch
in :class:`sbw_gym.SteerByWireVectorEnv` through
:func:`sbw_gym.evaluation.evaluate`, which holds a policy with the hold
protocol through the simulator's compiled steps and steps the others one
control step at a time. With ``jobs > 1`` and more than one policy to
score, the jobs run in a pool of fresh processes (forkserver where
available, else spawn; the forkserver imports the packages once, so workers
start warm); each worker imports the policy's
factory and builds its own env and policy, so nothing but job descriptions
and plain results cross process boundaries. Within a process, a policy is
designed once per (entry, nominal model) and deep-copied for each job
(factories read only the env's nominal model), so the python-control designs
and model loading do not repeat for every scenario.

A run, in named steps:

1. :func:`plan_policies`: each policy's fingerprint and, unless ``use_cache``
   is False, its complete results from the cache (:mod:`leaderboard.cache`);
2. :func:`probe_entry` for each policy to score: import, build, one
   ``predict`` on a batch of two, then a few timed control steps (:data:`PROBE_STEPS`); a policy
   that fails is recorded as a failure with the reason and skipped, unless
   it passes on a batch of one: then its episodes run one per job. The
   timing is the progress estimate's expected cost (:mod:`leaderboard.progress`);
3. :func:`plan_jobs`, run one by one or in the pool (:func:`run_job`); a job
   that raises (a crash in one policy, NaN or wrongly shaped actions
   mid-episode) is recorded as a failure of that (policy, scenario) and the
   run goes on; a policy whose every job succeeded is stored in the cache;
4. :func:`results_document`, written atomically to ``results.json``.

``results.json`` is only ever replaced whole, by a finished run; an
interrupted run leaves it as it was, and the policies it finished are in
the cache, so running the same command again scores only the rest.

Determinism: episodes are sorted by (policy, scenario, seed) and contain no
timing, so the same command gives the same file whatever ``jobs`` is, and a
rerun that reproduces it leaves the file byte for byte as it was.
"""

from __future__ import annotations

import copy
import json
import multiprocessing
import multiprocessing.pool
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import sbw_gym
from leaderboard.cache import CACHE_NAME, ResultCache, policy_fingerprint
from leaderboard.policies import AGENT_PREFIX, PolicyError, build_policy, check_policy, scenario_env_kwargs
from leaderboard.progress import Progress
from leaderboard.results import SCHEMA_ID, SCHEMA_VERSION, write_results
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import EpisodeResult, PolicyPredictor, Trajectory, evaluate
from sbw_gym.nominal import nominal_model
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "PROBE_STEPS",
    "RESULTS_NAME",
    "Job",
    "JobOutcome",
    "PolicyPlan",
    "Probe",
    "RunSummary",
    "plan_jobs",
    "plan_policies",
    "probe_entry",
    "record_trajectories",
    "results_document",
    "run_job",
    "run_suite",
    "tracking_trajectories",
]

RESULTS_NAME = "results.json"
RUN_RECORD_NAME = "last-run.json"
#: Control steps of a policy's short and long timed probes, and of the untimed run before them.
PROBE_STEPS = (25, 125)
PROBE_WARM_UP_STEPS = 10


@dataclass(frozen=True)
class Job:
    """One policy on the given seeds of one scenario; ``index`` counts the policy's jobs."""

    policy: str
    entry: str
    scenario: Scenario
    seeds: tuple[int, ...]
    index: int = 0


@dataclass(frozen=True)
class JobOutcome:
    """What a job produced: its episode records, or the error that stopped it."""

    policy: str
    scenario: str
    episodes: tuple[dict[str, Any], ...]
    error: str | None
    wall_time: float
    planned: int
    cpu_time: float = 0.0
    index: int = 0


@dataclass(frozen=True)
class PolicyPlan:
    """A policy of the run: its entry, its fingerprint (None: cannot be cached) and its cached episodes."""

    name: str
    entry: str
    fingerprint: str | None
    cached: tuple[dict[str, Any], ...] | None = None


@dataclass(frozen=True)
class Probe:
    """A policy's check: the reason it fails (None if it works), whether it takes a batch, what a job costs.

    A job of ``steps`` control steps is expected to take
    ``seconds_per_job + seconds_per_step * steps`` (s).
    """

    reason: str | None
    batched: bool = True
    seconds_per_step: float = 0.0
    seconds_per_job: float = 0.0

    def expected(self, steps: int) -> float:
        """The expected seconds of a job of ``steps`` control steps."""
        return self.seconds_per_job + self.seconds_per_step * steps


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

    @property
    def episodes_per_second(self) -> float:
        """Episodes scored per second of wall time (cached ones not counted)."""
        return self.episodes_run / self.wall_time if self.wall_time > 0 else 0.0


def _episode_record(policy: str, scenario: Scenario, result: EpisodeResult) -> dict[str, Any]:
    metrics = result.metrics._asdict()
    return {
        "policy": policy,
        "scenario": scenario.name,
        "group": scenario.group,
        "plant": scenario.plant,
        "reference": scenario.reference,
        "delay": round(float(result.delay), 9),
        "seed": int(result.seed),
        "terminated": bool(result.terminated),
        "metrics": {k: (int(v) if k == "steps" else float(v)) for k, v in metrics.items()},
    }


def _limit_threads() -> None:
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def _describe(error: BaseException) -> str:
    if isinstance(error, PolicyError):
        return str(error)
    return f"{type(error).__name__}: {error}"


#: (entry, nominal model) -> the policy as its factory built it, never itself run: jobs get deep copies.
_DESIGNS: dict[tuple[str, str], PolicyPredictor] = {}


def _policy_for(entry: str, env: SteerByWireVectorEnv) -> PolicyPredictor:
    """A fresh policy for ``env``: a deep copy of the one designed for its nominal model in this process."""
    key = (entry, repr(nominal_model(env)))
    design = _DESIGNS.get(key)
    if design is None:
        design = _DESIGNS[key] = build_policy(entry, env)
        _limit_threads()
    try:
        return copy.deepcopy(design)
    except Exception:  # a policy that cannot be copied is built afresh
        return build_policy(entry, env)


def run_job(job: Job) -> JobOutcome:
    """Run one job; an exception becomes the outcome's ``error`` (never propagates)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        env = SteerByWireVectorEnv(num_envs=len(job.seeds), **scenario_env_kwargs(job.entry, job.scenario))
        results = evaluate(_policy_for(job.entry, env), env=env, seeds=job.seeds)
        episodes = tuple(_episode_record(job.policy, job.scenario, r) for r in results)
        error = None
    except Exception as exception:
        episodes, error = (), _describe(exception)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return JobOutcome(job.policy, job.scenario.name, episodes, error, wall, len(job.seeds), cpu, job.index)


def _probe_scenario(suite: Suite) -> Scenario:
    """The scenario the probes run on: the first whose batch is nearest the suite's mean batch.

    A stepped policy's cost per step grows with its batch; probed on a
    typical one, the estimate fits the run as a whole.
    """
    mean = suite.episodes / len(suite.scenarios)
    return min(suite.scenarios, key=lambda s: abs(len(s.seeds) - mean))


def _timed_run(entry: str, scenario: Scenario, seeds: Sequence[int], steps: int) -> float:
    """Seconds to score ``seeds`` of ``scenario`` cut at ``steps`` control steps (the env built beforehand)."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), max_episode_steps=steps, **scenario_env_kwargs(entry, scenario))
    start = time.perf_counter()
    evaluate(_policy_for(entry, env), env=env, seeds=seeds)
    return time.perf_counter() - start


def probe_entry(entry: str, scenario: Scenario) -> Probe:
    """Check ``entry`` and time it on ``scenario`` (see the module docstring).

    The check builds the policy and runs one ``predict`` on a batch of two,
    else of one (a policy that takes one observation at a time). Then it
    scores ``scenario``'s seeds as its jobs would (all in one batch, or one
    at a time) three times, cut at :data:`PROBE_WARM_UP_STEPS` and
    :data:`PROBE_STEPS` control steps: once untimed, paying the one-off costs (a network's first calls, compiled
    code's first dispatch), then short and long, whose difference gives the
    cost per control step and the rest the cost per job (reset, design). A
    failure within these runs is left to the jobs to report.
    """
    reason = None
    for batch in (2, 1):
        try:
            env = SteerByWireVectorEnv(num_envs=batch, **scenario_env_kwargs(entry, scenario))
            observations, _ = env.reset(seed=list(range(batch)))
            check_policy(_policy_for(entry, env), observations)
        except Exception as exception:
            reason = reason or _describe(exception)
            continue
        seeds = scenario.seeds if batch == 2 else scenario.seeds[:1]
        calls = 1 if batch == 2 else len(scenario.seeds)
        long = min(PROBE_STEPS[1], _episode_steps(scenario))
        short = max(1, min(PROBE_STEPS[0], long // 2))
        try:
            _timed_run(entry, scenario, seeds, min(short, PROBE_WARM_UP_STEPS))
            short_seconds = _timed_run(entry, scenario, seeds, short)
            long_seconds = _timed_run(entry, scenario, seeds, long)
        except Exception:
            return Probe(None, batch == 2)
        per_step = (long_seconds - short_seconds) / (long - short) if long > short else 0.0
        if per_step <= 0:  # timing noise on a busy machine: no split, all of it per step
            per_step = long_seconds / long
        per_job = max(0.0, short_seconds - per_step * short)
        return Probe(None, batch == 2, per_step * calls, per_job * calls)
    return Probe(reason)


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


def plan_jobs(suite: Suite, policies: Mapping[str, str], unbatched: frozenset[str] = frozenset()) -> list[Job]:
    """The jobs of ``policies`` on ``suite``: per policy (in order), per scenario (suite order).

    A policy in ``unbatched`` (one that only takes one observation at a time)
    gets one job per seed.
    """
    jobs = []
    for name, entry in policies.items():
        index = 0
        for scenario in suite.scenarios:
            batches = [(s,) for s in scenario.seeds] if name in unbatched else [scenario.seeds]
            for seeds in batches:
                jobs.append(Job(name, entry, scenario, seeds, index))
                index += 1
    return jobs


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
    }


def _preloaded_modules(entries: Sequence[str]) -> list[str]:
    """What the forkserver imports once for all workers: the simulator and baselines, the agents and SB3 if needed.

    Loading the first SB3 model imports Stable-Baselines3 and torch (seconds);
    done in the server, no worker pays it, and only when an agent is to be
    scored. A module that is not installed is skipped.
    """
    modules = ["leaderboard.runner", "baselines"]
    if any(entry.startswith(AGENT_PREFIX) for entry in entries):
        modules += ["agents", "agents.algorithms"]
    return modules


def _pool_context(entries: Sequence[str]) -> multiprocessing.context.BaseContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        # the server imports these once; every worker forked from it starts with them
        context.set_forkserver_preload(_preloaded_modules(entries))
        return context
    return multiprocessing.get_context("spawn")


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group; the main process alone handles it
    # (terminate the pool), so workers die quietly.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    _limit_threads()


class _Workers:
    """The pool of worker processes, started in a background thread so that its start-up overlaps the probes.

    With one worker (or one job) the jobs run in this process.
    """

    def __init__(self, workers: int, entries: Sequence[str], jobs_hint: int) -> None:
        self.size = min(workers, jobs_hint)
        self._entries = list(entries)
        self._pool: multiprocessing.pool.Pool | None = None
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        if self.size > 1:
            self._thread = threading.Thread(target=self._start, daemon=True)
            self._thread.start()

    def _start(self) -> None:
        try:
            self._pool = _pool_context(self._entries).Pool(self.size, initializer=_worker_init)
        except BaseException as error:  # re-raised in the main thread
            self._error = error

    def outcomes(self, jobs: Sequence[Job]) -> Iterator[JobOutcome]:
        """The jobs' outcomes as they finish."""
        if self._thread is None or len(jobs) <= 1:
            for job in jobs:
                yield run_job(job)
            return
        self._thread.join()
        if self._error is not None:
            raise self._error
        assert self._pool is not None
        yield from self._pool.imap_unordered(run_job, jobs)

    def close(self) -> None:
        """Stop the workers (at once: on an error or Ctrl-C, nothing of theirs is wanted)."""
        if self._thread is not None:
            self._thread.join()
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()


class _Collector:
    """Gathers job outcomes per policy; a policy complete without failure goes to the cache."""

    def __init__(
        self, suite: Suite, plans: Mapping[str, PolicyPlan], jobs: Sequence[Job], cache: ResultCache | None
    ) -> None:
        self.suite, self.plans, self.cache = suite, plans, cache
        self.pending = {name: sum(job.policy == name for job in jobs) for name in plans}
        self.seconds = dict.fromkeys(plans, 0.0)
        self.episodes: dict[tuple[str, str, int], dict[str, Any]] = {}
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
    _DESIGNS.clear()  # designed anew by each run: its code may have changed since the last
    store = ResultCache(cache if cache is not None else out / CACHE_NAME)
    plans = plan_policies(suite, policies, store, use_cache)
    to_score = {name: p.entry for name, p in plans.items() if p.cached is None}
    # one policy to score runs here: the workers' start-up would cost more than they save
    workers = _Workers(jobs if len(to_score) > 1 else 1, list(to_score.values()), len(to_score) * len(suite.scenarios))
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
    workers: _Workers,
    store: ResultCache,
    progress: bool,
    on_outcome: Callable[[JobOutcome], None] | None,
    start: float,
) -> RunSummary:
    """:func:`run_suite` from the probes on: check, plan, run, collect, write."""
    cached = [p for p in plans.values() if p.cached is not None]
    probes = _probe(suite, to_score)
    failures = {(name, None): probe.reason for name, probe in probes.items() if probe.reason is not None}
    runnable = {name: entry for name, entry in to_score.items() if (name, None) not in failures}
    unbatched = frozenset(name for name in runnable if not probes[name].batched)
    planned = plan_jobs(suite, runnable, unbatched)
    steps = {s.name: _episode_steps(s) for s in suite.scenarios}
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
    )
    _record_run(store, summary, max(1, workers.size))
    return summary


def _episode_steps(scenario: Scenario) -> int:
    config = SteerByWireVectorEnv(**scenario.env_kwargs()).config
    return config.episode_steps


def _probe(suite: Suite, policies: Mapping[str, str]) -> dict[str, Probe]:
    """Each policy's :func:`probe_entry`, after one warm-up run so that no probe pays the kernels' loading."""
    if not policies:
        return {}
    scenario = _probe_scenario(suite)
    env = SteerByWireVectorEnv(num_envs=1, max_episode_steps=PROBE_STEPS[0], **scenario.env_kwargs())
    evaluate(_Zero(), env=env, seeds=(0,))
    return {name: probe_entry(entry, scenario) for name, entry in policies.items()}


class _Zero:
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 1)), None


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


def record_trajectories(entry: str, scenario: Scenario, seeds: Sequence[int] = (0,)) -> list[EpisodeResult]:
    """Re-run ``entry`` on ``scenario`` with trajectories recorded (for plots)."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), **scenario_env_kwargs(entry, scenario))
    return evaluate(_policy_for(entry, env), env=env, seeds=seeds, record=True)


def tracking_trajectories(
    document: Mapping[str, Any], top: Sequence[str], cache: ResultCache | None = None
) -> dict[tuple[str, str], tuple[int, Trajectory]]:
    """The trajectories of the tracking figures, (policy, scenario) -> (seed, trajectory), cached or recorded.

    The ``top`` policies on each of :meth:`Suite.tracking_scenarios`, at its
    first seed (what :mod:`leaderboard.plots` draws); a policy that fails is
    left out (the figures then say why).
    """
    suite = Suite.from_dict(document["suite"])
    found: dict[tuple[str, str], tuple[int, Trajectory]] = {}
    for scenario in suite.tracking_scenarios():
        seed = scenario.seeds[0]
        for name in top:
            entry = document["policies"][name]
            fingerprint = policy_fingerprint(entry) if cache is not None else None
            trajectory = cache.load_trajectory(suite, fingerprint, scenario, seed) if cache is not None else None
            if trajectory is None:
                try:
                    trajectory = record_trajectories(entry, scenario, (seed,))[0].trajectory
                except Exception:
                    continue
                if cache is not None and trajectory is not None:
                    cache.store_trajectory(suite, fingerprint, scenario, seed, trajectory)
            found[(name, scenario.name)] = (seed, trajectory)
    return found
