"""The predictor LQR: with a matched linear model it is the delay-free LQR loop, delayed."""

from __future__ import annotations

import control as ct
import numpy as np

from baselines.lqr import PredictorLQR
from sbw_gym.evaluation import evaluate

from .conftest import LINEAR

T, STEPS = 1e-3, 90


def test_matched_loop_is_delay_free_lqr_delayed():
    """No extrapolation or friction feed-forward: u_k = K (x*(r_k) - x_{k+N}) + r_k/G_i(0), so y_k = y_free(k - N)."""
    q = (1e6, 10.0)
    lqr = PredictorLQR(*q, extrapolate=False, friction_compensation=False, max_current=1e4)
    tr = evaluate(lqr, seeds=[0], record=True, env_kwargs={**LINEAR, "max_current": 1e4})[0].trajectory
    a = np.array([[0, 1], [-506.0, -29.74]])
    b = np.array([[0], [10.12 * 6.192 / 10]])
    plant = ct.sample_system(ct.ss(a, b, [[1, 0]], 0), T, "zoh")
    gain, _, _ = ct.dlqr(plant.A, plant.B, np.diag(q), 1.0)
    feedforward = np.array([[5060 / (10.12 * 6.192)]]) + gain @ np.array([[1.0], [0.0]])
    loop = ct.ss(plant.A - plant.B @ gain, plant.B @ feedforward, plant.C, 0, T)
    free = ct.forced_response(loop, tr.time, tr.reference).outputs
    expected = np.r_[np.zeros(STEPS), free[:-STEPS]]
    # Measured up to 3e-8 (Smith) and 9e-8 rad (LQR): the env matches the ZOH model to 1e-10 and the
    # high-gain loops amplify that; a predictor off by one sample errs by 1e-3 rad.
    np.testing.assert_allclose(tr.angle, expected, rtol=0, atol=1e-6)


def test_respects_current_limit_and_settles():
    tr = evaluate(PredictorLQR(max_current=25.0), seeds=[0], record=True, env_kwargs={"max_current": 25.0})[0]
    assert np.max(np.abs(tr.trajectory.command)) <= 25.0 + 1e-9
    assert tr.metrics.saturation_fraction > 0  # the limit binds: unlimited, it commands 28 A at the ramp start
    assert abs(tr.trajectory.reference[-1] - tr.trajectory.angle[-1]) < 0.01
