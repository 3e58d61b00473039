"""Gymnasium wrappers that make the delayed plant learnable: decision period, history features, residual action.

At the env's 1 ms control period an episode is 5000 steps and a command acts
up to 150 steps later, which plain RL learns slowly. The shipped agents
decide every 10 ms on a summary of the command history, some as a bounded
correction of a classical controller. The same three pieces, composable with
``gym.make`` as rl-baselines3-zoo's ``FrameSkip`` and ``HistoryWrapper`` are::

    import gymnasium as gym
    from stable_baselines3 import PPO
    from sbw_gym.wrappers import wrap

    env = wrap(gym.make("sbw_gym/SteerByWireRandom-v1"), decision_period=10, history=150)
    model = PPO("MlpPolicy", env).learn(200_000)

:func:`wrap` stacks, innermost first, :class:`ResidualAction` (with
``residual=``), :class:`DecisionPeriod` and :class:`HistoryObservation`. To
score such a model on the benchmark, which runs policies on the raw env, use
:class:`sbw_gym.wrapped_policy.WrappedPolicy` with the same arguments.

In rl-baselines3-zoo's YAML, the same stack is::

    env_wrapper:
      - sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbw_gym.features import DEFAULT_DECISION_PERIOD, DEFAULT_HISTORY, LEADING, HistoryFeatures
from sbw_gym.nominal import nominal_model
from sbw_gym.residual import check_scale, make_base, residual_command

__all__ = ["DecisionPeriod", "HistoryObservation", "ResidualAction", "wrap"]


class DecisionPeriod(gym.Wrapper):
    """Hold each action for ``steps`` control periods (action repeat, frame skip).

    The reward is the sum of the control periods' rewards; the hold stops early
    where the episode ends, and ``info["control_steps"]`` tells how many
    periods it took. The returned observation and info are the last period's.

    Parameters
    ----------
    env
        A steer-by-wire env (or one wrapped by :class:`ResidualAction`).
    steps
        Control periods per decision (>= 1).
    """

    def __init__(self, env: gym.Env, steps: int = 10) -> None:
        if not isinstance(steps, (int, np.integer)) or isinstance(steps, bool) or steps < 1:
            raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
        super().__init__(env)
        self.steps = int(steps)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        total = 0.0
        taken = 0
        while True:
            observation, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            taken += 1
            if terminated or truncated or taken == self.steps:
                break
        info["control_steps"] = taken
        return observation, total, terminated, truncated, info


class HistoryObservation(gym.Wrapper):
    """Observe :class:`~sbw_gym.features.HistoryFeatures` instead of the raw observation.

    Parameters
    ----------
    env
        A steer-by-wire env, usually wrapped in :class:`DecisionPeriod`.
    history
        Commands summarized (control periods; a multiple of ``decision_period``).
    decision_period
        Control periods per step of this wrapper, which the slopes and the
        blocks of the history are taken over (default: the steps of the
        :class:`DecisionPeriod` beneath, or 1 without one).
    """

    def __init__(self, env: gym.Env, history: int = DEFAULT_HISTORY, decision_period: int | None = None) -> None:
        super().__init__(env)
        if decision_period is None:
            decision_period = _decision_period(env)
        model = nominal_model(env)
        self.features = HistoryFeatures(history, decision_period, model.control_period)
        self.features.check_layout(model.layout)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.features.size,), np.float32)
        self._previous = np.zeros(2)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._previous = np.array([observation[LEADING[0]], observation[LEADING[1]]], dtype=np.float64)
        return self._observe(observation), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(observation), reward, terminated, truncated, info

    def _observe(self, observation: np.ndarray) -> np.ndarray:
        features = self.features(observation[None, :], self._previous[:1], self._previous[1:])[0]
        self._previous = np.array([observation[LEADING[0]], observation[LEADING[1]]], dtype=np.float64)
        return features


class ResidualAction(gym.Wrapper):
    """Act as a bounded correction of a base controller: ``clip(base(obs) + scale * a, -1, 1)``.

    Parameters
    ----------
    env
        A steer-by-wire env (unwrapped by :class:`DecisionPeriod`: the base acts
        every control period).
    base
        A ``PolicyPredictor``, a factory ``env -> policy`` or a ``"module:factory"``
        string (``"baselines.factories:lqr"``), designed for ``env``.
    scale
        Largest correction, a fraction of the current limit, in (0, 1].
    """

    def __init__(self, env: gym.Env, base: object, scale: float = 0.2) -> None:
        super().__init__(env)
        self.base = make_base(base, env)
        self.scale = check_scale(scale)
        self._observation: np.ndarray | None = None
        self._start = True

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._observation = observation
        self._start = True
        return observation, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._observation is None:
            raise RuntimeError("call reset() before step()")
        base, _ = self.base.predict(self._observation[None, :], episode_start=np.array([self._start]))
        self._start = False
        decision = np.asarray(action, dtype=np.float64).reshape(1)
        command = residual_command(np.asarray(base).reshape(1), decision, self.scale)
        observation, reward, terminated, truncated, info = self.env.step(command)
        self._observation = observation
        return observation, reward, terminated, truncated, info


def wrap(
    env: gym.Env,
    decision_period: int = DEFAULT_DECISION_PERIOD,
    history: int = DEFAULT_HISTORY,
    residual: object | None = None,
    residual_scale: float = 0.2,
) -> gym.Env:
    """The shipped agents' view of ``env``: residual (optional), decision period, history features.

    Parameters
    ----------
    env
        A steer-by-wire env from ``gym.make``.
    decision_period
        Control periods per decision (10: every 10 ms).
    history
        Commands summarized by the features (150 covers the training ids' longest delay).
    residual, residual_scale
        Base controller and bound of a residual policy (see :class:`ResidualAction`), or None.
    """
    HistoryFeatures(history, decision_period)  # the arguments' errors name them, before any wrapper is built
    if residual is not None:
        env = ResidualAction(env, residual, residual_scale)
    env = DecisionPeriod(env, decision_period)
    return HistoryObservation(env, history, decision_period)


def _decision_period(env: gym.Env) -> int:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, DecisionPeriod):
            return env.steps
        env = env.env
    return 1
