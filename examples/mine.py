"""Train a policy through ``gym.make`` and the wrappers, then score it on the leaderboard.

    python examples/mine.py                                  # train (a few minutes on 2 cores), writes mine.zip
    sbw-leaderboard --quick --policy mine=examples.mine:factory

The policy is plain Stable-Baselines3 PPO on the env behind :func:`sbw_gym.wrappers.wrap`:
it decides every 10 ms on the history features, as a bounded correction of the
predictor LQR. ``factory`` gives the leaderboard the same wrappers around the
saved model, as a policy on the env's raw 1 ms observations.
"""

from __future__ import annotations

import os
import sys

import gymnasium as gym

from sbw_gym.wrapped_policy import WrappedPolicy
from sbw_gym.wrappers import wrap

MODEL = os.environ.get("SBW_MINE_MODEL", "mine.zip")
WRAPPERS = {"decision_period": 10, "history": 150, "residual": "baselines.factories:lqr", "residual_scale": 0.2}


def factory(env: object) -> WrappedPolicy:
    """The trained model for ``env``, acting through the same wrappers it was trained behind."""
    from stable_baselines3 import PPO

    return WrappedPolicy(PPO.load(MODEL, device="cpu"), env=env, name="mine", **WRAPPERS)


def train(timesteps: int) -> None:
    """Train PPO for ``timesteps`` decisions (10 ms each) on randomized delay and save it to ``MODEL``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    env = make_vec_env(lambda: wrap(gym.make("sbw_gym/SteerByWireRandom-v1"), **WRAPPERS), n_envs=4, seed=0)
    model = PPO("MlpPolicy", env, n_steps=500, batch_size=500, gamma=0.98, policy_kwargs={"log_std_init": -1.0})
    model.learn(timesteps, progress_bar=False)
    model.save(MODEL)


if __name__ == "__main__":
    train(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
