from __future__ import annotations

import numpy as np
import pytest

from sbw_gym.env import SteerByWireEnv


def rollout(env, actions, seed=0, options=None):
    """Step ``env`` through ``actions``; return (observations, rewards, infos)."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(np.array([a], dtype=np.float32))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(observations), np.array(rewards), infos


@pytest.fixture
def quiet_env():
    """A factory for envs tracking a zero reference."""

    def make(**kwargs):
        kwargs.setdefault("reference", lambda t: 0.0 * t)
        return SteerByWireEnv(**kwargs)

    return make
