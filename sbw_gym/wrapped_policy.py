"""A model trained on the wrapped env, as a policy on the env's own observations.

A network trained through :func:`sbw_gym.wrappers.wrap` decides every
``decision_period`` control periods on :class:`~sbw_gym.features.HistoryFeatures`,
possibly as a correction of a base controller. The benchmark scores policies
on the raw env, one control period at a time, in batches
(:func:`sbw_gym.evaluation.evaluate`, ``sbw-leaderboard``).
:class:`WrappedPolicy` does in a batch what the wrappers do around one env::

    from stable_baselines3 import PPO
    from sbw_gym.wrapped_policy import WrappedPolicy

    def factory(env):  # sbw-leaderboard --policy mine=mine:factory
        return WrappedPolicy(PPO.load("mine.zip"), env=env, decision_period=10, history=150)

:class:`DecisionState` is the per-episode state of such a policy (its clock,
held decision and the angle at its last decision); the agents' batched
training env steps the same class. A policy that sends horizon packets
(``plan=``, a :class:`sbw_gym.plans.HorizonPlan`, on an env made with
``horizon=K``) decides a plan of commands every ``decision_period`` steps and
sends, at step ``i`` of the decision, the packet of the plan from step ``i``
on; a residual one adds to every entry the base's command of that step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from sbw_gym.config import DEFAULT_CONTROL_PERIOD
from sbw_gym.evaluation import Hold
from sbw_gym.features import DEFAULT_DECISION_PERIOD, DEFAULT_HISTORY, LEADING, HistoryFeatures
from sbw_gym.nominal import nominal_model
from sbw_gym.plans import HorizonPlan
from sbw_gym.residual import ResidualBase, check_scale, make_base

__all__ = ["DecisionState", "WrappedPolicy", "check_aligned", "check_horizon", "env_horizon"]


class DecisionState:
    """Decision clock, held decision and the last decisions' references and angles of ``num_envs`` episodes.

    ``previous_reference`` and ``previous_angle`` have shape (num_envs, features.memory), the latest decision first.

    ``width`` is the decision's size where it is a plan (``held`` then has shape (num_envs, width)), or None
    for one number per row (``held`` of shape (num_envs,)).
    """

    def __init__(self, features: HistoryFeatures, num_envs: int, width: int | None = None) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if width is not None and (not isinstance(width, int) or width < 1):
            raise ValueError(f"width must be an integer >= 1 or None, got {width!r}")
        self.features = features
        self.num_envs = num_envs
        self.width = width
        self.clock = np.zeros(num_envs, dtype=np.int64)
        self.held = np.zeros(num_envs) if width is None else np.zeros((num_envs, width))
        self.shift = np.zeros(num_envs, dtype=np.int64)  # where an aligned plan starts (sbw_gym.plans)
        self.previous_reference = np.zeros((num_envs, features.memory))
        self.previous_angle = np.zeros((num_envs, features.memory))

    def start(self, observation: np.ndarray, mask: np.ndarray) -> None:
        """Begin new episodes in the rows of ``mask``, whose first observations are in ``observation``."""
        if not mask.any():
            return
        self.clock[mask] = 0
        self.held[mask] = 0.0
        self.shift[mask] = 0
        self.previous_reference[mask] = observation[mask, LEADING[0], None]
        self.previous_angle[mask] = observation[mask, LEADING[1], None]

    def due(self) -> np.ndarray:
        """Rows that decide at this control step."""
        return self.clock % self.features.decision_period == 0

    def observe(self, observation: np.ndarray) -> np.ndarray:
        """The features of every row, shape (num_envs, features.size)."""
        return self.features(observation, self.previous_reference, self.previous_angle)

    def decide(self, observation: np.ndarray, mask: np.ndarray, decisions: np.ndarray) -> None:
        """Hold ``decisions`` (one per row of ``mask``, clipped to [-1, 1]) from now on."""
        shape = (-1,) if self.width is None else (-1, self.width)
        self.held[mask] = np.clip(np.asarray(decisions, dtype=np.float64).reshape(shape), -1.0, 1.0)
        for kept, field in ((self.previous_reference, LEADING[0]), (self.previous_angle, LEADING[1])):
            kept[mask, 1:] = kept[mask, :-1]
            kept[mask, 0] = observation[mask, field]


class WrappedPolicy:
    """A network of the wrapped env as a ``PolicyPredictor`` on raw observations, single or batched.

    Parameters
    ----------
    model
        What decides: anything with SB3's ``predict(features, deterministic=...)``
        (a model or its ``policy``).
    env
        The env it will act in: gives the control period and the observation
        layout, and is what a base controller named by a factory is designed for.
    decision_period, history
        As given to :func:`sbw_gym.wrappers.wrap` in training.
    residual, residual_scale
        The base controller (a ``PolicyPredictor``, a factory ``env -> policy`` or
        a ``"module:factory"`` string) and the bound of the correction, as given to
        :func:`~sbw_gym.wrappers.wrap`; None for a policy whose decision is the command.
    normalize
        Applied to the features before the network sees them (for instance SB3's
        ``VecNormalize`` statistics), or None.
    name
        For messages.
    plan
        For a policy that sends horizon packets: how its decision (a plan of
        ``plan.length`` entries) becomes the packets of ``plan.horizon``
        commands (:class:`sbw_gym.plans.HorizonPlan`); ``env`` must then send
        packets of that many (``horizon=plan.horizon``). None: one command per step.
    network
        The features include the network fields (the env made with ``observe_network=True``).
    past
        Earlier decisions the features' longer slopes reach back to, as given to :func:`~sbw_gym.wrappers.wrap`.

    Its state (clock, held decision, base controller) restarts for the rows
    where ``episode_start`` is True, for every row when the batch size changes,
    and with :meth:`reset`.
    """

    def __init__(
        self,
        model: object,
        env: object | None = None,
        decision_period: int = DEFAULT_DECISION_PERIOD,
        history: int = DEFAULT_HISTORY,
        residual: object | None = None,
        residual_scale: float = 0.2,
        normalize: Callable[[np.ndarray], np.ndarray] | None = None,
        name: str = "policy",
        plan: HorizonPlan | None = None,
        network: bool = False,
        past: int = 0,
    ) -> None:
        if not hasattr(model, "predict"):
            raise ValueError(f"model must have a predict(features, deterministic=...) method, got {model!r}")
        if plan is not None and not isinstance(plan, HorizonPlan):
            raise ValueError(f"plan must be a HorizonPlan or None, got {plan!r}")
        nominal = nominal_model(env) if env is not None else None
        control_period = nominal.control_period if nominal is not None else DEFAULT_CONTROL_PERIOD
        self.features = HistoryFeatures(history, decision_period, control_period, network, past)
        if env is not None:
            check_horizon(env, plan, name)
        if nominal is not None:
            self.features.check_layout(nominal.layout)
        if plan is not None and plan.align and nominal is not None:
            check_aligned(nominal.layout)
        self.plan = plan
        self.model = model
        self.base = make_base(residual, env) if residual is not None else None
        self.residual_scale = check_scale(residual_scale) if self.base is not None else 0.0
        self.normalize = normalize
        self.name = name
        self._state: DecisionState | None = None
        self._residual: ResidualBase | None = None

    def __repr__(self) -> str:
        kind = "plain" if self.base is None else f"residual on {self.base!r}"
        return f"{type(self).__name__}({self.name!r}, {kind}, every {self.features.decision_period} steps)"

    def reset(self) -> None:
        """Forget every episode: the next call starts all rows afresh."""
        self._state = None
        if self.base is not None and hasattr(self.base, "reset"):
            self.base.reset()

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Commands for a batch (N, obs_dim) or a single observation (obs_dim,); ``state`` is not used."""
        raw = np.asarray(observation)
        single = raw.ndim == 1
        if single:
            raw = raw[None, :]
        if raw.ndim != 2:
            raise ValueError(f"observation must have shape (obs_dim,) or (N, obs_dim), got {np.shape(observation)}")
        starts = self._begin(raw, episode_start)
        decision = self._state
        due = decision.due()
        if due.any():
            self._decide(raw, due, starts, deterministic)
        held = decision.held
        if self.plan is not None:
            held = self.plan.packets(held, decision.clock % self.features.decision_period, decision.shift)
        command = held.copy() if self._residual is None else self._residual.command(raw, held)
        decision.clock += 1
        actions = command.reshape(len(raw), -1)
        return (actions[0] if single else actions), None

    def hold(self, observation: np.ndarray, episode_start: np.ndarray | None = None) -> Hold | None:
        """The next ``decision_period`` steps in one compiled call (see :class:`sbw_gym.evaluation.Hold`).

        None where the rows' clocks are not all at a decision, where the base
        controller hands the env no law it can run (no ``feedback_loop``, or it returns None),
        or where the policy sends horizon packets (each step's packet differs).
        """
        raw = np.asarray(observation)
        if raw.ndim != 2 or self.plan is not None:
            return None
        if self.base is not None and not hasattr(self.base, "feedback_loop"):
            return None
        starts = self._begin(raw, episode_start)
        decision = self._state
        if not decision.due().all():
            return None
        loop = None
        if self._residual is not None:
            loop = self._residual.feedback_loop()
            if loop is None:  # the env cannot run the base's law: step it through predict
                return None
        everyone = np.ones(len(raw), dtype=bool)
        self._decide(raw, everyone, starts, deterministic=True)
        steps = self.features.decision_period
        if loop is None:
            return Hold(decision.held.copy(), steps)
        return Hold(self.residual_scale * decision.held, steps, loop)

    def held(self, sent: np.ndarray) -> None:
        """After a :meth:`hold`: ``sent`` (steps_taken, N) were applied; the clocks move on."""
        self._state.clock += np.asarray(sent).shape[0]

    def _begin(self, raw: np.ndarray, episode_start: np.ndarray | None) -> np.ndarray:
        """Start the rows of ``episode_start`` (every row on a new batch size); returns them."""
        n = raw.shape[0]
        if episode_start is None:
            starts = np.zeros(n, dtype=bool)
        else:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.shape != (n,):
                raise ValueError(f"episode_start must have shape ({n},), got {np.shape(episode_start)}")
        if self._state is None or self._state.num_envs != n:
            if raw.shape[1] < 4 + self.features.history:
                raise ValueError(
                    f"observation must hold at least {4 + self.features.history} entries "
                    f"(4 leading fields and {self.features.history} commands), got {raw.shape[1]}"
                )
            self._state = DecisionState(self.features, n, None if self.plan is None else self.plan.length)
            if self.base is not None:
                self._residual = ResidualBase(self.base, self.residual_scale, n)
            starts = np.ones(n, dtype=bool)
            self._started(n)
        self._state.start(raw, starts)
        if self._residual is not None:
            self._residual.start(starts)
        return starts

    def _started(self, num_envs: int) -> None:
        """Hook: a new batch of ``num_envs`` rows begins (a recurrent network resets its memory here)."""

    def _decide(self, raw: np.ndarray, due: np.ndarray, starts: np.ndarray, deterministic: bool) -> None:
        """The network's decisions for the rows of ``due``, held from now on."""
        features = self._state.observe(raw)[due]
        if self.normalize is not None:
            features = self.normalize(features)
        decisions = self._network(features, due, starts, deterministic)
        self._state.decide(raw, due, decisions)
        if self.plan is not None:
            self._state.shift[due] = self.plan.shifts(raw[due], self.features.control_period)

    def _network(self, features: np.ndarray, due: np.ndarray, starts: np.ndarray, deterministic: bool) -> np.ndarray:
        """Hook: the network's decisions for ``features`` (the rows of ``due``)."""
        decisions, _ = self.model.predict(features, deterministic=deterministic)
        return np.asarray(decisions)


def env_horizon(env: object) -> int:
    """The commands per packet ``env`` takes (its ``horizon``; 1 for an env without one)."""
    for candidate in (env, getattr(env, "unwrapped", None)):
        horizon = getattr(candidate, "horizon", None)
        if horizon is not None:
            return int(horizon)
    return 1


def check_aligned(layout: object) -> None:
    """A ``ValueError`` unless observations of ``layout`` end in the ``command_delay`` an aligned plan reads."""
    if layout.names[-1] != "command_delay":
        raise ValueError("an aligned plan reads the reported command delay: make the env with observe_network=True")


def check_horizon(env: object, plan: HorizonPlan | None, name: str = "policy") -> None:
    """A ``ValueError`` unless ``env`` takes the packets ``plan`` sends (one command per step without a plan)."""
    horizon = env_horizon(env)
    wanted = 1 if plan is None else plan.horizon
    if horizon != wanted:
        raise ValueError(
            f"{name} sends packets of {wanted} command(s) but the env takes {horizon}: make the env with "
            f"horizon={wanted}"
        )
