"""``sbw-train --init``: a run that goes on from a trained model's network and normalization."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
import torch

from agents.registry import ModelFileError
from agents.train import main
from agents.warm_start import check_compatible, load_normalization, load_weights
from tests.agents.conftest import write_yaml


def train(tmp_path, name, yaml, *extra):
    out = tmp_path / name
    args = ["--algo", "ppo", "--hyperparams", str(yaml), "--out", str(out), "--log-dir", str(tmp_path / f"{name}-logs")]
    assert main([*args, "--eval-freq", "10000", "--eval-episodes", "2", "--no-progress-bar", *extra]) == 0
    return out


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("warm-start")
    return tmp_path, train(tmp_path, "first", write_yaml(tmp_path, -1.0))


def fresh_model(net_arch=(16,)):
    from stable_baselines3 import PPO

    from agents.train import build_env
    from sbw_gym.features import HistoryFeatures

    env = build_env("sbw_gym/SteerByWireRandom-v1", 4, HistoryFeatures(), {"episode_duration": 0.2})
    kwargs = {"net_arch": list(net_arch), "log_std_init": -3.0}
    return PPO("MlpPolicy", env, policy_kwargs=kwargs, seed=5, device="cpu")


def test_the_weights_carry_over_but_the_exploration_noise_starts_afresh(trained):
    from stable_baselines3 import PPO

    _, first = trained
    saved = PPO.load(first / "model.zip", device="cpu").policy.state_dict()
    fresh = fresh_model()
    load_weights(fresh, first, "ppo", -3.0)
    loaded = fresh.policy.state_dict()
    assert set(loaded) == set(saved)
    for key, value in saved.items():
        if key == "log_std":
            assert torch.all(loaded[key] == -3.0) and not torch.equal(loaded[key], value)
        else:
            assert torch.equal(loaded[key], value), key
    load_weights(fresh, first, "ppo", None)  # None keeps the trained log std too
    assert torch.equal(fresh.policy.state_dict()["log_std"], saved["log_std"])


def test_the_normalization_statistics_carry_over_and_keep_updating(trained):
    from agents.train import build_env
    from sbw_gym.features import HistoryFeatures

    _, first = trained
    with (first / "vecnormalize.pkl").open("rb") as handle:
        saved = pickle.load(handle)
    env = load_normalization(first, build_env("sbw_gym/SteerByWireRandom-v1", 2, HistoryFeatures(), {}))
    np.testing.assert_array_equal(env.obs_rms.mean, saved.obs_rms.mean)
    assert env.training and env.num_envs == 2 and env.obs_rms.count == saved.obs_rms.count


def test_a_warm_started_run_records_where_it_started(trained):
    tmp_path, first = trained
    second = train(tmp_path, "second", write_yaml(tmp_path, -3.0), "--init", str(first))
    meta = json.loads((second / "metadata.json").read_text())
    first_meta = json.loads((first / "metadata.json").read_text())
    assert meta["init"] == {"from": str(first), "timesteps": first_meta["timesteps"]}
    assert meta["hyperparams"]["policy_kwargs"]["log_std_init"] == -3.0
    # it went on from the trained statistics: more observations counted than this run saw
    with (second / "vecnormalize.pkl").open("rb") as handle, (first / "vecnormalize.pkl").open("rb") as old:
        assert pickle.load(handle).obs_rms.count > pickle.load(old).obs_rms.count


def test_a_model_of_another_design_or_algorithm_is_refused_by_name(trained):
    tmp_path, first = trained
    with pytest.raises(ValueError, match=r"--init model .* has design .* but this run has"):
        train(tmp_path, "other", write_yaml(tmp_path, -3.0, history=160), "--init", str(first))
    agent = json.loads((first / "metadata.json").read_text())["agent"]
    with pytest.raises(ValueError, match=r"--init model .* has algo 'ppo', but this run has 'sac'"):
        check_compatible(first, "sac", agent)
    with pytest.raises(ValueError, match=r"--init model .* has normalize_obs True, but this run has False"):
        check_compatible(first, "ppo", {**agent, "normalize_obs": False})
    with pytest.raises(ValueError, match=r"--init model .*model.zip has another network shape than this run"):
        load_weights(fresh_model(net_arch=(8,)), first, "ppo", None)
    with pytest.raises(ValueError, match=r"--init must be a folder with a model.s metadata\.json"):
        check_compatible(tmp_path / "nowhere", "ppo", agent)


def test_missing_files_are_named(trained, tmp_path):
    import shutil

    _, first = trained
    broken = tmp_path / "broken"
    shutil.copytree(first, broken)
    (broken / "vecnormalize.pkl").unlink()
    (broken / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError, match=f"{broken / 'vecnormalize.pkl'} is missing"):
        load_normalization(broken, None)
    with pytest.raises(ModelFileError, match=f"{broken / 'model.zip'} is corrupt"):
        load_weights(fresh_model(), broken, "ppo", None)
    (broken / "model.zip").unlink()
    with pytest.raises(ModelFileError, match=f"{broken / 'model.zip'} is missing"):
        load_weights(fresh_model(), broken, "ppo", None)
