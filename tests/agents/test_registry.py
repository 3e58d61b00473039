from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import agents
from agents.registry import ModelFileError


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """A freshly initialized (untrained) SAC model in the shipped format."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.training.vec_env import SB3VecEnv
    from sbw_gym import SteerByWireVectorEnv
    from sbw_gym.features import HistoryFeatures

    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("models")
    folder = root / "tiny"
    folder.mkdir()
    env = VecNormalize(SB3VecEnv(SteerByWireVectorEnv(num_envs=2, delay=0.05), HistoryFeatures()), norm_reward=False)
    SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, device="cpu", seed=0).save(folder / "model.zip")
    env.save(folder / "vecnormalize.pkl")
    meta = {
        "algo": "sac",
        "env_id": "sbw_gym/SteerByWireRandom-v1",
        "env_kwargs": {},
        "agent": {
            "design": {"name": "subsampled", "history": 150, "action_repeat": 10},
            "base": None,
            "residual_scale": 0.0,
            "normalize_obs": True,
        },
    }
    (folder / "metadata.json").write_text(json.dumps(meta))
    return root


def test_available_lists_model_folders(model_dir):
    assert agents.available(model_dir) == ["tiny"]


def test_loaded_model_acts_on_batches_and_single_observations(model_dir):
    policy = agents.load("tiny", models_dir=model_dir)
    actions, _ = policy.predict(np.zeros((3, 204), np.float32), episode_start=np.ones(3, bool))
    assert actions.shape == (3, 1) and np.all(np.abs(actions) <= 1)
    single, _ = agents.load("tiny", models_dir=model_dir).predict(np.zeros(204, np.float32))
    np.testing.assert_allclose(single, actions[0], rtol=1e-6)


@pytest.mark.parametrize("filename", ["model.zip", "vecnormalize.pkl", "metadata.json"])
def test_missing_model_file_is_named(model_dir, tmp_path, filename):
    broken = tmp_path / "broken"
    shutil.copytree(model_dir / "tiny", broken)
    (broken / filename).unlink()
    if filename == "metadata.json":
        assert agents.available(tmp_path) == []
        with pytest.raises(ModelFileError, match=f"{broken / filename}.* is missing"):
            agents.read_metadata(str(broken))
        return
    with pytest.raises(ModelFileError, match=f"{broken / filename}.* is missing"):
        agents.load("broken", models_dir=tmp_path)


@pytest.mark.parametrize("filename", ["model.zip", "vecnormalize.pkl", "metadata.json"])
def test_corrupt_model_file_is_named(model_dir, tmp_path, filename):
    broken = tmp_path / "broken"
    shutil.copytree(model_dir / "tiny", broken)
    (broken / filename).write_bytes(b"\x00not a model")
    with pytest.raises(ModelFileError, match=f"{broken / filename}.* is corrupt"):
        agents.load("broken", models_dir=tmp_path)


def test_unknown_name_lists_the_shipped_models(model_dir):
    with pytest.raises(ValueError, match=r"name must be one of the shipped models \['tiny'\]"):
        agents.load("nope", models_dir=model_dir)


def test_acting_settings_are_what_the_policy_uses_and_nothing_else(model_dir):
    from agents.registry import acting_settings

    meta = agents.read_metadata("tiny", models_dir=model_dir)
    settings = acting_settings(meta)
    assert settings == {
        "algo": "sac",
        "design": meta["agent"]["design"],
        "base": None,
        "residual_scale": 0.0,
        "normalize_obs": True,
        "plan": None,
        "supervisor": None,
        "correction_filter": None,
    }
    # A correction filter counts: it changes what every decision sends.
    smoothed = {**meta, "agent": {**meta["agent"], "correction_filter": {"time_constant": 0.05}}}
    assert acting_settings(smoothed)["correction_filter"] == {"time_constant": 0.05}
    # A hold supervisor counts: it changes what a decision sends on a held reference.
    supervised = {**meta, "agent": {**meta["agent"], "supervisor": {"threshold": 0.1}}}
    assert acting_settings(supervised)["supervisor"] == {"threshold": 0.1}
    # A plan of horizon packets counts: it decides what a decision sends.
    planned = {**meta, "agent": {**meta["agent"], "plan": {"horizon": 120, "length": 4, "step": 10, "align": True}}}
    assert acting_settings(planned)["plan"] == planned["agent"]["plan"]
    # A training-only setting does not count; a plain model written without a bound has bound 0.
    shaped = {**meta, "agent": {**meta["agent"], "action_rate_weight": 0.1}}
    assert acting_settings(shaped) == settings
    unbounded = {**meta, "agent": {key: v for key, v in meta["agent"].items() if key != "residual_scale"}}
    assert acting_settings(unbounded) == settings
    assert acting_settings({**meta, "algo": "td3"})["algo"] == "td3"


# Every network a shipped model acts with: its own, its plants' and its ensemble members'.
NETWORKS = sorted(str(p.relative_to(agents.MODELS_DIR)) for p in agents.MODELS_DIR.rglob("model.zip"))


@pytest.mark.parametrize("network", NETWORKS)
def test_a_network_loaded_to_act_is_sb3_s_loaded_model_bit_for_bit(network):
    """The policy alone (no algorithm, no optimizer) acts as SB3's ``load(path).policy`` does."""
    from agents.algorithms import algorithm_class
    from agents.policy import deterministic_actions
    from agents.registry import _acting_network

    path = agents.MODELS_DIR / network
    light = _acting_network(path)
    algo = json.loads((path.parent / "metadata.json").read_text())["algo"]
    full = algorithm_class(algo).load(path, device="cpu").policy
    assert type(light) is type(full)
    for (key, a), (other, b) in zip(light.state_dict().items(), full.state_dict().items(), strict=True):
        assert key == other and a.equal(b), key
    light.set_training_mode(False)
    features = np.random.default_rng(1).normal(size=(8, full.observation_space.shape[0])).astype(np.float32)
    if hasattr(full, "lstm_hidden_state_shape"):
        expected, _ = full.predict(features, deterministic=True)
        np.testing.assert_array_equal(light.predict(features, deterministic=True)[0], expected)
    else:
        np.testing.assert_array_equal(
            deterministic_actions(light, features), full.predict(features, deterministic=True)[0]
        )


@pytest.mark.parametrize("filename", ["model.zip", "vecnormalize.pkl"])
@pytest.mark.parametrize("damage", ["truncated", "empty", "garbage"])
def test_a_damaged_shipped_model_file_is_a_model_file_error_naming_it(tmp_path, filename, damage):
    """A shipped model folder copied and one file damaged: truncated (half its bytes), emptied or overwritten."""
    broken = tmp_path / "ppo-plain"
    shutil.copytree(agents.MODELS_DIR / "ppo-plain", broken)
    data = (broken / filename).read_bytes()
    (broken / filename).write_bytes(
        {"truncated": data[: len(data) // 2], "empty": b"", "garbage": b"\x80\x04junk"}[damage]
    )
    with pytest.raises(ModelFileError, match=f"model file {broken / filename} is corrupt"):
        agents.load(str(broken))


def test_a_residual_agent_without_its_env_is_refused_naming_the_argument():
    with pytest.raises(ValueError, match=r"env: 'ppo-residual-all' is a residual agent on .*pass that env"):
        agents.load("ppo-residual-all")


def test_a_residual_agent_corrects_the_base_designed_for_the_bench_env_it_acts_on():
    """On SteerByWireBench-v1 the base is the one the baselines build for the bench, not for the training env."""
    import gymnasium as gym

    from agents.residual import design_env
    from sbw_gym.entry_points import load
    from sbw_gym.evaluation import evaluate

    meta = agents.read_metadata("ppo-residual-all")
    bench = gym.make_vec("sbw_gym/SteerByWireBench-v1", num_envs=1, vectorization_mode="vector_entry_point")
    policy = agents.load("ppo-residual-all", bench)
    expected = load(meta["agent"]["base"])(bench)
    trained_on = load(meta["agent"]["base"])(design_env(meta["env_id"], meta["env_kwargs"]))
    assert type(policy.base) is type(expected)
    assert policy.base.design == expected.design != trained_on.design
    obs, _ = bench.reset(seed=0)
    np.testing.assert_array_equal(policy.base.predict(obs)[0], expected.predict(obs)[0])
    # the bench's base scores better than the training env's (3.1 against 11.1 mrad over the bench episode)
    wrong = agents.registry.AgentPolicy(policy.network, policy.features, policy.statistics, bench, trained_on,
                                        policy.residual_scale, "wrong base")  # fmt: skip
    (right,) = evaluate(policy, env=bench, seeds=(0,))
    (worse,) = evaluate(wrong, env=bench, seeds=(0,))
    assert right.metrics.mean_abs_error < 0.5 * worse.metrics.mean_abs_error
