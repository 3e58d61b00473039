"""The steer-by-wire plant: its equation, discretized once, and its integration over a control period.

The equation (paper eqs. 1-9), divided by Mr::

    delta'' = -a delta' - k delta + b i - k_nl (tanh(delta) - delta) - f sign(delta')

with a = Br/Mr, k = K0 rho_f/(Ls Mr), b = K0 Keq/Mr, f = K0 xi_f/(Ls Mr), and
k_nl = k for the tanh aligning torque (0 for the linear design model).

The aligning torque's nonlinear remainder k_nl (tanh(delta) - delta), a
smooth term (about k delta^3 / 3, under 2% of the linear spring below 0.25
rad), is linearized once per control period about the angle at its start:
one tanh per control period, at an error second order in the angle's change
over a period; the convergence tests bound what this costs.

Integration (``"stick-slip"`` and ``"none"`` friction). Over a control
period the current is piecewise constant, switching only where a delayed
command arrives (a whole physics step h), and so is the friction while the
velocity keeps its sign. Between those instants the equation, with its
remainder linearized, is linear with constant coefficients, and it is
integrated exactly: the state after m physics steps is a tabulated matrix
exponential (zero-order hold), the remainder's slope entering through the
exponential's Taylor series in the stiffness to second order (Van Loan's
block exponential), which leaves a relative error of order (slope m h^2)^3
per span (slope m h^2 is about 1e-4 at 0.5 rad); the tests hold the result
to the fixed-step scheme at a fortieth of the step. The period is split only where a command
arrives and where the velocity reaches zero; between such instants the
velocity, a solution of a damped oscillator, has at most one zero while the
span is under half its period, so a zero is present exactly when the
velocity's sign differs at the span's ends. It is then located by Newton's
method on the span's Taylor series (exact to rounding over spans of
``rho h m <= 0.5``, rho = sqrt(k) + a), and the wheel sticks there or
reverses under the drive for the rest of the span. With ``friction="none",
aligning="linear"`` the integration is the exact sampled linear model, so it
agrees with python-control's simulation of G_i(s) to rounding.

Friction (``friction=``, the env's argument) follows one of three laws.

``"stick-slip"`` (the default): a wheel at rest stays at rest while the drive
(everything but damping and friction) is inside the friction band
``|b i - k tanh(delta)| <= f``; otherwise it breaks away against friction
opposing the drive. A moving wheel feels friction opposing its velocity;
where the velocity reaches zero the wheel sticks, if the drive is inside the
band, or sets off the other way, so friction alone can never reverse the
wheel (no chattering around zero velocity). This is the equation's Filippov
solution.

``"coulomb"``: the paper's eq. (2) as written, ``f sign(delta')`` with
sign(0) = 0, evaluated at the start of every physics step and held over it
(no splitting, no stiction; integrated in fixed physics steps, each exact for
its held current and friction, the remainder evaluated at the step's
predicted midpoint angle). A wheel at rest feels no friction, so any drive
moves it; inside the friction band the next step's friction then overshoots
and the velocity chatters around zero with an amplitude of order ``f h``, so
the wheel creeps towards the frictionless balance ``b i = k tanh(delta)`` at
a speed of order h. A velocity reversal is seen one step late. The scheme is
first order in h, and as h shrinks it converges to the same Filippov solution
as ``"stick-slip"`` (the equation's only solution through a sticking phase),
the creep vanishing with h: ``tests/sbw_gym/test_friction.py`` measures both.
Exact splitting makes no sense for it: splitting at a zero of the velocity
would make it stick, which is the stick-slip law.

``"none"``: f = 0.

The fixed-step scheme (:func:`plant_substep`) also serves a plant whose
table would span too much (``rho h > 0.5``, a physics step over 10 ms for
the paper's plant).

What can be simulated. The discretization counts its series terms until the
next, (rho h m)^n / n!, is negligible; the largest of them, near n = rho h m,
is about e^(rho h m) / sqrt(2 pi rho h m), and float64 ends at e^709.8, so a
reach ``rho h m`` beyond :data:`MAX_REACH` would overflow that loop and never
end (the paper's plant at mass 1e-5 kg). :func:`plant_reach` is that reach;
the env refuses a plant and physics step beyond it (:mod:`sbw_gym.config`).
:func:`max_rate` bounds the wheel's speed under a current limit, from which
the env bounds how far one control period can carry the angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sbw_gym.params import SteerByWireParams

__all__ = [
    "MAX_REACH",
    "PlantCoefficients",
    "aligning_remainder",
    "coefficient_count",
    "max_rate",
    "plant_reach",
    "plant_rho",
    "plant_segment",
    "plant_substep",
    "table_length",
]

# Indices into the coefficient vector that the compiled steps read: the
# one-step discretization, the equation's coefficients, the law (STICTION 1
# for stick-slip, 0 for the paper's sign(0) = 0 law), whether the period is
# integrated exactly (EXACT) and the table's length.
A00, A01, A10, A11, G0, G1, INPUT_GAIN, STIFFNESS, NONLINEAR_STIFFNESS, FRICTION, PHYSICS_STEP = range(11)
STICTION, DAMPING, EXACT, TABLE_LENGTH, SERIES_TERMS = range(11, 16)
TABLE_AT = 16
# A row of the table, for a span of m physics steps: the transition Phi and
# the input column Gamma, then the first and half the second derivative of
# each in the stiffness (the coefficients of its Taylor series in the slope).
PHI00, PHI01, PHI10, PHI11, GAMMA0, GAMMA1 = range(6)
FIRST, SECOND = 6, 12
TABLE_ROW = 18
# Spans are tabulated up to this many physics steps; a longer span is split.
MAX_TABLE_LENGTH = 64
# rho h m (rho = sqrt(k) + a) bounds how far a span reaches: the table is as
# long as keeps it under SPAN for the given plant, and a plant drawn per
# episode is integrated exactly while its span stays under 2 SPAN.
SPAN = 0.25
# The Taylor series that locates a zero of the velocity has as many terms as
# make the next one, (rho L)^n / n!, negligible (``SERIES_TOLERANCE``) for the
# plant's longest span L: 10 for the paper's plant, 19 at 2 SPAN.
SERIES_TOLERANCE = 1e-18
# The largest reach rho h m a discretization accepts: its series loop's largest term, about
# e^R / sqrt(2 pi R), stays finite (under 1.8e308 = e^709.8) with a margin of e^9.
MAX_REACH = 700.0


def plant_rho(params: SteerByWireParams) -> float:
    """The plant's speed rho = sqrt(k) + a (1/s), with k = stiffness / mass and a = damping / mass."""
    return math.sqrt(params.stiffness / params.mass) + params.damping / params.mass


def plant_reach(params: SteerByWireParams, physics_step: float, length: int = 1) -> float:
    """The reach rho h m of a span of ``length`` physics steps of ``physics_step`` s (at most :data:`MAX_REACH`)."""
    return plant_rho(params) * physics_step * length


def max_rate(params: SteerByWireParams, max_current: float) -> float:
    """A bound (rad/s) on the wheel's speed from rest while its angle stays within +-pi rad.

    With the angle within +-pi, every force but damping is at most
    ``F = b max_current + k pi + f`` per unit mass (the spring, tanh or
    linear, linearized about an angle within the limit, at most ``k pi``;
    the friction counted as if it could push, as the ``"coulomb"`` law's
    held sign does for part of a step). Then ``|rate| <= F / a`` (damping
    ``a`` balances it), and, since the energy gained between two instants of
    rest is at most ``F`` times the distance covered (at most 2 pi),
    ``|rate| <= sqrt(4 pi F)``; the bound is the smaller.
    """
    force = (params.input_gain * max_current + params.stiffness * math.pi + params.friction_force) / params.mass
    return min(force / (params.damping / params.mass), math.sqrt(4.0 * math.pi * force))


def table_length(params: SteerByWireParams, physics_step: float, substeps: int) -> int:
    """How many span lengths (1 .. m physics steps) to tabulate for ``params``.

    Parameters
    ----------
    params
        The plant.
    physics_step
        The physics step h (s).
    substeps
        Physics steps per control period: a span never needs more.

    Returns
    -------
    int
        At least 1, at most ``substeps`` and :data:`MAX_TABLE_LENGTH`, and
        with ``rho h m <= SPAN`` where that allows more than 1.
    """
    rho = math.sqrt(params.stiffness / params.mass) + params.damping / params.mass
    return max(1, min(substeps, MAX_TABLE_LENGTH, math.floor(SPAN / (rho * physics_step))))


def coefficient_count(length: int) -> int:
    """The size of a coefficient vector whose table spans ``length`` physics steps."""
    return TABLE_AT + TABLE_ROW * length


@njit(cache=True)
def _expm(m):
    """The matrix exponential by scaling and squaring of its Taylor series (exact to rounding)."""
    n = m.shape[0]
    norm = 0.0
    for i in range(n):
        row = 0.0
        for j in range(n):
            row += abs(m[i, j])
        norm = max(norm, row)
    squarings = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0.25 else 0
    scaled = m / 2.0**squarings
    result = np.eye(n)
    term = np.eye(n)
    for order in range(1, 20):
        term = term @ scaled / order
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


@njit(cache=True)
def _discretization(k, a, h, length):
    """The one-step transition (3 x 3, the input as a third state) and the table of spans 1 .. ``length``.

    Van Loan: the exponential of [[A, E, 0], [0, A, E], [0, 0, A]] h holds
    the exponential of A h and, along its first row, its first and half its
    second derivative along E, here the stiffness's.
    """
    block = np.zeros((9, 9))
    for offset in (0, 3, 6):
        block[offset, offset + 1] = h
        block[offset + 1, offset] = -k * h
        block[offset + 1, offset + 1] = -a * h
        block[offset + 1, offset + 2] = h
    block[1, 3] = -h
    block[4, 6] = -h
    step = _expm(block)
    table = np.empty((length, TABLE_ROW))
    power = step.copy()
    for m in range(length):
        for d, column in ((0, 0), (FIRST, 3), (SECOND, 6)):
            table[m, d + PHI00] = power[0, column]
            table[m, d + PHI01] = power[0, column + 1]
            table[m, d + PHI10] = power[1, column]
            table[m, d + PHI11] = power[1, column + 1]
            table[m, d + GAMMA0] = power[0, column + 2]
            table[m, d + GAMMA1] = power[1, column + 2]
        power = power @ step
    return step[:3, :3], table


@dataclass(frozen=True)
class PlantCoefficients:
    """The plant discretized at one physics step, packed for the compiled kernel."""

    vector: np.ndarray

    @classmethod
    def discretize(
        cls, params: SteerByWireParams, physics_step: float, friction: str, aligning: str, length: int = 1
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
        length
            Span lengths to tabulate (:func:`table_length`), the same for
            every plant a simulator steps.
        """
        reach = plant_reach(params, physics_step, length)
        if not reach <= MAX_REACH:
            raise ValueError(
                f"params, physics_step: the plant's reach rho*h*m = {reach:.6g} (rho = sqrt(stiffness/mass) + "
                f"damping/mass = {plant_rho(params):.6g} 1/s, h = {physics_step!r} s, m = {length}) must be at most "
                f"{MAX_REACH:g}: its discretization would overflow"
            )
        a = params.damping / params.mass
        k = params.stiffness / params.mass
        b = params.input_gain / params.mass
        f = params.friction_force / params.mass if friction != "none" else 0.0
        step, table = _discretization(k, a, physics_step, length)
        rho = math.sqrt(k) + a
        reach = rho * physics_step * length
        terms, term = 1, 1.0
        while term > SERIES_TOLERANCE:
            term *= reach / terms
            terms += 1
        # Without a friction torque the laws coincide, and the spans are exact for each.
        exact = (friction != "coulomb" or f == 0.0) and rho * physics_step * length <= 2 * SPAN
        head = [
            step[0, 0], step[0, 1], step[1, 0], step[1, 1], step[0, 2], step[1, 2],
            b, k, k if aligning == "tanh" else 0.0, f, physics_step,
            1.0 if friction == "stick-slip" else 0.0, a, 1.0 if exact else 0.0, float(length), float(terms),
        ]  # fmt: skip
        vector = np.concatenate([head, table.reshape(-1)])
        if not np.isfinite(vector).all():
            raise ValueError(
                f"params, physics_step: the plant's discretization at physics_step={physics_step!r} s overflows "
                f"(rho = sqrt(stiffness/mass) + damping/mass = {plant_rho(params):.6g} 1/s)"
            )
        return cls(vector)


@njit(cache=True, inline="always")
def aligning_remainder(delta, t, c):
    """k_nl (tanh(delta) - delta) and its slope in delta, at ``delta``, given ``t`` = tanh(delta).

    The aligning torque's departure from its linear design model, linearized
    at the start of a control period and used through it. The caller passes
    the tanh, which it may have from an earlier period at the same angle.
    """
    return c[NONLINEAR_STIFFNESS] * (t - delta), -c[NONLINEAR_STIFFNESS] * t * t


@njit(cache=True, inline="always")
def plant_substep(delta, rate, current, anchor, remainder, slope, c):
    """Advance (angle rad, rate rad/s) by one physics step under ``current`` (A): the fixed-step scheme.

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


@njit(cache=True, inline="always")
def _series(delta, rate, acceleration, stiffness, damping, t, terms):
    """Angle, rate and acceleration after ``t`` s of delta'' = -damping delta' - stiffness delta + const.

    From the Taylor series at the start, each derivative from the two before
    it: d_{n+3} = -damping d_{n+2} - stiffness d_{n+1}.
    """
    # (d_n, d_{n+1}, d_{n+2}) and t^n / n!, from n = 0
    p, q, r = delta, rate, acceleration
    angle = velocity = accel = 0.0
    term = 1.0
    for n in range(terms):
        angle += p * term
        velocity += q * term
        accel += r * term
        p, q, r = q, r, -damping * r - stiffness * q
        term *= t / (n + 1)
    return angle, velocity, accel


@njit(cache=True, inline="always")
def _stop_within(delta, rate, force, direction, span, stiffness, end_delta, end_rate, c):
    """The span's end when its velocity (sign ``direction`` at the start) reaches zero inside it.

    ``force`` is the drive without the spring and friction, ``end_delta`` and
    ``end_rate`` the span's end had the velocity kept its sign. The zero is
    found by Newton's method on the Taylor series, safeguarded by bisection,
    from the root of the cubic Hermite interpolant of the velocity between the
    span's ends; from there the wheel sticks or reverses for the rest of the
    span (no second zero fits).
    """
    damping = c[DAMPING]
    friction = c[FRICTION]
    terms = int(c[SERIES_TERMS])
    drive = force - friction * direction
    acceleration = drive - stiffness * delta - damping * rate
    end_acceleration = drive - stiffness * end_delta - damping * end_rate
    # The Hermite cubic's root in theta = t / span, by Newton from the linear interpolation's.
    v0, v1, s0, s1 = rate, end_rate, acceleration * span, end_acceleration * span
    theta = v0 / (v0 - v1) if v0 != v1 else 0.5
    for _ in range(3):
        t2 = theta * theta
        t3 = t2 * theta
        value = (2 * t3 - 3 * t2 + 1) * v0 + (t3 - 2 * t2 + theta) * s0 + (3 * t2 - 2 * t3) * v1 + (t3 - t2) * s1
        change = (6 * t2 - 6 * theta) * (v0 - v1) + (3 * t2 - 4 * theta + 1) * s0 + (3 * t2 - 2 * theta) * s1
        if change == 0.0:
            break
        theta = min(1.0, max(0.0, theta - value / change))
    low, high = 0.0, span
    t = theta * span
    converged = False
    for _ in range(60):
        angle, velocity, accel = _series(delta, rate, acceleration, stiffness, damping, t, terms)
        if velocity * direction > 0.0:
            low = t
        else:
            high = t
        step = velocity / accel if accel != 0.0 else 0.0
        following = t - step
        if accel == 0.0 or not low <= following <= high:
            following = 0.5 * (low + high)
        elif abs(step) <= 1e-6 * span:
            # Newton converges quadratically, leaving about rho step^2: under 1e-16 of the span
            # (rho span <= 0.5). From the Hermite root (off by about (rho span)^3 / 400 of the
            # span) one step is then enough.
            stop = angle - step * (velocity - 0.5 * accel * step)
            t = following
            converged = True
            break
        t = following
    if not converged:
        stop, _, _ = _series(delta, rate, acceleration, stiffness, damping, t, terms)
    total = force - stiffness * stop
    if abs(total) <= friction:
        return stop, 0.0
    acceleration = total - (friction if total > 0.0 else -friction)
    angle, velocity, _ = _series(stop, 0.0, acceleration, stiffness, damping, span - t, terms)
    return angle, velocity


@njit(cache=True, inline="always")
def _exact_span(delta, rate, current, steps, anchor, remainder, slope, c):
    """Advance over ``steps`` (1 .. table length) physics steps under ``current``, exactly (module docstring)."""
    # The drive without spring and friction, with the remainder's line folded
    # in: force - (k + slope) delta. Each tabulated coefficient is taken to
    # second order in the slope (the error is of order (slope m h^2)^3).
    force = c[INPUT_GAIN] * current - remainder + slope * anchor
    stiffness = c[STIFFNESS] + slope
    friction = c[FRICTION]
    direction = 0.0
    if friction > 0.0:
        if rate != 0.0:
            direction = 1.0 if rate > 0.0 else -1.0
        else:
            total = force - stiffness * delta
            if abs(total) <= friction:
                return delta, 0.0
            direction = 1.0 if total > 0.0 else -1.0
    drive = force - friction * direction
    j = TABLE_AT + TABLE_ROW * (steps - 1)
    d, e = j + FIRST, j + SECOND
    new_delta = (
        (c[j + PHI00] + slope * (c[d + PHI00] + slope * c[e + PHI00])) * delta
        + (c[j + PHI01] + slope * (c[d + PHI01] + slope * c[e + PHI01])) * rate
        + (c[j + GAMMA0] + slope * (c[d + GAMMA0] + slope * c[e + GAMMA0])) * drive
    )
    new_rate = (
        (c[j + PHI10] + slope * (c[d + PHI10] + slope * c[e + PHI10])) * delta
        + (c[j + PHI11] + slope * (c[d + PHI11] + slope * c[e + PHI11])) * rate
        + (c[j + GAMMA1] + slope * (c[d + GAMMA1] + slope * c[e + GAMMA1])) * drive
    )
    if friction > 0.0 and new_rate * direction <= 0.0:
        return _stop_within(delta, rate, force, direction, steps * c[PHYSICS_STEP], stiffness, new_delta, new_rate, c)
    return new_delta, new_rate


@njit(cache=True, inline="always")
def plant_segment(delta, rate, current, steps, anchor, remainder, slope, c):
    """Advance (angle rad, rate rad/s) by ``steps`` physics steps under a constant ``current`` (A).

    Exactly for the stick-slip law and without friction, a span of at most
    the table's length at a time; in fixed physics steps for the paper's
    sign(0) = 0 law (see the module docstring). ``anchor``, ``remainder`` and
    ``slope`` linearize the aligning torque's remainder (see
    :func:`aligning_remainder`).
    """
    if c[EXACT] == 0.0:
        for _ in range(steps):
            delta, rate = plant_substep(delta, rate, current, anchor, remainder, slope, c)
        return delta, rate
    length = int(c[TABLE_LENGTH])
    while steps > length:
        delta, rate = _exact_span(delta, rate, current, length, anchor, remainder, slope, c)
        steps -= length
    return _exact_span(delta, rate, current, steps, anchor, remainder, slope, c)
