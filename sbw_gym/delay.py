"""The delay between a commanded current and the plant: models and the delay line.

Semantics
---------
The command ``u_k`` issued at ``t_k = k * control_period`` reaches the plant
``tau_k`` later, rounded to the physics step. From then on the plant applies
it, until a newer command arrives. The delay ``tau_k`` is

- fixed (``delay=0.09``);
- drawn once per episode, uniformly in ``[low, high]`` (``delay=(0.02, 0.15)``);
- and, with ``jitter > 0``, varied per command uniformly in
  ``[base - jitter, base + jitter]`` (truncated at 0) around that base delay,
  like a network: a command may overtake an older one, and then the older one
  is dropped when it arrives, so the plant never applies an older command after
  a newer one.

At reset the line is empty and the plant applies 0 A, as if the controller had
commanded 0 A for all t < 0.

The line is a monotone queue: pending commands with strictly increasing
arrival times. A new command evicts every pending one that would arrive no
earlier than it (those can never be applied), so each command is pushed and
popped at most once: O(1) amortized per step, whatever the jitter.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["DelayModel", "next_arrival", "pop_arrived", "push_command"]


def _is_real(value: object) -> bool:
    """Whether ``value`` is a real number (numpy's included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class DelayModel:
    """Base delay uniform in ``[low, high]`` s per episode, plus per-command ``jitter`` s."""

    low: float
    high: float
    jitter: float = 0.0

    @classmethod
    def from_arguments(cls, delay: object, jitter: object = 0.0) -> DelayModel:
        """Validate the env's ``delay`` and ``delay_jitter`` arguments.

        Any real number is taken (numpy's scalars too, not bools). The base
        delay and the jitter must be finite, and so must the longest delay,
        ``high + jitter``; the env then requires it to fit in the observation's
        command history (:mod:`sbw_gym.config`).
        """
        if _is_real(delay):
            low = high = float(delay)
        elif isinstance(delay, (tuple, list)) and len(delay) == 2:
            if not all(_is_real(d) for d in delay):
                raise TypeError(f"delay must be a number of seconds or a (low, high) range of numbers, got {delay!r}")
            low, high = (float(d) for d in delay)
        else:
            raise TypeError(f"delay must be a number of seconds or a (low, high) range, got {delay!r}")
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high):
            raise ValueError(f"delay must satisfy 0 <= low <= high (s), finite, got {delay!r}")
        if not _is_real(jitter) or not math.isfinite(jitter) or jitter < 0:
            raise ValueError(f"delay_jitter must be a finite number >= 0 s, got {jitter!r}")
        jitter = float(jitter)
        if not math.isfinite(high + jitter):
            raise ValueError(
                f"delay, delay_jitter: the longest delay, high + jitter = {high!r} + {jitter!r} s, must be finite"
            )
        return cls(low, high, jitter)

    @property
    def max_delay(self) -> float:
        """The longest delay any command can have (s)."""
        return self.high + self.jitter

    @property
    def nominal(self) -> float:
        """The delay a designer would assume: the middle of the base range (s)."""
        return 0.5 * (self.low + self.high)

    def draw_base(self, rng: np.random.Generator) -> float:
        """The episode's base delay; a fixed delay consumes no random numbers."""
        return self.low if self.low == self.high else float(rng.uniform(self.low, self.high))

    def draw_commands(self, rng: np.random.Generator, base: float, n: int) -> np.ndarray | None:
        """Per-command delays for ``n`` commands, or None when every command has ``base``."""
        if self.jitter == 0.0:
            return None
        return np.maximum(base + rng.uniform(-self.jitter, self.jitter, size=n), 0.0)


# The queue of row i lives in row i of ``queue``, a ring buffer of (value,
# arrival, lag) triples, so that a command, its arrival time and its delay
# share a cache line; arrival times and lags are whole physics steps, exact in
# float64. The value is the commanded current, or for a horizon packet the
# control step it was sent at (:mod:`sbw_gym.network`). The caller keeps
# the queue's head index and length in local variables for the whole control
# step and passes them in, so that they stay in registers (the compiler cannot
# tell an integer state array from the queue, so state kept in an array is
# reloaded after every store). Ring indices wrap by a comparison: an integer
# division costs more than the rest of a step.
VALUE, ARRIVAL, LAG = 0, 1, 2


@njit(cache=True, inline="always")
def _wrap(index, capacity):
    return index - capacity if index >= capacity else index


@njit(cache=True, inline="always")
def push_command(queue, i, head, length, value, arrival, lag):
    """Enqueue ``value`` for row ``i``, arriving at physics step ``arrival`` after ``lag``; return the new length.

    Every pending command that would arrive no earlier is dropped (it is
    stale: the plant would never apply it), so the length may shrink.
    """
    capacity = queue.shape[1]
    while length > 0 and queue[i, _wrap(head + length - 1, capacity), ARRIVAL] >= arrival:
        length -= 1
    tail = _wrap(head + length, capacity)
    queue[i, tail, VALUE] = value
    queue[i, tail, ARRIVAL] = arrival
    queue[i, tail, LAG] = lag
    return length + 1


@njit(cache=True, inline="always")
def pop_arrived(queue, i, head, length, now, applied, lag):
    """Dequeue what row ``i`` has received by physics step ``now``.

    Returns the new head and length, the value the plant applies from ``now``
    on and its delay in physics steps (``applied`` and ``lag`` if nothing
    arrived).
    """
    capacity = queue.shape[1]
    while length > 0 and queue[i, head, ARRIVAL] <= now:
        applied = queue[i, head, VALUE]
        lag = queue[i, head, LAG]
        head = _wrap(head + 1, capacity)
        length -= 1
    return head, length, applied, lag


@njit(cache=True, inline="always")
def next_arrival(queue, i, head, length, never):
    """The physics step at which row ``i``'s next pending command arrives, or ``never``."""
    return queue[i, head, ARRIVAL] if length > 0 else never
