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
below 0.25 rad) is evaluated once per control period and held over it: one
tanh per control period instead of one per physics step, which is what makes
the batched env fast; the convergence tests bound what this costs. With
``friction=False, aligning="linear"`` the integration is the exact sampled
linear model, so it agrees with python-control's simulation of G_i(s) to
rounding.

Coulomb friction is a stick-slip model. A wheel at rest stays at rest while
the drive (everything but damping and friction) is inside the friction band
``|b i - k tanh(delta)| <= f``; otherwise it breaks away against friction
opposing the drive. A moving wheel feels friction opposing its velocity, and a
step in which the velocity would change sign ends at rest instead, so friction
alone can never reverse the wheel (no chattering around zero velocity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numba import njit

from sbw_gym.params import SteerByWireParams

__all__ = ["COEFFICIENTS", "PlantCoefficients", "aligning_remainder", "plant_substep"]

# Indices into the coefficient vector that the compiled step reads.
A00, A01, A10, A11, G0, G1, INPUT_GAIN, STIFFNESS, NONLINEAR_STIFFNESS, FRICTION = range(10)
COEFFICIENTS = 10


@dataclass(frozen=True)
class PlantCoefficients:
    """The plant discretized at one physics step, packed for the compiled kernel."""

    vector: np.ndarray

    @classmethod
    def discretize(
        cls, params: SteerByWireParams, physics_step: float, friction: bool, aligning: str
    ) -> PlantCoefficients:
        a = params.damping / params.mass
        k = params.stiffness / params.mass
        b = params.input_gain / params.mass
        f = params.friction_force / params.mass if friction else 0.0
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
            ]
        )
        return cls(vector)


@njit(cache=True, inline="always")
def aligning_remainder(delta, c):
    """k_nl (tanh(delta) - delta): the aligning torque's departure from its linear design model."""
    return c[NONLINEAR_STIFFNESS] * (math.tanh(delta) - delta)


@njit(cache=True, inline="always")
def plant_substep(delta, rate, current, remainder, c):
    """Advance (angle rad, rate rad/s) by one physics step under ``current`` (A)."""
    drive = c[INPUT_GAIN] * current - remainder
    friction = c[FRICTION]
    if friction > 0.0:
        if rate == 0.0:
            total = drive - c[STIFFNESS] * delta
            if abs(total) <= friction:
                return delta, 0.0
            drive -= friction if total > 0.0 else -friction
        else:
            drive -= friction if rate > 0.0 else -friction
    new_delta = c[A00] * delta + c[A01] * rate + c[G0] * drive
    new_rate = c[A10] * delta + c[A11] * rate + c[G1] * drive
    if friction > 0.0 and new_rate * rate < 0.0:
        new_rate = 0.0
    return new_delta, new_rate
