from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sbw_gym
from sbw_gym.env import SteerByWireEnv
from sbw_gym.nominal import nominal_model
from sbw_gym.state import OUTCOME, OUTCOME_FIELDS
from sbw_gym.vector_env import SteerByWireVectorEnv


def _policy(obs, layout):
    return np.clip(8.0 * obs[..., layout.index("error")] + 0.3, -1, 1)


@pytest.mark.parametrize("env_id", sbw_gym.ENV_IDS)
def test_vector_env_equals_single_envs_with_the_same_seeds(env_id):
    n, steps, seed = 4, 300, 11
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    layout = nominal_model(vec).layout
    obs, _ = vec.reset(seed=seed)
    vec_obs, vec_rewards = [obs], []
    for _ in range(steps):
        obs, rewards, _, _, _ = vec.step(_policy(obs, layout)[:, None])
        vec_obs.append(obs)
        vec_rewards.append(rewards)
    vec_obs, vec_rewards = np.array(vec_obs), np.array(vec_rewards)
    for i in range(n):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed + i)
        single_obs, single_rewards = [obs], []
        for _ in range(steps):
            obs, reward, _, _, _ = env.step(np.array([_policy(obs, layout)], dtype=np.float32))
            single_obs.append(obs)
            single_rewards.append(reward)
        np.testing.assert_allclose(vec_obs[:, i], np.array(single_obs), rtol=0, atol=1e-6)
        np.testing.assert_allclose(vec_rewards[:, i], single_rewards, rtol=0, atol=1e-9)


def test_next_step_autoreset_and_episode_metrics():
    vec = SteerByWireVectorEnv(num_envs=2, episode_duration=0.01, reference="paper-ramp")
    first, _ = vec.reset(seed=0)
    for _ in range(10):
        obs, rewards, terminated, truncated, infos = vec.step(np.full((2, 1), 0.5))
    assert truncated.all() and not terminated.any()
    assert infos["_episode_metrics"].all()
    assert infos["episode_metrics"]["steps"].tolist() == [10, 10]
    single = SteerByWireEnv(episode_duration=0.01, reference="paper-ramp")
    single.reset(seed=0)
    for _ in range(10):
        *_, info = single.step(np.array([0.5], dtype=np.float32))
    assert infos["episode_metrics"]["mean_abs_error"][0] == pytest.approx(info["episode_metrics"]["mean_abs_error"])
    obs, rewards, terminated, truncated, infos = vec.step(np.full((2, 1), 0.9))  # the action is ignored
    np.testing.assert_array_equal(obs, first)
    assert rewards.tolist() == [0.0, 0.0] and not (terminated | truncated).any()
    assert "episode_metrics" not in infos


def test_make_vec_passes_the_registered_time_limit():
    vec = gym.make_vec("sbw_gym/SteerByWire-v1", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec, SteerByWireVectorEnv) and vec.episode_steps == 5000
    assert vec.observation_space.shape == (3, 204) and vec.action_space.shape == (3, 1)


def test_vector_env_bad_input():
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        SteerByWireVectorEnv(num_envs=0)
    vec = SteerByWireVectorEnv(num_envs=3)
    with pytest.raises(RuntimeError, match="call reset"):
        vec.step(np.zeros((3, 1)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(3, 1\) or \(3,\), got \(2, 1\)"):
        vec.step(np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"sub-env\(s\) \[1\] got \[nan\]"):
        vec.step(np.array([[0.0], [np.nan], [0.0]]))
    with pytest.raises(ValueError, match=r"sub-env\(s\) \[0, 2\] got \[inf, -inf\]"):
        vec.step(np.array([np.inf, 0.0, -np.inf], dtype=np.float32))  # the compiled copy's check
    with pytest.raises(ValueError, match=r"sub-env\(s\) \[2\] got \[nan\]"):
        vec.step([0.0, 0.0, float("nan")])  # numpy's conversion, then its check
    with pytest.raises(ValueError, match="seed must be an int or a list of 3 seeds"):
        vec.reset(seed=[1, 2])


@pytest.mark.parametrize(
    "actions",
    [
        np.array([[0.3], [-0.7]], dtype=np.float32),
        np.array([0.3, -0.7]),
        np.array([[0.3, -0.7]], dtype=np.float32).T,  # not contiguous
        np.array([0.3, -0.7], dtype=np.float16),
        [[0.3], [-0.7]],
    ],
    ids=["float32", "float64", "strided", "float16", "list"],
)
def test_actions_of_every_dtype_step_as_their_float64_values(actions):
    exact = np.asarray(actions, dtype=np.float64).reshape(2, 1)
    taken, reference = SteerByWireVectorEnv(num_envs=2), SteerByWireVectorEnv(num_envs=2)
    taken.reset(seed=3)
    reference.reset(seed=3)
    for _ in range(20):
        got, want = taken.step(actions), reference.step(exact)
        np.testing.assert_array_equal(taken._sim.actions, exact[:, 0])
        for a, b in zip(got[:4], want[:4], strict=True):
            np.testing.assert_array_equal(a, b)


def test_terminated_and_truncated_rows_apart():
    """One row ends beyond the angle limit, the other at the time limit; each is marked as such, alone."""
    vec = SteerByWireVectorEnv(num_envs=2, max_angle=0.01, episode_duration=0.2, reference="paper-ramp")
    vec.reset(seed=0)
    ends = []
    for step in range(1, 201):
        actions = np.array([[1.0 if not ends else 0.0], [0.0]])  # row 0 pushed past the limit once
        _, _, terminated, truncated, infos = vec.step(actions)
        if terminated.any() or truncated.any():
            ends.append((step, terminated.tolist(), truncated.tolist(), infos["_episode_metrics"].tolist()))
            assert abs(infos["angle"][0]) > 0.01 if terminated[0] else True
    assert len(ends) == 2, ends
    (beyond, *first), (last, *second) = ends
    assert beyond < 200 and first == [[True, False], [False, False], [True, False]]
    assert last == 200 and second == [[False, False], [False, True], [False, True]]
    assert infos["episode_metrics"]["steps"][1] == 200


def test_returned_observations_are_not_overwritten_by_later_steps():
    vec = SteerByWireVectorEnv(num_envs=2, reference="paper-ramp")
    first, _ = vec.reset(seed=0)
    kept = first.copy()
    returned = vec.step(np.full((2, 1), 0.5))
    obs, rewards, terminated, truncated, infos = returned
    kept_step = [
        obs.copy(),
        rewards.copy(),
        terminated.copy(),
        truncated.copy(),
        {k: v.copy() for k, v in infos.items()},
    ]
    for _ in range(5):
        vec.step(np.full((2, 1), -0.5))
    np.testing.assert_array_equal(first, kept)
    for now, then in zip(returned[:4], kept_step[:4], strict=True):
        np.testing.assert_array_equal(now, then)
    for key, then in kept_step[4].items():
        np.testing.assert_array_equal(infos[key], then)


@pytest.mark.parametrize("repeats", [1, 7, 10])
def test_step_held_equals_repeated_steps_across_episode_ends(repeats):
    """Holding the actions in one call is stepping them one at a time, stopping where an episode ends."""
    kwargs = {"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.055}  # 55 steps: ends mid-hold
    held = SteerByWireVectorEnv(num_envs=3, **kwargs)
    stepped = SteerByWireVectorEnv(num_envs=3, **kwargs)
    held.reset(seed=2)
    stepped.reset(seed=2)
    rng = np.random.default_rng(3)
    total = 0
    while total < 130:
        actions = rng.uniform(-1, 1, (3, 1))
        trace = np.full((repeats, OUTCOME, 3), np.nan)
        obs, rewards, terminated, truncated, infos, steps = held.step_held(actions, repeats, trace=trace)
        expected = np.zeros(3)
        for k in range(steps):
            obs_s, r, term_s, trunc_s, infos_s = stepped.step(actions)
            expected += r
            # the trace is each step's outcome, the first step of a hold after an episode end (the autoreset) too
            for row, name in enumerate(OUTCOME_FIELDS[:4]):
                np.testing.assert_array_equal(trace[k, row], infos_s[name])
            np.testing.assert_array_equal(trace[k, 4], r)
        total += steps
        assert 1 <= steps <= repeats
        assert steps == repeats or (term_s | trunc_s).any()
        np.testing.assert_array_equal(obs, obs_s)
        np.testing.assert_allclose(rewards, expected, rtol=1e-12)
        np.testing.assert_array_equal(terminated, term_s)
        np.testing.assert_array_equal(truncated, trunc_s)
        assert set(infos) == set(infos_s)
        if "episode_metrics" in infos:
            for name, values in infos["episode_metrics"].items():
                np.testing.assert_array_equal(values, infos_s["episode_metrics"][name])


def test_step_held_rejects_a_bad_repeat_count():
    venv = SteerByWireVectorEnv(num_envs=2)
    venv.reset(seed=0)
    for bad in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="repeats must be an integer >= 1"):
            venv.step_held(np.zeros((2, 1)), bad)
    with pytest.raises(ValueError, match=r"trace must be a float64 array of shape \(3, 7, 2\), got float32 of shape"):
        venv.step_held(np.zeros((2, 1)), 3, trace=np.zeros((3, OUTCOME, 2), np.float32))
    with pytest.raises(ValueError, match=r"trace must be a float64 array of shape \(3, 7, 2\), got list"):
        venv.step_held(np.zeros((2, 1)), 3, trace=[0.0])


def test_a_batch_stepped_on_every_core_is_the_batch_stepped_on_one(monkeypatch):
    import numba

    from sbw_gym import simulator

    if numba.get_num_threads() < 2:
        pytest.skip("one numba thread: nothing runs in parallel")
    kwargs = {"num_envs": 8, "delay": (0.02, 0.15), "delay_jitter": 0.01, "reference": "random"}
    serial = SteerByWireVectorEnv(**kwargs)
    monkeypatch.setattr(simulator, "PARALLEL_ROWS", 4)
    parallel = SteerByWireVectorEnv(**kwargs)
    assert parallel._sim._threads > 1 and serial._sim._threads == 1
    actions = np.random.default_rng(0).uniform(-1, 1, (300, 8, 1))
    a, _ = serial.reset(seed=list(range(8)))
    b, _ = parallel.reset(seed=list(range(8)))
    for action in actions:
        np.testing.assert_array_equal(a, b)
        a, *_ = serial.step(action)
        b, *_ = parallel.step(action)
    np.testing.assert_array_equal(a, b)
