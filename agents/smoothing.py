"""A correction filter: a residual agent's decisions low-passed before they reach the command.

On the bench's plant (a noisy sensor behind a 35 ms filter) the every-condition
network's correction chatters: on slow, small sines its error is 2-6 times the
LQR's (``research/agents_v3/slow-references.md``), and on the validation
episodes of the bench's random references it is 1.3-1.6 times its own base's
(``research/agents_v3/bench-network-s*.md``). A first-order low-pass of time
constant ``time_constant`` over the decisions (updated at each decision, from 0
at an episode's start) takes the chatter out of the command and leaves the slow
correction in.

Like the hold supervisor it is an acting setting, the ``agent.correction_filter``
block of a model's metadata (:meth:`CorrectionFilter.from_dict`); it acts only
when the agent acts (:class:`agents.policy.AgentPolicy`), after the supervisor,
never in training. ``research/agents_v3/bench-network-s*.md`` records how the
shipped time constant was chosen, on validation episodes only.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

__all__ = ["CorrectionFilter", "FilterState"]


@dataclass(frozen=True)
class CorrectionFilter:
    """A first-order low-pass over a residual agent's decisions.

    Attributes
    ----------
    time_constant
        Seconds; > 0. Each decision moves the filtered value by
        ``decision_time / (time_constant + decision_time)`` of the way to it.
    """

    time_constant: float

    def __post_init__(self) -> None:
        value = self.time_constant
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ValueError(f"correction_filter time_constant must be a finite number > 0 s, got {value!r}")

    @classmethod
    def from_dict(cls, settings: dict[str, Any]) -> CorrectionFilter:
        """The filter of a metadata ``agent.correction_filter`` block (a ``ValueError`` names a wrong key)."""
        known = sorted(f.name for f in fields(cls))
        if not isinstance(settings, dict):
            raise ValueError(f"correction_filter must be a mapping of {known}, got {settings!r}")
        if sorted(settings) != known:
            raise ValueError(f"correction_filter must have exactly the keys {known}, got {sorted(settings)}")
        return cls(**settings)

    def to_dict(self) -> dict[str, float]:
        """Its settings as the metadata's ``agent.correction_filter`` block."""
        return asdict(self)

    def state(self, num_envs: int, decision_time: float) -> FilterState:
        """A fresh state for ``num_envs`` episodes whose network decides every ``decision_time`` seconds."""
        return FilterState(self, num_envs, decision_time)


class FilterState:
    """The per-episode state of a :class:`CorrectionFilter` over a batch of ``num_envs`` rows."""

    def __init__(self, settings: CorrectionFilter, num_envs: int, decision_time: float) -> None:
        if not decision_time > 0:
            raise ValueError(f"decision_time must be > 0 s, got {decision_time!r}")
        self.settings = settings
        self.weight = decision_time / (settings.time_constant + decision_time)
        self.value = np.zeros(num_envs)

    def start(self, mask: np.ndarray) -> None:
        """Begin new episodes in the rows of ``mask``: their filtered value restarts from 0."""
        self.value[mask] = 0.0

    def smooth(self, due: np.ndarray, decisions: np.ndarray) -> None:
        """Move the rows of ``due`` toward their new ``decisions`` and write the filtered values in place."""
        self.value[due] += self.weight * (decisions[due] - self.value[due])
        decisions[due] = self.value[due]
