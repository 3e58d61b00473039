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

from baselines.policy import Controller, make_design, non_negative, positive
from baselines.state_space import DiscreteFilter
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams

__all__ = ["PID", "pid_transfer_function"]


def pid_transfer_function(P: float, I: float, D: float, N: float) -> ct.TransferFunction:  # noqa: E741 (Simulink names)
    """P + I/s + D N s/(s + N): the continuous parallel-form PID (A per rad)."""
    return ct.tf([P], [1]) + ct.tf([I], [1, 0]) + ct.tf([D * N, 0], [1, N])


class PID(Controller):
    """The parallel-form PID of the paper's Simulink baseline.

    Parameters
    ----------
    P, I, D
        Proportional (A/rad), integral (A/(rad s)) and derivative (A s/rad) gains, >= 0.
    N
        Derivative filter coefficient (1/s, > 0).
    params, delay, control_period, max_current, layout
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
        delay: float = 0.09,
        control_period: float = 1e-3,
        max_current: float = 60.0,
        layout: ObservationLayout | None = None,
        anti_windup: bool = True,
    ) -> None:
        design = make_design(params, delay, control_period, max_current, layout)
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

    def __repr__(self) -> str:
        return f"{type(self).__name__}(P={self.P:g}, I={self.I:g}, D={self.D:g}, N={self.N:g})"
