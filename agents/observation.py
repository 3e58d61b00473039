"""What the agent sees: observation designs computed from the env's raw observation.

The delayed plant is Markov given the commands still in flight, so every
design carries a command history. The agent keeps its own 1 ms record of the
commands it sent (:class:`agents.agent_state.AgentState`) rather than reading
the env's ``commands`` field, so a model works on any env layout (any
``history_length``, with or without preview) and reads only the four leading
fields, whose positions are fixed by :class:`sbw_gym.observation.ObservationLayout`.

Designs
-------
``"full"``
    reference, angle, error, angle rate and the last ``history`` commands at 1 ms.
``"subsampled"``
    reference, angle, error, angle rate, the reference and angle slopes over the
    last decision period, and the command history averaged over blocks of
    ``action_repeat`` steps (exact for a plain policy, whose command is constant
    over a block; a low-pass summary for a residual one).
``"integral"``
    the subsampled features plus a leaky integral of the measured error
    (time constant ``integral_time``): a memoryless network cannot otherwise
    tell the current that holds a constant angle against the aligning torque
    and friction, so a plain policy keeps a steady-state offset.
``"fine"``
    the subsampled features plus ``tanh(error / 5 mrad)``: the error at the
    resolution of the offsets that friction leaves (a few mrad), which the
    error feature scaled for 0.3 rad references shows only as a tiny value.
``"errors"``
    the subsampled features plus the measured error at each of the last
    ``history / action_repeat`` decisions, newest first: with the command
    history, the record of how the angle answered, from which the delay
    (which no env of the suite tells) can be inferred.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbw_gym.observation import ObservationLayout

__all__ = ["DESIGNS", "LEADING_FIELDS", "ObservationDesign"]

DESIGNS = ("full", "subsampled", "integral", "fine", "errors")

_LAYOUT = ObservationLayout(history_length=1)
LEADING_FIELDS = tuple(_LAYOUT.index(name) for name in ("reference", "angle", "error", "angle_rate"))
"""Positions of reference, angle, error and angle rate in every raw observation."""
# The same positions as a slice when they are contiguous (a view, not a gathered copy).
_LEADING: slice | tuple[int, ...] = (
    slice(LEADING_FIELDS[0], LEADING_FIELDS[0] + 4)
    if LEADING_FIELDS == tuple(range(LEADING_FIELDS[0], LEADING_FIELDS[0] + 4))
    else LEADING_FIELDS
)

# Feature scales: angles up to ~0.3 rad, angle rates up to a few rad/s. VecNormalize
# refines them; these only keep the raw features within a few units.
_ANGLE_SCALE = 0.3
_RATE_SCALE = 3.0
_FINE_SCALE = 0.005
_LEADING_SCALES = np.array([_ANGLE_SCALE, _ANGLE_SCALE, _ANGLE_SCALE, _RATE_SCALE])


@dataclass(frozen=True)
class ObservationDesign:
    """How raw observations and the command record become the agent's features.

    Parameters
    ----------
    name
        One of :data:`DESIGNS`.
    history
        Commands remembered, in control periods (150 covers the longest training delay at 1 ms).
    action_repeat
        Control periods between two decisions of the agent.
    control_period
        The env's control period (s).
    integral_time
        Time constant (s) of the leaky error integral of the ``"integral"`` design.
    """

    name: str = "subsampled"
    history: int = 150
    action_repeat: int = 10
    control_period: float = 1e-3
    integral_time: float = 1.0

    def __post_init__(self) -> None:
        if self.name not in DESIGNS:
            raise ValueError(f"name must be one of {DESIGNS}, got {self.name!r}")
        if not isinstance(self.action_repeat, int) or isinstance(self.action_repeat, bool) or self.action_repeat < 1:
            raise ValueError(f"action_repeat must be an integer >= 1, got {self.action_repeat!r}")
        if not isinstance(self.history, int) or isinstance(self.history, bool) or self.history < 1:
            raise ValueError(f"history must be an integer >= 1, got {self.history!r}")
        if self.name != "full" and self.history % self.action_repeat:
            raise ValueError(
                f"history must be a multiple of action_repeat for the subsampled design, "
                f"got history={self.history}, action_repeat={self.action_repeat}"
            )
        if not self.control_period > 0:
            raise ValueError(f"control_period must be > 0 s, got {self.control_period!r}")
        if not self.integral_time > 0:
            raise ValueError(f"integral_time must be > 0 s, got {self.integral_time!r}")

    @property
    def size(self) -> int:
        """Number of features."""
        if self.name == "full":
            return 4 + self.history
        blocks = self.history // self.action_repeat
        return 6 + blocks + (self.name in ("integral", "fine")) + (blocks if self.name == "errors" else 0)

    def features(
        self,
        raw: np.ndarray,
        commands: np.ndarray,
        previous_reference: np.ndarray,
        previous_angle: np.ndarray,
        integral: np.ndarray | None = None,
        past_errors: np.ndarray | None = None,
    ) -> np.ndarray:
        """Features of a batch.

        Parameters
        ----------
        raw
            Raw env observations, shape (N, obs_dim).
        commands
            The commands sent, newest first, shape (N, history), in [-1, 1].
        previous_reference, previous_angle
            Reference and measured angle at the previous decision, shape (N,)
            (equal to the current ones at the first decision of an episode).
        integral
            The leaky error integral (rad s), shape (N,); used by the ``"integral"`` design.
        past_errors
            The measured errors (rad) at the last ``history / action_repeat`` decisions,
            newest first, shape (N, history / action_repeat); used by the ``"errors"`` design.

        Examples
        --------
        >>> design = ObservationDesign("subsampled", history=4, action_repeat=2)
        >>> raw = np.array([[0.3, 0.0, 0.3, 0.0]])
        >>> design.features(raw, np.array([[1.0, 1.0, 0.5, 0.0]]), np.array([0.3]), np.array([0.0])).round(3)
        array([[1.  , 0.  , 1.  , 0.  , 0.  , 0.  , 1.  , 0.25]], dtype=float32)
        """
        lead = np.asarray(raw)[:, _LEADING].astype(np.float64)
        out = np.empty((len(lead), self.size), dtype=np.float32)
        out[:, :4] = lead / _LEADING_SCALES
        if self.name == "full":
            out[:, 4:] = commands
            return out
        period = self.action_repeat * self.control_period
        out[:, 4] = (lead[:, 0] - previous_reference) / period / _RATE_SCALE
        out[:, 5] = (lead[:, 1] - previous_angle) / period / _RATE_SCALE
        start = 6
        if self.name == "integral":
            if integral is None:
                raise ValueError("integral must be given for the 'integral' design")
            out[:, 6] = np.asarray(integral, dtype=np.float64) / (_ANGLE_SCALE * self.integral_time)
            start = 7
        elif self.name == "fine":
            out[:, 6] = np.tanh(lead[:, 2] / _FINE_SCALE)
            start = 7
        blocks = np.asarray(commands, dtype=np.float64).reshape(len(lead), -1, self.action_repeat)
        stop = start + blocks.shape[1]
        out[:, start:stop] = blocks.mean(axis=2)
        if self.name == "errors":
            if past_errors is None:
                raise ValueError("past_errors must be given for the 'errors' design")
            out[:, stop:] = np.asarray(past_errors, dtype=np.float64) / _ANGLE_SCALE
        return out
