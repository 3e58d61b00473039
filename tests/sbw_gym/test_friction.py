"""The friction laws: stick-slip against the paper's sign(0) = 0 law, their convergence and their limits."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sbw_gym import SteerByWireVectorEnv, feedback
from sbw_gym.env import SteerByWireEnv
from sbw_gym.feedback import FeedbackLoop, LinearFeedback
from sbw_gym.params import SteerByWireParams
from tests.sbw_gym.conftest import rollout

P = SteerByWireParams()
# Halving the physics step twice, at the default 1 ms control period.
STEPS = (1e-4, 5e-5, 2.5e-5)


def _angles(env, actions):
    return np.array([info["angle"] for info in rollout(env, actions)[2][1:]])


def _random_currents(seed=3, n=3000, hold=50, amplitude=0.8):
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(-amplitude, amplitude, n // hold), hold).astype(np.float32)


def test_a_drive_inside_the_band_creeps_under_coulomb_and_sticks_under_stick_slip(quiet_env):
    """Half the friction current from rest, 1 s: sign(0) = 0 feels no friction at rest, so the wheel moves."""
    actions = np.full(1000, 0.5 * P.friction_current / 60.0)
    stuck = _angles(quiet_env(delay=0.0, friction="stick-slip"), actions)
    creeping = _angles(quiet_env(delay=0.0, friction="coulomb"), actions)
    assert np.all(stuck == 0.0)
    # measured 4.9e-4 rad at 1 s; the frictionless balance, atanh(b i / k), is 1.0e-2 rad
    assert creeping[-1] > 1e-4
    assert creeping[-1] < np.arctanh(P.input_gain * 0.5 * P.friction_current / P.stiffness)


def test_the_creep_inside_the_band_is_first_order_in_the_physics_step(quiet_env):
    """The creep is a discretization effect: halving the step halves it (the Filippov limit is at rest)."""
    actions = np.full(1000, 0.5 * P.friction_current / 60.0)
    creep = [_angles(quiet_env(delay=0.0, friction="coulomb", physics_step=h), actions)[-1] for h in STEPS]
    # measured 4.94e-4, 2.50e-4, 1.26e-4 rad
    for coarse, fine in itertools.pairwise(creep):
        assert 1.7 < coarse / fine < 2.3


def test_coulomb_converges_as_the_physics_step_halves_twice():
    """Random currents up to 48 A, 90 ms delay: the trajectory's changes shrink at the scheme's first order."""
    actions = _random_currents()
    angles = [_angles(SteerByWireEnv(physics_step=h, friction="coulomb", delay=0.09), actions) for h in STEPS]
    first = np.max(np.abs(angles[0] - angles[1]))
    second = np.max(np.abs(angles[1] - angles[2]))
    # measured 3.1e-5 and 1.2e-5 rad: the wheel moves (up to 0.5 rad), the changes are far smaller
    assert np.max(np.abs(angles[0])) > 0.1
    assert first < 1e-4
    assert second < first / 1.5


def test_coulomb_tends_to_stick_slip_as_the_physics_step_shrinks():
    """Both laws solve the same equation; their gap (the sign(0) = 0 chatter) shrinks with the step."""
    actions = _random_currents()
    gaps = []
    for h in STEPS:
        coulomb = _angles(SteerByWireEnv(physics_step=h, friction="coulomb", delay=0.09), actions)
        stick_slip = _angles(SteerByWireEnv(physics_step=h, friction="stick-slip", delay=0.09), actions)
        gaps.append(np.max(np.abs(coulomb - stick_slip)))
    # measured 4.2e-5, 2.0e-5, 9.9e-6 rad
    assert gaps[0] > 0.0
    assert gaps[1] < gaps[0] / 1.5
    assert gaps[2] < gaps[1] / 1.5


@pytest.mark.parametrize("law", ["stick-slip", "coulomb"])
def test_without_a_friction_torque_every_law_is_the_frictionless_plant(law):
    """With xi_f = 0 each law takes the frictionless path, bit for bit."""
    params = SteerByWireParams(friction_torque=0.0)
    actions = _random_currents(n=1000)
    expected = _angles(SteerByWireEnv(params=params, friction="none", delay=0.03), actions)
    np.testing.assert_array_equal(_angles(SteerByWireEnv(params=params, friction=law, delay=0.03), actions), expected)


@pytest.mark.parametrize(("alias", "law"), [(True, "stick-slip"), (False, "none")])
def test_true_and_false_are_aliases_of_stick_slip_and_none(alias, law):
    actions = _random_currents(n=1000)
    assert SteerByWireEnv(friction=alias).config.friction == law
    np.testing.assert_array_equal(
        _angles(SteerByWireEnv(friction=alias), actions), _angles(SteerByWireEnv(friction=law), actions)
    )


@pytest.mark.parametrize("bad", ["Coulomb", "sign", 1, None])
def test_a_bad_friction_law_is_refused_naming_the_accepted_ones(bad):
    with pytest.raises(ValueError, match=r"friction must be one of 'stick-slip', 'coulomb', 'none'"):
        SteerByWireEnv(friction=bad)


def test_the_vector_env_steps_coulomb_as_the_single_env_does():
    kwargs = {"friction": "coulomb", "delay": (0.02, 0.15), "reference": "random"}
    n, seed = 3, 5
    actions = _random_currents(n=400, hold=20, amplitude=0.3)
    vec = SteerByWireVectorEnv(num_envs=n, **kwargs)
    vec.reset(seed=seed)
    vec_angles = np.array([vec.step(np.full((n, 1), a))[4]["angle"].copy() for a in actions])
    for i in range(n):
        env = SteerByWireEnv(**kwargs)
        single = np.array([info["angle"] for info in rollout(env, actions, seed=seed + i)[2][1:]])
        np.testing.assert_array_equal(vec_angles[:, i], single)


def test_step_held_and_step_feedback_run_coulomb_as_single_steps_do():
    """The hold and the in-kernel feedback loop step the same law as step() (a proportional law on the error)."""
    kwargs = {"friction": "coulomb", "delay": 0.03, "reference": "random"}
    law = LinearFeedback(np.zeros((1, 1)), np.zeros((1, 3)), np.zeros(1), np.array([200.0, -200.0]), 0, 60.0)
    held, fed, stepped = (SteerByWireVectorEnv(num_envs=2, **kwargs) for _ in range(3))
    held.reset(seed=1)
    fed.reset(seed=1)
    obs_s = stepped.reset(seed=1)[0]
    loop = FeedbackLoop(law, np.zeros((2, 1)), np.zeros((2, 1)))
    sent = np.zeros((10, 2))
    offsets = np.array([0.01, -0.02])
    for _ in range(20):
        obs_h = held.step_held(np.full(2, 0.1), 10)[0]
        obs_f = fed.step_held(offsets, 10, feedback=loop, sent=sent)[0]
        for step in range(10):
            r, y = obs_s[:, 0].astype(float), obs_s[:, 1].astype(float)
            action = np.clip(feedback.command(law, np.zeros((2, 1)), r, y) / 60.0 + offsets, -1.0, 1.0)
            np.testing.assert_array_equal(sent[step], action)
            obs_s = stepped.step(action)[0]
        np.testing.assert_array_equal(obs_f, obs_s)
    reference = SteerByWireVectorEnv(num_envs=2, **kwargs)
    reference.reset(seed=1)
    for _ in range(200):
        obs_r = reference.step(np.full(2, 0.1))[0]
    np.testing.assert_array_equal(obs_h, obs_r)
