"""The steer-by-wire plant: its equation, discretized once, and one physics step.

The equation (paper eqs. 1-9), divided by Mr::

    delta'' = -a delta' - k delta + b i - k_nl (tanh(delta) - delta) - f sign(delta')

with a = Br/Mr, k = K0 rho_f/(Ls Mr), b = K0 Keq/Mr, f = K0 xi_f/(Ls Mr), and
k_nl = k for the tanh aligning torque (0 for the linear design model).

Integration: the linear part is integrated exactly over a physics step h
(zero-order hold, the matrix exponential), with the current and the friction
held over the step; the current switches and the friction is decided at every
physics step. The aligning torque's nonlinear remainder k_nl (tanh(delta) -
delta), a smooth term (about k delta^3 / 3, under 2% of the linear spring
below 0.25 rad), is linearized once per control period about the angle at
its start and evaluated from that line at every physics step: one tanh per
control period instead of one per physics step, which is what makes the
batched env fast, at an error second order in the angle's change over a
period; the convergence tests bound what this costs. With
``friction="none", aligning="linear"`` the integration is the exact sampled
linear model, so it agrees with python-control's simulation of G_i(s) to
rounding.

Friction (``friction=``, the env's argument) follows one of three laws.

``"stick-slip"`` (the default): a wheel at rest stays at rest while the drive
(everything but damping and friction) is inside the friction band
``|b i - k tanh(delta)| <= f``; otherwise it breaks away against friction
opposing the drive. A moving wheel feels friction opposing its velocity, and a
step in which the velocity would change sign ends at rest instead, so friction
alone can never reverse the wheel (no chattering around zero velocity). When
the velocity reaches zero inside a step, the step is split there: the wheel
sticks, or reverses under the drive for the rest of the step. This is the
Filippov solution of the equation, resolved to the physics step.

``"coulomb"``: the paper's eq. (2) as written, ``f sign(delta')`` with
sign(0) = 0, evaluated at the start of every physics step and held over it
(no splitting, no stiction). A wheel at rest feels no friction, so any drive
moves it; inside the friction band the next step's friction then overshoots
and the velocity chatters around zero with an amplitude of order ``f h`` (h
the physics step), so the wheel creeps towards the frictionless balance
``b i = k tanh(delta)`` at a speed of order h. A velocity reversal is seen one
step late. The scheme is first order in h, and as h shrinks it converges to
the same Filippov solution as ``"stick-slip"`` (the equation's only solution
through a sticking phase), the creep vanishing with h:
``tests/sbw_gym/test_friction.py`` measures both.

``"none"``: f = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit

from sbw_gym.params import SteerByWireParams

__all__ = ["COEFFICIENTS", "PlantCoefficients", "aligning_remainder", "plant_substep"]

# Indices into the coefficient vector that the compiled step reads. STICTION
# is 1 for the stick-slip law and 0 for the paper's sign(0) = 0 law.
A00, A01, A10, A11, G0, G1, INPUT_GAIN, STIFFNESS, NONLINEAR_STIFFNESS, FRICTION, PHYSICS_STEP, STICTION = range(12)
COEFFICIENTS = 12


@dataclass(frozen=True)
class PlantCoefficients:
    """The plant discretized at one physics step, packed for the compiled kernel."""

    vector: np.ndarray

    @classmethod
    def discretize(
        cls, params: SteerByWireParams, physics_step: float, friction: str, aligning: str
    ) -> PlantCoefficients:
        """The coefficients of ``params`` at ``physics_step`` (s) under a friction law and an aligning torque.

        Parameters
        ----------
        params
            The plant's physical parameters.
        physics_step
            The integration step h (s).
        friction
            ``"stick-slip"``, ``"coulomb"`` or ``"none"`` (see the module docstring).
        aligning
            ``"tanh"`` or ``"linear"``.
        """
        a = params.damping / params.mass
        k = params.stiffness / params.mass
        b = params.input_gain / params.mass
        f = params.friction_force / params.mass if friction != "none" else 0.0
        continuous = np.array([[0.0, 1.0, 0.0], [-k, -a, 1.0], [0.0, 0.0, 0.0]])
        discrete = scipy.linalg.expm(continuous * physics_step)
        vector = np.array(
            [
                discrete[0, 0],
                discrete[0, 1],
                discrete[1, 0],
                discrete[1, 1],
                discrete[0, 2],
                discrete[1, 2],
                b,
                k,
                k if aligning == "tanh" else 0.0,
                f,
                physics_step,
                1.0 if friction == "stick-slip" else 0.0,
            ]
        )
        return cls(vector)


@njit(cache=True, inline="always")
def aligning_remainder(delta, c):
    """k_nl (tanh(delta) - delta) and its slope in delta, at ``delta``.

    The aligning torque's departure from its linear design model, linearized
    at the start of a control period and used through it.
    """
    t = math.tanh(delta)
    return c[NONLINEAR_STIFFNESS] * (t - delta), -c[NONLINEAR_STIFFNESS] * t * t


@njit(cache=True, inline="always")
def plant_substep(delta, rate, current, anchor, remainder, slope, c):
    """Advance (angle rad, rate rad/s) by one physics step under ``current`` (A).

    ``remainder`` and ``slope`` linearize the aligning torque's nonlinear
    remainder about the angle ``anchor`` (see :func:`aligning_remainder`);
    it is taken at the step's midpoint angle, predicted from the rate.
    """
    remainder += slope * (delta + 0.5 * c[PHYSICS_STEP] * rate - anchor)
    drive = c[INPUT_GAIN] * current - remainder
    friction = c[FRICTION]
    sticks = friction > 0.0 and c[STICTION] > 0.0
    if sticks:
        if rate == 0.0:
            total = drive - c[STIFFNESS] * delta
            if abs(total) <= friction:
                return delta, 0.0
            drive -= friction if total > 0.0 else -friction
        else:
            drive -= friction if rate > 0.0 else -friction
    elif friction > 0.0 and rate != 0.0:
        # The paper's sign(0) = 0 law: held over the step at the sign the rate starts it with.
        drive -= friction if rate > 0.0 else -friction
    new_delta = c[A00] * delta + c[A01] * rate + c[G0] * drive
    new_rate = c[A10] * delta + c[A11] * rate + c[G1] * drive
    if sticks and new_rate * rate < 0.0:
        # The velocity reaches zero inside the step, at the fraction theta
        # (linear interpolation). From there the wheel sticks if the drive is
        # inside the friction band, or sets off the other way with friction
        # reversed, for the rest of the step (second order in the step).
        theta = rate / (rate - new_rate)
        stop = delta + theta * (new_delta - delta)
        total = c[INPUT_GAIN] * current - remainder - c[STIFFNESS] * stop
        if abs(total) <= friction:
            return stop, 0.0
        rest = (1.0 - theta) * c[PHYSICS_STEP]
        acceleration = total - (friction if total > 0.0 else -friction)
        return stop + 0.5 * acceleration * rest * rest, acceleration * rest
    return new_delta, new_rate
