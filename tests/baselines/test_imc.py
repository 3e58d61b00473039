"""IMC2DOF against the paper's closed-loop transfer functions (eq. 15), simulated independently."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from baselines.delay_approximations import APPROXIMATIONS
from baselines.imc import IMC2DOF, imc_filters, plant_model
from sbw_gym.evaluation import evaluate
from sbw_gym.params import SteerByWireParams
from sbw_gym.references import Sine
from sbw_gym.vector_env import SteerByWireVectorEnv

from .conftest import first_order_power

TAU = 0.09
T = 1e-3

# approximation, lambda_r, lambda_d, closed-loop numerator of y/r = num(s) e^{-tau s} / (lambda_r s + 1)^n, n
CASES = [
    ("all-pole", 0.0055, 0.4, [TAU, 1.0], 3),
    ("pade", 0.004, 0.3, [TAU / 2, 1.0], 3),
    ("taylor", 0.0005, 0.25, [1.0], 2),
    ("none", 0.0005, 0.5, [1.0], 2),
]


def continuous_response(num, lam, order, time, lag):
    """y(t) = (num(s)/(lam s + 1)^order) r(t - lag) for the paper ramp, simulated by python-control."""
    fine = np.arange(0.0, time[-1] + 1e-4 / 2, 1e-4)
    ramp = 0.25 * np.clip(fine, 0.0, 1.0)
    out = ct.forced_response(ct.tf(num, first_order_power(lam, order)), fine, ramp).outputs
    return np.interp(time - lag, fine, out, left=0.0)


@pytest.mark.parametrize(("approximation", "lambda_r", "lambda_d", "num", "order"), CASES)
def test_closed_loop_matches_design(approximation, lambda_r, lambda_d, num, order, linear_kwargs):
    """With a matched linear model, y = M Q_r r: the model error is zero and the loop is feed-forward.

    The discrete loop holds each command for a sample, half a sample of lag
    the continuous design lacks. Against the design delayed by tau + T/2 the
    measured discrepancy is 2.7e-5 rad at most (the all-pole ramp end), so
    1e-4 rad leaves a margin of 3; against tau alone it is 6e-4 rad
    (a*T/2 = 1.25e-4 rad on the ramp plus the corners), within 1e-3 rad.
    """
    # The exact delay in every internal model (for "none" not the paper's IMC_nd): the model matches.
    imc = IMC2DOF(
        approximation, lambda_r, lambda_d, delay=TAU, max_current=linear_kwargs["max_current"], model_delay=True
    )
    trajectory = evaluate(imc, seeds=[0], record=True, env_kwargs={**linear_kwargs, "delay": TAU})[0].trajectory
    half_sample = continuous_response(num, lambda_r, order, trajectory.time, TAU + T / 2)
    assert np.max(np.abs(trajectory.angle - half_sample)) < 1e-4
    no_hold = continuous_response(num, lambda_r, order, trajectory.time, TAU)
    assert np.max(np.abs(trajectory.angle - no_hold)) < 1e-3
    # Not vacuous: the response does move to the ramp's 0.25 rad.
    assert trajectory.angle[-1] == pytest.approx(0.25, abs=1e-6)


def test_all_pole_lead_beats_no_delay_model_on_the_ramp(linear_kwargs):
    """The (tau s + 1) lead removes the delay's ramp lag: error 3 lambda_r a, not a (tau + 2 lambda_r)."""
    errors = {}
    for approximation, lam in (("all-pole", 0.0055), ("none", 0.0005)):
        # The exact delay in both internal models (matched), so the loop is the feed-forward M Q_r.
        imc = IMC2DOF(approximation, lam, 0.4, delay=TAU, max_current=linear_kwargs["max_current"], model_delay=True)
        tr = evaluate(imc, seeds=[0], record=True, env_kwargs=linear_kwargs)[0].trajectory
        errors[approximation] = (tr.reference - tr.angle)[700]  # mid-ramp, t = 0.7 s
    assert errors["all-pole"] == pytest.approx(0.25 * 3 * 0.0055, abs=2e-4)
    assert errors["none"] == pytest.approx(0.25 * (TAU + 2 * 0.0005), abs=2e-4)


@pytest.mark.parametrize("approximation", sorted(APPROXIMATIONS))
@pytest.mark.parametrize("delay", [0.0, 0.03, 0.09, 0.15])
def test_filters_proper_and_stable(approximation, delay):
    for q in [
        q
        for lam in (1e-4, 0.0055, 0.4, 10.0)
        for q in imc_filters(SteerByWireParams(), delay, approximation, lam, 2 * lam)
    ]:
        num = np.trim_zeros(np.atleast_1d(np.squeeze(q.num[0][0])), "f")
        den = np.trim_zeros(np.atleast_1d(np.squeeze(q.den[0][0])), "f")
        assert len(num) <= len(den), "Q must be proper"
        assert np.all(np.roots(den).real < 0), "Q must be stable"
        # Q(0) = 1/G_i(0): the loop is offset-free.
        assert float(q(0).real) == pytest.approx(5060 / (10.12 * 6.192), rel=1e-9)


def test_default_orders_are_table_4():
    """n = m default to the relative degree of M_-: 3 for all-pole and Pade, 2 for Taylor and none."""
    params = SteerByWireParams()
    for approximation, order in (("all-pole", 3), ("pade", 3), ("taylor", 2), ("none", 2)):
        for q, lam in zip(imc_filters(params, TAU, approximation, 0.01, 0.1), (0.01, 0.1), strict=True):
            num = np.trim_zeros(np.atleast_1d(np.squeeze(q.num[0][0])), "f")
            den = np.trim_zeros(np.atleast_1d(np.squeeze(q.den[0][0])), "f")
            assert len(num) == len(den), f"{approximation}: Q biproper at the default order"
            poles = np.roots(den)
            assert np.sum(np.isclose(poles, -1 / lam, rtol=1e-3)) == order


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lambda_r": 0.0}, "lambda_r must be a finite number > 0"),
        ({"lambda_d": -0.1}, "lambda_d must be a finite number > 0"),
        ({"lambda_r": float("nan")}, "lambda_r must be a finite number > 0"),
        ({"delay": -0.01}, "delay must be a finite number >= 0"),
        ({"approximation": "smith"}, "approximation must be one of"),
        ({"n": 2}, "n must be an integer >= 3"),
        ({"approximation": "taylor", "m": 1}, "m must be an integer >= 2"),
        ({"control_period": 0.0}, "control_period must be a finite number > 0"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        IMC2DOF(**kwargs)


def _discrete(system, period):
    return ct.ss(ct.sample_system(system, period, method="zoh"))


def _shift(steps, period):
    """z^{-steps} as a discrete state-space shift register (the exact delay of ``steps`` periods)."""
    if steps == 0:
        return ct.ss([], [], [], [[1.0]], period)
    A = np.eye(steps, k=-1)
    B = np.zeros((steps, 1))
    B[0, 0] = 1.0
    C = np.zeros((1, steps))
    C[0, -1] = 1.0
    return ct.ss(A, B, C, [[0.0]], period)


def test_no_delay_imc_closed_loop_matches_python_control(linear_kwargs):
    """IMC_nd on the linear plant against the loop u = Q_r r - Q_d (y - G_i u) built by python-control.

    An independent interconnection of the same discrete pieces (plant G_i
    sampled with a hold, then z^{-d}; Q_r and Q_d by Tustin; the internal
    model G_i with no delay), on a sine the paper does not use, at 50 ms.
    The internal model's mismatch makes the loop ring: the exact-delay model
    (``model_delay=True``) tracks differently, by far more than the tolerance.
    """
    delay, lam_r, lam_d = 0.05, 0.005, 0.3
    env = {**linear_kwargs, "delay": delay, "reference": Sine(amplitude=0.1, frequency=0.5), "episode_duration": 3.0}
    imc = IMC2DOF("none", lam_r, lam_d, delay=delay, max_current=linear_kwargs["max_current"])
    trajectory = evaluate(imc, seeds=[0], record=True, env_kwargs=env)[0].trajectory

    q_r, q_d = (ct.ss(ct.sample_system(q, T, method="tustin")) for q in (imc.q_r, imc.q_d))
    model = _discrete(plant_model(SteerByWireParams()), T)
    plant = _shift(round(delay / T), T) * model
    inner = ct.feedback(ct.ss([], [], [], [[1.0]], T), q_d * model, sign=1)  # 1 / (1 - Q_d G_i)
    loop = ct.feedback(plant * inner, q_d) * q_r  # y = P K / (1 + P K Q_d) Q_r r
    steps = np.arange(trajectory.time.size)
    expected = ct.forced_response(loop, steps * T, trajectory.reference).outputs
    assert np.max(np.abs(trajectory.angle - expected)) < 1e-8
    assert np.max(np.abs(trajectory.angle)) > 0.09  # it does track the 0.1 rad sine

    delayed_model = IMC2DOF(
        "none", lam_r, lam_d, delay=delay, max_current=linear_kwargs["max_current"], model_delay=True
    )
    other = evaluate(delayed_model, seeds=[0], record=True, env_kwargs=env)[0].trajectory
    assert np.max(np.abs(other.angle - expected)) > 1e-3


def test_no_delay_imc_overshoots_after_the_paper_ramp():
    """On the paper's plant and ramp at 90 ms, IMC_nd's error over 2-5 s is negative (the paper: about -0.0070 rad).

    The delay-free internal model lets the Q_d loop wind up over the ramp
    and carry the wheel past the held reference. Measured (stick-slip
    friction): -0.0135 rad on average over 2-5 s. The exact-delay variant
    settles on the reference instead (|mean| < 1 mrad).
    """
    errors = {}
    for model_delay in (False, True):
        imc = IMC2DOF("none", 0.0005, 0.5, delay=TAU, model_delay=model_delay)
        tr = evaluate(imc, seeds=[0], record=True)[0].trajectory
        window = (tr.time >= 2.0) & (tr.time <= 5.0)
        errors[model_delay] = float(np.mean((tr.reference - tr.angle)[window]))
    assert -0.03 < errors[False] < -0.005
    assert abs(errors[True]) < 1e-3


def test_model_delay_default_and_validation():
    assert IMC2DOF("none").feedback_law.lag == 0
    assert IMC2DOF("none", model_delay=True).feedback_law.lag == round(TAU / T)
    assert IMC2DOF("all-pole").feedback_law.lag == round(TAU / T)
    with pytest.raises(ValueError, match="model_delay must be True, False or None"):
        IMC2DOF("none", model_delay=1)


@pytest.mark.parametrize(("approximation", "model_delay"), [("none", None), ("none", True), ("all-pole", None)])
def test_feedback_loop_equals_predict(approximation, model_delay):
    """The law the env runs in its compiled hold moves the wheel exactly as predict at every step does."""
    runs = []
    for held in (True, False):
        venv = SteerByWireVectorEnv(num_envs=2, delay=(0.03, 0.15))
        imc = IMC2DOF.from_env(
            venv, approximation=approximation, lambda_r=0.0005, lambda_d=0.5, model_delay=model_delay
        )
        obs, _ = venv.reset(seed=[3, 4], options={"delay": 0.07})
        if held:
            loop = imc.feedback_loop(2, np.ones(2, dtype=bool))
            sent = np.zeros((300, 2))
            obs = venv.step_held(np.zeros((2, 1)), 300, feedback=loop, sent=sent)[0]
        else:
            for step in range(300):
                action, _ = imc.predict(obs, episode_start=np.full(2, step == 0))
                obs = venv.step(action)[0]
        runs.append(obs)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.max(np.abs(runs[0][:, imc.design.layout.index("angle")])) > 0.01  # the wheel moved
