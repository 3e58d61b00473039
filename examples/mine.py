"""Train a policy through ``gym.make`` and the wrappers, then score the saved file on the leaderboard.

    python examples/mine.py                          # train (a minute or two on 2 cores), writes mine.zip
    sbw-leaderboard --quick --policy mine=mine.zip

The policy is plain Stable-Baselines3 PPO on the env behind :func:`sbw_gym.wrappers.wrap`:
it decides every 10 ms on the history features, as a bounded correction of the
predictor LQR. The wrappers are recorded in ``mine.zip``
(:func:`agents.saved.record_wrappers`), so ``--policy mine=mine.zip`` scores the
model behind them, as a policy on the env's raw 1 ms observations. ``factory`` is
the same policy in the other form ``--policy`` takes, ``mine=examples.mine:factory``.
"""

from __future__ import annotations

import os
import sys
import time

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
    """Train PPO for ``timesteps`` decisions (10 ms each) on random delay; save it and its wrappers to ``MODEL``."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    from agents.saved import record_wrappers

    class Progress(BaseCallback):
        """One line per rollout: decisions so far, the mean return of the last episodes, elapsed time."""

        def _on_training_start(self) -> None:
            self.started = time.perf_counter()

        def _on_rollout_end(self) -> None:
            returns = [info["r"] for info in self.model.ep_info_buffer]
            mean = f"{sum(returns) / len(returns):8.1f}" if returns else "       -"
            elapsed = time.perf_counter() - self.started
            done = f"{self.num_timesteps:>9,} / {timesteps:,} decisions"
            print(f"{done}   mean return {mean}   {elapsed:5.0f} s", flush=True)

        def _on_step(self) -> bool:
            return True

    # One thread: on a small machine torch's default (one per core) makes PPO several times slower (docs/threads.md).
    torch.set_num_threads(1)
    env = make_vec_env(lambda: wrap(gym.make("sbw_gym/SteerByWireRandom-v1"), **WRAPPERS), n_envs=4, seed=0)
    model = PPO("MlpPolicy", env, n_steps=500, batch_size=500, gamma=0.98, policy_kwargs={"log_std_init": -1.0})
    print(f"training PPO for {timesteps:,} decisions (10 ms each) on sbw_gym/SteerByWireRandom-v1", flush=True)
    model.learn(timesteps, callback=Progress(), progress_bar=False)
    model.save(MODEL)
    record_wrappers(MODEL, "ppo", **WRAPPERS)
    print(f"wrote {MODEL}; score it with: sbw-leaderboard --quick --policy mine={MODEL}", flush=True)


if __name__ == "__main__":
    train(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
