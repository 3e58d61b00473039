"""rl-baselines3-zoo trains from the shipped YAMLs, and trains the agent sbw-train trains."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from agents.training.hyperparams import ALGOS, HYPERPARAMS_DIR, load_hyperparams

pytest.importorskip("rl_zoo3")

# The zoo calls RecurrentPPO "ppo_lstm".
ZOO_NAMES = {"recurrentppo": "ppo_lstm"}
# A few hundred decisions on 0.2 s episodes, with two sub-envs: seconds per algorithm.
TINY = {
    "ppo": ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"],
    "recurrentppo": ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"],
    "sac": ["n_envs:2", "learning_starts:64", "batch_size:32", "buffer_size:1000"],
    "td3": ["n_envs:2", "learning_starts:64", "batch_size:32", "buffer_size:1000"],
    "tqc": ["n_envs:2", "learning_starts:64", "batch_size:32", "buffer_size:1000"],
    "crossq": ["n_envs:2", "learning_starts:64", "batch_size:32", "buffer_size:1000"],
}


# Every YAML on the random-delay id; PPO's also on every condition at once, the entry of ppo-residual-all
# (a residual on the delay estimate's base, named in its env_wrapper).
CASES = [(algo, "sbw_gym/SteerByWireRandom-v1") for algo in ALGOS] + [("ppo", "sbw_gym/SteerByWireRandomAll-v1")]


@pytest.mark.slow
@pytest.mark.parametrize(("algo", "env_id"), CASES)
def test_the_zoo_trains_from_every_shipped_yaml(tmp_path, algo, env_id):
    command = [
        sys.executable, "-m", "rl_zoo3.train",
        "--algo", ZOO_NAMES.get(algo, algo),
        "--env", env_id,
        "--gym-packages", "sbw_gym",
        "-conf", str(HYPERPARAMS_DIR / f"{algo}.yml"),
        "-n", "300",
        "--eval-freq", "-1",
        "--seed", "0",
        "--env-kwargs", "episode_duration:0.2",
        "-f", str(tmp_path),
        "-params", *TINY[algo],
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list(tmp_path.rglob("*.zip")), done.stdout[-2000:]


def _capture() -> object:
    """An SB3 logger output that keeps what each dump wrote (its class made lazily: SB3 stays out of collection)."""
    from stable_baselines3.common.logger import KVWriter

    class Capture(KVWriter):
        def __init__(self) -> None:
            self.dumps: list[dict] = []

        def write(self, key_values, key_excluded, step=0) -> None:
            self.dumps.append(dict(key_values))

    return Capture()


def _first_update(env: object) -> tuple[dict, list[np.ndarray]]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    env = VecNormalize(env, gamma=0.98, norm_obs=True, norm_reward=True)
    model = PPO("MlpPolicy", env, n_steps=40, batch_size=80, n_epochs=2, gamma=0.98, seed=3, device="cpu")
    capture = _capture()
    model.set_logger(Logger(None, [capture]))
    model.learn(160)  # two rollouts: the second one's log holds the first update's losses
    losses = {k: v for k, v in capture.dumps[1].items() if k.startswith("train/") and "loss" in k}
    return losses, [p.detach().numpy().copy() for p in model.policy.parameters()]


def test_the_zoo_env_and_the_training_env_give_the_same_first_update():
    """sbw-train's batched env and the zoo's DummyVecEnv of wrap(gym.make(id)): the same features, rewards
    and episode ends, hence the same PPO update for the same seed (which seeds sub-env i with seed + i in both)."""
    from stable_baselines3.common.env_util import make_vec_env

    from agents.training.train import build_env
    from sbw_gym.features import HistoryFeatures
    from sbw_gym.wrappers import wrap

    env_id = "sbw_gym/SteerByWireRandom-v1"
    hp = load_hyperparams("ppo", env_id)
    short = {"episode_duration": 0.2}  # 20 decisions: episodes end and restart within the rollout
    ours = build_env(env_id, 2, HistoryFeatures(hp.wrapper["history"], hp.wrapper["decision_period"]), short)
    zoo = make_vec_env(lambda: wrap(gym.make(env_id, **short), **hp.wrapper), n_envs=2)
    a_losses, a_params = _first_update(ours)
    b_losses, b_params = _first_update(zoo)
    assert a_losses and a_losses == pytest.approx(b_losses, rel=1e-5)
    for a, b in zip(a_params, b_params, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-7)
