"""The LQR scheduled on the delay: the oracle is the LQR designed for the true delay; the estimate finds it."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import make_policy
from baselines.lqr import PredictorLQR
from baselines.presets import preset_for
from baselines.scheduled_lqr import DelayScheduledLQR
from sbw_gym.evaluation import evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

TUNING = preset_for("lqr", False).kwargs
SHORT = {"reference": "random", "episode_duration": 1.0}


def test_the_oracle_on_a_fixed_delay_is_the_lqr_designed_for_it():
    kwargs = {**SHORT, "delay": 0.12}
    env = SteerByWireVectorEnv(num_envs=3, observe_delay=True, **kwargs)
    oracle = evaluate(DelayScheduledLQR.from_env(env, schedule="oracle", **TUNING), env=env, seeds=[0, 1, 2])
    plain = SteerByWireVectorEnv(num_envs=3, **kwargs)
    lqr = evaluate(PredictorLQR.from_env(plain, **TUNING), env=plain, seeds=[0, 1, 2])
    for a, b in zip(oracle, lqr, strict=True):
        assert a.metrics._asdict() == pytest.approx(b.metrics._asdict(), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize(
    ("delay", "spacing", "found"),
    [(0.04, 0.005, 40), (0.1, 0.005, 100), (0.14, 0.005, 140), (0.037, 0.001, 37), (0.037, 0.005, 35)],
)
def test_the_estimate_finds_the_delay_of_the_linear_plant(delay, spacing, found):
    """Friction off and the aligning torque linear: the model is exact, and the candidate nearest the true lag
    explains the angle best (the lag itself when the candidates are every lag)."""
    env = SteerByWireVectorEnv(num_envs=2, friction=False, aligning="linear", delay=delay, **SHORT)
    policy = DelayScheduledLQR.from_env(env, delay_range=(0.02, 0.15), lag_spacing=spacing, **TUNING)
    assert len(policy.lags) == {0.001: 131, 0.005: 27}[spacing]
    evaluate(policy, env=env, seeds=[3, 4])
    np.testing.assert_array_equal(policy._state["lag"][:, 0], found)


def test_the_estimate_lowers_the_lqr_error_on_random_delays():
    env = SteerByWireVectorEnv(num_envs=8, delay=(0.02, 0.15), reference="random")
    seeds = list(range(8))
    lqr = np.mean([r.metrics.mean_abs_error for r in evaluate(make_policy("lqr", env), env=env, seeds=seeds)])
    policy = make_policy("lqr-delay-estimate", env)
    estimate = np.mean([r.metrics.mean_abs_error for r in evaluate(policy, env=env, seeds=seeds)])
    assert estimate < 0.9 * lqr


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match=r"schedule must be one of \('oracle', 'estimate', 'timestamps'\), got 'x'"):
        DelayScheduledLQR("x")
    env = SteerByWireVectorEnv(num_envs=1)
    with pytest.raises(ValueError, match=r"schedule 'oracle' reads the true delay: .*observe_delay=True"):
        make_policy("lqr-delay-oracle", env)
    with pytest.raises(ValueError, match=r"delay_range high must leave two commands"):
        DelayScheduledLQR.from_env(env, delay_range=(0.02, 0.25), **TUNING)
    for bias in (-0.01, 1.0, True, "0.02"):
        with pytest.raises(ValueError, match=r"lag_bias must be a number of seconds in \[0, 1\), got"):
            DelayScheduledLQR.from_env(env, lag_bias=bias, **TUNING)
    spacing_range = r"lag_spacing must be a number of seconds in \(0, delay_range high = 0.15\), got"
    for spacing in (0.0, -0.005, 0.15, True, "0.005"):
        with pytest.raises(ValueError, match=spacing_range):
            DelayScheduledLQR.from_env(env, lag_spacing=spacing, **TUNING)


def test_the_gentle_estimate_is_the_gentle_lqr_on_the_estimated_delay():
    """The residual base ``lqr_gentle_delay_estimate``: lqr-gentle's gain, the estimate's schedule."""
    from baselines.factories import lqr_gentle_delay_estimate

    env = SteerByWireVectorEnv(num_envs=2, delay=0.06, **SHORT)
    policy = lqr_gentle_delay_estimate(env)
    gentle = make_policy("lqr-gentle", env)
    assert isinstance(policy, DelayScheduledLQR) and policy.schedule == "estimate"
    assert (policy.q_angle, policy.q_rate) == (gentle.q_angle, gentle.q_rate) != (TUNING["q_angle"], TUNING["q_rate"])
    evaluate(policy, env=env, seeds=[5, 6])
    np.testing.assert_array_equal(policy._state["lag"][:, 0], 60)  # the true 60 ms, from the nominal 90


@pytest.mark.parametrize(("delay", "used"), [(0.06, 80), (0.14, 150)])
def test_the_ahead_base_runs_20_ms_past_the_estimate_and_at_most_the_longest(delay, used):
    """``lqr_gentle_delay_estimate_ahead``: the estimate still finds the true lag; the controller runs 20 ms more."""
    from baselines.factories import lqr_gentle_delay_estimate_ahead

    env = SteerByWireVectorEnv(num_envs=2, friction=False, aligning="linear", delay=delay, **SHORT)
    policy = lqr_gentle_delay_estimate_ahead(env)
    assert policy.lag_bias == 0.02
    evaluate(policy, env=env, seeds=[3, 4])
    np.testing.assert_array_equal(policy._state["chosen"][:, 0], round(delay / 1e-3))
    np.testing.assert_array_equal(policy._state["lag"][:, 0], used)


@pytest.mark.parametrize(("delay", "narrow", "wide"), [(0.18, 150, 180), (0.01, 20, 10)])
def test_the_wide_base_finds_delays_past_the_randomized_ids(delay, narrow, wide):
    """``lqr_gentle_delay_estimate_wide``: candidates 5-195 ms find a delay the 20-150 ms estimate stops short of."""
    from baselines.factories import WIDE_ESTIMATE, lqr_gentle_delay_estimate, lqr_gentle_delay_estimate_wide

    kwargs = {**SHORT, "friction": False, "aligning": "linear", "delay": delay, "history_length": 200}
    found = {}
    for name, factory in (("narrow", lqr_gentle_delay_estimate), ("wide", lqr_gentle_delay_estimate_wide)):
        env = SteerByWireVectorEnv(num_envs=2, **kwargs)
        policy = factory(env)
        evaluate(policy, env=env, seeds=[3, 4])
        found[name] = policy._state["lag"][:, 0]
    np.testing.assert_array_equal(found["narrow"], narrow)  # the edge of 20-150 ms
    np.testing.assert_array_equal(found["wide"], wide)
    assert round(WIDE_ESTIMATE[1] / 1e-3) + 2 <= 200  # inside the 200 ms history it reads
