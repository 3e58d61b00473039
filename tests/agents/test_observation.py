from __future__ import annotations

import numpy as np
import pytest

from agents.observation import LEADING_FIELDS, ObservationDesign
from sbw_gym.observation import ObservationLayout


def test_leading_fields_are_where_every_layout_puts_them():
    for layout in (ObservationLayout(150), ObservationLayout(90, preview_steps=5, observe_delay=True)):
        assert LEADING_FIELDS == tuple(layout.index(n) for n in ("reference", "angle", "error", "angle_rate"))


def test_subsampled_design_is_exact_for_held_commands():
    design = ObservationDesign("subsampled", history=150, action_repeat=10)
    decisions = np.linspace(-1, 1, 15)
    commands = np.repeat(decisions, 10)[None, :]  # newest first, each held 10 steps
    raw = np.array([[0.1, 0.05, 0.05, 0.3]])
    features = design.features(raw, commands, np.array([0.09]), np.array([0.04]))
    assert features.shape == (1, design.size) == (1, 21)
    np.testing.assert_allclose(features[0, 6:], decisions, rtol=1e-6)
    # slopes over one decision period (10 ms), in units of 3 rad/s
    np.testing.assert_allclose(features[0, 4:6], [0.01 / 0.01 / 3, 0.01 / 0.01 / 3], rtol=1e-5)


def test_full_design_keeps_every_command():
    design = ObservationDesign("full", history=20, action_repeat=5)
    commands = np.random.default_rng(0).uniform(-1, 1, (3, 20))
    raw = np.zeros((3, 154))
    features = design.features(raw, commands, np.zeros(3), np.zeros(3))
    assert features.shape == (3, 24)
    np.testing.assert_allclose(features[:, 4:], commands, rtol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": "stacked"}, "name must be one of"),
        ({"action_repeat": 0}, "action_repeat must be an integer >= 1"),
        ({"history": 0}, "history must be an integer >= 1"),
        ({"history": 25, "action_repeat": 10}, "history must be a multiple of action_repeat"),
        ({"control_period": 0.0}, "control_period must be > 0"),
    ],
)
def test_bad_design_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ObservationDesign(**kwargs)


def test_integral_design_adds_the_leaky_error_integral_of_the_agent_state():
    from agents.agent_state import AgentState

    design = ObservationDesign("integral", history=20, action_repeat=10, integral_time=0.5)
    state = AgentState(design, 1)
    raw = np.array([[0.1, 0.0, 0.1, 0.0]])
    state.start(raw, np.ones(1, bool))
    for _ in range(100):
        state.command(raw)
    # 100 steps of a constant 0.1 rad error through x <- (1 - T/tau) x + T e
    expected = 0.1 * 1e-3 * (1 - (1 - 1e-3 / 0.5) ** 100) / (1e-3 / 0.5)
    np.testing.assert_allclose(state.integral, [expected], rtol=1e-12)
    features = state.features(raw)
    assert features.shape == (1, design.size) == (1, 9)
    np.testing.assert_allclose(features[0, 6], expected / (0.3 * 0.5), rtol=1e-6)


def test_fine_design_resolves_the_mrad_errors_that_friction_leaves():
    design = ObservationDesign("fine", history=20, action_repeat=10)
    errors = np.array([0.0, 0.001, -0.005, 0.2])
    raw = np.column_stack([np.full(4, 0.25), 0.25 - errors, errors, np.zeros(4)])
    features = design.features(raw, np.zeros((4, 20)), np.full(4, 0.25), 0.25 - errors)
    assert features.shape == (4, design.size) == (4, 9)
    np.testing.assert_allclose(features[:, 6], np.tanh(errors / 0.005), rtol=1e-6)
    subsampled = ObservationDesign("subsampled", history=20, action_repeat=10)
    expected = subsampled.features(raw, np.zeros((4, 20)), np.full(4, 0.25), 0.25 - errors)
    np.testing.assert_array_equal(np.delete(features, 6, axis=1), expected)


def test_errors_design_adds_the_errors_at_the_last_decisions_newest_first():
    """The errors seen at each decision (of the rows that decide), newest first, after the subsampled features."""
    from agents.agent_state import AgentState

    design = ObservationDesign("errors", history=30, action_repeat=10)
    assert design.size == 6 + 3 + 3
    state = AgentState(design, 2)
    raw = np.zeros((2, 4))
    state.start(raw, np.ones(2, bool))
    for k in range(1, 5):
        raw[:, 2] = [0.01 * k, -0.02 * k]
        state.decide(raw, np.array([True, k != 3]), np.zeros(2 if k != 3 else 1))
    # row 0 decided at k = 1..4 and keeps the last three; row 1 skipped k = 3
    np.testing.assert_allclose(state.past_errors, [[0.04, 0.03, 0.02], [-0.08, -0.04, -0.02]])
    features = state.features(raw)
    subsampled = ObservationDesign("subsampled", history=30, action_repeat=10)
    expected = subsampled.features(raw, state.commands, state.previous_reference, state.previous_angle)
    np.testing.assert_array_equal(features[:, :9], expected)
    np.testing.assert_allclose(features[:, 9:], state.past_errors / 0.3, rtol=1e-6)
    state.start(raw, np.array([False, True]))
    np.testing.assert_array_equal(state.past_errors[1], 0.0)
    with pytest.raises(ValueError, match="past_errors must be given"):
        design.features(raw, state.commands, state.previous_reference, state.previous_angle)
