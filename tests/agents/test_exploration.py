from __future__ import annotations

import json

import numpy as np
import pytest

from agents.exploration import ExplorationSchedule, log_std_at
from tests.agents.conftest import write_yaml


def test_the_schedule_is_a_line_from_start_to_final_held_at_the_ends():
    assert log_std_at(0.0, -1.0, -3.0) == -1.0
    assert log_std_at(0.25, -1.0, -3.0) == pytest.approx(-1.5)
    assert log_std_at(1.0, -1.0, -3.0) == -3.0
    assert log_std_at(-0.5, -1.0, -3.0) == -1.0 and log_std_at(2.0, -1.0, -3.0) == -3.0


def _tiny(algo):
    import torch
    from stable_baselines3 import PPO, SAC

    from agents.observation import ObservationDesign
    from agents.vec_env import SB3VecEnv
    from sbw_gym import SteerByWireVectorEnv

    torch.set_num_threads(1)
    env = SB3VecEnv(SteerByWireVectorEnv(num_envs=4, delay=0.05, episode_duration=0.2), ObservationDesign())
    if algo == "ppo":
        return PPO("MlpPolicy", env, n_steps=32, batch_size=64, n_epochs=2, policy_kwargs={"net_arch": [8]}, seed=0)
    return SAC("MlpPolicy", env, learning_starts=10, policy_kwargs={"net_arch": [8]}, seed=0)


def test_each_rollout_explores_with_the_scheduled_noise():
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList

    class Record(BaseCallback):
        def __init__(self):
            super().__init__()
            self.seen = []

        def _on_rollout_start(self):
            self.seen.append((self.num_timesteps, self.model.policy.log_std.detach().numpy().copy()))

        def _on_step(self):
            return True

    model, record = _tiny("ppo"), Record()
    model.learn(512, callback=CallbackList([ExplorationSchedule(-1.0, -3.0, 512), record]))
    assert [t for t, _ in record.seen] == [0, 128, 256, 384]
    for timesteps, log_std in record.seen:
        np.testing.assert_allclose(log_std, log_std_at(timesteps / 512, -1.0, -3.0), rtol=0, atol=1e-6)
    # the optimizer moved it between rollouts, so the line is the schedule's doing, not PPO's
    assert not np.allclose(model.policy.log_std.detach().numpy(), log_std_at(384 / 512, -1.0, -3.0))


def test_a_policy_without_a_learned_log_std_is_refused():
    with pytest.raises(ValueError, match=r"log_std_final needs a policy with a learned log std .*not SAC"):
        _tiny("sac").learn(64, callback=ExplorationSchedule(-1.0, -3.0, 64))


@pytest.mark.parametrize("final", ["-3", float("nan"), True])
def test_a_final_log_std_that_is_not_a_finite_number_is_refused(final):
    with pytest.raises(ValueError, match=r"log_std_final of the exploration schedule must be a finite number, got"):
        ExplorationSchedule(-1.0, final, 100)


def test_training_with_a_schedule_records_it_in_the_metadata(tmp_path):
    from agents.train import main

    path = write_yaml(tmp_path, -1.0)
    path.write_text(path.read_text().replace("action_repeat: 10}", "action_repeat: 10, log_std_final: -3.0}"))
    out = tmp_path / "model"
    args = ["--algo", "ppo", "--hyperparams", str(path), "--out", str(out), "--log-dir", str(tmp_path / "logs")]
    assert main([*args, "--eval-freq", "10000", "--eval-episodes", "1", "--no-progress-bar"]) == 0
    assert json.loads((out / "metadata.json").read_text())["agent"]["log_std_final"] == -3.0
