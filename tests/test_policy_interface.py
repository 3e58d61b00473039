"""One policy interface: every kind of policy the project hands out acts the same in the plain loop and in SB3's
evaluate_policy (ensembles were retired: no shipped model was one)."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest

import agents
from baselines import POLICIES, PRIVILEGED, env_arguments, make_policy
from sbw_gym.wrapped_policy import WrappedPolicy

ENV_ID = "sbw_gym/SteerByWireRandom-v1"
SHORT = {"episode_duration": 0.4}


class Linear:
    def predict(self, features, state=None, episode_start=None, deterministic=True):
        return np.tanh(np.asarray(features, np.float64).sum(axis=1, keepdims=True) * 0.1), None


KINDS = {
    **{name: (lambda env, name=name: make_policy(name, env)) for name in POLICIES if name not in PRIVILEGED},
    "lqr-delay-oracle": lambda env: make_policy("lqr-delay-oracle", env),
    "agent-plain": lambda env: agents.load("ppo-plain", env),
    "agent-residual": lambda env: agents.load("ppo-residual-lqr", env),
    "agent-sac": lambda env: agents.load("sac-residual", env),
    "wrapped": lambda env: WrappedPolicy(Linear(), env=env, residual="baselines.factories:imc_allpole"),
}


def _plain_loop(policy, env, seed):
    """Two episodes: reset the env (seeded once) and the policy, then predict(obs) at every step."""
    returns = []
    for episode in range(2):
        obs, _ = env.reset(seed=seed if episode == 0 else None)
        policy.reset()
        total, done = 0.0, False
        while not done:
            action, _ = policy.predict(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return returns


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_policy_acts_the_same_in_the_plain_loop_and_in_evaluate_policy(kind):
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    kwargs = {**SHORT, **(env_arguments(kind) if kind in POLICIES else {})}
    env = gym.make(ENV_ID, **kwargs)
    policy = KINDS[kind](env)
    parameters = list(inspect.signature(policy.predict).parameters)
    assert parameters == ["observation", "state", "episode_start", "deterministic"]
    assert callable(policy.reset)
    loop = _plain_loop(policy, env, seed=11)
    vec = DummyVecEnv([lambda: Monitor(gym.make(ENV_ID, **kwargs))])
    vec.seed(11)
    rewards, _ = evaluate_policy(policy, vec, n_eval_episodes=2, return_episode_rewards=True, warn=False)
    assert rewards == pytest.approx(loop, rel=1e-6)
