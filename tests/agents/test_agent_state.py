"""The agent's command record: the doubled ring, written a hold at a time."""

from __future__ import annotations

import numpy as np
import pytest

from agents.agent_state import AgentState
from agents.observation import ObservationDesign


@pytest.mark.parametrize(("history", "repeat"), [(150, 10), (20, 7), (5, 1)])
def test_recording_holds_keeps_the_newest_commands_first(history, repeat):
    """Holds of any length (also longer than the history) leave the newest commands first, as step by step."""
    state = AgentState(ObservationDesign("full", history=history, action_repeat=repeat), 3)
    sent_all = np.zeros((0, 3))
    rng = np.random.default_rng(0)
    for _ in range(200):
        steps = int(rng.integers(1, 2 * history + 3))
        if rng.random() < 0.5:
            state.held[:] = rng.normal(size=3)
            state.record_held(steps)
            sent = np.tile(state.held, (steps, 1))
        else:
            sent = rng.normal(size=(steps, 3))
            state.record(sent)
        sent_all = np.vstack([sent_all, sent])[-history:]
        newest_first = sent_all[::-1].T
        np.testing.assert_array_equal(state.commands[:, : newest_first.shape[1]], newest_first)
    assert state.clock[0] == state.clock[2] > 200
