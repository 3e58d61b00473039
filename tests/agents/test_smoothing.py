from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

from agents.policy import AgentPolicy
from agents.smoothing import CorrectionFilter
from sbw_gym.features import HistoryFeatures

DT = 0.01  # a decision every 10 ms


def test_a_constant_decision_is_approached_as_a_first_order_lag_from_zero():
    state = CorrectionFilter(time_constant=0.05).state(2, DT)
    due = np.ones(2, dtype=bool)
    w = DT / (0.05 + DT)
    for n in range(1, 30):
        decisions = np.array([0.6, -0.3])
        state.smooth(due, decisions)
        np.testing.assert_allclose(decisions, np.array([0.6, -0.3]) * (1 - (1 - w) ** n), rtol=1e-12)


def test_an_alternating_decision_is_damped_to_its_steady_amplitude():
    state = CorrectionFilter(time_constant=0.05).state(1, DT)
    w = DT / (0.05 + DT)
    out = []
    for k in range(400):
        decisions = np.array([(-1.0) ** k])
        state.smooth(np.ones(1, dtype=bool), decisions)
        out.append(decisions[0])
    # x_k = (1 - w) x_{k-1} + w (-1)^k settles to +-w / (2 - w): a sixth of the swing here.
    np.testing.assert_allclose(np.abs(out[-10:]), w / (2 - w), rtol=1e-9)


def test_rows_restart_with_their_episode_and_rows_not_due_keep_their_value():
    state = CorrectionFilter(time_constant=0.02).state(3, DT)
    decisions = np.ones(3)
    state.smooth(np.ones(3, dtype=bool), decisions)
    first = decisions.copy()
    state.start(np.array([True, False, False]))
    decisions = np.ones(3)
    state.smooth(np.array([True, True, False]), decisions)
    np.testing.assert_allclose(decisions[0], first[0])  # restarted from 0: its first value again
    assert decisions[1] > first[1]  # moved on toward 1
    assert decisions[2] == 1.0  # not due: left as the caller held it
    np.testing.assert_allclose(state.value[2], first[2])


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"time_constant": 0.0}, "correction_filter time_constant must be a finite number > 0 s, got 0.0"),
        ({"time_constant": float("nan")}, "correction_filter time_constant must be a finite number > 0 s, got nan"),
        ({"time_constant": True}, "correction_filter time_constant must be a finite number > 0 s, got True"),
        ({"tau": 0.05}, "correction_filter must have exactly the keys ['time_constant'], got ['tau']"),
        ({}, "correction_filter must have exactly the keys ['time_constant'], got []"),
        (0.05, "correction_filter must be a mapping of ['time_constant'], got 0.05"),
    ],
)
def test_bad_settings_name_the_key_and_the_range(settings, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        CorrectionFilter.from_dict(settings)


class Sequence:
    """A stand-in network whose n-th call decides ``values[n]`` in every row."""

    def __init__(self, values) -> None:
        self.values, self.calls = list(values), 0

    def predict(self, features, deterministic=True):
        value = self.values[self.calls]
        self.calls += 1
        return np.full((len(features), 1), value), None


def test_a_filtered_agent_commands_what_an_unfiltered_one_deciding_the_filtered_values_commands():
    env = gym.make("sbw_gym/SteerByWireRandom-v1")
    lag = CorrectionFilter(time_constant=0.03)
    w = DT / (0.03 + DT)
    decided = [0.8, -0.5, 0.9, 0.9, -1.0, 0.2, 0.0, 0.7]
    filtered, value = [], 0.0
    for d in decided:
        value += w * (d - value)
        filtered.append(value)
    base = "baselines.factories:lqr"
    commands = {}
    for label, network, smoothing in (("filter", decided, lag), ("by hand", filtered, None)):
        policy = AgentPolicy(Sequence(network), HistoryFeatures(), env=env, base=base, correction_filter=smoothing)
        obs, _ = env.reset(seed=4)
        out = []
        for _ in range(10 * len(decided)):
            action = policy.predict(obs[None])[0].reshape(env.action_space.shape)
            obs, *_ = env.step(action)
            out.append(float(action[0]))
        commands[label] = np.array(out)
    np.testing.assert_allclose(commands["filter"], commands["by hand"], rtol=0, atol=1e-12)


def test_only_a_residual_agent_with_one_command_per_step_has_a_filter():
    message = "correction_filter: 'agent' must be a residual agent that sends one command per step to have one"
    with pytest.raises(ValueError, match=re.escape(message)):
        AgentPolicy(Sequence([0.0]), HistoryFeatures(), correction_filter=CorrectionFilter(0.05))
    with pytest.raises(ValueError, match=re.escape("correction_filter must be a CorrectionFilter or None, got 0.05")):
        AgentPolicy(Sequence([0.0]), HistoryFeatures(), correction_filter=0.05)


def test_a_bad_filter_block_in_a_model_folder_names_its_file(tmp_path):
    import json
    import shutil

    import agents
    from agents.registry import MODELS_DIR

    folder = tmp_path / "model"
    shutil.copytree(MODELS_DIR / "ppo-residual-lqr", folder)
    meta = json.loads((folder / "metadata.json").read_text())
    meta["agent"]["correction_filter"] = {"tau": 1}
    (folder / "metadata.json").write_text(json.dumps(meta))
    message = f"{folder / 'metadata.json'}: correction_filter must have exactly the keys ['time_constant'], got ['tau']"
    with pytest.raises(ValueError, match=re.escape(message)):
        agents.load(str(folder), gym.make("sbw_gym/SteerByWireRandom-v1"))
