"""Run any policy on a batch of episodes and collect the paper's metrics.

A policy is anything with Stable-Baselines3's ``PolicyPredictor`` method::

    predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)

called on a batch of observations (shape ``(N, obs_dim)``) and returning
actions of shape ``(N, 1)`` (or ``(N,)``). Episodes run in one
:class:`~sbw_gym.vector_env.SteerByWireVectorEnv`, so a policy that computes
on arrays pays its Python overhead once per step for the whole batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np

from sbw_gym.feedback import FeedbackLoop
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = ["EpisodeResult", "Hold", "PolicyPredictor", "Trajectory", "evaluate", "policy_actions"]


class PolicyPredictor(Protocol):
    """Stable-Baselines3's policy protocol: what every controller and agent implements."""

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for a batch of observations."""
        ...


class Hold(NamedTuple):
    """What a policy's optional ``hold(observation, episode_start)`` returns: steps to run in one compiled call.

    ``actions`` (N,) is the held action, or with ``feedback`` the offset added to
    the loop's command; ``steps`` (>= 1) the control steps to hold it (the
    evaluator may stop earlier when an episode ends). After the hold the
    evaluator calls the policy's ``held(sent)`` with the commands applied,
    shape (steps_taken, N), oldest first.
    """

    actions: np.ndarray
    steps: int
    feedback: FeedbackLoop | None = None


@dataclass(frozen=True)
class Trajectory:
    """One episode sampled every control period, t = 0 included."""

    time: np.ndarray
    reference: np.ndarray
    angle: np.ndarray
    current: np.ndarray  # the current acting on the plant (A)
    command: np.ndarray  # the commanded current of each step (A); one sample fewer


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one episode."""

    seed: int
    metrics: EpisodeMetrics
    terminated: bool
    delay: float
    trajectory: Trajectory | None = None


def policy_actions(actions: object, num_envs: int, argument: str = "policy") -> np.ndarray:
    """Check a policy's batch of actions: shape (N, 1) or (N,), finite; returns shape (N, 1)."""
    array = np.asarray(actions, dtype=float)
    if array.shape not in ((num_envs, 1), (num_envs,)):
        raise ValueError(f"{argument} returned actions of shape {array.shape}, expected ({num_envs}, 1)")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{argument} returned non-finite actions {array[~np.isfinite(array)][:3].tolist()}")
    return array.reshape(num_envs, 1)


def evaluate(
    policy: PolicyPredictor,
    env: SteerByWireVectorEnv | None = None,
    seeds: Sequence[int] = (0,),
    options: dict | None = None,
    record: bool = False,
    env_kwargs: dict[str, Any] | None = None,
    deterministic: bool = True,
) -> list[EpisodeResult]:
    """Run one episode per seed, all in one batch, and return their results.

    Parameters
    ----------
    policy
        A ``PolicyPredictor``; it sees a batch of ``len(seeds)`` observations.
    env
        The vector env to run in, with ``num_envs == len(seeds)``; built from
        ``env_kwargs`` when None.
    seeds
        Episode ``i`` resets with ``seeds[i]``, like a single env reset with that seed.
    options
        Reset options for every episode (``{"delay": s, "reference": ...}``).
    record
        Keep each episode's trajectory.
    env_kwargs
        Keyword arguments of the env (see :class:`sbw_gym.env.SteerByWireEnv`).
    deterministic
        Passed to ``predict``.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    if env is None:
        env = SteerByWireVectorEnv(num_envs=len(seeds), **(env_kwargs or {}))
    elif env_kwargs is not None:
        raise ValueError("pass either env or env_kwargs, not both")
    if env.num_envs != len(seeds):
        raise ValueError(f"env has {env.num_envs} sub-envs but {len(seeds)} seeds were given")
    n = len(seeds)
    obs, infos = env.reset(seed=seeds, options=options)
    delays = env.base_delays.copy()
    steps = env.episode_steps
    if record:
        reference = np.empty((steps + 1, n))
        angle = np.empty((steps + 1, n))
        current = np.empty((steps + 1, n))
        command = np.empty((steps, n))
        reference[0], angle[0], current[0] = infos["reference"], infos["angle"], infos["current"]
    results: list[EpisodeResult | None] = [None] * n
    running = np.ones(n, dtype=bool)
    state = None
    episode_start = np.ones(n, dtype=bool)
    k = 0
    while running.any():
        actions, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
        actions = policy_actions(actions, n)
        obs, _, terminated, truncated, infos = env.step(actions)
        episode_start = np.zeros(n, dtype=bool)
        if record and k < steps:
            reference[k + 1], angle[k + 1], current[k + 1] = infos["reference"], infos["angle"], infos["current"]
            command[k] = np.clip(actions[:, 0], -1, 1) * env.config.max_current
        k += 1
        ended = running & (terminated | truncated)
        for i in np.flatnonzero(ended):
            metrics = EpisodeMetrics(**{name: values[i].item() for name, values in infos["episode_metrics"].items()})
            trajectory = None
            if record:
                last = metrics.steps + 1
                trajectory = Trajectory(
                    time=np.arange(last) * env.config.control_period,
                    reference=reference[:last, i].copy(),
                    angle=angle[:last, i].copy(),
                    current=current[:last, i].copy(),
                    command=command[: last - 1, i].copy(),
                )
            results[i] = EpisodeResult(seeds[i], metrics, bool(terminated[i]), float(delays[i]), trajectory)
        running &= ~ended
    return [r for r in results if r is not None]
