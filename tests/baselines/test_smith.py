"""The Smith predictor: with a matched linear model the loop is the delay-free PID loop, delayed."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from baselines.smith import SmithPID
from sbw_gym.evaluation import evaluate
from sbw_gym.params import SteerByWireParams

from .conftest import LINEAR
from .test_pid import PLANT, T


@pytest.mark.parametrize("delay", [0.03, 0.09])
def test_matched_loop_is_delay_free_loop_delayed(delay):
    P, I = 400.0, 8000.0  # noqa: E741 (the Simulink gain names)
    smith = SmithPID(P, I, delay=delay, max_current=1e4)
    tr = evaluate(smith, seeds=[0], record=True, env_kwargs={**LINEAR, "max_current": 1e4, "delay": delay})[0]
    tr = tr.trajectory
    z = ct.tf([1, 0], [1], T)
    loop = ct.feedback(ct.sample_system(PLANT, T, "zoh") * (P + I * T / (z - 1)), 1)
    free = ct.forced_response(loop, tr.time, tr.reference).outputs
    steps = round(delay / T)
    expected = np.r_[np.zeros(steps), free[:-steps]]
    # Measured up to 3e-8 (Smith) and 9e-8 rad (LQR): the env matches the ZOH model to 1e-10 and the
    # high-gain loops amplify that; a predictor off by one sample errs by 1e-3 rad.
    np.testing.assert_allclose(tr.angle, expected, rtol=0, atol=1e-6)


def test_beats_plain_pid_with_same_gains_on_the_nominal_plant():
    """The paper's PID gains around a predictor: the delay no longer destabilizes high gains."""
    from baselines.pid import PID

    smith = evaluate(SmithPID(400.0, 8000.0, 1.0), seeds=[0])[0].metrics
    plain = evaluate(PID(400.0, 8000.0, 1.0), seeds=[0])[0].metrics
    assert smith.max_abs_error < 0.05
    assert plain.max_abs_error > 2 * smith.max_abs_error


def test_filtered_sensor_is_modelled():
    """Bench-like sensor (35 ms low-pass, no noise): the true angle is the delay-free loop delayed by 45 ms only.

    With the filter modelled the loop is exact up to rounding (measured 3e-8 rad); treating the
    filter as 35 ms more delay (the nominal model's 80 ms) instead destabilizes these gains
    (measured 0.95 rad).
    """
    import sbw_gym

    P, I = 400.0, 8000.0  # noqa: E741 (the Simulink gain names)
    params = SteerByWireParams(sensor_filter_time_constant=0.035)
    kwargs = {**LINEAR, "max_current": 1e4, "params": params, "delay": 0.045}
    env = sbw_gym.SteerByWireVectorEnv(num_envs=1, **kwargs)
    nominal = sbw_gym.nominal_model(env)
    assert nominal.delay == pytest.approx(0.08)
    z = ct.tf([1, 0], [1], T)
    loop = ct.feedback(ct.sample_system(PLANT, T, "zoh") * (P + I * T / (z - 1)), 1)
    errors = {}
    for name, smith in (
        ("filter", SmithPID.from_env(env, P=P, I=I)),
        ("pure delay", SmithPID(P, I, params="sim", delay=0.08, max_current=1e4, layout=nominal.layout)),
    ):
        tr = evaluate(smith, env=env, seeds=[0], record=True)[0].trajectory
        free = ct.forced_response(loop, tr.time, tr.reference).outputs
        expected = np.r_[np.zeros(45), free[:-45]]
        errors[name] = np.max(np.abs(tr.angle - expected))
    assert errors["filter"] < 1e-6
    assert errors["pure delay"] > 1e-3
