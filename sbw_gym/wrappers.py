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

On an env made with ``horizon=K`` (horizon packets of K commands) the agent
decides a plan (:class:`sbw_gym.plans.HorizonPlan`): :class:`DecisionPeriod`
sends, at control step ``i`` of a decision, the packet of the plan from step
``i`` on, and :class:`ResidualAction` adds the base's command of that step to
every entry of the packet. ``wrap(..., plan_step=R)`` sets the plan's
resolution; ``network=True`` adds the packets' timestamps to the features
(``observe_network=True``).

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
from sbw_gym.plans import HorizonPlan
from sbw_gym.residual import check_scale, make_base, residual_command
from sbw_gym.wrapped_policy import check_aligned, env_horizon

__all__ = ["DecisionPeriod", "HistoryObservation", "ResidualAction", "wrap"]


class DecisionPeriod(gym.Wrapper):
    """Hold each action for ``steps`` control periods (action repeat, frame skip).

    The reward is the sum of the control periods' rewards; the hold stops early
    where the episode ends, and ``info["control_steps"]`` tells how many
    periods it took. The returned observation and info are the last period's.
    With ``plan`` the action is a plan of ``plan.length`` entries and control
    step ``i`` of the hold sends its packet ``plan.packets(action, i)``.

    Parameters
    ----------
    env
        A steer-by-wire env (or one wrapped by :class:`ResidualAction`).
    steps
        Control periods per decision (>= 1).
    plan
        How a plan becomes the packets of an env made with ``horizon=plan.horizon``, or None.
    """

    def __init__(self, env: gym.Env, steps: int = 10, plan: HorizonPlan | None = None) -> None:
        if not isinstance(steps, (int, np.integer)) or isinstance(steps, bool) or steps < 1:
            raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
        if plan is not None and not isinstance(plan, HorizonPlan):
            raise ValueError(f"plan must be a HorizonPlan or None, got {plan!r}")
        super().__init__(env)
        self.steps = int(steps)
        self.plan = plan
        if plan is not None:
            if env.action_space.shape != (plan.horizon,):
                raise ValueError(
                    f"plan sends packets of {plan.horizon} commands; the env takes actions of shape "
                    f"{env.action_space.shape}: make it with horizon={plan.horizon}"
                )
            self.action_space = spaces.Box(-1.0, 1.0, (plan.length,), np.float32)
            model = nominal_model(env)
            if plan.align:
                check_aligned(model.layout)
            self._control_period = model.control_period
        self._observation: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._observation = observation
        return observation, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        total = 0.0
        taken = 0
        if self.plan is not None:
            if self._observation is None:
                raise RuntimeError("call reset() before step()")
            plan = np.asarray(action, dtype=np.float64).reshape(1, self.plan.length)
            shift = self.plan.shifts(self._observation[None, :], self._control_period)
        while True:
            sent = action if self.plan is None else self.plan.packets(plan, np.array([taken]), shift)[0]
            observation, reward, terminated, truncated, info = self.env.step(sent)
            total += float(reward)
            taken += 1
            if terminated or truncated or taken == self.steps:
                break
        info["control_steps"] = taken
        self._observation = observation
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
    network
        Add the network fields to the features (an env made with ``observe_network=True``).
    past
        Earlier decisions the features' longer slopes reach back to (:class:`~sbw_gym.features.HistoryFeatures`).
    """

    def __init__(
        self,
        env: gym.Env,
        history: int = DEFAULT_HISTORY,
        decision_period: int | None = None,
        network: bool = False,
        past: int = 0,
    ) -> None:
        super().__init__(env)
        if decision_period is None:
            decision_period = _decision_period(env)
        model = nominal_model(env)
        self.features = HistoryFeatures(history, decision_period, model.control_period, network, past)
        self.features.check_layout(model.layout)
        self.observation_space = spaces.Box(-np.inf, np.inf, (self.features.size,), np.float32)
        self._previous = np.zeros((2, 1, self.features.memory))  # reference, angle at the last decisions

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._previous[:] = np.array([observation[LEADING[0]], observation[LEADING[1]]], dtype=np.float64)[
            :, None, None
        ]
        return self._observe(observation), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(observation), reward, terminated, truncated, info

    def _observe(self, observation: np.ndarray) -> np.ndarray:
        features = self.features(observation[None, :], self._previous[0], self._previous[1])[0]
        self._previous[:, :, 1:] = self._previous[:, :, :-1]
        self._previous[:, 0, 0] = observation[LEADING[0]], observation[LEADING[1]]
        return features


class ResidualAction(gym.Wrapper):
    """Act as a bounded correction of a base controller: ``clip(base(obs) + scale * a, -1, 1)``.

    On an env made with ``horizon=K`` the action is a packet of K corrections,
    each added to the base's one command of this step.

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
        self.horizon = env_horizon(env)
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
        shape = (1,) if self.horizon == 1 else (1, self.horizon)
        decision = np.asarray(action, dtype=np.float64).reshape(shape)
        command = residual_command(np.asarray(base).reshape(1), decision, self.scale)
        if self.horizon > 1:
            command = command.reshape(self.horizon)
        observation, reward, terminated, truncated, info = self.env.step(command)
        self._observation = observation
        return observation, reward, terminated, truncated, info


def wrap(
    env: gym.Env,
    decision_period: int = DEFAULT_DECISION_PERIOD,
    history: int = DEFAULT_HISTORY,
    residual: object | None = None,
    residual_scale: float = 0.2,
    plan_step: int = 1,
    network: bool = False,
    plan_length: int | None = None,
    plan_align: bool = False,
    past: int = 0,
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
    plan_step
        On an env made with ``horizon=K``: control periods per entry of the plan
        the agent decides (:meth:`sbw_gym.plans.HorizonPlan.covering`); unused with ``horizon=1``.
    network
        The features include the network fields (an env made with ``observe_network=True``).
    plan_length, plan_align
        The plan's entries (default: :meth:`~sbw_gym.plans.HorizonPlan.covering`'s) and whether it starts
        at the reported command delay (:class:`~sbw_gym.plans.HorizonPlan`'s ``align``).
    past
        Earlier decisions the features' longer slopes of the reference and the angle reach back to (0: none).
    """
    HistoryFeatures(history, decision_period, network=network, past=past)  # the arguments' errors name them first
    plan = horizon_plan(env_horizon(env), decision_period, plan_step, plan_length, plan_align)
    if residual is not None:
        env = ResidualAction(env, residual, residual_scale)
    env = DecisionPeriod(env, decision_period, plan)
    return HistoryObservation(env, history, decision_period, network, past)


def horizon_plan(
    horizon: int, decision_period: int, step: int = 1, length: int | None = None, align: bool = False
) -> HorizonPlan | None:
    """The plan an agent deciding every ``decision_period`` periods sends as packets of ``horizon`` (None for 1)."""
    if horizon == 1:
        return None
    if length is None:
        return HorizonPlan(horizon, HorizonPlan.covering(decision_period, horizon, step).length, step, align)
    return HorizonPlan(horizon, length, step, align)


def _decision_period(env: gym.Env) -> int:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, DecisionPeriod):
            return env.steps
        env = env.env
    return 1
