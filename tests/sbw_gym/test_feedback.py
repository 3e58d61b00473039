"""The linear feedback law the simulator can run: its arithmetic, its validation, and the env's run of it."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from sbw_gym import SteerByWireVectorEnv, feedback
from sbw_gym.feedback import FeedbackLoop, LinearFeedback

# A PI law on the error with a first-order model of its own command fed back after 7 periods.
A = np.array([[1.0, 0.0], [0.0, 0.9]])
B = np.array([[1e-3, -1e-3, 0.0], [0.0, 0.0, 0.1]])
C = np.array([400.0, -2.0])
D = np.array([300.0, -300.0])


def _law(lag: int = 7, limit: float = 60.0, **changes) -> LinearFeedback:
    matrices = {"A": A, "B": B, "C": C, "D": D, **changes}
    return LinearFeedback(matrices["A"], matrices["B"], matrices["C"], matrices["D"], lag, limit)


def test_without_own_commands_the_law_is_the_lti_system_from_reference_and_angle():
    """With B_u = 0 and no clipping, the commands are python-control's response of (A, B_r B_y, C, D)."""
    b = B.copy()
    b[:, 2] = 0.0
    law = _law(limit=1e9, B=b)
    rng = np.random.default_rng(0)
    r, y = rng.normal(size=(2, 200))
    state = law.initial_state()
    z, commands = state["z"][None].copy(), state["commands"][None].copy()
    u = np.empty(200)
    for k in range(200):
        u[k] = feedback.command(law, z, r[k : k + 1], y[k : k + 1])[0]
        feedback.advance(law, z, commands, r[k : k + 1], y[k : k + 1], u[k : k + 1])
    expected = ct.forced_response(ct.ss(A, b[:, :2], C[None], D[None], 1e-3), U=np.vstack([r, y])).outputs[0]
    np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-12)


def test_own_commands_enter_lag_periods_later_and_clipped():
    """The recurrence written out plainly: commands clipped at the limit, fed back ``lag`` periods later."""
    law = _law(lag=3, limit=5.0)
    rng = np.random.default_rng(1)
    r, y = rng.normal(scale=0.05, size=(2, 100))
    z, commands = np.zeros((1, 2)), np.zeros((1, 4))
    x, past = np.zeros(2), [0.0] * 4
    for k in range(100):
        u = feedback.command(law, z, r[k : k + 1], y[k : k + 1])
        feedback.advance(law, z, commands, r[k : k + 1], y[k : k + 1], u)
        expected = float(np.clip(C @ x + D @ [r[k], y[k]], -5.0, 5.0))
        past = [expected, *past[:-1]]
        x = A @ x + B @ [r[k], y[k], past[3]]
        assert u[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(z[0], x, rtol=1e-12, atol=1e-15)
    assert np.abs(commands).max() <= 5.0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"A": np.eye(3)}, r"A must have shape \(2, 2\)"),
        ({"B": np.zeros((2, 2))}, r"B must have shape \(2, 3\)"),
        ({"D": np.zeros(3)}, r"D must have shape \(2,\)"),
        ({"C": np.array([np.nan, 0.0])}, "C must be finite"),
        ({"lag": -1}, "lag must be an integer >= 0"),
        ({"lag": 2.5}, "lag must be an integer >= 0"),
        ({"limit": 0.0}, "limit must be a current > 0 A"),
    ],
)
def test_a_bad_law_is_refused_naming_the_argument(changes, message):
    lag = changes.pop("lag", 7)
    limit = changes.pop("limit", 60.0)
    with pytest.raises(ValueError, match=message):
        _law(lag, limit, **changes)


def _loop(law: LinearFeedback, n: int) -> FeedbackLoop:
    state = law.initial_state()
    return FeedbackLoop(law, np.tile(state["z"], (n, 1)), np.tile(state["commands"], (n, 1)))


@pytest.mark.parametrize("repeats", [1, 10])
def test_step_held_with_feedback_equals_stepping_the_law_by_hand(repeats):
    """The env's run of the law is the law's own steps plus the offsets, bit for bit, until an episode ends."""
    kwargs = {"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.055}  # ends mid-hold
    held, stepped = SteerByWireVectorEnv(num_envs=3, **kwargs), SteerByWireVectorEnv(num_envs=3, **kwargs)
    law = _law()
    loop, mine = _loop(law, 3), _loop(law, 3)
    obs, _ = held.reset(seed=2)
    obs_s, _ = stepped.reset(seed=2)
    sent = np.zeros((repeats, 3))
    rng = np.random.default_rng(3)
    for _ in range(60):
        offsets = rng.uniform(-0.3, 0.3, 3)
        obs, rewards, terminated, truncated, _, steps = held.step_held(offsets, repeats, feedback=loop, sent=sent)
        expected = np.zeros(3)
        for step in range(steps):
            r, y = obs_s[:, 0].astype(float), obs_s[:, 1].astype(float)
            u = feedback.command(law, mine.z, r, y)
            feedback.advance(law, mine.z, mine.commands, r, y, u)
            action = np.clip(u / law.limit + offsets, -1.0, 1.0)
            np.testing.assert_array_equal(sent[step], action)
            obs_s, reward, term_s, trunc_s, _ = stepped.step(action)
            expected += reward
        np.testing.assert_array_equal(obs, obs_s)
        np.testing.assert_array_equal(rewards, expected)
        np.testing.assert_array_equal(loop.z, mine.z)
        np.testing.assert_array_equal(terminated | truncated, term_s | trunc_s)
        if (terminated | truncated).any():
            assert steps == (55 % repeats or repeats)
            break
    else:
        pytest.fail("the episode should have ended")


def test_step_held_with_feedback_refuses_what_it_cannot_run():
    venv = SteerByWireVectorEnv(num_envs=2, episode_duration=0.002)
    loop = _loop(_law(), 2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"sent must be a C-contiguous float64 array of shape \(3, 2\)"):
        venv.step_held(np.zeros(2), 3, feedback=loop, sent=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="feedback must hold 2 rows"):
        venv.step_held(np.zeros(2), 3, feedback=_loop(_law(), 3), sent=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="actions must be finite"):
        venv.step_held(np.array([np.nan, 0.0]), 3, feedback=loop, sent=np.zeros((3, 2)))
    venv.step(np.zeros(2))
    venv.step(np.zeros(2))  # the episode of 2 steps ends: the sub-envs wait for their autoreset
    with pytest.raises(RuntimeError, match=r"sub-env\(s\) \[0, 1\] wait for their autoreset"):
        venv.step_held(np.zeros(2), 3, feedback=loop, sent=np.zeros((3, 2)))


def test_a_compiled_loop_is_refused_naming_what_is_wrong():
    from sbw_gym.feedback import CompiledLoop

    with pytest.raises(ValueError, match="function must be a compiled function"):
        CompiledLoop(3, ())
    with pytest.raises(ValueError, match="arguments must be a tuple"):
        CompiledLoop(np.sum, [1.0])


def test_step_held_refuses_feedback_that_is_no_loop():
    from sbw_gym.vector_env import SteerByWireVectorEnv

    env = SteerByWireVectorEnv(num_envs=2, episode_duration=0.05)
    env.reset(seed=[0, 1])
    with pytest.raises(ValueError, match="feedback must be a FeedbackLoop or a CompiledLoop, got str"):
        env.step_held(np.zeros(2), 5, feedback="loop", sent=np.empty((5, 2)))
