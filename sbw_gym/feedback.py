"""A linear feedback law the simulator can run inside its compiled step: a residual agent's base.

A residual agent adds its held decision to a base controller's command at
every control period. When that controller is linear in what it observes and
in its own past commands, the simulator can run it inside the step kernel
(:meth:`~sbw_gym.vector_env.SteerByWireVectorEnv.step_held` with
``feedback=``), so that a whole hold is one compiled call. The law, for each
row, with ``r_k`` and ``y_k`` the reference and angle it reads from the
observation at step k::

    u_k = clip(C z_k + D_r r_k + D_y y_k, -limit, limit)         (A)
    z_{k+1} = A z_k + B_r r_k + B_y y_k + B_u u_{k-lag}

with ``u_{k-lag}`` its own clipped command ``lag`` periods earlier (a
controller that models the plant's delay, such as IMC, feeds its internal
model with it). The controller itself calls :func:`command` and
:func:`advance`, on the same compiled helpers as the kernel, so its own steps and the
kernel's are the same arithmetic, bit for bit.

A controller that is not linear but has a compiled step of its own
(``function(batch, *arguments, action)``, writing every row's action and
moving its state, held in ``arguments``, on) is a :class:`CompiledLoop`: the
env calls it once per control period between its own compiled steps, with no
Python of the controller's in between (a few microseconds a period instead of
a hundred).

This module knows nothing of any particular controller; ``baselines`` builds
its laws (for instance ``IMC2DOF.feedback_law``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["CompiledLoop", "FeedbackLoop", "LinearFeedback", "advance", "advance_row", "command", "command_row"]


@dataclass(frozen=True, eq=False)
class LinearFeedback:
    """The matrices of the law (see the module docstring).

    Attributes
    ----------
    A
        State matrix, shape (n, n).
    B
        Input matrix, shape (n, 3): the columns take the reference, the angle
        and the own command ``lag`` periods earlier.
    C
        Output row, shape (n,).
    D
        Direct feedthrough of the reference and the angle, shape (2,).
    lag
        Periods after which the own command enters the state (>= 0).
    limit
        Current limit of the command (A, > 0); the action is the command over it.
    reference_index, angle_index
        Where the reference and the angle lie in the observation.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    lag: int
    limit: float
    reference_index: int = 0
    angle_index: int = 1

    def __post_init__(self) -> None:
        for name, value in (("A", self.A), ("B", self.B), ("C", self.C), ("D", self.D)):
            array = np.ascontiguousarray(value, dtype=np.float64)
            if not np.isfinite(array).all():
                raise ValueError(f"{name} must be finite")
            object.__setattr__(self, name, array)
        n = self.C.shape[0] if self.C.ndim == 1 else -1
        shapes = {"A": (n, n), "B": (n, 3), "C": (n,), "D": (2,)}
        for name, shape in shapes.items():
            if n < 1 or getattr(self, name).shape != shape:
                raise ValueError(
                    f"{name} must have shape {shape} for a state of size {max(n, 1)}, got {getattr(self, name).shape}"
                )
        for name in ("lag", "reference_index", "angle_index"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
            object.__setattr__(self, name, int(value))
        if not (isinstance(self.limit, (int, float)) and np.isfinite(self.limit) and self.limit > 0):
            raise ValueError(f"limit must be a current > 0 A, got {self.limit!r}")
        object.__setattr__(self, "limit", float(self.limit))

    @property
    def order(self) -> int:
        """The size of the state z."""
        return self.C.shape[0]

    def initial_state(self) -> dict[str, np.ndarray]:
        """One row's zero state: ``z`` (order,) and ``commands`` (lag + 1,), the own commands newest first."""
        return {"z": np.zeros(self.order), "commands": np.zeros(self.lag + 1)}


@dataclass(frozen=True, eq=False)
class FeedbackLoop:
    """A law with the state of its N rows, ``z`` (N, order) and ``commands`` (N, lag + 1), stepped in place."""

    law: LinearFeedback
    z: np.ndarray
    commands: np.ndarray

    def __post_init__(self) -> None:
        n = self.z.shape[0] if self.z.ndim == 2 else -1
        for name, width in (("z", self.law.order), ("commands", self.law.lag + 1)):
            array = getattr(self, name)
            if array.dtype != np.float64 or not array.flags.c_contiguous or array.shape != (n, width):
                raise ValueError(
                    f"{name} must be a C-contiguous float64 array of shape (N, {width}), got {array.shape}"
                )


@dataclass(frozen=True, eq=False)
class CompiledLoop:
    """A controller's compiled step, which the env calls at every control period of a hold.

    Attributes
    ----------
    function
        A compiled function ``function(batch, *arguments, action)``: from the
        observations ``batch`` (N, obs_dim) float64 it writes every row's
        action in [-1, 1] (the command over the current limit) into ``action``
        (N,) float64 and moves the controller's state on in place.
    arguments
        The rest of its arguments (settings and the state arrays), a tuple.
    hold
        Optional: the same loop as one compiled call for a whole hold, so that
        no Python runs between the control steps: ``hold(fa, ia, hist, obs,
        repeats, max_angle, episode_steps, rewards, offsets, add, sent, trace,
        action, arguments)`` with the simulator's buffers, doing at every
        step what :meth:`~sbw_gym.simulator.Simulator.step_compiled` does
        (``function``'s law on the observations, offsets added if ``add``,
        the actions to ``sent``, then :func:`~sbw_gym.kernels.held_step`);
        returns the steps taken. Its law reads the simulator's float32
        observations in place (each value it reads as float64, as from the
        float64 copy the function gets), not a copy of them. It
        calls the simulator's compiled step (as a module global, not through its
        closure), whose code numba links into it, so its cache must be keyed on
        :func:`~sbw_gym.kernels.held_step_fingerprint` (see :mod:`baselines.lqr`).
    """

    function: object
    arguments: tuple
    hold: object | None = None

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise ValueError(f"function must be a compiled function, got {self.function!r}")
        if not isinstance(self.arguments, tuple):
            raise ValueError(f"arguments must be a tuple, got {type(self.arguments).__name__}")
        if self.hold is not None and not callable(self.hold):
            raise ValueError(f"hold must be a compiled function or None, got {self.hold!r}")


@njit(cache=True, inline="always", _nrt=False)
def command_row(C, D, limit, z, i, r, y):
    """Row ``i``'s clipped command (A)."""
    u = D[0] * r + D[1] * y
    for j in range(C.shape[0]):
        u += C[j] * z[i, j]
    return min(limit, max(-limit, u))


@njit(cache=True, inline="always", _nrt=False)
def advance_row(A, B, z, commands, i, r, y, u, scratch):
    """Record row ``i``'s command ``u`` and move its state one period on (``scratch``: a float64 array of order)."""
    lag = commands.shape[1] - 1
    for j in range(lag, 0, -1):
        commands[i, j] = commands[i, j - 1]
    commands[i, 0] = u
    delayed = commands[i, lag]
    n = z.shape[1]
    for j in range(n):
        s = B[j, 0] * r + B[j, 1] * y + B[j, 2] * delayed
        for m in range(n):
            s += A[j, m] * z[i, m]
        scratch[j] = s
    for j in range(n):
        z[i, j] = scratch[j]


@njit(cache=True, _nrt=False)
def _commands(C, D, limit, z, r, y, out):
    for i in range(z.shape[0]):
        out[i] = command_row(C, D, limit, z, i, r[i], y[i])


@njit(cache=True, _nrt=False)
def _advances(A, B, z, commands, r, y, u, scratch):
    for i in range(z.shape[0]):
        advance_row(A, B, z, commands, i, r[i], y[i], u[i], scratch)


def command(law: LinearFeedback, z: np.ndarray, r: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Every row's clipped command u_k (A), shape (N,), from its state ``z`` (N, order) and ``r``, ``y`` (N,)."""
    out = np.empty(z.shape[0])
    _commands(law.C, law.D, law.limit, z, np.ascontiguousarray(r, np.float64), np.ascontiguousarray(y, np.float64), out)
    return out


def advance(
    law: LinearFeedback, z: np.ndarray, commands: np.ndarray, r: np.ndarray, y: np.ndarray, u: np.ndarray
) -> None:
    """Record each row's command ``u`` (A) and move ``z`` one period on, in place."""
    _advances(
        law.A, law.B, z, commands,
        np.ascontiguousarray(r, np.float64), np.ascontiguousarray(y, np.float64),
        np.ascontiguousarray(u, np.float64), np.empty(law.order),
    )  # fmt: skip
