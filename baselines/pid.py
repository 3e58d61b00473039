"""PID in the parallel form of the Simulink PID block, with clamping anti-windup.

::

    u = P e + I/s e + D N/(1 + N/s) e,    e = r - y (rad),  u the commanded current (A)

The paper's baseline (section 4.1: P = 42.48, I = 507.4, D = 0, N = 100 in
simulation; section 5: P = 28.6, I = 143.2, D = 0, N = 100 on the bench).
The gains act on the error in rad and give the current in A.

Discretization (once, with ``ct.sample_system``): the integrator I/s with the
zero-order hold, which is the forward-Euler integrator of Simulink's discrete
PID block (and lets the clamping below act on a state that does not include
the current error); the derivative filter D N s/(s + N) with Tustin, as the
IMC filters (:mod:`baselines.imc`).

Anti-windup by clamping (Simulink's "clamping" method): the integrator holds
while the output is saturated at the current limit and the error would drive
it further into saturation.
"""

from __future__ import annotations

import control as ct
import numpy as np
from numba import njit

from baselines.policy import Controller, make_design, non_negative, positive
from baselines.state_space import DiscreteFilter
from sbw_gym.config import DEFAULT_CONTROL_PERIOD, DEFAULT_MAX_CURRENT
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams

__all__ = ["PID", "filter_advance", "filter_output", "pid_current", "pid_transfer_function"]

#: The largest filter order the compiled path takes: it adds a row's terms left to right, which is
#: numpy's sum whatever its summation order for up to two terms; beyond, the array code runs.
COMPILED_MAX_ORDER = 2


def pid_transfer_function(P: float, I: float, D: float, N: float) -> ct.TransferFunction:  # noqa: E741 (Simulink names)
    """P + I/s + D N s/(s + N): the continuous parallel-form PID (A per rad)."""
    return ct.tf([P], [1]) + ct.tf([I], [1, 0]) + ct.tf([D * N, 0], [1, N])


@njit(cache=True, inline="always", _nrt=False)
def filter_output(C, D, x, i, u):
    """Row ``i``'s output C x + D u of a :class:`~baselines.state_space.DiscreteFilter`, summed as numpy does."""
    n = C.shape[0]
    s = 0.0
    if n > 0:
        s = x[i, 0] * C[0]
        for j in range(1, n):
            s += x[i, j] * C[j]
    return s + D * u


@njit(cache=True, inline="always", _nrt=False)
def filter_advance(A, B, x, i, u, scratch):
    """Row ``i``'s state moved on, x <- A x + B u, summed as :func:`~baselines.state_space.row_products` does."""
    n = A.shape[0]
    for j in range(n):
        s = x[i, 0] * A[j, 0]
        for m in range(1, n):
            s += x[i, m] * A[j, m]
        scratch[j] = s + u * B[j]
    for j in range(n):
        x[i, j] = scratch[j]


@njit(cache=True, inline="always", _nrt=False)
def pid_current(P, limit, anti_windup, iA, iB, iC, iD, xi, dA, dB, dC, dD, xd, i, e, scratch):
    """Row ``i``'s PID current (A) for the error ``e``, its integrator and derivative filter moved on."""
    integral = filter_output(iC, iD, xi, i, e)
    derivative = filter_output(dC, dD, xd, i, e)
    filter_advance(dA, dB, xd, i, e, scratch)
    u = P * e + integral + derivative
    if not (anti_windup and ((u > limit and e > 0) or (u < -limit and e < 0))):
        filter_advance(iA, iB, xi, i, e, scratch)
    return u


@njit(cache=True)
def _pid_actions(obs, ri, yi, P, limit, anti_windup, iA, iB, iC, iD, xi, dA, dB, dC, dD, xd, action):
    scratch = np.empty(max(iA.shape[0], dA.shape[0], 1))
    for i in range(obs.shape[0]):
        e = obs[i, ri] - obs[i, yi]
        u = pid_current(P, limit, anti_windup, iA, iB, iC, iD, xi, dA, dB, dC, dD, xd, i, e, scratch)
        action[i] = min(max(u, -limit), limit) / limit


class PID(Controller):
    """The parallel-form PID of the paper's Simulink baseline.

    Parameters
    ----------
    P, I, D
        Proportional (A/rad), integral (A/(rad s)) and derivative (A s/rad) gains, >= 0.
    N
        Derivative filter coefficient (1/s, > 0).
    params, delay, transport_delay, control_period, max_current, layout
        Design inputs (see :class:`baselines.imc.IMC2DOF`); PID itself uses
        only the control period and the current limit.
    anti_windup
        Clamp the integrator at the current limit (default True).

    Examples
    --------
    >>> pid = PID(P=42.48, I=507.4)
    >>> obs = np.zeros(pid.design.layout.size)
    >>> obs[pid.design.layout.index("reference")] = 0.1
    >>> pid.predict(obs)[0] * pid.max_current  # P e; the integrator starts at 0
    array([4.248])
    """

    fields = ("reference", "angle")

    def __init__(
        self,
        P: float = 42.48,
        I: float = 507.4,  # noqa: E741 (the Simulink PID block's gain names)
        D: float = 0.0,
        N: float = 100.0,
        *,
        params: str | SteerByWireParams = "sim",
        delay: float | None = None,
        transport_delay: float | None = None,
        control_period: float = DEFAULT_CONTROL_PERIOD,
        max_current: float = DEFAULT_MAX_CURRENT,
        layout: ObservationLayout | None = None,
        anti_windup: bool = True,
    ) -> None:
        design = make_design(params, delay, control_period, max_current, layout, transport_delay=transport_delay)
        self.P, self.I, self.D = (non_negative(k, v) for k, v in (("P", P), ("I", I), ("D", D)))
        self.N = positive("N", N)
        self.anti_windup = bool(anti_windup)
        T = design.control_period
        self._integral = DiscreteFilter.from_system(ct.sample_system(ct.tf([self.I], [1, 0]), T, method="zoh"))
        derivative = ct.tf([self.D * self.N, 0], [1, self.N]) if self.D > 0 else None
        self._derivative = DiscreteFilter.from_system(
            ct.sample_system(derivative, T, method="tustin") if derivative is not None else ct.ss([], [], [], 0.0, T)
        )
        super().__init__(design, self.initial_state())

    def initial_state(self) -> dict[str, np.ndarray]:
        """The per-env initial state: the integrator and the derivative filter."""
        return {"integral": self._integral.initial_state(), "derivative": self._derivative.initial_state()}

    def error(self, fields, state) -> np.ndarray:
        """The error the PID acts on (rad): r - y here; the Smith predictor corrects it."""
        return fields["reference"] - fields["angle"]

    def current(self, fields, state):
        e = self.error(fields, state)
        integral = self._integral.output(state["integral"], e)
        u = self.P * e + integral + self._derivative.step(state["derivative"], e)
        if self.anti_windup:
            limit = self.max_current
            winding = ((u > limit) & (e > 0)) | ((u < -limit) & (e < 0))
            held = state["integral"][winding].copy()
            self._integral.advance(state["integral"], e)
            state["integral"][winding] = held
        else:
            self._integral.advance(state["integral"], e)
        return u

    def _filters(self) -> tuple:
        """The integrator's and the derivative filter's matrices and states, as the compiled kernels take them."""
        i, d = self._integral, self._derivative
        state = self._state
        return (i.A, i.B, i.C, i.D, state["integral"], d.A, d.B, d.C, d.D, state["derivative"])

    def _compilable(self) -> bool:
        return max(self._integral.order, self._derivative.order) <= COMPILED_MAX_ORDER

    def compiled_kernel(self):
        """:meth:`current` in a compiled loop (the hook of :class:`~baselines.policy.Controller`)."""
        if type(self).error is not PID.error or not self._compilable():
            return None
        layout = self.design.layout
        arguments = (layout.index("reference"), layout.index("angle"), self.P, self.max_current, self.anti_windup)
        return _pid_actions, arguments + self._filters()
