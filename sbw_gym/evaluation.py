"""Run any policy on a batch of episodes and collect the paper's metrics.

A policy is anything with Stable-Baselines3's ``PolicyPredictor`` method::

    predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)

called on a batch of observations (shape ``(N, obs_dim)``) and returning
actions of shape ``(N, 1)`` (or ``(N,)``). Episodes run in one
:class:`~sbw_gym.vector_env.SteerByWireVectorEnv`, so a policy that computes
on arrays pays its Python overhead once per step for the whole batch.

Holding: running many steps in one call
---------------------------------------
A policy whose action stays fixed for several control steps (an agent that
decides every few steps), or whose law the simulator can run itself (a
linear controller, :class:`~sbw_gym.feedback.FeedbackLoop`, or one with a
compiled step, :class:`~sbw_gym.feedback.CompiledLoop`), may also
implement the *hold* protocol::

    hold(observation, episode_start) -> Hold | None
    held(sent) -> None                    # optional

``hold`` sees the batch of observations and which rows start an episode, as
``predict`` does, and returns a :class:`Hold`: the actions to hold and for how
many control steps, optionally with a feedback loop whose command the
simulator computes at every step (the held actions are then offsets added to
it). :func:`evaluate` runs the hold in one compiled call
(:meth:`~sbw_gym.vector_env.SteerByWireVectorEnv.step_held`), stopping
earlier when an episode of the batch ends or the episodes' time is up, and
then calls ``held`` with the commands actually applied, shape
``(steps_taken, N)``, oldest first, so that the policy can move its own state
on. ``hold`` returning None means "step me one control step through
``predict``" for this call. A policy may mix the two: after an episode of the
batch ends, the evaluator steps once through ``predict`` (the env restarts
the ended rows in that step) before it asks for a hold again, so ``predict``
and ``hold`` must share the policy's state.

Either way the per-episode metrics are those of stepping one control step at
a time (``tests/sbw_gym/test_evaluation.py`` holds the two paths to identical
metrics for a linear controller).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple, Protocol

import numpy as np

from sbw_gym.feedback import CompiledLoop, FeedbackLoop
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.state import APPLIED, DELTA, OUTCOME, REFERENCE
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "WHOLE_EPISODE",
    "EpisodeResult",
    "Hold",
    "HoldingPolicy",
    "PolicyPredictor",
    "Trajectory",
    "evaluate",
    "hold_plan",
    "policy_actions",
]

#: ``Hold.steps`` for "as long as the evaluator lets me": until an episode ends or time is up.
WHOLE_EPISODE = sys.maxsize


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
    """What a policy holds, for how long, and on top of which feedback loop.

    Attributes
    ----------
    actions
        Shape (N,) (or (N, 1)), float: the held actions in [-1, 1]; with
        ``feedback``, the offsets added to the loop's command (as a fraction
        of its current limit) at every step, the sum clipped to [-1, 1].
    steps
        Control steps to hold them, >= 1 (:data:`WHOLE_EPISODE` for as long
        as possible); the evaluator may stop earlier when an episode ends.
    feedback
        A linear law with its rows' state that the simulator steps in place
        (:class:`~sbw_gym.feedback.FeedbackLoop`), a controller's compiled step
        that the env calls each period (:class:`~sbw_gym.feedback.CompiledLoop`),
        or None.
    """

    actions: np.ndarray
    steps: int
    feedback: FeedbackLoop | CompiledLoop | None = None


class HoldingPolicy(PolicyPredictor, Protocol):
    """A ``PolicyPredictor`` that can also hold its actions (see the module docstring)."""

    def hold(self, observation: np.ndarray, episode_start: np.ndarray) -> Hold | None:
        """The next hold for the batch, or None to be stepped once through ``predict``."""
        ...

    def held(self, sent: np.ndarray) -> None:
        """After a hold: ``sent`` (steps_taken, N), the commands in [-1, 1] applied at each step, oldest first."""
        ...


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


def policy_actions(actions: object, num_envs: int, argument: str = "policy", horizon: int = 1) -> np.ndarray:
    """Check a policy's batch of actions: shape (N, 1) or (N,), finite; returns shape (N, 1).

    On an env that takes horizon packets (``horizon`` K > 1): shape (N, K), returned as it is.
    """
    if type(actions) is np.ndarray and actions.dtype == np.float64:
        array = actions
    else:
        array = np.asarray(actions, dtype=float)
    shapes = ((num_envs, 1), (num_envs,)) if horizon == 1 else ((num_envs, horizon),)
    if array.shape not in shapes:
        raise ValueError(f"{argument} returned actions of shape {array.shape}, expected {shapes[0]}")
    if not np.isfinite(array).all():
        raise ValueError(f"{argument} returned non-finite actions {array[~np.isfinite(array)][:3].tolist()}")
    return array.reshape(num_envs, 1) if horizon == 1 else array


def hold_plan(
    plan: object, num_envs: int, remaining: int
) -> tuple[np.ndarray, int, FeedbackLoop | CompiledLoop | None]:
    """Check a policy's :class:`Hold`: (actions (N,), steps capped at ``remaining``, feedback); ValueError if bad."""
    if not isinstance(plan, tuple) or len(plan) not in (2, 3):
        raise ValueError(f"hold must return a Hold(actions, steps, feedback) or None, got a {type(plan).__name__}")
    actions, steps = plan[0], plan[1]
    loop = plan[2] if len(plan) == 3 else None
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"hold returned steps={steps!r}, expected an integer >= 1")
    if loop is not None and not isinstance(loop, (FeedbackLoop, CompiledLoop)):
        raise ValueError(
            f"hold returned feedback of type {type(loop).__name__}, expected a FeedbackLoop, a CompiledLoop or None"
        )
    return policy_actions(actions, num_envs, argument="hold").reshape(num_envs), min(int(steps), remaining), loop


class _Episodes:
    """The results of a batch's first episodes as they end (rows restarted by the autoreset are not scored)."""

    def __init__(self, env: SteerByWireVectorEnv, seeds: list[int]) -> None:
        self.seeds = seeds
        self.delays = env.base_delays.copy()
        self.results: list[EpisodeResult | None] = [None] * len(seeds)
        self.running = np.ones(len(seeds), dtype=bool)

    def conclude(self, terminated: np.ndarray, truncated: np.ndarray, infos: dict) -> np.ndarray:
        """Record the first episodes that ended this step; returns them."""
        ended = self.running & (terminated | truncated)
        if ended.any():
            columns = infos["episode_metrics"]
            for i in np.flatnonzero(ended):
                metrics = EpisodeMetrics(**{name: values[i].item() for name, values in columns.items()})
                self.results[i] = EpisodeResult(self.seeds[i], metrics, bool(terminated[i]), float(self.delays[i]))
            self.running &= ~ended
        return ended

    def finished(self) -> list[EpisodeResult]:
        return [r for r in self.results if r is not None]


def _build_env(
    env: SteerByWireVectorEnv | None, seeds: Sequence[int], env_kwargs: dict[str, Any] | None
) -> tuple[SteerByWireVectorEnv, list[int]]:
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    if env is None:
        env = SteerByWireVectorEnv(num_envs=len(seeds), **(env_kwargs or {}))
    elif env_kwargs is not None:
        raise ValueError("pass either env or env_kwargs, not both")
    if env.num_envs != len(seeds):
        raise ValueError(f"env has {env.num_envs} sub-envs but {len(seeds)} seeds were given")
    return env, seeds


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
        With a ``hold`` method (:class:`HoldingPolicy`) it is held through
        the simulator's compiled steps whenever it says so.
    env
        The vector env to run in, with ``num_envs == len(seeds)``; built from
        ``env_kwargs`` when None.
    seeds
        Episode ``i`` resets with ``seeds[i]``, like a single env reset with that seed.
    options
        Reset options for every episode (``{"delay": s, "reference": ...}``).
    record
        Keep each episode's trajectory (holds record every step they take,
        at their own speed: the same trajectory as stepping one step at a time).
    env_kwargs
        Keyword arguments of the env (see :class:`sbw_gym.env.SteerByWireEnv`).
    deterministic
        Passed to ``predict``.
    """
    env, seeds = _build_env(env, seeds, env_kwargs)
    n = len(seeds)
    obs, infos = env.reset(seed=seeds, options=options)
    episodes = _Episodes(env, seeds)
    recording = _Recording(env, infos) if record else None
    hold = getattr(policy, "hold", None)
    held = getattr(policy, "held", None)
    predict = policy.predict
    episode_start = np.ones(n, dtype=bool)
    restarted = np.zeros(n, dtype=bool)  # rows that ended last step: the next step restarts them
    none_restarted = restarted
    state = None
    k = 0
    while episodes.running.any():
        plan = hold(obs, episode_start) if hold is not None and not restarted.any() else None
        if plan is None:
            actions, state = predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)
            actions = policy_actions(actions, n, horizon=getattr(env, "horizon", 1))
            obs, _, terminated, truncated, infos = env.step(actions)
            taken = 1
            if recording is not None:
                recording.step(k, infos, np.clip(actions[:, 0], -1.0, 1.0))
        else:
            actions, repeats, loop = hold_plan(plan, n, env.episode_steps - k)
            trace = np.empty((repeats, OUTCOME, n)) if recording is not None else None
            if loop is None:
                obs, _, terminated, truncated, infos, taken = env.step_held(actions, repeats, trace=trace)
                sent = np.broadcast_to(np.clip(actions, -1.0, 1.0), (taken, n))
            else:
                buffer = np.empty((repeats, n))
                obs, _, terminated, truncated, infos, taken = env.step_held(actions, repeats, loop, buffer, trace)
                sent = buffer[:taken]
            if recording is not None:
                recording.hold(k, trace[:taken], sent)
            if held is not None:
                held(sent)
        k += taken
        episode_start = restarted
        ended = terminated | truncated
        if ended.any():
            concluded = episodes.conclude(terminated, truncated, infos)
            if recording is not None:
                recording.attach(episodes, concluded)
            restarted = ended
        else:
            restarted = none_restarted
    return episodes.finished()


class _Recording:
    """Every step's reference, angle, applied current and command of a batch's first episodes (for plots)."""

    def __init__(self, env: SteerByWireVectorEnv, infos: dict) -> None:
        steps, n = env.episode_steps, env.num_envs
        self.period, self.max_current, self.steps = env.config.control_period, env.config.max_current, steps
        self.reference, self.angle, self.current = (np.empty((steps + 1, n)) for _ in range(3))
        self.command = np.empty((steps, n))
        self.reference[0], self.angle[0], self.current[0] = infos["reference"], infos["angle"], infos["current"]

    def step(self, k: int, infos: dict, sent: np.ndarray) -> None:
        """Step ``k`` (0-based) taken with the actions ``sent`` (clipped to [-1, 1])."""
        if k < self.steps:
            self.reference[k + 1], self.angle[k + 1], self.current[k + 1] = (
                infos["reference"], infos["angle"], infos["current"]
            )  # fmt: skip
            self.command[k] = sent * self.max_current

    def hold(self, k: int, trace: np.ndarray, sent: np.ndarray) -> None:
        """Steps ``k`` to ``k + len(trace) - 1`` of a hold: their outcomes and the actions sent."""
        taken = min(len(trace), self.steps - k)
        if taken > 0:
            self.reference[k + 1 : k + 1 + taken] = trace[:taken, REFERENCE]
            self.angle[k + 1 : k + 1 + taken] = trace[:taken, DELTA]
            self.current[k + 1 : k + 1 + taken] = trace[:taken, APPLIED]
            self.command[k : k + taken] = sent[:taken] * self.max_current

    def attach(self, episodes: _Episodes, rows: np.ndarray) -> None:
        """The trajectories of the episodes of ``rows``, just ended, added to their results."""
        for i in np.flatnonzero(rows):
            result = episodes.results[i]
            last = result.metrics.steps + 1
            trajectory = Trajectory(
                time=np.arange(last) * self.period,
                reference=self.reference[:last, i].copy(),
                angle=self.angle[:last, i].copy(),
                current=self.current[:last, i].copy(),
                command=self.command[: last - 1, i].copy(),
            )
            episodes.results[i] = replace(result, trajectory=trajectory)
