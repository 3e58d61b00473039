"""Every bad input gets a clear error naming the argument and the accepted range."""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest

from sbw_gym.config import EnvConfig
from sbw_gym.env import SteerByWireEnv
from sbw_gym.observation import ObservationLayout


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"delay": -0.01}, ValueError, r"delay must satisfy 0 <= low <= high"),
        ({"delay": (0.15, 0.02)}, ValueError, r"delay must satisfy 0 <= low <= high"),
        ({"delay": (0.02, float("nan"))}, ValueError, r"delay must satisfy 0 <= low <= high"),
        ({"delay_jitter": -0.001}, ValueError, r"delay_jitter must be a finite number >= 0"),
        ({"control_period": 0.0}, ValueError, r"control_period must be a finite number > 0, got 0.0"),
        ({"control_period": -1e-3}, ValueError, r"control_period must be a finite number > 0"),
        ({"physics_step": 0.0}, ValueError, r"physics_step must be a finite number > 0"),
        ({"physics_step": 3e-4}, ValueError, r"physics_step must divide control_period a whole number of times"),
        ({"physics_step": 2e-3}, ValueError, r"physics_step must divide control_period"),
        ({"episode_duration": 0.0}, ValueError, r"episode_duration must be a finite number > 0"),
        ({"episode_duration": 1.0005}, ValueError, r"episode_duration must be a whole number"),
        ({"max_current": 0}, ValueError, r"max_current must be a finite number > 0"),
        ({"max_angle": 4.0}, ValueError, r"max_angle must be in \(0, pi\] rad"),
        ({"params": "road"}, ValueError, r"params must be one of \['bench', 'sim'\]"),
        ({"nominal_params": "road"}, ValueError, r"nominal_params must be one of"),
        ({"reference": "zigzag"}, ValueError, r"reference must be one of \[.*'paper-ramp'.*\], got 'zigzag'"),
        ({"reference": 1.5}, TypeError, r"reference must be a preset name"),
        ({"aligning": "cubic"}, ValueError, r"aligning must be 'tanh' or 'linear', got 'cubic'"),
        ({"friction": "yes"}, ValueError, r"friction must be one of 'stick-slip', 'coulomb', 'none'"),
        ({"history_length": 0}, ValueError, r"history_length must be an integer >= 1"),
        ({"preview_steps": -1}, ValueError, r"preview_steps must be an integer >= 0"),
        ({"observe_delay": 1}, TypeError, r"observe_delay must be True or False"),
        (
            {"randomize_params": {"sensor_noise_std": (0.5, 2)}},
            ValueError,
            r"randomize_params: 'sensor_noise_std' is not one of mass, damping",
        ),
        ({"randomize_params": {"mass": 1.2}}, ValueError, r"randomize_params\['mass'\] must be a \(low, high\) pair"),
        (
            {"randomize_params": {"mass": (0.0, 1.2)}},
            ValueError,
            r"randomize_params\['mass'\] low must be a finite number > 0",
        ),
        ({"randomize_params": {"mass": (1.2, 0.8)}}, ValueError, r"randomize_params\['mass'\] must have low <= high"),
        ({"randomize_params": [("mass", 0.8, 1.2)]}, ValueError, r"randomize_params must be a dict"),
        ({"error_weight": -1.0}, ValueError, r"error_weight must be a finite number >= 0"),
        ({"effort_weight": float("inf")}, ValueError, r"effort_weight must be a finite number >= 0"),
        ({"render_mode": "ansi"}, ValueError, r"render_mode must be one of \['human', 'rgb_array'\] or None"),
    ],
)
def test_bad_arguments(kwargs, error, message):
    with pytest.raises(error, match=message):
        SteerByWireEnv(**kwargs)


def test_unknown_argument_is_named():
    with pytest.raises(TypeError, match="delay_ms"):
        SteerByWireEnv(delay_ms=90)


def test_reference_with_non_finite_values_fails_at_reset():
    env = SteerByWireEnv(reference=lambda t: np.where(t > 2.0, np.inf, 0.1 * t))
    with pytest.raises(ValueError, match=r"reference returned a non-finite value inf at t = 2.001 s"):
        env.reset(seed=0)


@pytest.mark.parametrize(
    "action, message",
    [
        (np.zeros(2, dtype=np.float32), r"action must have shape \(1,\), got shape \(2,\)"),
        (np.zeros((1, 1, 1)), r"action must have shape \(1,\), got shape \(1, 1, 1\)"),
        ("left", r"action must have shape \(1,\), got a string"),
        (np.array([np.nan], dtype=np.float32), r"action must be a finite number in \[-1, 1\], got nan"),
        (np.array([np.inf]), r"action must be a finite number in \[-1, 1\], got inf"),
    ],
)
def test_bad_actions(action, message):
    env = SteerByWireEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_scalar_and_list_actions_are_accepted():
    env = SteerByWireEnv()
    env.reset(seed=0)
    env.step(0.5)
    env.step([0.5])


def test_documented_defaults_are_the_code_defaults():
    """The Arguments table of the env's docstring cannot drift from EnvConfig.from_kwargs."""
    doc = SteerByWireEnv.__doc__
    rows = dict(re.findall(r"^\s*\| `(\w+)` \| [^|]+ \| `([^`]+)` \|", doc, flags=re.M))
    signature = inspect.signature(EnvConfig.from_kwargs)
    for name, parameter in signature.parameters.items():
        if name == "cls":
            continue
        assert name in rows, f"{name} is not documented"
        documented = rows[name].replace('"', "'")
        try:
            documented = repr(eval(documented))  # numbers in any notation: 1e-3 == 0.001
        except (NameError, SyntaxError):
            pass
        assert documented == repr(parameter.default), name
    assert set(rows) == set(signature.parameters) - {"cls"} | {"render_mode"}


def test_documented_observation_table_matches_the_layout():
    layout = ObservationLayout(history_length=3, preview_steps=2, observe_delay=True)
    for name in layout.names:
        assert f"`{name}`" in SteerByWireEnv.__doc__
    assert layout.table().count("\n") == len(layout.names) + 1
    with pytest.raises(KeyError, match="observation has no field 'speed'"):
        layout["speed"]
    with pytest.raises(KeyError, match="field 'commands' has 3 entries"):
        layout.index("commands")
