"""PID against python-control closed loops on the linear delayed plant."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from baselines.pid import PID, pid_transfer_function
from sbw_gym.evaluation import evaluate

from .conftest import LINEAR

T, TAU, N = 1e-3, 0.09, 90
PLANT = ct.tf([10.12 * 6.192], [10.0, 297.4, 10.12 * 150 / 0.3])


def delay_line(steps: int) -> ct.StateSpace:
    """z^-steps as a shift register."""
    a = np.eye(steps, k=-1)
    b = np.zeros((steps, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, steps))
    c[0, -1] = 1.0
    return ct.ss(a, b, c, 0.0, T)


def discrete_loop(P, I, D, Nf):  # noqa: E741 (the Simulink gain names)
    """The discrete loop built independently: forward-Euler integrator, Tustin derivative, ZOH plant, z^-90."""
    z = ct.tf([1, 0], [1], T)
    pid = P + I * T / (z - 1) + (D * Nf * 2 / T * (z - 1) / (z + 1)) / (2 / T * (z - 1) / (z + 1) + Nf)
    open_loop = ct.ss(ct.sample_system(PLANT, T, "zoh")) * delay_line(N) * ct.ss(pid)
    return ct.feedback(open_loop, 1)


@pytest.mark.parametrize(("P", "I", "D"), [(42.48, 507.4, 0.0), (30.0, 300.0, 0.2)])
def test_closed_loop_matches_discrete_feedback(P, I, D):  # noqa: E741
    pid = PID(P, I, D, 100.0, max_current=1e4)
    tr = evaluate(pid, seeds=[0], record=True, env_kwargs={**LINEAR, "max_current": 1e4})[0].trajectory
    expected = ct.forced_response(discrete_loop(P, I, D, 100.0), tr.time, tr.reference).outputs
    # Same discrete loop two ways: only rounding separates them.
    np.testing.assert_allclose(tr.angle, expected, atol=1e-9)
    assert np.max(np.abs(tr.angle)) > 0.2


def test_closed_loop_matches_continuous_feedback_with_pade_delay():
    """The continuous design loop with a 10th-order Pade delay.

    The 1 kHz discretization (forward-Euler integrator, a held command: about
    half a sample of extra lag) separates the two; measured 1.2e-3 rad on the
    0.25 rad ramp, so the tolerance is 2e-3 rad.
    """
    pid = PID(42.48, 507.4, max_current=1e4)
    tr = evaluate(pid, seeds=[0], record=True, env_kwargs={**LINEAR, "max_current": 1e4})[0].trajectory
    loop = ct.feedback(pid_transfer_function(42.48, 507.4, 0.0, 100.0) * PLANT * ct.tf(*ct.pade(TAU, 10)), 1)
    fine = np.arange(0, 5.0 + 5e-5, 1e-4)
    y = ct.forced_response(loop, fine, 0.25 * np.clip(fine, 0, 1)).outputs
    assert np.max(np.abs(tr.angle - np.interp(tr.time, fine, y))) < 2e-3


def test_anti_windup_reduces_overshoot():
    """A 0.3 rad step with a 25 A limit (holding it takes 24 A): clamping stops the integrator winding up.

    Measured: overshoot 21.2 vs 25.3 mrad, saturated 1.3% vs 4.0% of the time.
    """
    limit = 25.0
    kwargs = {**LINEAR, "max_current": limit, "reference": np.full(5001, 0.3)}
    overshoot, saturated = {}, {}
    for clamp in (True, False):
        pid = PID(42.48, 507.4, max_current=limit, anti_windup=clamp)
        tr = evaluate(pid, seeds=[0], record=True, env_kwargs=kwargs)[0].trajectory
        assert np.max(np.abs(tr.command)) <= limit + 1e-9
        overshoot[clamp] = np.max(tr.angle) - 0.3
        saturated[clamp] = np.mean(np.abs(tr.command) >= limit - 1e-9)
    assert overshoot[True] < overshoot[False] - 0.002
    assert saturated[True] < 0.5 * saturated[False]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"P": -1.0}, "P must be a finite number >= 0"),
        ({"I": float("inf")}, "I must be a finite number >= 0"),
        ({"N": 0.0}, "N must be a finite number > 0"),
    ],
)
def test_bad_gains(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PID(**kwargs)
