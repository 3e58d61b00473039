"""The predictor LQR: with a matched linear model it is the delay-free LQR loop, delayed."""

from __future__ import annotations

import control as ct
import gymnasium as gym
import numpy as np
import pytest

import sbw_gym
from baselines import make_policy
from baselines.lqr import PredictorLQR
from sbw_gym.evaluation import evaluate
from sbw_gym.params import SteerByWireParams

from .conftest import LINEAR

T, STEPS = 1e-3, 90


def delay_free_loop(q: tuple[float, float]) -> ct.StateSpace:
    """r -> delta of the delay-free discrete LQR loop with the static feed-forward, built independently."""
    a = np.array([[0, 1], [-506.0, -29.74]])
    b = np.array([[0], [10.12 * 6.192 / 10]])
    plant = ct.sample_system(ct.ss(a, b, [[1, 0]], 0), T, "zoh")
    gain, _, _ = ct.dlqr(plant.A, plant.B, np.diag(q), 1.0)
    feedforward = np.array([[5060 / (10.12 * 6.192)]]) + gain @ np.array([[1.0], [0.0]])
    return ct.ss(plant.A - plant.B @ gain, plant.B @ feedforward, plant.C, 0, T)


def test_matched_loop_is_delay_free_lqr_delayed():
    """No extrapolation or friction feed-forward: u_k = K (x*(r_k) - x_{k+N}) + r_k/G_i(0), so y_k = y_free(k - N)."""
    q = (1e6, 10.0)
    lqr = PredictorLQR(*q, extrapolate=False, friction_compensation=False, max_current=1e4)
    tr = evaluate(lqr, seeds=[0], record=True, env_kwargs={**LINEAR, "max_current": 1e4})[0].trajectory
    free = ct.forced_response(delay_free_loop(q), tr.time, tr.reference).outputs
    expected = np.r_[np.zeros(STEPS), free[:-STEPS]]
    # Measured up to 3e-8 (Smith) and 9e-8 rad (LQR): the env matches the ZOH model to 1e-10 and the
    # high-gain loops amplify that; a predictor off by one sample errs by 1e-3 rad.
    np.testing.assert_allclose(tr.angle, expected, rtol=0, atol=1e-6)


def test_respects_current_limit_and_settles():
    tr = evaluate(PredictorLQR(max_current=25.0), seeds=[0], record=True, env_kwargs={"max_current": 25.0})[0]
    assert np.max(np.abs(tr.trajectory.command)) <= 25.0 + 1e-9
    assert tr.metrics.saturation_fraction > 0  # the limit binds: unlimited, it commands 28 A at the ramp start
    assert abs(tr.trajectory.reference[-1] - tr.trajectory.angle[-1]) < 0.01


def test_filtered_sensor_is_modelled():
    """Bench-like sensor (35 ms low-pass, no noise): the true angle is the delay-free LQR loop delayed by 45 ms.

    The Kalman filter models the low-pass, so the prediction covers only the transport delay;
    measured 3.4e-7 rad. Treating the filter as 35 ms more delay destabilizes the loop (1.1 rad).
    """
    q = (1e6, 10.0)
    params = SteerByWireParams(sensor_filter_time_constant=0.035)
    env = sbw_gym.SteerByWireVectorEnv(num_envs=1, **LINEAR, max_current=1e4, params=params, delay=0.045)
    layout = sbw_gym.nominal_model(env).layout
    loop = delay_free_loop(q)
    errors = {}
    for name, lqr in (
        (
            "filter",
            PredictorLQR.from_env(env, q_angle=q[0], q_rate=q[1], extrapolate=False, friction_compensation=False),
        ),
        (
            "pure delay",
            PredictorLQR(
                *q,
                extrapolate=False,
                friction_compensation=False,
                params="sim",
                delay=0.08,
                max_current=1e4,
                layout=layout,
            ),
        ),
    ):
        tr = evaluate(lqr, env=env, seeds=[0], record=True)[0].trajectory
        free = ct.forced_response(loop, tr.time, tr.reference).outputs
        errors[name] = np.max(np.abs(tr.angle - np.r_[np.zeros(45), free[:-45]]))
    assert errors["filter"] < 1e-6
    assert errors["pure delay"] > 1e-2


def test_bench_preset_predicts_over_the_transport_delay():
    """On the bench the LQR models the 35 ms filter: it predicts 45 periods ahead, not the 80 of the whole delay."""
    bench = make_policy("lqr", gym.make("sbw_gym/SteerByWireBench-v1"))
    assert (bench.design.transport_steps, bench.design.delay_steps) == (45, 80)
    assert bench._initial["commands"].shape == (45 + 1,)  # u_{k-1} .. u_{k-1-N}, N the transport delay
    assert bench._horizon == pytest.approx(46 * T)
    sim = make_policy("lqr", gym.make("sbw_gym/SteerByWire-v1"))  # no filter: the transport delay is the delay
    assert sim.design.transport_steps == sim.design.delay_steps == 90
    assert sim._initial["commands"].shape == (90 + 1,)


def test_kalman_filter_told_the_nominal_sensor():
    bench, sim = (PredictorLQR(params=p, delay=0.08) for p in ("bench", "sim"))
    assert bench.measurement_noise == 1e-3 and sim.measurement_noise == 1e-4
    assert len(bench.observer_gain) == 4 and len(sim.observer_gain) == 3  # the filtered angle is a state
    with pytest.raises(ValueError, match="measurement_noise must be a finite number > 0"):
        PredictorLQR(measurement_noise=0.0)
