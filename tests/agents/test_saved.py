"""A user's saved SB3 file as a policy on the raw env: raw, with recorded wrappers, refused or damaged."""

from __future__ import annotations

import shutil

import gymnasium as gym
import numpy as np
import pytest

from agents.registry import ModelFileError
from agents.saved import RECORD, load_saved, read_record, record_wrappers

ENV_ID = "sbw_gym/SteerByWireRandom-v1"
WRAPPERS = {"decision_period": 10, "history": 150, "residual": "baselines.factories:lqr", "residual_scale": 0.2}


def _train(env: gym.Env, path, steps: int) -> None:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
                policy_kwargs={"net_arch": [8]})  # fmt: skip
    model.learn(steps)
    model.save(path)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A plain PPO trained on gym.make(id) and one trained behind wrap(...), a couple of rollouts each."""
    from sbw_gym.wrappers import wrap

    root = tmp_path_factory.mktemp("saved")
    _train(gym.make(ENV_ID, episode_duration=0.2), root / "raw.zip", 128)
    _train(wrap(gym.make(ENV_ID, episode_duration=0.2), **WRAPPERS), root / "wrapped.zip", 64)
    return root


def _vector_env(num_envs: int = 3) -> object:
    return gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point")


def test_a_zip_without_a_record_acts_on_the_raw_env_as_sb3_predicts(saved):
    from stable_baselines3 import PPO

    env = _vector_env()
    policy = load_saved(saved / "raw.zip", env)
    model = PPO.load(saved / "raw.zip", device="cpu")
    obs, _ = env.reset(seed=0)
    for step in range(20):
        actions, _ = policy.predict(obs, episode_start=np.full(3, step == 0))
        np.testing.assert_array_equal(actions, model.predict(obs, deterministic=True)[0])
        obs, *_ = env.step(actions)
    single, _ = policy.predict(obs[0])
    np.testing.assert_array_equal(single, model.predict(obs[0], deterministic=True)[0])


def test_a_zip_trained_behind_wrappers_without_a_record_is_refused_with_both_shapes(saved):
    shapes = r"wrapped.zip takes observations of shape \(21,\), but the env's raw .*\(204,\)"
    with pytest.raises(ValueError, match=shapes):
        load_saved(saved / "wrapped.zip", _vector_env())


def test_recorded_wrappers_make_the_policy_the_wrapped_policy_of_the_same_model(saved, tmp_path):
    from stable_baselines3 import PPO

    from sbw_gym.wrapped_policy import WrappedPolicy

    path = tmp_path / "mine.zip"
    shutil.copy(saved / "wrapped.zip", path)
    record_wrappers(path, "ppo", **WRAPPERS)
    assert read_record(path)["agent"]["base"] == WRAPPERS["residual"]
    assert read_record(saved / "wrapped.zip") is None
    env = _vector_env()
    ours = load_saved(path, env)
    theirs = WrappedPolicy(PPO.load(path, device="cpu"), env=env, **WRAPPERS)  # SB3 still loads the recorded file
    obs, _ = env.reset(seed=1)
    for step in range(30):
        start = np.full(3, step == 0)
        actions, _ = ours.predict(obs, episode_start=start)
        np.testing.assert_allclose(actions, theirs.predict(obs, episode_start=start)[0], rtol=0, atol=1e-6)
        obs, *_ = env.step(actions)


def test_a_recorded_residual_needs_its_env(saved, tmp_path):
    path = tmp_path / "mine.zip"
    shutil.copy(saved / "wrapped.zip", path)
    record_wrappers(path, "ppo", **WRAPPERS)
    with pytest.raises(ValueError, match="env: 'mine' is a residual agent"):
        load_saved(path, None)


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("missing", "is missing"),
        ("empty", "is corrupt"),
        ("truncated", "is corrupt"),
        ("garbage", "is corrupt"),
        ("not a zip suffix", "is not an SB3 model"),
    ],
)
def test_a_damaged_file_is_a_model_file_error_naming_it(saved, tmp_path, damage, message):
    path = tmp_path / ("mine.pt" if damage == "not a zip suffix" else "mine.zip")
    data = (saved / "raw.zip").read_bytes()
    contents = {"empty": b"", "truncated": data[: len(data) // 2], "garbage": b"\x00not a model" * 10}
    if damage != "missing":
        path.write_bytes(contents.get(damage, data))
    with pytest.raises(ModelFileError, match=f"{path}.* {message}"):
        load_saved(path, _vector_env())


def test_a_zip_with_its_data_entry_removed_is_a_model_file_error(saved, tmp_path):
    import zipfile

    path = tmp_path / "mine.zip"
    with zipfile.ZipFile(saved / "raw.zip") as source, zipfile.ZipFile(path, "w") as target:
        for item in source.infolist():
            if item.filename != "data":
                target.writestr(item, source.read(item.filename))
        target.writestr(RECORD, "{not json")
    with pytest.raises(ModelFileError, match=f"{path}.* corrupt"):
        load_saved(path, _vector_env())


def test_a_folder_that_is_no_model_is_named(tmp_path):
    with pytest.raises(ModelFileError, match=f"model folder {tmp_path} holds neither"):
        load_saved(tmp_path, _vector_env())
