"""The delay line: fixed, random per episode, and jittered commands, against reconstructions."""

from __future__ import annotations

import numpy as np
import pytest

from sbw_gym.delay import DelayModel
from sbw_gym.env import SteerByWireEnv
from tests.sbw_gym.conftest import rollout


def _applied_by_reconstruction(infos, values, period=1e-3):
    """The current the plant applies from t_k on: the newest command issued before t_k that has arrived."""
    arrivals = np.array([j * period + infos[j + 1]["delay"] for j in range(len(values))])
    expected = []
    for k in range(len(infos)):
        arrived = np.flatnonzero(arrivals[:k] <= k * period + 1e-12)
        expected.append(values[arrived.max()] if arrived.size else 0.0)
    return np.array(expected)


@pytest.mark.parametrize("delay, jitter", [(0.09, 0.0), (0.0455, 0.0), (0.06, 0.03), (0.02, 0.02)])
def test_the_plant_applies_the_newest_command_that_has_arrived(delay, jitter):
    env = SteerByWireEnv(delay=delay, delay_jitter=jitter, friction=False, reference=lambda t: 0 * t)
    actions = np.linspace(0.01, 0.6, 400).astype(np.float32)
    _, _, infos = rollout(env, actions, seed=5)
    values = actions.astype(float) * 60.0
    applied = np.array([i["current"] for i in infos])
    assert applied == pytest.approx(_applied_by_reconstruction(infos, values), abs=1e-9)
    # increasing commands: never an older (smaller) one after a newer
    assert np.all(np.diff(applied) >= 0)
    delays = np.array([i["delay"] for i in infos[1:]])
    if jitter:
        assert delays.min() >= max(0.0, delay - jitter) - 1e-12 and delays.max() <= delay + jitter + 1e-12
        assert np.unique(np.round(delays, 6)).size > 50
    else:
        assert np.all(np.abs(delays - delay) < 1e-12)


def test_jitter_lets_commands_overtake_and_drops_the_older_ones():
    env = SteerByWireEnv(delay=0.05, delay_jitter=0.04, reference=lambda t: 0 * t)
    actions = np.linspace(0.01, 0.6, 1000).astype(np.float32)
    _, _, infos = rollout(env, actions, seed=1)
    applied = {round(i["current"], 9) for i in infos}
    commanded = {round(float(a) * 60.0, 9) for a in actions}
    assert applied <= commanded | {0.0}
    assert len(commanded - applied) > 100  # overtaken commands were never applied


def test_random_delay_is_drawn_per_episode_from_the_env_generator():
    env = SteerByWireEnv(delay=(0.02, 0.15))
    delays = [env.reset(seed=s)[1]["delay"] for s in range(100)]
    assert min(delays) >= 0.02 and max(delays) <= 0.15
    assert np.std(delays) > 0.03
    assert env.reset(seed=3)[1]["delay"] == delays[3]
    # a new episode without a seed draws a new delay from the same generator
    env.reset(seed=0)
    assert env.reset()[1]["delay"] != delays[0] or env.reset()[1]["delay"] != delays[0]


def test_delay_model_validation_names_the_argument():
    with pytest.raises(ValueError, match=r"delay must satisfy 0 <= low <= high"):
        DelayModel.from_arguments((0.15, 0.02))
    with pytest.raises(ValueError, match=r"delay must satisfy 0 <= low <= high"):
        DelayModel.from_arguments(-0.01)
    with pytest.raises(TypeError, match="delay must be a number of seconds or a"):
        DelayModel.from_arguments("90ms")
    with pytest.raises(ValueError, match="delay_jitter must be a finite number >= 0"):
        DelayModel.from_arguments(0.09, -0.01)
    model = DelayModel.from_arguments((0.02, 0.15), 0.01)
    assert model.max_delay == pytest.approx(0.16) and model.nominal == pytest.approx(0.085)
