"""Jobs: one policy on the seeds of one scenario, and how one runs.

A *job* is one policy on one scenario: all the scenario's seeds as one batch
in :class:`sbw_gym.SteerByWireVectorEnv` through
:func:`sbw_gym.evaluation.evaluate`, which holds a policy with the hold
protocol through the simulator's compiled steps and steps the others one
control step at a time (a policy that takes one observation at a time gets
one job per seed). Each job builds its own env and policy, so nothing but job
descriptions and plain results cross process boundaries. Within a process, a
policy is designed once per (entry, nominal model) and deep-copied for each
job (factories read only the env's nominal model), so the python-control
designs and model loading do not repeat for every scenario.
"""

from __future__ import annotations

import copy
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from leaderboard.policies import PolicyError, build_policy, scenario_env_kwargs
from leaderboard.precision import stored
from leaderboard.results import METRICS
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import EpisodeResult, PolicyPredictor, Trajectory, evaluate
from sbw_gym.nominal import nominal_model
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "Job",
    "JobOutcome",
    "clear_designs",
    "describe",
    "episode_steps",
    "limit_threads",
    "plan_jobs",
    "policy_for",
    "run_job",
]


@dataclass(frozen=True)
class Job:
    """One policy on the given seeds of one scenario; ``index`` counts the policy's jobs.

    With ``record``, the job also keeps the trajectory of its first seed (a
    tracking figure's episode: :meth:`Suite.tracking_scenarios` at its first seed).
    """

    policy: str
    entry: str
    scenario: Scenario
    seeds: tuple[int, ...]
    index: int = 0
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
    cpu_time: float = 0.0
    index: int = 0
    trajectory: tuple[int, Trajectory] | None = None  # (seed, trajectory) of a job with ``record``


def plan_jobs(suite: Suite, policies: Mapping[str, str], unbatched: frozenset[str] = frozenset()) -> list[Job]:
    """The jobs of ``policies`` on ``suite``: per policy (in order), per scenario (suite order).

    A policy in ``unbatched`` (one that only takes one observation at a time)
    gets one job per seed. The job that runs a tracking scenario's first seed
    records its trajectory (the tracking figures', at no extra run).
    """
    tracked = {s.name for s in suite.tracking_scenarios()}
    jobs = []
    for name, entry in policies.items():
        index = 0
        for scenario in suite.scenarios:
            batches = [(s,) for s in scenario.seeds] if name in unbatched else [scenario.seeds]
            for seeds in batches:
                record = scenario.name in tracked and seeds[0] == scenario.seeds[0]
                jobs.append(Job(name, entry, scenario, seeds, index, record))
                index += 1
    return jobs


def run_job(job: Job) -> JobOutcome:
    """Run one job; an exception becomes the outcome's ``error`` (never propagates)."""
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        env = SteerByWireVectorEnv(num_envs=len(job.seeds), **scenario_env_kwargs(job.entry, job.scenario))
        results = evaluate(policy_for(job.entry, env), env=env, seeds=job.seeds, record=job.record)
        episodes = tuple(_episode_record(job.policy, job.scenario, r) for r in results)
        trajectory = (results[0].seed, results[0].trajectory) if job.record else None
        error = None
    except (Exception, SystemExit) as exception:  # a policy's sys.exit is its failure, not the run's end
        episodes, trajectory, error = (), None, describe(exception)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return JobOutcome(job.policy, job.scenario.name, episodes, error, wall, len(job.seeds), cpu, job.index, trajectory)


#: (entry, nominal model) -> the policy as its factory built it, never itself run: jobs get deep copies.
_DESIGNS: dict[tuple[str, str], PolicyPredictor] = {}


def policy_for(entry: str, env: SteerByWireVectorEnv) -> PolicyPredictor:
    """A fresh policy for ``env``: a deep copy of the one designed for its nominal model in this process."""
    key = (entry, repr(nominal_model(env)))
    design = _DESIGNS.get(key)
    if design is None:
        design = _DESIGNS[key] = build_policy(entry, env)
        limit_threads()
    try:
        return copy.deepcopy(design)
    except Exception:  # a policy that cannot be copied is built afresh
        return build_policy(entry, env)


def clear_designs() -> None:
    """Forget the designs of this process, so that the next job designs its policy anew."""
    _DESIGNS.clear()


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
        # The paper's metrics and the effort beside them (the packet counts are the env's, not scored).
        "metrics": {k: (int(metrics[k]) if k == "steps" else stored(metrics[k])) for k in METRICS},
    }


def episode_steps(scenario: Scenario) -> int:
    """The control steps of an episode of ``scenario``."""
    config = SteerByWireVectorEnv(**scenario.env_kwargs()).config
    return config.episode_steps


def limit_threads() -> None:
    """One torch thread per process, if torch is loaded: the jobs run side by side in processes."""
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


def describe(error: BaseException) -> str:
    """The error as a failure record says it: a policy's own message, else the exception's type and message."""
    if isinstance(error, PolicyError):
        return str(error)
    if isinstance(error, SystemExit):
        return f"called sys.exit({error.code!r})"
    return f"{type(error).__name__}: {error}"
