"""The per-episode state an agent carries between control steps.

An agent decides every ``action_repeat`` control periods and holds its
decision in between; a residual agent adds its (bounded) decision to a base
controller's command at every control period. Both the training env
(:mod:`agents.vec_env`) and the loaded policy (:mod:`agents.policy`) step this
one class, so what the network sees in training is what it sees when scored.
"""

from __future__ import annotations

import numpy as np

from agents.observation import LEADING_FIELDS, ObservationDesign
from sbw_gym.feedback import FeedbackLoop

__all__ = ["AgentState"]


class AgentState:
    """Command record, decision clock and held decision of ``num_envs`` episodes.

    Parameters
    ----------
    design
        The observation design (it fixes the history length and the action repeat).
    num_envs
        Episodes in the batch.
    base
        A controller with a batched ``predict(obs, state, episode_start, deterministic)``
        (a ``PolicyPredictor``) whose command the decision corrects, or None for a
        plain agent whose decision is the command.
    residual_scale
        Largest correction of a residual agent, as a fraction of the current limit;
        in (0, 1], required with ``base`` and ignored without.
    """

    def __init__(
        self, design: ObservationDesign, num_envs: int, base: object | None = None, residual_scale: float = 0.0
    ) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if base is not None and not 0 < residual_scale <= 1:
            raise ValueError(f"residual_scale must be in (0, 1] for a residual agent, got {residual_scale!r}")
        self.design = design
        self.num_envs = num_envs
        self.base = base
        self.residual_scale = float(residual_scale) if base is not None else 0.0
        # The command record is a ring written twice over (every row gets one command per
        # control step, stored at ``_head`` and ``_head + history``), so that the commands,
        # newest first, are the contiguous slice ``[_head, _head + history)``.
        self._ring = np.zeros((num_envs, 2 * design.history))
        self._head = 0
        self._integrate = design.name == "integral"
        self.clock = np.zeros(num_envs, dtype=np.int64)
        self.held = np.zeros(num_envs)
        self.previous_reference = np.zeros(num_envs)
        self.previous_angle = np.zeros(num_envs)
        self.integral = np.zeros(num_envs)
        self._remember = design.name == "errors"
        self.past_errors = np.zeros((num_envs, design.history // design.action_repeat if self._remember else 0))
        self._leak = 1.0 - design.control_period / design.integral_time
        self._fresh = np.ones(num_envs, dtype=bool)
        self._base_state = None

    def start(self, raw: np.ndarray, mask: np.ndarray) -> None:
        """Begin new episodes in the rows of ``mask``, whose first observations are in ``raw``."""
        mask = np.asarray(mask, dtype=bool)
        if not mask.any():
            return
        lead = np.asarray(raw, dtype=np.float64)[:, LEADING_FIELDS]
        self._ring[mask] = 0.0
        self.clock[mask] = 0
        self.held[mask] = 0.0
        self.integral[mask] = 0.0
        self.past_errors[mask] = 0.0
        self.previous_reference[mask] = lead[mask, 0]
        self.previous_angle[mask] = lead[mask, 1]
        self._fresh |= mask

    @property
    def commands(self) -> np.ndarray:
        """The commands sent, newest first, shape (num_envs, history) (a copy)."""
        return self._recent().copy()

    def _recent(self) -> np.ndarray:
        """The commands sent, newest first (a view into the ring)."""
        return self._ring[:, self._head : self._head + self.design.history]

    def due(self) -> np.ndarray:
        """Rows whose agent decides at this control step."""
        return self.clock % self.design.action_repeat == 0

    def features(self, raw: np.ndarray) -> np.ndarray:
        """The agent's features of every row, shape (num_envs, design.size)."""
        return self.design.features(
            raw, self._recent(), self.previous_reference, self.previous_angle, self.integral, self.past_errors
        )

    def decide(self, raw: np.ndarray, mask: np.ndarray, decisions: np.ndarray) -> None:
        """Hold the network's ``decisions`` (in [-1, 1], one per row of ``mask``) from now on."""
        mask = np.asarray(mask, dtype=bool)
        raw = np.asarray(raw)
        decisions = np.clip(np.asarray(decisions, dtype=np.float64).reshape(-1), -1.0, 1.0)
        reference, angle = raw[:, LEADING_FIELDS[0]], raw[:, LEADING_FIELDS[1]]
        if mask.all():  # every row decides (the training env): plain copies
            self.held[:] = decisions
            self.previous_reference[:] = reference
            self.previous_angle[:] = angle
        else:
            self.held[mask] = decisions
            self.previous_reference[mask] = reference[mask]
            self.previous_angle[mask] = angle[mask]
        if self._remember:  # the error at this decision joins the record, newest first
            error = raw[mask, LEADING_FIELDS[2]]
            self.past_errors[mask] = np.concatenate([error[:, None], self.past_errors[mask, :-1]], axis=1)

    @property
    def holds(self) -> bool:
        """Whether the command is the held decision itself (a plain agent without an error integral).

        Then a whole hold can be stepped at once and recorded with :meth:`record_held`.
        """
        return self.base is None and not self._integrate

    def feedback_loop(self) -> FeedbackLoop | None:
        """The base controller as a linear law the env can run through a whole hold, or None.

        Offered by a residual agent without an error integral whose base has a
        ``feedback_loop`` (the IMC); the rows of fresh episodes are reset as
        :meth:`command` would reset them. Step the env with the offsets
        :attr:`correction`, then record the commands sent with :meth:`record`.
        """
        make_loop = getattr(self.base, "feedback_loop", None)
        if make_loop is None or self._integrate:
            return None
        loop = make_loop(self.num_envs, self._fresh.copy())
        self._fresh[:] = False
        return loop

    @property
    def correction(self) -> np.ndarray:
        """A residual agent's held correction of the base command (a fraction of the current limit), shape (N,)."""
        return self.residual_scale * self.held

    def record_held(self, steps: int) -> None:
        """Record the held decisions as the commands of the next ``steps`` control steps (see :attr:`holds`)."""
        if not self.holds:
            raise RuntimeError("only a plain agent without an error integral sends its held decision unchanged")
        self._write(self.held[:, None], steps)

    def record(self, sent: np.ndarray) -> None:
        """Record ``sent`` (steps, N), the commands of the next control steps, oldest first; advances the clock."""
        self._write(sent[::-1].T, sent.shape[0])

    def _write(self, newest_first: np.ndarray, steps: int) -> None:
        """Put ``steps`` commands before the ring's head: ``newest_first`` (N, steps), or (N, 1) for all alike."""
        history = self.design.history
        head = (self._head - steps) % history
        alike = newest_first.shape[1] == 1

        def part(start: int, stop: int) -> np.ndarray:
            return newest_first if alike else newest_first[:, start:stop]

        if steps > history:  # only the newest history commands remain
            columns = (head + np.arange(history)) % history
            self._ring[:, columns] = self._ring[:, columns + history] = part(0, history)
        else:
            # Columns head .. head + steps - 1 of the doubled ring, then their twins a history away.
            inside = min(steps, history - head)
            self._ring[:, head : head + steps] = part(0, steps)
            self._ring[:, head + history : head + history + inside] = part(0, inside)
            if steps > inside:
                self._ring[:, : steps - inside] = part(inside, steps)
        self._head = head
        self.clock += steps
        self._fresh[:] = False

    def command(self, raw: np.ndarray) -> np.ndarray:
        """The command of every row at this control step, shape (num_envs, 1), in [-1, 1]; advances the clock."""
        if self.base is None:
            command = self.held.copy()
        else:
            base, self._base_state = self.base.predict(
                raw, state=self._base_state, episode_start=self._fresh.copy(), deterministic=True
            )
            base = np.asarray(base, dtype=np.float64).reshape(self.num_envs)
            command = np.clip(base + self.correction, -1.0, 1.0)
        self._fresh[:] = False
        if self._integrate:
            # The error integral counts the errors seen up to this control step, as the features read them next.
            error = np.asarray(raw, dtype=np.float64)[:, LEADING_FIELDS[2]]
            self.integral = self._leak * self.integral + self.design.control_period * error
        self._head = (self._head - 1) % self.design.history
        self._ring[:, self._head] = command
        self._ring[:, self._head + self.design.history] = command
        self.clock += 1
        return command.reshape(self.num_envs, 1)
