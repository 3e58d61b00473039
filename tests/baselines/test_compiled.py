"""The classical controllers' compiled fast paths compute their array code's actions bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import make_policy
from baselines.presets import preset_for
from baselines.scheduled_lqr import DelayScheduledLQR
from sbw_gym.entry_points import load
from sbw_gym.evaluation import evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

# 30 ms: a delay line under 128 commands; 150 ms: over, numpy's sum goes by halves; the bench: a filtered sensor
CASES = [
    {"delay": 0.03},
    {"delay": 0.15},
    {"delay": (0.02, 0.15)},
    {"params": "bench", "delay": 0.045},
    {"delay": 0.0},
]


def _every_lag(env):
    """The delay estimate with a candidate at every lag (1 ms apart, its views of the command record contiguous)."""
    return DelayScheduledLQR.from_env(env, lag_spacing=0.001, **preset_for("lqr", False).kwargs)


def _run(name, compiled: bool, kwargs: dict):
    env = SteerByWireVectorEnv(num_envs=3, reference="random", episode_duration=0.4, **kwargs)
    if callable(name):
        policy = name(env)
    else:
        policy = load(name)(env) if ":" in name else make_policy(name, env)
    policy.compiled = compiled
    steps = []
    observation, _ = env.reset(seed=[0, 1, 2])
    for _ in range(env.episode_steps):
        action, _ = policy.predict(observation)
        steps.append(action.copy())
        observation, *_ = env.step(action)
    return np.array(steps), {k: np.array(v) for k, v in policy._state.items()}


# (the last two: a residual base, run past the estimated delay; the estimate at every lag)
NAMES = [
    "pid",
    "smith-pid",
    "lqr",
    "lqr-delay-estimate",
    "lqr-delay-oracle",
    "baselines.factories:lqr_gentle_delay_estimate_ahead",
    pytest.param(_every_lag, id="lqr-delay-estimate-every-lag"),
]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("kwargs", CASES)
def test_compiled_and_array_code_give_the_same_actions_and_state(name, kwargs):
    if name == "lqr-delay-oracle":
        kwargs = {**kwargs, "observe_delay": True}  # the oracle reads the true delay
    fast, fast_state = _run(name, True, kwargs)
    slow, slow_state = _run(name, False, kwargs)
    assert np.array_equal(fast, slow)
    assert fast_state.keys() == slow_state.keys()
    for key in fast_state:
        if key not in ("inputs",):
            assert np.array_equal(fast_state[key], slow_state[key]), key
    assert np.abs(fast).max() > 0  # the controllers did act


def test_the_compiled_path_is_the_default_and_scores_the_same():
    env = SteerByWireVectorEnv(num_envs=2, reference="random", episode_duration=0.3)
    fast = make_policy("lqr", env)
    slow = make_policy("lqr", env)
    slow.compiled = False
    assert fast.compiled
    assert [r.metrics for r in evaluate(fast, env=env, seeds=(3, 4))] == [
        r.metrics for r in evaluate(slow, env=env, seeds=(3, 4))
    ]
