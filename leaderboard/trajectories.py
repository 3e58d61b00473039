"""The recorded trajectories of the tracking figures: re-run, or read from the cache.

The results file holds no trajectories. The jobs that run a tracking
scenario's first seed record its trajectory (:func:`leaderboard.jobs.plan_jobs`),
and the run keeps them in the cache under the policy's fingerprint;
:func:`tracking_trajectories` takes them from there, or for a policy that
was not scored (its results cached from an older run without them) re-runs it
with :func:`record_trajectories` (for :mod:`leaderboard.plots`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from leaderboard.behaviour import assess_entry
from leaderboard.cache import ResultCache, policy_fingerprint
from leaderboard.jobs import policy_for
from leaderboard.policies import scenario_env_kwargs
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import EpisodeResult, Trajectory, evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = ["record_trajectories", "tracking_trajectories"]


def record_trajectories(entry: str, scenario: Scenario, seeds: Sequence[int] = (0,)) -> list[EpisodeResult]:
    """Re-run ``entry`` on ``scenario`` with trajectories recorded (for plots)."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), **scenario_env_kwargs(entry, scenario))
    return evaluate(policy_for(entry, env), env=env, seeds=seeds, record=True)


def tracking_trajectories(
    document: Mapping[str, Any],
    top: Sequence[str],
    cache: ResultCache | None = None,
    known: Mapping[tuple[str, str], tuple[int, Trajectory]] | None = None,
    fingerprints: Mapping[str, tuple[str | None, str | None]] | None = None,
) -> dict[tuple[str, str], tuple[int, Trajectory]]:
    """The trajectories of the tracking figures, (policy, scenario) -> (seed, trajectory): known, cached or recorded.

    The ``top`` policies on each of :meth:`Suite.tracking_scenarios`, at its
    first seed (what :mod:`leaderboard.plots` draws), taken from ``known``
    (what the run's jobs recorded), else from ``cache`` under the policy's
    (files, behaviour) ``fingerprints`` found by the run (found here for a
    policy they lack), else recorded now; a policy that fails is left out (the
    figures then say why).
    """
    suite = Suite.from_dict(document["suite"])
    fingerprints = dict(fingerprints or {})
    found: dict[tuple[str, str], tuple[int, Trajectory]] = {}
    for scenario in suite.tracking_scenarios():
        seed = scenario.seeds[0]
        for name in top:
            recorded = (known or {}).get((name, scenario.name))
            if recorded is not None and recorded[0] == seed:
                found[(name, scenario.name)] = recorded
                continue
            entry = document["policies"][name]
            if cache is not None and name not in fingerprints:
                fingerprints[name] = (policy_fingerprint(entry), assess_entry(entry, suite)[0])
            files, behaviour = fingerprints.get(name, (None, None))
            trajectory = cache.load_trajectory(suite, files, behaviour, scenario, seed) if cache is not None else None
            if trajectory is None:
                try:
                    trajectory = record_trajectories(entry, scenario, (seed,))[0].trajectory
                except Exception:
                    continue
                if cache is not None and trajectory is not None:
                    cache.store_trajectory(suite, files, behaviour, scenario, seed, trajectory)
            found[(name, scenario.name)] = (seed, trajectory)
    return found
