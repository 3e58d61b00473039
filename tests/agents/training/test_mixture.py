"""A mixture of training envs, its YAML key, and training on from a saved model (``--init``)."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from agents.training import cli
from agents.training.hyperparams import HyperparamsError, load_hyperparams
from agents.training.mixture import MixtureVecEnv
from agents.training.train import build_env, start_from
from sbw_gym.features import HistoryFeatures

FEATURES = HistoryFeatures(history=150, decision_period=10)
SHORT = {"episode_duration": 0.1}  # 100 control steps: 10 decisions
PARTS = (("sbw_gym/SteerByWireRandom-v1", 2), ("sbw_gym/SteerByWireBenchRandom-v1", 1))


def parts(base=None):
    return [build_env(env_id, n, FEATURES, SHORT, 0.2 if base else 0.0, base) for env_id, n in PARTS]


@pytest.mark.parametrize("base", [None, "lqr"])
def test_a_mixtures_rows_are_its_envs_rows_stepped_alone(base):
    mixture = MixtureVecEnv(parts(base))
    alone = parts(base)
    assert mixture.num_envs == 3
    mixture.seed(5)
    for env, seed in zip(alone, (5, 7), strict=True):  # row j of the mixture starts from seed 5 + j
        env.seed(seed)
    np.testing.assert_array_equal(mixture.reset(), np.concatenate([env.reset() for env in alone]))
    rng = np.random.default_rng(0)
    ended = []
    for _ in range(12):  # through the episodes' end at the 10th decision and into the next ones
        action = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        obs, reward, done, infos = mixture.step(action)
        expected = [env.step(action[rows]) for env, rows in zip(alone, (slice(0, 2), slice(2, 3)), strict=True)]
        np.testing.assert_array_equal(obs, np.concatenate([e[0] for e in expected]))
        np.testing.assert_array_equal(reward, np.concatenate([e[1] for e in expected]))
        np.testing.assert_array_equal(done, np.concatenate([e[2] for e in expected]))
        mine = [info.get("terminal_observation") for info in infos]
        theirs = [info.get("terminal_observation") for e in expected for info in e[3]]
        for a, b in zip(mine, theirs, strict=True):
            assert (a is None and b is None) or np.array_equal(a, b)
        ended.append(bool(done.all()))
    assert ended == [False] * 9 + [True, False, False]  # every row's episode ended, and the next went on


def test_each_part_keeps_its_own_env_and_base():
    mixture = MixtureVecEnv(parts("lqr"))
    lags = [part.venv.config.params.sensor_filter_time_constant for part in mixture.parts]
    assert lags == [0.0, 0.035]  # the bench rows see the bench's sensor low-pass, the others an exact sensor
    assert mixture.parts[0].base is not mixture.parts[1].base  # a base designed on each part's nominal model
    assert mixture.get_attr("num_envs", [0, 1, 2]) == [2, 2, 1]


def test_envs_with_other_spaces_are_refused():
    other = build_env("sbw_gym/SteerByWireRandom-v1", 1, HistoryFeatures(history=200), SHORT)
    with pytest.raises(ValueError, match=r"parts\[1\] has spaces .*must share them"):
        MixtureVecEnv([parts()[0], other])


MIXTURE = (
    "sbw_gym/SteerByWireRandom-v1:\n  n_timesteps: 600\n  env_mixture:\n"
    "    - {env: sbw_gym/SteerByWireRandom-v1, n_envs: 3}\n"
    "    - {env: sbw_gym/SteerByWireBenchRandom-v1, n_envs: 2, env_kwargs: {delay: 0.05}}\n"
)


def test_the_yamls_env_mixture_gives_the_components_and_their_rows(tmp_path):
    path = tmp_path / "ppo.yml"
    path.write_text(MIXTURE)
    hp = load_hyperparams("ppo", "sbw_gym/SteerByWireRandom-v1", path)
    assert [(c.env_id, c.n_envs, c.env_kwargs) for c in hp.mixture] == [
        ("sbw_gym/SteerByWireRandom-v1", 3, {}),
        ("sbw_gym/SteerByWireBenchRandom-v1", 2, {"delay": 0.05}),
    ]
    assert hp.n_envs == 5


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ("  n_envs: 4\n", "n_envs must be the env_mixture's rows summed, 5, got 4"),
        ("  env_kwargs: {delay: 0.05}\n", "give env_kwargs per env_mixture component"),
    ],
)
def test_a_mixture_that_contradicts_its_entry_is_named(tmp_path, extra, message):
    path = tmp_path / "ppo.yml"
    path.write_text(MIXTURE + extra)
    with pytest.raises(HyperparamsError, match=message):
        load_hyperparams("ppo", "sbw_gym/SteerByWireRandom-v1", path)


@pytest.mark.parametrize(
    ("mixture", "message"),
    [
        ("[]", r"env_mixture must be a list of \{env: REGISTERED_ID"),
        ("[{env: sbw_gym/SteerByWireRandm-v1}]", r"env_mixture\[0\].env must be a registered env id"),
        ("[{env: sbw_gym/SteerByWireRandom-v1, n_envs: 0}]", r"env_mixture\[0\].n_envs must be a whole number >= 1"),
        ("[{env: sbw_gym/SteerByWireRandom-v1, rows: 2}]", r"env_mixture\[0\] must be one of"),
        ("[{env: sbw_gym/SteerByWireRandom-v1, env_kwargs: 3}]", r"env_mixture\[0\].env_kwargs must be a mapping"),
    ],
)
def test_a_bad_mixture_is_named(tmp_path, mixture, message):
    path = tmp_path / "ppo.yml"
    path.write_text(f"sbw_gym/SteerByWireRandom-v1:\n  n_timesteps: 600\n  env_mixture: {mixture}\n")
    with pytest.raises(HyperparamsError, match=message):
        load_hyperparams("ppo", "sbw_gym/SteerByWireRandom-v1", path)


def ppo(seed, history=150):
    env = VecNormalize(build_env("sbw_gym/SteerByWireRandom-v1", 2, HistoryFeatures(history=history), SHORT))
    return PPO("MlpPolicy", env, seed=seed, n_steps=8, batch_size=16, policy_kwargs={"net_arch": [8]}, device="cpu")


def test_init_starts_from_the_saved_network_and_statistics(tmp_path):
    saved = ppo(seed=0)
    saved.get_env().obs_rms.mean[:] = np.arange(FEATURES.size)  # statistics a fresh env does not have
    saved.save(tmp_path / "model.zip")
    saved.get_env().save(str(tmp_path / "vecnormalize.pkl"))
    model = ppo(seed=1)
    obs = np.random.default_rng(0).normal(size=(5, FEATURES.size)).astype(np.float32)
    assert not np.allclose(model.predict(obs, deterministic=True)[0], saved.predict(obs, deterministic=True)[0])
    start_from(model, tmp_path)
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], saved.predict(obs, deterministic=True)[0])
    np.testing.assert_array_equal(model.get_env().obs_rms.mean, np.arange(FEATURES.size))


def test_an_init_that_does_not_fit_is_named(tmp_path):
    ppo(seed=0, history=200).save(tmp_path / "model.zip")
    with pytest.raises(ValueError, match=r"init '.*model.zip' does not fit this run's network"):
        start_from(ppo(seed=1), tmp_path)
    with pytest.raises(ValueError, match=r"init must be a model folder with model\.zip"):
        start_from(ppo(seed=1), tmp_path / "none")


def test_an_init_folder_without_a_model_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--algo", "ppo", "--init", "nowhere"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("sbw-train: error: --init must be a model")
