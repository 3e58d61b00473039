"""The benchmark's central flow, end to end: train through gym.make, score the file with ``--policy NAME=PATH``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
SBW_LEADERBOARD = Path(sys.executable).with_name("sbw-leaderboard")


@pytest.mark.slow
def test_plain_ppo_trained_through_gym_make_is_scored_by_the_leaderboard(tmp_path):
    """examples/mine.py (PPO on wrap(gym.make(id))) for one rollout, then the quick suite, --policy mine=mine.zip."""
    model = tmp_path / "mine.zip"
    env = {**os.environ, "SBW_MINE_MODEL": str(model)}
    trained = subprocess.run(
        [sys.executable, "examples/mine.py", "2000"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=600
    )
    assert trained.returncode == 0, trained.stderr[-2000:]
    assert "/ 2,000 decisions" in trained.stdout and f"wrote {model}" in trained.stdout  # it shows its progress
    out = tmp_path / "board"
    command = [str(SBW_LEADERBOARD), "--quick", "--only", "imc-allpole", "--policy", "mine=mine.zip"]
    scored = subprocess.run(
        [*command, "--out", str(out), "--no-plots", "--no-progress"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert scored.returncode == 0, scored.stderr[-2000:]
    document = json.loads((out / "results.json").read_text())
    assert not document["failures"]
    assert document["policies"]["mine"] == f"saved:{model}"
    assert {e["policy"] for e in document["episodes"]} == {"mine", "imc-allpole"}
    table = (out / "leaderboard.md").read_text()
    assert any(
        line.startswith("| ") and "`mine`" in line and line.split("|")[1].strip().isdigit()
        for line in table.splitlines()
    )


@pytest.mark.slow
def test_a_trained_agent_scores_through_policy_as_in_its_training_evaluation(tmp_path, monkeypatch):
    """sbw-train's own check episode and the leaderboard's scoring of the same model on that seed agree."""
    import gymnasium as gym

    from agents.training.train import CHECK_SEED, TrainConfig, train
    from leaderboard.precision import stored
    from leaderboard.results import METRICS
    from leaderboard.runner import run_suite
    from leaderboard.suite import Scenario, Suite

    yaml = tmp_path / "ppo.yml"
    yaml.write_text(
        "sbw_gym/SteerByWireRandom-v1:\n  n_timesteps: 256\n  policy: MlpPolicy\n  n_envs: 4\n"
        "  normalize: \"{'norm_obs': True, 'norm_reward': True}\"\n  policy_kwargs: \"dict(net_arch=[16])\"\n"
        "  env_kwargs: {episode_duration: 0.2}\n"
        "  env_wrapper: [{sbw_gym.wrappers.wrap: {decision_period: 10, history: 150, "
        "residual: 'baselines.factories:imc_allpole'}}]\n"
        "  n_steps: 32\n  batch_size: 64\n  n_epochs: 2\n"
    )
    out = tmp_path / "model"
    config = TrainConfig(algo="ppo", hyperparams=yaml, out=out, log_dir=tmp_path / "logs", eval_freq=10_000,
                         eval_episodes=1, progress_bar=False)  # fmt: skip
    meta = train(config).metadata
    assert meta["agent"]["base"] == "imc-allpole"
    spec = gym.spec("sbw_gym/SteerByWireRandom-v1").kwargs
    scenario = Scenario(
        "random-delay/random/20-150ms", "random-delay", "sim", spec["reference"], spec["delay"],
        seeds=(CHECK_SEED,), episode_duration=0.2,
    )  # fmt: skip
    monkeypatch.setenv("SBW_TEST_MODEL", str(out))
    policies = {"mine": "tests.leaderboard.policies:trained_agent"}
    document = run_suite(Suite("one", "t1", (scenario,)), policies, tmp_path / "board", progress=False).document
    (episode,) = document["episodes"]
    # the leaderboard stores the paper's metrics (leaderboard.results.METRICS) with 9 significant digits
    # (leaderboard/precision.py); the check episode keeps them all, and the packet counts beside them
    check = meta["check"]["metrics"]
    assert episode["metrics"] == {k: check[k] if k == "steps" else stored(check[k]) for k in METRICS}
