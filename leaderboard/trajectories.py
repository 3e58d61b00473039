"""The recorded trajectories of the tracking figures: re-run, or read from the cache.

The results file holds no trajectories; :func:`tracking_trajectories`
re-runs the top policies on each tracking scenario with
:func:`record_trajectories` (for :mod:`leaderboard.plots`) and keeps what it
recorded in the cache, under the policy's fingerprint.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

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
