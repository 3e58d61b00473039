from __future__ import annotations

import json
import re

import pytest

import agents
from agents.residual import design_env
from agents.training.cli import config_from, main
from agents.training.train import CHECK_SEED, TrainConfig, train

TINY = {
    "sac": "learning_starts: 100\n  batch_size: 64\n  buffer_size: 5000\n  gradient_steps: 1\n  train_freq: 1",
    "td3": "learning_starts: 100\n  batch_size: 64\n  buffer_size: 5000\n  noise_type: normal\n  noise_std: 0.1",
    "tqc": "learning_starts: 100\n  batch_size: 64\n  buffer_size: 5000",
    "crossq": "learning_starts: 100\n  batch_size: 64\n  buffer_size: 5000",
    "ppo": "n_steps: 32\n  batch_size: 64\n  n_epochs: 2",
    "recurrentppo": "n_steps: 32\n  batch_size: 64\n  n_epochs: 2",
}
POLICY = {"recurrentppo": "MlpLstmPolicy"}


def write_yaml(tmp_path, algo, extra=""):
    path = tmp_path / f"{algo}.yml"
    path.write_text(
        "sbw_gym/SteerByWireRandom-v1:\n"
        "  n_timesteps: 600\n"
        f"  policy: {POLICY.get(algo, 'MlpPolicy')}\n"
        "  n_envs: 4\n"
        "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n"
        '  policy_kwargs: "dict(net_arch=[16])"\n'
        "  env_kwargs: {episode_duration: 0.2}\n"
        "  env_wrapper: [{sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}}]\n"
        f"  {TINY[algo]}\n{extra}"
    )
    return path


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["sac", "td3", "tqc", "crossq", "ppo", "recurrentppo"])
def test_training_smoke_writes_a_loadable_model_whose_check_replays(tmp_path, algo):
    out = tmp_path / "model"
    args = [
        "--algo",
        algo,
        "--hyperparams",
        str(write_yaml(tmp_path, algo)),
        "--out",
        str(out),
        "--log-dir",
        str(tmp_path / "logs"),
        "--eval-freq",
        "300",
        "--eval-episodes",
        "2",
        "--no-progress-bar",
    ]
    assert main(args) == 0
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["algo"] == algo and meta["timesteps"] >= 600 and meta["command"].startswith("sbw-train --algo")
    assert {"torch", "stable-baselines3", "gymnasium"} <= set(meta["versions"])
    # periodic validation happened (two scorings plus the final one) and was logged for TensorBoard
    assert len(meta["validation"]["history"]) >= 2
    assert list((tmp_path / "logs").glob("events.out.tfevents.*"))
    assert (tmp_path / "logs" / "best" / "model.zip").is_file()
    from sbw_gym.evaluation import evaluate

    policy = agents.load(str(out), design_env(meta["env_id"], meta["env_kwargs"]))
    result = evaluate(
        policy, seeds=(CHECK_SEED,), env_kwargs={"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.2}
    )[0]
    assert result.metrics._asdict() == pytest.approx(meta["check"]["metrics"], rel=1e-9)


@pytest.mark.slow
def test_residual_training_smoke(tmp_path):
    """Through the typed API; the command line's --residual-scale wins over the YAML's env_wrapper value."""
    pytest.importorskip("baselines")
    out = tmp_path / "model"
    yaml = write_yaml(tmp_path, "sac")
    yaml.write_text(yaml.read_text().replace("history: 150}", "history: 150, residual_scale: 0.1}"))
    args = [
        "--algo",
        "sac",
        "--residual-scale",
        "0.2",
        "--hyperparams",
        str(yaml),
        "--out",
        str(out),
        "--residual",
        "--log-dir",
        str(tmp_path / "logs"),
        "--eval-freq",
        "10000",
        "--eval-episodes",
        "2",
        "--no-progress-bar",
    ]
    config = config_from(args)
    assert isinstance(config, TrainConfig) and config.base == "imc-allpole" and config.residual_scale == 0.2
    result = train(config)
    meta = json.loads((out / "metadata.json").read_text())
    assert result.out == out and result.metadata == meta
    assert meta["agent"]["base"] == "imc-allpole" and meta["agent"]["residual_scale"] == 0.2
    # the residual agent scores far closer to the IMC than to an untrained plain agent
    assert meta["validation"]["shipped"]["mean_abs_error"] < 3 * meta["validation"]["imc_mean_abs_error"]


def test_unknown_env_id_in_the_yaml_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(
            [
                "--algo",
                "sac",
                "--env",
                "sbw_gym/SteerByWire-v1",
                "--hyperparams",
                str(write_yaml(tmp_path, "sac")),
                "--out",
                str(tmp_path / "m"),
            ]
        )
    assert exit_.value.code == 2 and "has no entry in" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_training_episodes_start_from_seeds_apart_from_the_evaluation_seeds():
    """The model's own seed would reseed the env with 0, 1, ... (the leaderboard's); the training seeds are used."""
    import numpy as np
    from stable_baselines3 import PPO

    from agents.training.train import TRAINING_SEEDS, build_env, seed_training_env
    from sbw_gym.features import HistoryFeatures
    from sbw_gym.vector_env import SteerByWireVectorEnv

    env = build_env("sbw_gym/SteerByWireRandom-v1", 3, HistoryFeatures(), {})
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=48, seed=2, device="cpu")
    seed_training_env(model, 2)
    model.get_env().reset()
    expected = SteerByWireVectorEnv(num_envs=3, delay=(0.02, 0.15), reference="random")
    expected.reset(seed=TRAINING_SEEDS + 2000)
    np.testing.assert_array_equal(env.venv.base_delays, expected.base_delays)
    leaderboard = SteerByWireVectorEnv(num_envs=3, delay=(0.02, 0.15), reference="random")
    leaderboard.reset(seed=2)
    assert not np.array_equal(env.venv.base_delays, leaderboard.base_delays)


@pytest.mark.slow
def test_the_same_command_trains_the_same_network(tmp_path):
    """One seed, one result: two runs of one command end with equal weights; another seed differs."""
    from agents.registry import load_network

    def weights(name, seed):
        out = tmp_path / name
        args = ["--algo", "ppo", "--hyperparams", str(write_yaml(tmp_path, "ppo")), "--residual", "--seed", str(seed)]
        args += ["--out", str(out), "--log-dir", str(tmp_path / f"{name}-logs"), "--eval-freq", "10000"]
        assert main([*args, "--eval-episodes", "1", "--no-progress-bar"]) == 0
        return load_network("ppo", out / "model.zip").state_dict()

    first, again, other = weights("a", 0), weights("b", 0), weights("c", 1)
    assert all(torch_equal(first[k], again[k]) for k in first)
    assert not all(torch_equal(first[k], other[k]) for k in first)


def torch_equal(a, b):
    return bool((a == b).all())


def test_a_model_with_longer_slopes_records_them_and_replays_its_check(tmp_path):
    """``past`` in the YAML's wrapper: the features grow by 2 * past, the design records it, the loader acts on it."""
    yaml = write_yaml(tmp_path, "ppo")
    yaml.write_text(yaml.read_text().replace("history: 150}", "history: 150, past: 2}"))
    out = tmp_path / "model"
    args = ["--algo", "ppo", "--hyperparams", str(yaml), "--out", str(out), "--log-dir", str(tmp_path / "logs")]
    assert main([*args, "--eval-freq", "10000", "--eval-episodes", "1", "--no-progress-bar"]) == 0
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["agent"]["design"]["past"] == 2
    from sbw_gym.evaluation import evaluate

    policy = agents.load(str(out), design_env(meta["env_id"], meta["env_kwargs"]))
    assert policy.features.past == 2 and policy.features.size == 6 + 15 + 4
    result = evaluate(
        policy, seeds=(CHECK_SEED,), env_kwargs={"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.2}
    )[0]
    assert result.metrics._asdict() == pytest.approx(meta["check"]["metrics"], rel=1e-9)


@pytest.mark.parametrize(
    ("setting", "message"),
    [("past: -1", r"env_wrapper: past must be an integer >= 0, got -1"),
     ("decision_period: 0", r"env_wrapper: decision_period must be an integer >= 1, got 0")],
)  # fmt: skip
def test_bad_feature_settings_in_the_yaml_are_one_line_errors(tmp_path, capsys, setting, message):
    yaml = write_yaml(tmp_path, "ppo")
    yaml.write_text(
        yaml.read_text().replace(
            "decision_period: 10", setting if "decision" in setting else f"decision_period: 10, {setting}"
        )
    )
    with pytest.raises(SystemExit) as exit_:
        main(["--algo", "ppo", "--hyperparams", str(yaml), "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and re.search(f"{yaml.name}: {message}", err) and "Traceback" not in err
    assert not (tmp_path / "m").exists()


def test_an_init_whose_features_do_not_fit_the_yaml_is_one_line(tmp_path, capsys):
    """A network trained with past: 15 given as --init to a YAML without it: exit 2 naming both, no traceback."""
    yaml = write_yaml(tmp_path, "ppo")
    init = "agents/models/ppo-residual-every"
    with pytest.raises(SystemExit) as exit_:
        main(["--algo", "ppo", "--hyperparams", str(yaml), "--init", init, "--out", str(tmp_path / "m")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "Traceback" not in err
    assert re.search(r"--init 'agents/models/ppo-residual-every' sees 56 features \(history 200, past 15", err)
    assert "ppo.yml makes 21 (history 150, past 0" in err
    assert not (tmp_path / "m").exists()
