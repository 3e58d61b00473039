"""The evaluator's two paths, held through the simulator and stepped through ``predict``, give the same episodes."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from baselines import make_policy
from sbw_gym.evaluation import WHOLE_EPISODE, Hold, evaluate, hold_plan
from sbw_gym.vector_env import SteerByWireVectorEnv

SHORT = {"reference": "random", "episode_duration": 0.6}
SEEDS = (0, 1, 2, 3)


def _env(n: int, **kwargs) -> SteerByWireVectorEnv:
    return SteerByWireVectorEnv(num_envs=n, **{**SHORT, **kwargs})


class PredictOnly:
    """Hides a policy's ``hold``: the evaluator steps it one control step at a time."""

    def __init__(self, policy) -> None:
        self.policy = policy

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.policy.predict(observation, state, episode_start, deterministic)


class Counted:
    """A policy's hold and predict, counting the calls (``hold`` may be made to decline)."""

    def __init__(self, policy, decline: bool = False) -> None:
        self.policy, self.decline = policy, decline
        self.holds = self.predicts = 0
        self.sent: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.predicts += 1
        return self.policy.predict(observation, state, episode_start, deterministic)

    def hold(self, observation, episode_start):
        self.holds += 1
        return None if self.decline else self.policy.hold(observation, episode_start)

    def held(self, sent):
        self.sent.append(np.array(sent))


def _metrics(results):
    return [(r.seed, r.metrics, r.terminated, r.delay) for r in results]


SCHEDULED = ["lqr-delay-estimate", "lqr-delay-oracle"]


# The IMCs hand the env a linear law (FeedbackLoop); PID, Smith-PID and the LQRs their compiled step (CompiledLoop).
@pytest.mark.parametrize("name", ["imc-allpole", "imc-nodelay", "pid", "smith-pid", "lqr", *SCHEDULED])
@pytest.mark.parametrize("kwargs", [{}, {"params": "bench", "delay": 0.045}, {"delay": (0.02, 0.15)}])
def test_a_controller_the_env_runs_held_for_the_episode_scores_bit_for_bit_as_stepped(name, kwargs):
    if name == "lqr-delay-oracle":
        kwargs = {**kwargs, "observe_delay": True}  # the oracle reads the true delay
    held = Counted(make_policy(name, _env(len(SEEDS), **kwargs)))
    through_hold = evaluate(held, env=_env(len(SEEDS), **kwargs), seeds=SEEDS)
    stepped = evaluate(PredictOnly(make_policy(name, _env(1, **kwargs))), env=_env(len(SEEDS), **kwargs), seeds=SEEDS)
    # the independent answer: each episode alone, one control step at a time
    alone = [
        evaluate(PredictOnly(make_policy(name, _env(1, **kwargs))), env=_env(1, **kwargs), seeds=(s,))[0] for s in SEEDS
    ]
    assert _metrics(through_hold) == _metrics(stepped) == _metrics(alone)
    assert (held.holds, held.predicts) == (1, 0)  # the whole episode in one compiled call
    assert held.sent[0].shape == (through_hold[0].metrics.steps, len(SEEDS))
    assert np.abs(held.sent[0]).max() <= 1.0


def test_a_hold_that_declines_falls_back_to_predict_every_step():
    policy = Counted(make_policy("imc-allpole", _env(2)), decline=True)
    results = evaluate(policy, env=_env(2), seeds=(5, 6))
    reference = evaluate(PredictOnly(make_policy("imc-allpole", _env(2))), env=_env(2), seeds=(5, 6))
    assert _metrics(results) == _metrics(reference)
    assert policy.holds == policy.predicts == results[0].metrics.steps
    assert policy.sent == []


def _trajectories(results):
    return [[getattr(r.trajectory, f.name) for f in fields(r.trajectory)] for r in results]


# a linear law (FeedbackLoop), a compiled step (CompiledLoop), a held action without a loop
@pytest.mark.parametrize("name", ["imc-allpole", "lqr", "push"])
def test_a_recording_through_holds_is_the_recording_stepped_one_step_at_a_time(name):
    kwargs = {"reference": "paper-ramp", "max_angle": 0.5} if name == "push" else {}

    def build():
        return Push([1.0, 0.7, 0.0], 7) if name == "push" else make_policy(name, _env(3))

    held = Counted(build())
    results = evaluate(held, env=_env(3, **kwargs), seeds=(0, 1, 2), record=True)
    stepped = evaluate(PredictOnly(build()), env=_env(3, **kwargs), seeds=(0, 1, 2), record=True)
    assert held.holds > 0 and held.predicts < results[0].metrics.steps  # it did go through holds
    assert _metrics(results) == _metrics(stepped)
    for a, b in zip(_trajectories(results), _trajectories(stepped), strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    for r in results:
        assert r.trajectory.angle.shape == (r.metrics.steps + 1,) and r.trajectory.command.shape == (r.metrics.steps,)
    assert np.abs(results[0].trajectory.angle).max() > 0
    # the recording is the metrics' own record: their mean absolute error over its samples, t = 0 included
    t = results[-1].trajectory
    assert np.isclose(np.abs(t.reference - t.angle).mean(), results[-1].metrics.mean_abs_error, rtol=1e-12)


class Push:
    """Holds a fixed action per row for ``every`` steps (an agent's decision period); predict gives the same."""

    def __init__(self, actions, every: int) -> None:
        self.actions, self.every = np.asarray(actions, dtype=float), every
        self.holds = self.predicts = 0
        self.taken: list[int] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.predicts += 1
        return self.actions.reshape(-1, 1), None

    def hold(self, observation, episode_start):
        self.holds += 1
        return Hold(self.actions.copy(), self.every)

    def held(self, sent):
        assert np.array_equal(sent, np.broadcast_to(np.clip(self.actions, -1, 1), sent.shape))
        self.taken.append(len(sent))


def test_episodes_that_terminate_mid_hold_end_there_and_the_others_go_on():
    # full current one way, part of it, nothing: the first two leave the (narrowed) angle range at different steps
    actions = [1.0, 0.7, 0.0]
    policy = Push(actions, every=7)
    kwargs = {"reference": "paper-ramp", "max_angle": 0.5}
    results = evaluate(policy, env=_env(3, **kwargs), seeds=(0, 1, 2))
    stepped = evaluate(PredictOnly(Push(actions, 7)), env=_env(3, **kwargs), seeds=(0, 1, 2))
    assert _metrics(results) == _metrics(stepped)
    steps = [r.metrics.steps for r in results]
    assert [r.terminated for r in results] == [True, True, False]
    assert steps[0] < steps[1] < steps[2] == 600
    # holds stop at each termination (the restarted rows' too, which are not scored); the step after
    # one (the autoreset) goes through predict
    assert policy.predicts >= 2 and sum(policy.taken) + policy.predicts == steps[2]
    assert all(n <= 7 for n in policy.taken)


def test_a_residual_hold_on_a_feedback_loop_that_saturates_terminates_as_stepped():
    """Offsets on IMC's loop: the row pushed to the limit leaves the range, the kernel's sum is predict's."""
    offsets = np.array([0.0, 1.5, -0.2])

    class Residual:
        def __init__(self, env) -> None:
            self.imc = make_policy("imc-allpole", env)

        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            action, _ = self.imc.predict(observation, episode_start=episode_start)
            return np.clip(action + offsets[:, None], -1.0, 1.0), None

        def hold(self, observation, episode_start):
            return Hold(offsets, 25, self.imc.feedback_loop(len(observation), episode_start))

    narrow = {"max_angle": 0.5}
    results = evaluate(Residual(_env(3)), env=_env(3, **narrow), seeds=(0, 1, 2))
    stepped = evaluate(PredictOnly(Residual(_env(3))), env=_env(3, **narrow), seeds=(0, 1, 2))
    assert _metrics(results) == _metrics(stepped)
    assert [r.terminated for r in results] == [False, True, False]


@pytest.mark.parametrize(
    ("plan", "message"),
    [
        (Hold(np.zeros(2), 0), "steps=0, expected an integer >= 1"),
        (Hold(np.zeros(2), 2.5), "steps=2.5, expected an integer >= 1"),
        (Hold(np.zeros(3), 1), r"hold returned actions of shape \(3,\), expected \(2, 1\)"),
        (Hold(np.array([0.0, np.nan]), 1), "hold returned non-finite actions"),
        (Hold(np.zeros(2), 1, "loop"), "feedback of type str, expected a FeedbackLoop, a CompiledLoop or None"),
        (np.zeros(2), "must return a Hold"),
    ],
)
def test_a_bad_hold_is_refused_naming_what_is_wrong(plan, message):
    with pytest.raises(ValueError, match=message):
        hold_plan(plan, 2, 100)


def test_a_hold_is_capped_at_the_steps_left():
    actions, steps, loop = hold_plan(Hold(np.ones((2, 1)), WHOLE_EPISODE), 2, 17)
    assert steps == 17 and actions.shape == (2,) and loop is None
