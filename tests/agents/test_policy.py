from __future__ import annotations

import numpy as np
import pytest

from agents.policy import AgentPolicy
from sbw_gym.evaluation import evaluate
from sbw_gym.features import HistoryFeatures
from sbw_gym.vector_env import SteerByWireVectorEnv

KWARGS = {"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.2}


class CountingNetwork:
    """A stand-in network: returns its call count (scaled) and records the batches it saw."""

    def __init__(self) -> None:
        self.calls = 0
        self.batches: list[int] = []

    def predict(self, features, deterministic=True):
        self.calls += 1
        self.batches.append(len(features))
        return np.full((len(features), 1), 0.1 * self.calls), None


def test_holds_each_decision_for_action_repeat_steps_per_episode():
    network = CountingNetwork()
    policy = AgentPolicy(network, HistoryFeatures(decision_period=10))
    obs = np.zeros((2, 204))
    actions = [policy.predict(obs, episode_start=np.array([k == 0, k in (0, 4)]))[0] for k in range(12)]
    actions = np.array(actions)[:, :, 0]
    # env 0 decides at steps 0 and 10; env 1 restarts its clock at step 4, deciding at 0, 4
    assert network.batches == [2, 1, 1]
    np.testing.assert_allclose(actions[:4, 0], 0.1)
    np.testing.assert_allclose(actions[4:10, 0], 0.1)
    np.testing.assert_allclose(actions[10:, 0], 0.3)
    np.testing.assert_allclose(actions[4:, 1], 0.2)


def test_single_observation_gives_a_single_action():
    policy = AgentPolicy(CountingNetwork(), HistoryFeatures())
    action, state = policy.predict(np.zeros(204))
    assert action.shape == (1,) and state is None


def test_residual_agent_with_a_zero_network_is_its_base_controller():
    pytest.importorskip("baselines")
    import gymnasium as gym

    from baselines import make_policy

    class Zero:
        def predict(self, features, deterministic=True):
            return np.zeros((len(features), 1)), None

    design_env = gym.make_vec("sbw_gym/SteerByWireRandom-v1", num_envs=1, vectorization_mode="vector_entry_point")
    policy = AgentPolicy(Zero(), HistoryFeatures(), env=design_env, base="baselines.factories:imc_allpole")
    seeds = (3, 4, 5)
    imc = evaluate(make_policy("imc-allpole", design_env), seeds=seeds, env_kwargs=KWARGS)
    agent = evaluate(policy, seeds=seeds, env_kwargs=KWARGS)
    for a, b in zip(agent, imc, strict=True):
        assert a.metrics == b.metrics


def test_bad_observation_shape_is_refused():
    policy = AgentPolicy(CountingNetwork(), HistoryFeatures())
    with pytest.raises(ValueError, match="observation must have shape"):
        policy.predict(np.zeros((1, 2, 3)))


@pytest.mark.parametrize("name", ["ppo-plain", "sac-residual"])
def test_deterministic_actions_are_sb3_predict_bit_for_bit(name):
    from agents.policy import deterministic_actions
    from agents.registry import MODELS_DIR, load_network, read_metadata

    network = load_network(read_metadata(name)["algo"], MODELS_DIR / name / "model.zip")
    features = np.random.default_rng(0).normal(size=(64, network.observation_space.shape[0])).astype(np.float32)
    features[:8] *= 100.0  # far outside the training data: the clipping / squashing matters
    expected, _ = network.predict(features, deterministic=True)
    np.testing.assert_array_equal(deterministic_actions(network, features), expected)


def test_recurrent_actions_are_sb3_predict_bit_for_bit():
    from agents.policy import recurrent_actions
    from agents.registry import MODELS_DIR, load_network

    network = load_network("recurrentppo", MODELS_DIR / "ppo-lstm-residual-all" / "model.zip")
    rng = np.random.default_rng(0)
    features = rng.normal(size=(16, network.observation_space.shape[0])).astype(np.float32)
    features[:4] *= 100.0  # far outside the training data: the clipping matters
    layers, _, hidden = network.lstm_hidden_state_shape
    states = tuple(rng.normal(size=(layers, 16, hidden)).astype(np.float32) for _ in range(2))
    for starts in (np.zeros(16, dtype=bool), np.arange(16) % 3 == 0):  # the LSTM's two paths: no restart, some
        expected, expected_states = network.predict(features, state=states, episode_start=starts, deterministic=True)
        actions, next_states = recurrent_actions(network, features, states, starts)
        np.testing.assert_array_equal(actions, expected)
        for a, b in zip(next_states, expected_states, strict=True):
            np.testing.assert_array_equal(a, b)
        assert np.abs(actions).max() > 0 and not np.array_equal(next_states[0], states[0])


def test_an_agent_scored_in_a_batch_scores_as_alone_within_a_stated_tolerance():
    """A network's batched matrix products differ from a batch of one in the last bits, and the bench plant's
    oscillation under the shipped agent grows that into a visibly shifted trajectory; the paper's errors stay
    within a relative 1e-4 (measured: 3e-6)."""
    from leaderboard.jobs import policy_for
    from leaderboard.policies import scenario_env_kwargs
    from leaderboard.suite import DEFAULT_SUITE

    entry = "agent:ppo-residual-all"
    scenario = next(s for s in DEFAULT_SUITE.scenarios if s.name == "bench/bench-sine/45ms")
    env = SteerByWireVectorEnv(num_envs=len(scenario.seeds), **scenario_env_kwargs(entry, scenario))
    batched = evaluate(policy_for(entry, env), env=env, seeds=scenario.seeds)
    for result in batched:
        single = SteerByWireVectorEnv(num_envs=1, **scenario_env_kwargs(entry, scenario))
        (alone,) = evaluate(policy_for(entry, single), env=single, seeds=(result.seed,))
        assert alone.metrics.steps == result.metrics.steps
        for name in ("mean_abs_error", "max_abs_error", "rms_error"):
            assert getattr(result.metrics, name) == pytest.approx(getattr(alone.metrics, name), rel=1e-4), name
