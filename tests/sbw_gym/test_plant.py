"""The plant against independent answers: python-control, analytic limits, convergence."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from sbw_gym.env import SteerByWireEnv
from sbw_gym.params import SteerByWireParams
from sbw_gym.plant import EXACT
from tests.sbw_gym.conftest import rollout

P = SteerByWireParams()


def _current_sequence(seed, n, hold=20, amplitude=0.5):
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-amplitude, amplitude, n // hold), hold).astype(np.float32)


NO_FRICTION_TORQUE = SteerByWireParams(friction_torque=0.0)


@pytest.mark.parametrize("delay", [0.0, 0.03, 0.09, 0.0855])
@pytest.mark.parametrize(
    ("friction", "params"),
    [("none", P), (False, P), ("stick-slip", NO_FRICTION_TORQUE), ("coulomb", NO_FRICTION_TORQUE)],
)
def test_linear_plant_matches_python_control(quiet_env, delay, friction, params):
    """Friction off, aligning='linear': the angle is G_i(s) e^{-tau s} driven by the commanded current.

    Off means the law ``"none"`` (or its alias False), or either other law with no friction torque.
    """
    env = quiet_env(friction=friction, params=params, aligning="linear", delay=delay)
    actions = _current_sequence(1, 800)
    _, _, infos = rollout(env, actions)
    angle = np.array([i["angle"] for i in infos])
    # rad: measured about 1e-8, the rounding of 10^5 steps of the fine recurrence on angles of 0.1 rad
    assert np.max(np.abs(angle - _python_control_angles(P, actions, delay))) < 1e-7
    assert np.max(np.abs(angle)) > 0.01  # the input did move the wheel


def _python_control_angles(params, actions, delay):
    """Independent answer: python-control's continuous model, simulated on a fine grid with the
    input held between control instants and shifted by the delay; the angle at each control instant."""
    num, den = params.transfer_function_coefficients()
    fine = 1e-5
    t = np.arange(0, len(actions) * 1e-3 + fine / 2, fine)
    index = np.floor((t - delay) / 1e-3 + 1e-9).astype(int)
    u = np.where(index >= 0, actions.astype(float)[np.clip(index, 0, len(actions) - 1)] * 60.0, 0.0)
    response = ct.forced_response(ct.sample_system(ct.tf(num, den), fine, method="zoh"), T=t, U=u)
    return response.outputs[::100][: len(actions) + 1]


@pytest.mark.parametrize("seed", [0, 1])
def test_a_plant_drawn_per_episode_is_its_own_linear_plant(quiet_env, seed):
    """With randomize_params each row carries its own discretization: python-control on the drawn plant."""
    ranges = {"mass": (0.75, 1.25), "damping": (0.75, 1.25), "aligning_coefficient": (0.7, 1.3)}
    env = quiet_env(friction="none", aligning="linear", delay=0.03, randomize_params=ranges)
    actions = _current_sequence(1, 800)
    _, _, infos = rollout(env, actions, seed=seed)
    drawn = infos[0]["params"]
    assert drawn != P
    angle = np.array([i["angle"] for i in infos])
    assert np.max(np.abs(angle - _python_control_angles(drawn, actions, 0.03))) < 1e-7
    assert np.max(np.abs(angle - _python_control_angles(P, actions, 0.03))) > 1e-4  # the draw mattered


def test_current_step_shows_no_motion_before_the_delay(quiet_env):
    tau = 0.0455  # not a multiple of the control period
    env = quiet_env(delay=tau, friction=False)
    _, _, infos = rollout(env, np.full(100, 0.5))
    angle = np.array([i["angle"] for i in infos])
    current = np.array([i["current"] for i in infos])
    t = np.arange(len(infos)) * 1e-3
    assert np.all(angle[t <= tau] == 0.0)
    assert np.all(current[t < tau] == 0.0)
    assert angle[t >= tau + 1e-3][0] > 0.0
    assert current[t >= tau + 1e-3][0] == pytest.approx(30.0)


def test_current_inside_the_friction_band_never_moves_the_wheel(quiet_env):
    band = P.friction_current / 60.0
    env = quiet_env(delay=0.0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.98 * band, 0.98 * band, 3000)
    _, _, infos = rollout(env, actions)
    assert all(i["angle"] == 0.0 for i in infos)


def test_friction_holds_a_stuck_wheel_without_chattering(quiet_env):
    """Drive to rest, then hold a current inside the band: the wheel stays exactly where it stopped."""
    env = quiet_env(delay=0.0)
    actions = np.concatenate([np.full(300, 0.4), np.full(1500, 0.36)])
    _, _, infos = rollout(env, actions)
    angle = np.array([i["angle"] for i in infos])
    rate = np.diff(angle)
    # no sign flips of the velocity once it settles: the wheel comes to a stop and stays
    settled = angle[-500:]
    assert np.ptp(settled) == 0.0
    # and the rest angle is inside the friction band of the aligning torque: |b i - k tanh(d)| <= f
    i = 0.36 * 60
    assert abs(P.input_gain * i - P.stiffness * math.tanh(settled[-1])) <= P.friction_force + 1e-9
    assert np.sum(np.diff(np.sign(rate[rate != 0])) != 0) <= 2


def test_steady_state_without_friction_is_the_aligning_torque_balance(quiet_env):
    """K0 Keq i = (K0 rho_f / Ls) tanh(delta) at rest."""
    env = quiet_env(delay=0.0, friction=False)
    _, _, infos = rollout(env, np.full(3000, 0.5))
    expected = math.atanh(P.input_gain * 30.0 / P.stiffness)
    assert infos[-1]["angle"] == pytest.approx(expected, rel=1e-6)


def _angles(env, actions):
    return np.array([i["angle"] for i in rollout(env, actions)[2]])


def _fixed_step(env):
    """``env`` integrating in fixed physics steps (the scheme of the sign(0) = 0 law) instead of exact spans."""
    env._sim.plant[EXACT] = 0.0
    return env


def test_halving_the_physics_step_changes_an_exact_trajectory_only_by_rounding():
    """Random currents up to 48 A with friction and tanh, a delay on the step grid: the spans are exact,
    so the physics step matters only through the delay's resolution."""
    actions = _current_sequence(3, 3000, hold=50, amplitude=0.8)
    angles = [_angles(SteerByWireEnv(physics_step=h, delay=0.0855), actions) for h in (1e-4, 5e-5, 2.5e-5)]
    assert np.max(np.abs(angles[0])) > 0.1
    # rad: measured 1.5e-14
    assert np.max(np.abs(angles[0] - angles[1])) < 1e-12
    assert np.max(np.abs(angles[1] - angles[2])) < 1e-12


def test_the_fixed_step_scheme_converges_at_second_order():
    """The fixed-step scheme (the sign(0) = 0 law's, and the reference below) with stick-slip friction."""
    actions = _current_sequence(3, 3000, hold=50, amplitude=0.8)
    angles = [_angles(_fixed_step(SteerByWireEnv(physics_step=h, delay=0.09)), actions) for h in (1e-4, 5e-5, 2.5e-5)]
    first = np.max(np.abs(angles[0] - angles[1]))
    second = np.max(np.abs(angles[1] - angles[2]))
    assert first < 2e-6
    assert second < first / 3  # second order: halving the step quarters the change


@pytest.mark.parametrize("amplitude", [0.8, 0.08])
def test_exact_spans_agree_with_fixed_steps_of_a_fortieth_of_the_step(amplitude):
    """Stop and reversal instants found exactly: the default step's trajectory is the fixed-step scheme's
    limit. Up to 48 A (the wheel reverses) and up to 4.8 A (it sticks and breaks away, mrad moves)."""
    actions = _current_sequence(3, 3000, hold=50, amplitude=amplitude)
    exact = _angles(SteerByWireEnv(delay=0.0855), actions)
    fine = _angles(_fixed_step(SteerByWireEnv(physics_step=2.5e-6, delay=0.0855)), actions)
    coarse = _angles(_fixed_step(SteerByWireEnv(delay=0.0855)), actions)
    # rad, measured: 5.5e-10 (4e-11 for the small currents), the fine reference's own error by its second order;
    # the fixed step at the default step is 1.1e-6 (6.8e-8) away
    assert np.max(np.abs(exact - fine)) < 3e-9 * amplitude / 0.8
    assert np.max(np.abs(coarse - fine)) > 100 * np.max(np.abs(exact - fine))


def test_linearizing_the_aligning_remainder_per_control_period_costs_under_5_microradians():
    """The tanh remainder is linearized once per control period; doing it 10x as often (with a 10x
    finer physics step) changes a trajectory of random currents up to 48 A by under 5e-6 rad."""
    actions = _current_sequence(4, 3000, hold=50, amplitude=0.8)
    coarse = SteerByWireEnv(delay=0.09)
    _, _, infos = rollout(coarse, actions)
    fine = SteerByWireEnv(delay=0.09, control_period=1e-4, physics_step=1e-5, episode_duration=3.0, history_length=900)
    _, _, fine_infos = rollout(fine, np.repeat(actions, 10))
    a = np.array([i["angle"] for i in infos])
    b = np.array([i["angle"] for i in fine_infos])[::10]
    assert np.max(np.abs(a - b)) < 5e-6


def test_tanh_and_linear_aligning_agree_at_small_angles_and_differ_at_large(quiet_env):
    small = [rollout(quiet_env(aligning=a, friction=False, delay=0.0), np.full(2000, 0.05))[2][-1]["angle"]
             for a in ("tanh", "linear")]  # fmt: skip
    large = [rollout(quiet_env(aligning=a, friction=False, delay=0.0), np.full(2000, 0.8))[2][-1]["angle"]
             for a in ("tanh", "linear")]  # fmt: skip
    assert small[0] == pytest.approx(small[1], rel=1e-3)
    assert large[0] > large[1] * 1.05  # tanh saturates: the same current steers further
