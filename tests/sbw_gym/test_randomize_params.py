"""Per-episode plant randomization (``randomize_params``)."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import sbw_gym  # noqa: F401  (registers the ids)
from sbw_gym.env import SteerByWireEnv
from sbw_gym.params import PRESETS
from sbw_gym.vector_env import SteerByWireVectorEnv

SPREAD = {"mass": (0.75, 1.25), "damping": (0.75, 1.25), "aligning_coefficient": (0.7, 1.3)}
KWARGS = {"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.5}


def _rollout(env: gym.Env, seed: int, actions: np.ndarray) -> tuple[np.ndarray, dict]:
    obs, info = env.reset(seed=seed)
    trace = [obs]
    for a in actions:
        obs, *_ = env.step(np.array([a], dtype=np.float32))
        trace.append(obs)
    return np.array(trace), info


def test_an_episode_runs_the_plant_it_reports():
    """The randomized episode equals an episode of a fixed env built on the drawn parameters."""
    actions = np.random.default_rng(0).uniform(-0.7, 0.7, 500)
    randomized = SteerByWireEnv(randomize_params=SPREAD, **KWARGS)
    for seed in (1, 2, 3):
        trace, info = _rollout(randomized, seed, actions)
        drawn = info["params"]
        fixed = SteerByWireEnv(params=drawn, **KWARGS)
        expected, _ = _rollout(fixed, seed, actions)
        np.testing.assert_array_equal(trace, expected)
        # the drawn plant differs from the preset only in the named fields, within their ranges
        for field in dataclasses.fields(drawn):
            factor = getattr(drawn, field.name) / getattr(PRESETS["sim"], field.name) if getattr(
                PRESETS["sim"], field.name) else 1.0  # fmt: skip
            low, high = SPREAD.get(field.name, (1.0, 1.0))
            assert low <= factor <= high, field.name


def test_the_drawn_plant_changes_the_trajectory_but_not_the_other_draws():
    """Same seed: same delay and reference as without randomization, a different plant."""
    actions = np.full(300, 0.3)
    plain = SteerByWireEnv(**KWARGS)
    randomized = SteerByWireEnv(randomize_params=SPREAD, **KWARGS)
    a, _ = _rollout(plain, 4, actions)
    b, info = _rollout(randomized, 4, actions)
    np.testing.assert_array_equal(a[:, 0], b[:, 0])  # the reference
    assert info["params"] != PRESETS["sim"]
    assert np.abs(a[:, 1] - b[:, 1]).max() > 1e-3  # the angle


def test_factors_cover_their_ranges_and_the_nominal_model_stays():
    venv = SteerByWireVectorEnv(num_envs=256, randomize_params=SPREAD, **KWARGS)
    venv.reset(seed=0)
    masses = np.array([p.mass for p in venv.plant_params]) / PRESETS["sim"].mass
    assert 0.75 <= masses.min() < 0.78 and 1.22 < masses.max() <= 1.25
    assert abs(masses.mean() - 1.0) < 0.03  # uniform: mean 1, sd 0.144/sqrt(256)
    assert venv.nominal_model.params == PRESETS["sim"]


@pytest.mark.parametrize("num_envs", [1, 5])
def test_vector_env_rows_equal_single_envs(num_envs):
    actions = np.random.default_rng(1).uniform(-0.5, 0.5, (200, num_envs, 1)).astype(np.float32)
    venv = SteerByWireVectorEnv(num_envs=num_envs, randomize_params=SPREAD, **KWARGS)
    obs, _ = venv.reset(seed=10)
    batch = [obs]
    for a in actions:
        obs, *_ = venv.step(a)
        batch.append(obs)
    for i in range(num_envs):
        single, info = _rollout(SteerByWireEnv(randomize_params=SPREAD, **KWARGS), 10 + i, actions[:, i, 0])
        np.testing.assert_array_equal(np.array(batch)[:, i], single)
        assert info["params"] == venv.plant_params[i]


def test_registered_robustness_id_draws_a_new_plant_every_episode():
    env = gym.make("sbw_gym/SteerByWireRandomPlant-v1")
    masses = {env.reset(seed=s)[1]["params"].mass for s in range(5)}
    assert len(masses) == 5
    assert env.unwrapped.nominal_model.params == PRESETS["sim"]
