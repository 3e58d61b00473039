"""A residual agent's base controller: a baselines policy by name, built through the one residual path."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agents.residual import base_controller
from baselines import make_policy


@pytest.mark.parametrize("base", ["lqr", "baselines.factories:lqr"])
def test_a_base_by_name_or_entry_is_the_baselines_policy(base):
    env = gym.make_vec("sbw_gym/SteerByWireBench-v1", num_envs=2, vectorization_mode="vector_entry_point")
    built, expected = base_controller(env, base), make_policy("lqr", env)
    assert type(built) is type(expected) and built.name == expected.name == "lqr"
    assert built.design == expected.design and built.q_angle == expected.q_angle
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(built.predict(obs)[0], expected.predict(obs)[0])


def test_a_bad_base_names_the_argument_and_the_accepted_values():
    env = gym.make_vec("sbw_gym/SteerByWire-v1", num_envs=1, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=r"base must be one of the baselines policies \[.*'lqr'.*\] or a 'module:"):
        base_controller(env, "mpc")
    with pytest.raises(ValueError, match=r"base: cannot import module 'nowhere'"):
        base_controller(env, "nowhere:factory")
