"""A hold supervisor: a residual agent's swinging correction frozen while the reference is held.

On a held reference a residual agent whose network keeps swinging its
correction holds a limit cycle around the target: ``ppo-residual-every`` on
the paper's ramp at 150 ms swings its command by 2.6 A (standard deviation)
and its error by 18 mrad, where its base alone settles (0.42 A, 1.1 mrad;
``research/agents_v3/hold.md``). The supervisor watches the network's
decisions while the reference stays still; once the reference has been held
for ``arm`` seconds and the decisions' running standard deviation exceeds
``threshold``, it freezes the correction at the decisions' mean since the hold
began, until the reference moves again. It freezes at the mean, not at zero:
the base's disturbance observer has absorbed the mean correction, so taking
it away would be a step disturbance at the worst time (measured with a first
version of it on the validation episodes of long holds: zeroing the
correction raised their mean error from 5.96 to 6.64 mrad, freezing it at
its running mean lowered it to 5.59). The mean over the whole hold, not the
running one, is frozen: a running mean over less than a cycle is the cycle's
phase, a step again.

Its settings are an agent's acting settings, in the ``agent.supervisor``
block of the model's metadata (:meth:`HoldSupervisor.from_dict`); it acts only
when the agent acts (:class:`agents.policy.AgentPolicy`), never in training.
``research/agents_v3/supervisor.md`` records how the shipped settings were
chosen, on validation episodes only.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

__all__ = ["HoldSupervisor", "SupervisorState"]


@dataclass(frozen=True)
class HoldSupervisor:
    """When to freeze a residual agent's correction on a held reference.

    The defaults are the settings chosen on validation episodes
    (``research/agents_v3/supervisor.md``), the shipped agent's.

    Attributes
    ----------
    threshold
        Running standard deviation of the network's decisions (in units of the
        correction bound, so 0.12 is 12 % of it) above which the correction is frozen; > 0.
    arm
        Seconds the reference must have been held before the supervisor may freeze; >= 0.
    time_constant
        Seconds, of the running mean and variance of the decisions (exponential weights); > 0.
    still
        Largest change of the reference between two decisions (rad) that counts as held; >= 0.
    """

    threshold: float = 0.12
    arm: float = 0.6
    time_constant: float = 0.1
    still: float = 1e-6

    def __post_init__(self) -> None:
        for name, low, strict in (("threshold", 0.0, True), ("arm", 0.0, False), ("time_constant", 0.0, True),
                                  ("still", 0.0, False)):  # fmt: skip
            value = getattr(self, name)
            bad = isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            if bad or (value <= low if strict else value < low):
                bound = f"> {low:g}" if strict else f">= {low:g}"
                raise ValueError(f"supervisor {name} must be a finite number {bound}, got {value!r}")

    @classmethod
    def from_dict(cls, settings: dict[str, Any]) -> HoldSupervisor:
        """The supervisor of a metadata ``agent.supervisor`` block (a ``ValueError`` names an unknown key)."""
        if not isinstance(settings, dict):
            raise ValueError(f"supervisor must be a mapping of {[f.name for f in fields(cls)]}, got {settings!r}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(settings) - known)
        if unknown:
            raise ValueError(f"supervisor has unknown key(s) {unknown}; the keys are {sorted(known)}")
        return cls(**settings)

    def to_dict(self) -> dict[str, float]:
        """Its settings as the metadata's ``agent.supervisor`` block."""
        return asdict(self)

    def state(self, num_envs: int, decision_time: float) -> SupervisorState:
        """A fresh state for ``num_envs`` episodes whose network decides every ``decision_time`` seconds."""
        return SupervisorState(self, num_envs, decision_time)


class SupervisorState:
    """The per-episode state of a :class:`HoldSupervisor` over a batch of ``num_envs`` rows."""

    def __init__(self, settings: HoldSupervisor, num_envs: int, decision_time: float) -> None:
        if not decision_time > 0:
            raise ValueError(f"decision_time must be > 0 s, got {decision_time!r}")
        self.settings = settings
        self.weight = min(1.0, decision_time / settings.time_constant)
        self.decision_time = float(decision_time)
        self.reference = np.zeros(num_envs)  # at the last decision
        self.held_for = np.full(num_envs, -1.0)  # seconds the reference has been still; < 0 before the first decision
        self.mean = np.zeros(num_envs)
        self.square = np.zeros(num_envs)
        self.total = np.zeros(num_envs)  # of the decisions since the hold began
        self.frozen = np.zeros(num_envs, dtype=bool)
        self.value = np.zeros(num_envs)
        self.freezes = np.zeros(num_envs, dtype=np.int64)  # per row, since the row's episode began

    def start(self, mask: np.ndarray) -> None:
        """Begin new episodes in the rows of ``mask``."""
        self.held_for[mask] = -1.0
        self.frozen[mask] = False
        self.freezes[mask] = 0

    def supervise(self, reference: np.ndarray, due: np.ndarray, decisions: np.ndarray) -> None:
        """Update the rows of ``due`` with their ``reference`` and new ``decisions``; freeze these in place.

        ``decisions`` has shape (num_envs,): the held decision of every row, the
        ones of ``due`` just decided by the network.
        """
        s = self.settings
        first = due & (self.held_for < 0)
        still = due & ~first & (np.abs(reference - self.reference) <= s.still)
        begin = due & ~still  # a new hold may begin: the moments restart from this decision
        self.reference[due] = reference[due]
        self.held_for[begin] = 0.0
        self.mean[begin] = decisions[begin]
        self.square[begin] = decisions[begin] ** 2
        self.total[begin] = decisions[begin]
        self.frozen[begin] = False
        self.held_for[still] += self.decision_time
        w = self.weight
        self.mean[still] += w * (decisions[still] - self.mean[still])
        self.square[still] += w * (decisions[still] ** 2 - self.square[still])
        self.total[still] += decisions[still]
        spread = np.sqrt(np.maximum(self.square - self.mean**2, 0.0))
        trip = still & ~self.frozen & (self.held_for > s.arm) & (spread > s.threshold)
        self.frozen |= trip
        decided = np.rint(self.held_for[trip] / self.decision_time) + 1.0  # the hold's decisions so far
        self.value[trip] = self.total[trip] / decided
        self.freezes += trip
        hold = due & self.frozen
        decisions[hold] = self.value[hold]
