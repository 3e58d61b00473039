"""``--policy NAME=PATH``: a saved SB3 file, an sbw-train model folder and a zoo run folder, each scored."""

from __future__ import annotations

import subprocess
import sys

import pytest

from leaderboard.policies import (
    SAVED_PREFIX,
    parse_policy_argument,
    registered_policies,
    unknown_policy_message,
)
from leaderboard.runner import run_suite
from tests.agents.test_saved import saved  # noqa: F401 - the trained files, a module fixture
from tests.leaderboard.conftest import P, tiny_suite


def test_a_path_becomes_a_saved_entry_with_its_absolute_path(tmp_path, monkeypatch):
    (tmp_path / "mine.zip").write_bytes(b"")
    (tmp_path / "run").mkdir()
    monkeypatch.chdir(tmp_path)
    assert parse_policy_argument("mine=mine.zip") == ("mine", f"{SAVED_PREFIX}{tmp_path / 'mine.zip'}")
    assert parse_policy_argument("mine.zip") == ("mine", f"{SAVED_PREFIX}{tmp_path / 'mine.zip'}")
    assert parse_policy_argument("zoo=run") == ("zoo", f"{SAVED_PREFIX}{tmp_path / 'run'}")
    assert parse_policy_argument(f"x={tmp_path}/run/") == ("x", f"{SAVED_PREFIX}{tmp_path / 'run'}")
    with pytest.raises(ValueError, match=r"--policy must .*nor is 'gone.zip' the path of a saved model.*no such file"):
        parse_policy_argument("mine=gone.zip")
    with pytest.raises(ValueError, match="--policy name must be"):
        parse_policy_argument("bad name=mine.zip")


def test_the_shipped_agents_go_by_their_own_names_and_old_names_point_to_them():
    import agents

    policies = registered_policies()
    for name in agents.available():
        assert policies[name] == f"agent:{name}"
    message = unknown_policy_message("sb3-ppo-plain", list(policies))
    assert message.endswith("use 'ppo-plain'")
    assert "did you mean 'lqr'" in unknown_policy_message("lqq", list(policies))


def _score(policies: dict[str, str], out, jobs: int = 1) -> dict:
    document = run_suite(tiny_suite(), policies, out, jobs=jobs, progress=False, use_cache=False).document
    assert not document["failures"], document["failures"]
    scored = {e["policy"] for e in document["episodes"]}
    assert scored == set(policies)
    return document


def test_a_plain_sb3_zip_trained_through_gym_make_is_scored_as_sb3_predicts(saved, tmp_path):  # noqa: F811
    """The leaderboard's episodes of the saved file match an evaluation of the model's own predict."""
    import numpy as np
    from stable_baselines3 import PPO

    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    name, entry = parse_policy_argument(f"raw={saved / 'raw.zip'}")
    document = _score({name: entry, "prop": f"{P}:proportional"}, tmp_path)
    model = PPO.load(saved / "raw.zip", device="cpu")

    class Direct:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return model.predict(np.asarray(observation, np.float32), deterministic=True)

    scenario = tiny_suite().scenario("random-delay/random/20-150ms")
    env = SteerByWireVectorEnv(num_envs=3, **scenario.env_kwargs())
    direct = evaluate(Direct(), env=env, seeds=(0, 1, 2))
    ours = [e for e in document["episodes"] if e["policy"] == "raw" and e["scenario"] == scenario.name]
    # the leaderboard's agent acts through a float64 copy of the network (agents/policy.py), SB3's predict in float32:
    # the same actions to float32's last bit, so the same errors within what that bit grows to (1.9e-5 measured)
    assert [e["metrics"]["mean_abs_error"] for e in ours] == pytest.approx(
        [r.metrics.mean_abs_error for r in direct], rel=2e-5
    )


def test_a_model_trained_behind_wrappers_without_a_record_fails_as_that_policy(saved, tmp_path):  # noqa: F811
    name, entry = parse_policy_argument(f"wrapped={saved / 'wrapped.zip'}")
    document = run_suite(tiny_suite(), {name: entry, "prop": f"{P}:proportional"}, tmp_path, progress=False).document
    (failure,) = document["failures"]
    assert failure["policy"] == "wrapped" and "takes observations of shape (21,)" in failure["error"]
    assert {e["policy"] for e in document["episodes"]} == {"prop"}


@pytest.mark.slow
def test_an_sbw_train_model_and_a_zoo_run_are_scored_by_their_paths_in_worker_processes(saved, tmp_path):  # noqa: F811
    """Tiny runs of both trainers; each path scored by the leaderboard's workers as the model's own loader acts."""
    from agents.training.train import TrainConfig, train
    from tests.agents.conftest import write_yaml

    out = tmp_path / "trained"
    config = TrainConfig(algo="ppo", hyperparams=write_yaml(tmp_path, -1.0), out=out, log_dir=tmp_path / "logs",
                         eval_freq=10_000, eval_episodes=1, progress_bar=False)  # fmt: skip
    train(config)
    zoo = tmp_path / "zoo"
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "sbw_gym/SteerByWireRandom-v1",
        "--gym-packages", "sbw_gym", "-conf", "agents/training/hyperparams/ppo.yml", "-n", "256",
        "--eval-freq", "-1", "--seed", "0", "--env-kwargs", "episode_duration:0.2", "-f", str(zoo),
        "-params", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1",
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    (run,) = (zoo / "ppo").iterdir()
    policies = dict(
        parse_policy_argument(text)
        for text in (f"trained={out}", f"trained-zip={out / 'model.zip'}", f"zoo={run}", f"raw={saved / 'raw.zip'}")
    )
    document = _score(policies, tmp_path / "board", jobs=2)
    errors = {}
    for e in document["episodes"]:
        errors.setdefault((e["scenario"], e["seed"]), {})[e["policy"]] = e["metrics"]["mean_abs_error"]
    # the folder and its model.zip are the same policy
    assert all(v["trained"] == v["trained-zip"] for v in errors.values())
