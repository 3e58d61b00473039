from __future__ import annotations

import re

import pytest

from agents.training.hyperparams import ALGOS, load_hyperparams, parse_expression


def test_zoo_style_expressions_are_parsed_without_eval():
    assert parse_expression("dict(net_arch=dict(pi=[64, 64], vf=[64]), log_std_init=-1.0)", "x") == {
        "net_arch": {"pi": [64, 64], "vf": [64]},
        "log_std_init": -1.0,
    }
    assert parse_expression("{'norm_obs': True, 'norm_reward': False}", "x") == {"norm_obs": True, "norm_reward": False}
    with pytest.raises(ValueError, match="policy_kwargs must be a literal"):
        parse_expression("__import__('os').system('true')", "policy_kwargs")


@pytest.mark.parametrize("env_id", ["sbw_gym/SteerByWireRandom-v1", "sbw_gym/SteerByWireRandomPlant-v1"])
@pytest.mark.parametrize("algo", ALGOS)
def test_every_shipped_yaml_has_the_training_envs(algo, env_id):
    hp = load_hyperparams(algo, env_id)
    assert hp.n_timesteps > 0 and hp.n_envs >= 1
    assert hp.wrapper["decision_period"] >= 1 and hp.wrapper["history"] >= hp.wrapper["decision_period"]
    assert "n_timesteps" not in hp.algo_kwargs and "env_wrapper" not in hp.algo_kwargs


def test_bad_algo_and_missing_file_are_named(tmp_path):
    with pytest.raises(ValueError, match="algo must be one of"):
        load_hyperparams("dqn", "sbw_gym/SteerByWireRandom-v1")
    with pytest.raises(FileNotFoundError, match="no hyperparameter file"):
        load_hyperparams("sac", "sbw_gym/SteerByWireRandom-v1", tmp_path / "none.yml")


def test_zoo_linear_schedules_fall_from_the_value_to_zero(tmp_path):
    from agents.training.hyperparams import algorithm_kwargs

    path = tmp_path / "ppo.yml"
    path.write_text("env:\n  n_timesteps: 10\n  learning_rate: lin_3e-4\n  clip_range: lin_0.2\n  gamma: 0.9\n")
    kwargs = algorithm_kwargs(load_hyperparams("ppo", "env", path))
    assert kwargs["learning_rate"](1.0) == pytest.approx(3e-4) and kwargs["learning_rate"](0.25) == pytest.approx(
        7.5e-5
    )
    assert kwargs["clip_range"](0.5) == pytest.approx(0.1) and kwargs["gamma"] == 0.9


@pytest.mark.parametrize("bad", ["lin_fast", "fast"])
def test_a_bad_schedule_is_named(tmp_path, bad):
    from agents.training.hyperparams import algorithm_kwargs

    path = tmp_path / "ppo.yml"
    path.write_text(f"env:\n  n_timesteps: 10\n  learning_rate: {bad}\n")
    with pytest.raises(ValueError, match=r"learning_rate must be a number or 'lin_<number>'"):
        algorithm_kwargs(load_hyperparams("ppo", "env", path))


_RESIDUAL = "  env_wrapper:\n    - sbw_gym.wrappers.wrap: {residual: lqr}\n"


def test_the_correction_filter_is_sbw_trains_own_key_and_reaches_the_model(tmp_path):
    path = tmp_path / "ppo.yml"
    path.write_text("env:\n  n_timesteps: 10\n  correction_filter: 0.05\n" + _RESIDUAL)
    hp = load_hyperparams("ppo", "env", path)
    assert hp.correction_filter == 0.05 and "correction_filter" not in hp.algo_kwargs
    path.write_text("env:\n  n_timesteps: 10\n" + _RESIDUAL)
    assert load_hyperparams("ppo", "env", path).correction_filter is None


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("  correction_filter: 0\n" + _RESIDUAL, "env: correction_filter time_constant must be a finite number > 0 s"),
        ("  correction_filter: fast\n" + _RESIDUAL, "correction_filter time_constant must be a finite number > 0 s"),
    ],
)
def test_a_bad_correction_filter_is_one_line_naming_the_key(tmp_path, entry, message):
    path = tmp_path / "ppo.yml"
    path.write_text("env:\n  n_timesteps: 10\n" + entry)
    with pytest.raises(ValueError, match=re.escape(message)):
        load_hyperparams("ppo", "env", path)
