"""Gymnasium's batched ``VectorEnv`` seen through Stable-Baselines3's ``VecEnv`` interface.

The project's vector env (:class:`sbw_gym.vector_env.SteerByWireVectorEnv`)
follows Gymnasium 1.x: next-step autoreset, arrays of infos. SB3 expects a
``VecEnv``: the step that ends an episode returns the *reset* observation,
with the last one in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` telling a time limit from a failure. This
adapter provides that, plus what the agents need on top:

* the decision period: one SB3 step holds the agent's decision for
  ``features.decision_period`` control periods (rewards summed), the plant and
  its 1 ms samples unchanged; in one call of the project's vector env
  (``step_held``) for a plain agent, whose command is its decision all
  through the hold, and for a residual agent whose base controller hands the
  env a law it can run (``feedback_loop``: the IMC's linear law, the PID's,
  Smith's or LQR's compiled step); otherwise one control step at a time;
* a residual mode: the decision corrects a base controller's command at every
  control period (:func:`sbw_gym.residual.residual_command`, stepped by
  :class:`sbw_gym.residual.ResidualBase`);
* the history features (:class:`sbw_gym.features.HistoryFeatures`) as observations;
* horizon packets: with ``plan`` (a :class:`sbw_gym.plans.HorizonPlan`, on an
  env made with ``horizon=K``) the decision is a plan and each control step
  sends its packet (the base's command of the step added to every entry for a
  residual agent), one control step at a time;
* an optional penalty on changes of the decision, ``action_rate_weight *
  (a_j - a_{j-1})^2`` subtracted from each decision's reward (reward shaping for
  training only: the scores are the paper's metrics, which never see it).

These are the wrappers of :mod:`sbw_gym.wrappers` (decision period, history
observation, residual action) over a batch: the same feature function, the same
decision state (:class:`sbw_gym.wrapped_policy.DecisionState`) and the same
residual composition, so an agent trained here acts the same through
``sbw_gym.wrappers.wrap`` on one env and through the leaderboard.

When an episode ends, the adapter spends one more control step so that the
vector env resets it (that step's action is ignored for the ended sub-envs,
as Gymnasium specifies); the other sub-envs spend it still holding their
decision. A hold in which some sub-env's episode ends early (a failure) stops
there for all. Every episode of the training ids lasts a whole number of holds,
so in practice every sub-env ends together and holds are always whole.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from agents.smoothing import CorrectionFilter
from sbw_gym.features import HistoryFeatures
from sbw_gym.plans import HorizonPlan
from sbw_gym.residual import ResidualBase, check_scale
from sbw_gym.wrapped_policy import DecisionState, check_horizon

__all__ = ["SB3VecEnv"]


class SB3VecEnv(VecEnv):
    """Adapter from a Gymnasium ``VectorEnv`` (next-step autoreset) to SB3's ``VecEnv``.

    Parameters
    ----------
    venv
        The batched env, e.g. ``SteerByWireVectorEnv`` or ``gym.make_vec(..., "vector_entry_point")``.
    features
        The agent's history features (they fix the decision period).
    base
        Base controller of a residual agent (a batched ``PolicyPredictor``), or None.
    residual_scale
        Bound of the residual correction (fraction of the current limit).
    action_rate_weight
        Weight (>= 0) of the penalty on the change of the decision from the last one
        (the first decision of an episode counts from 0; for a plan, the squares summed over its entries).
    plan
        How a decision (a plan) becomes the packets of an env made with ``horizon=plan.horizon``, or None.
    correction_filter
        The low-pass a residual agent's decisions pass before they are held
        (:class:`agents.smoothing.CorrectionFilter`, as the loaded agent applies it), or None.
    """

    def __init__(
        self,
        venv: gym.vector.VectorEnv,
        features: HistoryFeatures | None = None,
        base: object | None = None,
        residual_scale: float = 0.0,
        action_rate_weight: float = 0.0,
        plan: HorizonPlan | None = None,
        correction_filter: CorrectionFilter | None = None,
    ) -> None:
        if correction_filter is not None and (base is None or plan is not None):
            raise ValueError("correction_filter: only a residual agent that sends one command per step has one")
        if (
            not (isinstance(action_rate_weight, (int, float)) and np.isfinite(action_rate_weight))
            or action_rate_weight < 0
        ):
            raise ValueError(f"action_rate_weight must be a finite number >= 0, got {action_rate_weight!r}")
        self.action_rate_weight = float(action_rate_weight)
        self.venv = venv
        self.features = features if features is not None else HistoryFeatures()
        check_horizon(venv, plan, "the agent")
        self.plan = plan
        n = venv.num_envs
        width = None if plan is None else plan.length
        self.state = DecisionState(self.features, n, width)
        self.residual_scale = check_scale(residual_scale) if base is not None else 0.0
        self._residual = ResidualBase(base, self.residual_scale, n) if base is not None else None
        decision_time = self.features.decision_period * self.features.control_period
        self._smoothing = correction_filter.state(n, decision_time) if correction_filter is not None else None
        observation_space = spaces.Box(-np.inf, np.inf, (self.features.size,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (1 if plan is None else plan.length,), np.float32)
        super().__init__(n, observation_space, action_space)
        self._raw: np.ndarray | None = None
        self._actions: np.ndarray | None = None
        self._sent = np.zeros((self.features.decision_period, n))
        self._since = np.zeros(n, dtype=np.int64)  # control steps since each row's decision (for a plan's packets)
        self._returns = np.zeros(n)
        self._lengths = np.zeros(n, dtype=np.int64)
        self._start_time = time.time()

    @property
    def base(self) -> object | None:
        """The base controller a residual agent corrects (None for a plain agent)."""
        return None if self._residual is None else self._residual.base

    def reset(self) -> np.ndarray:
        seeds = self._seeds
        seed: list[int | None] | None = None if all(s is None for s in seeds) else list(seeds)
        options = self._options[0] if self._options and self._options[0] else None
        raw, _ = self.venv.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        self._raw = raw
        self._start(raw, np.ones(self.num_envs, dtype=bool))
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return self.state.observe(raw)

    def step_async(self, actions: np.ndarray) -> None:
        width = 1 if self.plan is None else self.plan.length
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, width)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._raw is None or self._actions is None:
            raise RuntimeError("call reset() and step_async() before step_wait()")
        n = self.num_envs
        state = self.state
        previous = state.held.copy()
        state.decide(self._raw, np.ones(n, dtype=bool), self._actions)
        if self._smoothing is not None:
            self._smoothing.smooth(np.ones(n, dtype=bool), state.held)
        self._since[:] = 0
        if self.plan is not None:
            state.shift[:] = self.plan.shifts(self._raw, self.features.control_period)
        change = (state.held - previous) ** 2
        rewards = -self.action_rate_weight * (change if self.plan is None else change.sum(axis=1))
        dones = np.zeros(n, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        raw = self._raw
        repeats = self.features.decision_period
        hold = self._step_hold(repeats) if hasattr(self.venv, "step_held") and self.plan is None else None
        if hold is not None:
            raw, reward, terminated, truncated, vinfos, steps = hold
            rewards += reward
            self._lengths += steps
            dones = terminated | truncated
            if dones.any():
                self._finish(raw, terminated, truncated, vinfos, infos)
        else:
            for _ in range(repeats):
                raw, reward, terminated, truncated, vinfos = self.venv.step(self._command(raw))
                rewards += reward
                self._lengths += 1
                ended = terminated | truncated
                if ended.any():
                    self._finish(raw, terminated, truncated, vinfos, infos)
                    dones = ended
                    break
        if dones.any():
            # One more step resets the ended sub-envs (their action is ignored); the others keep holding.
            raw_next, reward, _, _, _ = self.venv.step(self._command(raw))
            still = ~dones
            rewards[still] += reward[still]
            self._lengths[still] += 1
            raw = raw_next
            self._start(raw, dones)
        self._returns += rewards
        for i in np.flatnonzero(dones):
            infos[i]["episode"] = {
                "r": float(self._returns[i]),
                "l": int(self._lengths[i]),
                "t": round(time.time() - self._start_time, 6),
            }
            self._returns[i] = 0.0
            self._lengths[i] = 0
        self._raw = raw
        return state.observe(raw), rewards.astype(np.float32), dones, infos

    def _start(self, raw: np.ndarray, mask: np.ndarray) -> None:
        """Begin new episodes in the rows of ``mask`` (decision state and, at its next call, the base)."""
        self.state.start(raw, mask)
        if self._residual is not None:
            self._residual.start(mask)
        if self._smoothing is not None:
            self._smoothing.start(mask)

    def _command(self, raw: np.ndarray) -> np.ndarray:
        """Every row's command at this control step, shape (N, 1) (N, K for a plan); advances the decision clocks."""
        held = self.state.held
        if self.plan is not None:
            held = self.plan.packets(held, self._since, self.state.shift)
        command = held.copy() if self._residual is None else self._residual.command(raw, held)
        self.state.clock += 1
        self._since += 1
        return command.reshape(self.num_envs, -1)

    def _step_hold(self, repeats: int) -> tuple | None:
        """The whole hold in one compiled call of the env, or None where the commands need Python each step.

        A plain agent's command is its decision all through the hold; a
        residual agent's base runs inside the call when it hands the env a law.
        """
        state = self.state
        if self._residual is None:
            out = self.venv.step_held(state.held.reshape(self.num_envs, 1), repeats)
        else:
            loop = self._residual.feedback_loop()
            if loop is None:  # the env cannot run the base's law: step it through predict
                return None
            out = self.venv.step_held(self.residual_scale * state.held, repeats, feedback=loop, sent=self._sent)
        state.clock += out[-1]
        return out

    def _finish(
        self,
        raw: np.ndarray,
        terminated: np.ndarray,
        truncated: np.ndarray,
        vinfos: dict,
        infos: list[dict[str, Any]],
    ) -> None:
        """Fill the SB3 infos of the sub-envs whose episode ended on this control step."""
        ended = terminated | truncated
        terminal = self.state.observe(raw)
        metrics = vinfos.get("episode_metrics", {})
        for i in np.flatnonzero(ended):
            infos[i]["terminal_observation"] = terminal[i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i]["episode_metrics"] = {name: float(values[i]) for name, values in metrics.items()}

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"{type(self).__name__} cannot set {attr_name!r} on single sub-envs of a batched env")

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        raise AttributeError(f"{type(self).__name__} cannot call {method_name!r} on single sub-envs of a batched env")

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is None:
            seed = int(np.random.default_rng().integers(2**31 - 1))
        self._seeds = [seed + i for i in range(self.num_envs)]
        return self._seeds
