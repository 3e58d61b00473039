"""The history features: what a learning policy that decides every few control periods sees.

The delayed plant is Markov given the commands still in flight, which the
env's observation holds at 1 ms (its ``commands`` field). A network that
decides every ``decision_period`` control periods does better on a summary:
the four leading fields scaled to a few units, the slopes of the reference and
of the measured angle over the last decision period, and the command history
averaged over blocks of ``decision_period`` commands (exact for a policy whose
command is constant over a block; a low-pass summary for a residual one).
With ``past=P``, 2P more: the reference's and the measured angle's mean
slopes over the last 2, 3, ..., P + 1 decisions, so that a network can see a
sine's curvature and how the angle answered its commands (what a history-based
adaptation reads the plant from). With ``network=True`` (an env made with
``observe_network=True``) two more, last: the measurement's age and the
actuator's report of the last command packet's delay, in units of 0.1 s: what
the packets' timestamps tell the controller.

One function computes them for a batch (:meth:`HistoryFeatures.__call__`); the
single-env wrapper (:class:`sbw_gym.wrappers.HistoryObservation`), the batched
policy adapter (:class:`sbw_gym.wrapped_policy.WrappedPolicy`) and the agents'
training env all call it, so a network sees the same numbers wherever it runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from sbw_gym.config import DEFAULT_CONTROL_PERIOD, positive
from sbw_gym.observation import ObservationLayout

__all__ = ["DEFAULT_DECISION_PERIOD", "DEFAULT_HISTORY", "LEADING", "HistoryFeatures"]

#: Control periods between two decisions of a learning policy (10 ms at 1 ms): the shipped agents' setting.
DEFAULT_DECISION_PERIOD = 10
#: Commands the features summarize (150 ms at 1 ms: the longest delay of the randomized-delay training ids).
DEFAULT_HISTORY = 150

_LAYOUT = ObservationLayout(history_length=1)
LEADING = tuple(_LAYOUT.index(name) for name in ("reference", "angle", "error", "angle_rate"))
"""Positions of the reference, angle, error and angle rate in every observation (fixed by the layout)."""
_COMMANDS = _LAYOUT["commands"].start
"""Where the command history starts in every observation."""

# Feature scales: angles up to ~0.3 rad, angle rates up to a few rad/s. A
# running normalization (SB3's VecNormalize) refines them; these only keep the
# raw features within a few units.
_ANGLE_SCALE = 0.3
_RATE_SCALE = 3.0
_LEADING_SCALES = np.array([_ANGLE_SCALE, _ANGLE_SCALE, _ANGLE_SCALE, _RATE_SCALE])
# The network fields (measurement age, command delay) are up to about 0.15 s on the network ids.
_NETWORK_SCALE = 0.1


def _whole(name: str, value: object) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class HistoryFeatures:
    """The features of a policy deciding every ``decision_period`` control periods.

    Parameters
    ----------
    history
        Commands summarized, in control periods (150 covers the longest delay
        of the training ids at 1 ms); a multiple of ``decision_period`` and at
        most the env's ``history_length``.
    decision_period
        Control periods between two decisions.
    control_period
        The env's control period (s).
    network
        Append the network fields (``measurement_age``, ``command_delay``, the
        observation's last two entries with ``observe_network=True``), scaled by 0.1 s.
    past
        Earlier decisions whose reference and angle the features' longer slopes
        reach back to (>= 0); the callers then keep ``past + 1`` decisions of
        both (:meth:`__call__`).

    Examples
    --------
    >>> features = HistoryFeatures(history=4, decision_period=2)
    >>> obs = np.array([[0.3, 0.0, 0.3, 0.0, 1.0, 1.0, 0.5, 0.0]], dtype=np.float32)
    >>> features(obs, np.array([0.3]), np.array([0.0])).round(3)
    array([[1.  , 0.  , 1.  , 0.  , 0.  , 0.  , 1.  , 0.25]], dtype=float32)
    """

    history: int = DEFAULT_HISTORY
    decision_period: int = DEFAULT_DECISION_PERIOD
    control_period: float = DEFAULT_CONTROL_PERIOD
    network: bool = False
    past: int = 0

    def __post_init__(self) -> None:
        _whole("history", self.history)
        _whole("decision_period", self.decision_period)
        if self.history % self.decision_period:
            raise ValueError(
                f"history must be a multiple of decision_period, got history={self.history}, "
                f"decision_period={self.decision_period}"
            )
        positive("control_period", self.control_period)
        if not isinstance(self.network, bool):
            raise ValueError(f"network must be True or False, got {self.network!r}")
        if isinstance(self.past, bool) or not isinstance(self.past, (int, np.integer)) or self.past < 0:
            raise ValueError(f"past must be an integer >= 0, got {self.past!r}")

    @property
    def size(self) -> int:
        """Number of features."""
        return 6 + self.history // self.decision_period + 2 * self.past + (2 if self.network else 0)

    @property
    def memory(self) -> int:
        """Decisions of reference and angle the callers keep per row: ``past + 1``."""
        return self.past + 1

    def check_layout(self, layout: ObservationLayout) -> None:
        """A ``ValueError`` unless observations of ``layout`` hold the ``history`` commands these features read."""
        if layout.history_length < self.history:
            raise ValueError(
                f"history must be at most the env's history_length ({layout.history_length} commands), "
                f"got {self.history}"
            )
        if self.network and not layout.observe_network:
            raise ValueError("network features need the network fields: make the env with observe_network=True")
        if self.network and layout.names[-2:] != ("measurement_age", "command_delay"):
            raise ValueError(f"network features read the observation's last two fields, got {layout.names[-2:]}")

    def __call__(
        self, observation: np.ndarray, previous_reference: np.ndarray, previous_angle: np.ndarray
    ) -> np.ndarray:
        """Features of a batch, shape (N, size), float32.

        Parameters
        ----------
        observation
            The env's observations, shape (N, obs_dim).
        previous_reference, previous_angle
            Reference and measured angle at the previous decision, shape (N,)
            (the current ones at the first decision of an episode); with
            ``past > 0``, at the last :attr:`memory` decisions, shape (N, memory),
            the latest first (an episode's first observation fills the columns
            it has no decision for).
        """
        obs = np.asarray(observation)
        previous = self._latest(previous_reference, previous_angle)
        n = len(obs)
        compiled = (
            obs.ndim == 2
            and obs.dtype in (np.float32, np.float64)
            and self.decision_period <= _BLOCK_LIMIT
            and all(p.shape == (n,) and p.dtype.kind == "f" for p in previous)
        )
        if not compiled:
            return self.array_features(obs, previous_reference, previous_angle)
        out = np.empty((n, self.size), dtype=np.float32)
        reference, angle = (np.ascontiguousarray(p, dtype=np.float64) for p in previous)
        period = self.decision_period * self.control_period
        _features(np.ascontiguousarray(obs), reference, angle, LEADING[0], _COMMANDS, self.history,
                  self.decision_period, period, _LEADING_SCALES, _RATE_SCALE, out)  # fmt: skip
        self._longer_slopes(obs, previous_reference, previous_angle, out)
        if self.network:
            out[:, -2:] = obs[:, -2:].astype(np.float64) / _NETWORK_SCALE
        return out

    def _latest(self, previous_reference: object, previous_angle: object) -> tuple[np.ndarray, np.ndarray]:
        """The previous decision's reference and angle: column 0 of (N, memory) arrays, or the (N,) arrays given."""
        latest = []
        for name, value in (("previous_reference", previous_reference), ("previous_angle", previous_angle)):
            value = np.asarray(value)
            if value.ndim == 2 and value.shape[1] == self.memory:
                value = value[:, 0]
            elif self.past:
                raise ValueError(f"{name} must have shape (N, {self.memory}) with past={self.past}, got {value.shape}")
            latest.append(value)
        return latest[0], latest[1]

    def _longer_slopes(
        self, obs: np.ndarray, previous_reference: object, previous_angle: object, out: np.ndarray
    ) -> None:
        """Write the ``past`` features, after the blocks: the mean slopes over the last 2 .. past + 1 decisions."""
        if not self.past:
            return
        start = 6 + self.history // self.decision_period
        period = self.decision_period * self.control_period
        spans = period * np.arange(2, self.past + 2)
        for k, (field, previous) in enumerate(((0, previous_reference), (1, previous_angle))):
            now = obs[:, LEADING[field]].astype(np.float64)[:, None]
            slopes = (now - np.asarray(previous, dtype=np.float64)[:, 1:]) / spans / _RATE_SCALE
            out[:, start + k * self.past : start + (k + 1) * self.past] = slopes

    def array_features(
        self, observation: np.ndarray, previous_reference: np.ndarray, previous_angle: np.ndarray
    ) -> np.ndarray:
        """:meth:`__call__` in array code: the readable definition, which the compiled path equals bit for bit."""
        obs = np.asarray(observation)
        latest = self._latest(previous_reference, previous_angle)
        lead = obs[:, LEADING[0] : LEADING[0] + 4].astype(np.float64)
        out = np.empty((len(obs), self.size), dtype=np.float32)
        out[:, :4] = lead / _LEADING_SCALES
        period = self.decision_period * self.control_period
        out[:, 4] = (lead[:, 0] - latest[0]) / period / _RATE_SCALE
        out[:, 5] = (lead[:, 1] - latest[1]) / period / _RATE_SCALE
        commands = obs[:, _COMMANDS : _COMMANDS + self.history].astype(np.float64)
        blocks = self.history // self.decision_period
        out[:, 6 : 6 + blocks] = commands.reshape(len(obs), -1, self.decision_period).mean(axis=2)
        self._longer_slopes(obs, previous_reference, previous_angle, out)
        if self.network:
            out[:, -2:] = obs[:, -2:].astype(np.float64) / _NETWORK_SCALE
        return out


#: The longest block the compiled features average as numpy does (its pairwise sum splits longer ones).
_BLOCK_LIMIT = 128


@njit(cache=True, inline="always")
def _block_sum(row, start, n):
    """Numpy's sum of ``row[start : start + n]`` (``n`` <= 128): 8 interleaved partial sums, added as a tree."""
    if n < 8:
        total = 0.0
        for k in range(start, start + n):
            total += np.float64(row[k])
        return total
    r0, r1, r2, r3 = (
        np.float64(row[start]),
        np.float64(row[start + 1]),
        np.float64(row[start + 2]),
        np.float64(row[start + 3]),
    )
    r4, r5, r6, r7 = (
        np.float64(row[start + 4]),
        np.float64(row[start + 5]),
        np.float64(row[start + 6]),
        np.float64(row[start + 7]),
    )
    k = 8
    last = n - n % 8
    while k < last:
        r0 += row[start + k]
        r1 += row[start + k + 1]
        r2 += row[start + k + 2]
        r3 += row[start + k + 3]
        r4 += row[start + k + 4]
        r5 += row[start + k + 5]
        r6 += row[start + k + 6]
        r7 += row[start + k + 7]
        k += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while k < n:
        total += row[start + k]
        k += 1
    return 0.0 + total  # numpy adds the sum to its identity: a sum of -0.0 is +0.0


@njit(cache=True)
def _features(obs, reference, angle, lead, commands, history, block, period, scales, rate_scale, out):
    """:meth:`HistoryFeatures.array_features` row by row, in the same order of operations."""
    for i in range(obs.shape[0]):
        row = obs[i]
        for k in range(4):
            out[i, k] = np.float64(row[lead + k]) / scales[k]
        out[i, 4] = (np.float64(row[lead]) - reference[i]) / period / rate_scale
        out[i, 5] = (np.float64(row[lead + 1]) - angle[i]) / period / rate_scale
        for b in range(history // block):
            out[i, 6 + b] = _block_sum(row, commands + b * block, block) / block
