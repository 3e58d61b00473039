"""Run every (policy, scenario) pair of a suite, batched, in parallel, resumably.

A *job* is one policy on one scenario: all the scenario's seeds still to run,
as one batch in :class:`sbw_gym.SteerByWireVectorEnv` through
:func:`sbw_gym.evaluation.evaluate`. With ``jobs > 1`` the jobs run in a pool
of fresh processes (forkserver where available, else spawn); each worker
imports the policy's factory and builds its own env and policy, so nothing
but job descriptions and plain results cross process boundaries.

Reliability:

- Before its jobs are queued, each policy is checked once in the main
  process (import, build, one ``predict`` on a batch of two); a policy that
  fails is recorded as a failure with the reason and skipped, unless it
  passes on a batch of one: then its episodes run one per job.
- A job that raises (a crash in one policy, NaN or wrongly shaped actions
  mid-episode) is recorded as a failure of that (policy, scenario) with the
  error text, and the run goes on.
- Progress is checkpointed atomically to ``results.partial.json`` every few
  seconds and on Ctrl-C or a crash; ``results.json`` is only ever replaced,
  atomically, by a finished run. ``resume=True`` loads the checkpoint (else
  the finished file) and runs only the (policy, scenario, seed) triples not
  in it; earlier failures are retried.

Determinism: episodes are sorted by (policy, scenario, seed) and contain no
timing, so the same command gives the same results whatever ``jobs`` is.
"""

from __future__ import annotations

import datetime as dt
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sbw_gym
from leaderboard.policies import PolicyError, build_policy, check_policy
from leaderboard.results import SCHEMA_ID, SCHEMA_VERSION, read_results, write_results
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import EpisodeResult, Trajectory, evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "PARTIAL_NAME",
    "RESULTS_NAME",
    "Job",
    "JobOutcome",
    "ResumeError",
    "RunSummary",
    "check_entry",
    "plan_jobs",
    "record_trajectories",
    "run_job",
    "run_suite",
]

RESULTS_NAME = "results.json"
PARTIAL_NAME = "results.partial.json"
_CHECKPOINT_SECONDS = 5.0


class ResumeError(ValueError):
    """The file to resume from belongs to another suite, package version or policy set."""


@dataclass(frozen=True)
class Job:
    """One policy on the given seeds of one scenario."""

    policy: str
    entry: str
    scenario: Scenario
    seeds: tuple[int, ...]
    record: bool = False


@dataclass(frozen=True)
class JobOutcome:
    """What a job produced: its episode records, or the error that stopped it."""

    policy: str
    scenario: str
    episodes: tuple[dict[str, Any], ...]
    error: str | None
    wall_time: float
    planned: int
    trajectory: tuple[int, Trajectory] | None = None
    cpu_time: float = 0.0


@dataclass(frozen=True)
class RunSummary:
    """The finished run: the document written and how long it took."""

    document: dict[str, Any]
    path: Path
    wall_time: float
    episodes_run: int
    trajectories: dict[tuple[str, str], tuple[int, Trajectory]] = field(default_factory=dict)

    @property
    def episodes_per_second(self) -> float:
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


def run_job(job: Job) -> JobOutcome:
    """Run one job; an exception becomes the outcome's ``error`` (never propagates)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        env = SteerByWireVectorEnv(num_envs=len(job.seeds), **job.scenario.env_kwargs())
        policy = build_policy(job.entry, env)
        _limit_threads()
        results = evaluate(policy, env=env, seeds=job.seeds, record=job.record)
        episodes = tuple(_episode_record(job.policy, job.scenario, r) for r in results)
        trajectory = (results[0].seed, results[0].trajectory) if job.record else None
        error = None
    except Exception as exception:
        episodes, error, trajectory = (), _describe(exception), None
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return JobOutcome(job.policy, job.scenario.name, episodes, error, wall, len(job.seeds), trajectory, cpu)


def check_entry(entry: str, scenario: Scenario, batch: int = 2) -> str | None:
    """Build the policy for ``scenario`` and run one ``predict``; the reason it fails, or None."""
    try:
        env = SteerByWireVectorEnv(num_envs=batch, **scenario.env_kwargs())
        observations, _ = env.reset(seed=list(range(batch)))
        policy = build_policy(entry, env)
        _limit_threads()
        check_policy(policy, observations)
    except Exception as exception:
        return _describe(exception)
    return None


def plan_jobs(
    suite: Suite,
    policies: Mapping[str, str],
    done: set[tuple[str, str, int]],
    record: bool = False,
    unbatched: frozenset[str] = frozenset(),
) -> list[Job]:
    """The jobs still to run: per scenario (suite order), per policy, the seeds not in ``done``.

    A policy in ``unbatched`` (one that only takes one observation at a time)
    gets one job per seed. With ``record``, the jobs of
    :meth:`Suite.tracking_scenarios` keep their first episode's trajectory.
    """
    tracking = {s.name for s in suite.tracking_scenarios()} if record else set()
    jobs = []
    for scenario in suite.scenarios:
        for name, entry in policies.items():
            seeds = tuple(s for s in scenario.seeds if (name, scenario.name, s) not in done)
            batches = [(s,) for s in seeds] if name in unbatched else [seeds] if seeds else []
            jobs += [Job(name, entry, scenario, b, scenario.name in tracking) for b in batches]
    return jobs


def _package_version() -> str:
    return str(sbw_gym.__version__)


def _now() -> str:
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


def _load_previous(out: Path, suite: Suite, policies: Mapping[str, str]) -> dict[str, Any] | None:
    for name in (PARTIAL_NAME, RESULTS_NAME):
        path = out / name
        if path.exists():
            document = read_results(path)
            break
    else:
        return None
    theirs = document["suite"]
    if (theirs["name"], theirs["version"], theirs["fingerprint"]) != (suite.name, suite.version, suite.fingerprint()):
        raise ResumeError(
            f"--resume: {path} holds suite {theirs['name']!r} version {theirs['version']} "
            f"({theirs['fingerprint']}), not {suite.name!r} version {suite.version} ({suite.fingerprint()}); "
            f"run without --resume or use another --out"
        )
    if document["package_version"] != _package_version():
        raise ResumeError(
            f"--resume: {path} was written by package version {document['package_version']}, "
            f"this is {_package_version()}; run without --resume"
        )
    for name, entry in policies.items():
        if document["policies"].get(name, entry) != entry:
            raise ResumeError(f"--resume: policy {name!r} is {document['policies'][name]!r} in {path}, not {entry!r}")
    return document


class _Progress:
    """A tqdm bar over episodes, or nothing."""

    def __init__(self, total: int, enabled: bool) -> None:
        self._bar = None
        if enabled and total:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="ep", desc="episodes", dynamic_ncols=True, file=sys.stderr)

    def update(self, n: int, label: str) -> None:
        if self._bar is not None:
            self._bar.set_postfix_str(label, refresh=False)
            self._bar.update(n)

    def write(self, message: str) -> None:
        if self._bar is not None:
            self._bar.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _pool_context() -> multiprocessing.context.BaseContext:
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group; the main process alone handles it
    # (checkpoint, then terminate the pool), so workers die quietly.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")


def run_suite(
    suite: Suite,
    policies: Mapping[str, str],
    out: str | os.PathLike,
    jobs: int = 1,
    resume: bool = False,
    progress: bool = True,
    on_outcome: Callable[[JobOutcome], None] | None = None,
    record: bool = False,
) -> RunSummary:
    """Run ``policies`` (name -> entry) on ``suite``; write ``out/results.json``.

    Parameters
    ----------
    suite
        The scenarios to run.
    policies
        Name -> entry (``"module:factory"`` or ``"agent:<name>"``), in display order.
    out
        The output folder.
    jobs
        Worker processes; 1 runs in this process.
    resume
        Skip the (policy, scenario, seed) triples already in ``out``'s checkpoint or results file.
    progress
        Show a progress bar over episodes (on stderr).
    on_outcome
        Called in the main process after each job (tests use it to interrupt a run).
    record
        Keep the trajectories of the tracking scenarios' first episodes (in the summary, not the file).
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if not policies:
        raise ValueError("policies must not be empty")
    out = Path(out)
    start_time, started_at = time.perf_counter(), _now()
    previous = _load_previous(out, suite, policies) if resume else None
    episodes: dict[tuple[str, str, int], dict[str, Any]] = {}
    failures: dict[tuple[str, str | None], str] = {}
    all_policies: dict[str, str] = {}
    if previous is not None:
        all_policies.update(previous["policies"])
        for e in previous["episodes"]:
            episodes[(e["policy"], e["scenario"], e["seed"])] = e
        for f in previous["failures"]:
            if f["policy"] not in policies:
                failures[(f["policy"], f["scenario"])] = f["error"]
    all_policies.update(policies)
    planned = plan_jobs(suite, policies, set(episodes))
    trajectories: dict[tuple[str, str], tuple[int, Trajectory]] = {}
    unbatched = set()
    for name in dict.fromkeys(job.policy for job in planned):
        first = next(job.scenario for job in planned if job.policy == name)
        reason = check_entry(policies[name], first)
        if reason is not None and check_entry(policies[name], first, batch=1) is None:
            unbatched.add(name)
            print(f"policy {name!r} does not take a batch ({reason}); its episodes run one at a time", file=sys.stderr)
            reason = None
        if reason is not None:
            failures[(name, None)] = reason
            print(f"policy {name!r} ({policies[name]}) failed its check and is skipped: {reason}", file=sys.stderr)
    planned = plan_jobs(suite, policies, set(episodes), record, frozenset(unbatched))
    runnable = [job for job in planned if (job.policy, None) not in failures]
    bar = _Progress(sum(len(job.seeds) for job in runnable), progress)

    episodes_run = 0
    job_cpu_time = 0.0
    last_checkpoint = time.perf_counter()

    def document(complete: bool) -> dict[str, Any]:
        wall = time.perf_counter() - start_time
        return {
            "schema": SCHEMA_ID,
            "schema_version": SCHEMA_VERSION,
            "suite": suite.to_dict(),
            "package_version": _package_version(),
            "complete": complete,
            "policies": dict(sorted(all_policies.items())),
            "episodes": [episodes[k] for k in sorted(episodes)],
            "failures": [
                {"policy": p, "scenario": s, "error": failures[(p, s)]}
                for p, s in sorted(failures, key=lambda key: (key[0], key[1] or ""))
            ],
            "run": {
                "started_at": started_at,
                "finished_at": _now(),
                "wall_time_s": round(wall, 3),
                "jobs": jobs,
                "episodes_run": episodes_run,
                "episodes_per_s": round(episodes_run / wall, 3) if wall > 0 else 0.0,
                "job_cpu_time_s": round(job_cpu_time, 3),
            },
        }

    def collect(outcome: JobOutcome) -> None:
        nonlocal episodes_run, job_cpu_time, last_checkpoint
        job_cpu_time += outcome.cpu_time
        if outcome.error is None:
            for e in outcome.episodes:
                episodes[(e["policy"], e["scenario"], e["seed"])] = e
            episodes_run += len(outcome.episodes)
            if outcome.trajectory is not None:
                trajectories[(outcome.policy, outcome.scenario)] = outcome.trajectory
        else:
            failures[(outcome.policy, outcome.scenario)] = outcome.error
            bar.write(f"policy {outcome.policy!r} failed on {outcome.scenario}: {outcome.error}")
        bar.update(outcome.planned, f"{outcome.policy} {outcome.scenario}")
        if on_outcome is not None:
            on_outcome(outcome)
        if time.perf_counter() - last_checkpoint > _CHECKPOINT_SECONDS:
            write_results(out / PARTIAL_NAME, document(complete=False))
            last_checkpoint = time.perf_counter()

    try:
        if jobs == 1 or len(runnable) <= 1:
            for job in runnable:
                collect(run_job(job))
        else:
            with _pool_context().Pool(min(jobs, len(runnable)), initializer=_worker_init) as pool:
                for outcome in pool.imap_unordered(run_job, runnable):
                    collect(outcome)
    except BaseException:
        bar.close()
        write_results(out / PARTIAL_NAME, document(complete=False))
        raise
    bar.close()
    final = document(complete=True)
    write_results(out / RESULTS_NAME, final)
    if (out / PARTIAL_NAME).exists():
        (out / PARTIAL_NAME).unlink()
    return RunSummary(final, out / RESULTS_NAME, time.perf_counter() - start_time, episodes_run, trajectories)


def record_trajectories(entry: str, scenario: Scenario, seeds: Sequence[int] = (0,)) -> list[EpisodeResult]:
    """Re-run ``entry`` on ``scenario`` with trajectories recorded (for plots)."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), **scenario.env_kwargs())
    policy = build_policy(entry, env)
    _limit_threads()
    return evaluate(policy, env=env, seeds=seeds, record=True)
