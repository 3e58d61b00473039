"""The wrappers around gym.make, and the batched policy that does what they do on raw observations."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

from sbw_gym.evaluation import evaluate
from sbw_gym.features import HistoryFeatures
from sbw_gym.registration import ENV_IDS
from sbw_gym.vector_env import SteerByWireVectorEnv
from sbw_gym.wrapped_policy import WrappedPolicy
from sbw_gym.wrappers import DecisionPeriod, HistoryObservation, ResidualAction, wrap

SHORT = {"episode_duration": 0.3}


class Linear:
    """A stand-in network: a fixed linear map of the features, squashed to [-1, 1]."""

    def __init__(self, size: int, seed: int = 0) -> None:
        self.w = np.random.default_rng(seed).normal(0.0, 0.3, size)

    def predict(self, features, state=None, episode_start=None, deterministic=True):
        return np.tanh(np.asarray(features, np.float64) @ self.w)[:, None], None


def test_decision_period_sums_the_rewards_of_the_held_steps():
    raw = gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT)
    held = DecisionPeriod(gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT), steps=10)
    raw.reset(seed=2)
    held.reset(seed=2)
    for action in (0.3, -0.2, 0.9):
        a = np.array([action], np.float32)
        expected = sum(raw.step(a)[1] for _ in range(10))
        obs, reward, *_, info = held.step(a)
        assert reward == pytest.approx(expected, rel=1e-12) and info["control_steps"] == 10
    np.testing.assert_array_equal(obs[4:14], np.float32(0.9))


def test_decision_period_stops_where_the_episode_ends():
    env = DecisionPeriod(gym.make("sbw_gym/SteerByWire-v1", episode_duration=0.025, max_episode_steps=25), steps=10)
    env.reset(seed=0)
    steps = [env.step(np.zeros(1, np.float32))[-1]["control_steps"] for _ in range(3)]
    assert steps == [10, 10, 5]


def test_history_features_are_the_documented_summary():
    features = HistoryFeatures(history=20, decision_period=10)
    obs = np.zeros((1, 204), np.float32)
    obs[0, :4] = [0.3, 0.15, 0.15, 3.0]
    obs[0, 4:14], obs[0, 14:24] = 0.5, -1.0
    out = features(obs, np.array([0.2]), np.array([0.05]))[0]
    period = 10 * 1e-3
    expected = [1.0, 0.5, 0.5, 1.0, 0.1 / period / 3.0, 0.1 / period / 3.0, 0.5, -1.0]
    np.testing.assert_allclose(out, expected, rtol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"decision_period": 0}, r"decision_period must be an integer >= 1, got 0"),
        ({"history": 25, "decision_period": 10}, r"history must be a multiple of decision_period"),
        ({"history": 250, "decision_period": 10}, r"history must be at most the env's history_length \(200"),
    ],
)
def test_bad_wrapper_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        wrap(gym.make("sbw_gym/SteerByWire-v1"), **kwargs)


def test_bad_residual_arguments_are_named():
    env = gym.make("sbw_gym/SteerByWire-v1")
    with pytest.raises(ValueError, match=r"residual: entry 'lqr' is not of the form package.module:attribute"):
        ResidualAction(env, "lqr")
    with pytest.raises(ValueError, match=r"residual: cannot import module 'nowhere'"):
        ResidualAction(env, "nowhere:lqr")
    with pytest.raises(ValueError, match=r"residual_scale must be a number in \(0, 1\], got 1.5"):
        ResidualAction(env, "baselines.factories:lqr", scale=1.5)


def test_the_wrapped_env_passes_the_checkers():
    env = wrap(gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT), residual="baselines.factories:lqr")
    check_env(env)
    assert isinstance(env, HistoryObservation) and env.observation_space.shape == (21,)


@pytest.mark.parametrize("residual", [None, "baselines.factories:lqr", "baselines.factories:imc_allpole"])
def test_the_wrapped_policy_acts_as_the_wrappers_do_bit_for_bit(residual):
    """One episode through wrap(gym.make(id)) and through WrappedPolicy on the raw vector env: the same metrics."""
    env_id = "sbw_gym/SteerByWireRandom-v1"
    env = wrap(gym.make(env_id, **SHORT), residual=residual)
    model = Linear(env.observation_space.shape[0])
    obs, _ = env.reset(seed=3)
    done = False
    while not done:
        action, _ = model.predict(obs[None, :])
        obs, _, terminated, truncated, info = env.step(action[0])
        done = terminated or truncated
    venv = SteerByWireVectorEnv(num_envs=1, **{**gym.spec(env_id).kwargs, **SHORT})
    scored = evaluate(WrappedPolicy(model, env=venv, residual=residual), env=venv, seeds=[3])[0]
    assert scored.metrics._asdict() == info["episode_metrics"]


@pytest.mark.parametrize("residual", [None, "baselines.factories:imc_allpole", "baselines.factories:lqr"])
def test_a_hold_in_one_call_gives_what_predict_gives_at_every_step(residual):
    """Plain and on the IMC's linear law the hold runs in the kernel; on the LQR (no linear law) it declines."""
    kwargs = {**gym.spec("sbw_gym/SteerByWireRandom-v1").kwargs, **SHORT}
    runs = []
    for use_hold in (False, True):
        venv = SteerByWireVectorEnv(num_envs=3, **kwargs)
        policy = WrappedPolicy(Linear(21), env=venv, residual=residual)
        obs, _ = venv.reset(seed=[5, 6, 7])
        starts = np.ones(3, bool)
        angles = []
        for _ in range(30):
            hold = policy.hold(obs, starts) if use_hold else None
            if hold is None:
                sent = []
                for _ in range(10):
                    action, _ = policy.predict(obs, episode_start=starts)
                    obs, _, _, _, info = venv.step(action)
                    starts = np.zeros(3, bool)
                    sent.append(action[:, 0])
            else:
                buffer = np.zeros((hold.steps, 3))
                if hold.feedback is None:
                    obs, _, _, _, info, taken = venv.step_held(hold.actions, hold.steps)
                else:
                    obs, _, _, _, info, taken = venv.step_held(hold.actions, hold.steps, hold.feedback, buffer)
                policy.held(buffer[:taken])
                starts = np.zeros(3, bool)
            angles.append(info["angle"].copy())
        runs.append(np.array(angles))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_reset_starts_every_row_afresh():
    venv = SteerByWireVectorEnv(num_envs=2, **SHORT)
    policy = WrappedPolicy(Linear(21), env=venv)
    obs, _ = venv.reset(seed=0)
    first = [policy.predict(obs)[0] for _ in range(3)]
    policy.reset()
    again = [policy.predict(obs)[0] for _ in range(3)]
    np.testing.assert_array_equal(first, again)


def test_plain_sb3_trained_through_gym_make_acts_on_every_registered_id():
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    torch.set_num_threads(1)
    raw = PPO("MlpPolicy", gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT), n_steps=64, batch_size=64, seed=0)
    raw.learn(128)
    wrapped = PPO("MlpPolicy", wrap(gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT)), n_steps=64, batch_size=64)
    wrapped.learn(128)
    for env_id in ENV_IDS:
        reward, _ = evaluate_policy(raw, Monitor(gym.make(env_id, **SHORT)), n_eval_episodes=1)
        assert np.isfinite(reward)
        reward, _ = evaluate_policy(wrapped, Monitor(wrap(gym.make(env_id, **SHORT))), n_eval_episodes=1)
        assert np.isfinite(reward)
