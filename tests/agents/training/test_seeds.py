"""``sbw-train --seeds``: one run per seed as Ray tasks, each run folder as a single ``sbw-train`` leaves it."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from agents.training.cli import config_from, main
from agents.training.seeds import parse_seeds

TINY = (
    "sbw_gym/SteerByWireRandom-v1:\n"
    "  n_timesteps: 600\n"
    "  policy: MlpPolicy\n"
    "  n_envs: 4\n"
    "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n"
    '  policy_kwargs: "dict(net_arch=[16])"\n'
    "  env_kwargs: {episode_duration: 0.2}\n"
    "  env_wrapper: [{sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}}]\n"
    "  n_steps: 32\n  batch_size: 64\n  n_epochs: 2\n"
)
ARGS = ["--algo", "ppo", "--hyperparams", "tiny.yml", "--eval-episodes", "1", "--eval-freq", "10000"]


@pytest.mark.parametrize(
    ("text", "seeds"), [("0-5", (0, 1, 2, 3, 4, 5)), ("3", (3,)), ("0,2,7", (0, 2, 7)), ("0-1, 9", (0, 1, 9))]
)
def test_seeds_are_a_range_or_a_list(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a", "-1", "1-", "0..5", "5-2", "1,1", "0-1000"])
def test_bad_seeds_are_named(text):
    with pytest.raises(ValueError, match="--seeds"):
        parse_seeds(text)


@pytest.mark.slow
def test_two_seeds_through_a_local_ray_leave_two_run_folders(tmp_path, monkeypatch, capsys):
    from agents.registry import load_network
    from agents.training.selection import candidates

    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    (tmp_path / "tiny.yml").write_text(TINY)
    assert main([*ARGS, "--seeds", "0-1", "--checkpoint-freq", "320"]) == 0
    out = capsys.readouterr().out
    assert "Ray: " in out and "2 of 2 runs done" in out
    networks = []
    for seed in (0, 1):
        run = tmp_path / "runs" / f"ppo-plain-s{seed}"
        meta = json.loads((run / "model" / "metadata.json").read_text())
        assert meta["seed"] == seed and meta["timesteps"] >= 600 and meta["threads"] == 1
        # the metadata records the single command that makes this run again
        single = config_from(meta["command"].split()[1:])
        assert single.seed == seed and single.hyperparams.name == "tiny.yml"
        assert (run / "progress.csv").is_file() and list(run.glob("events.out.tfevents.*"))
        assert [c.timesteps for c in candidates(run, 320)] == [320, 640]  # what selection scores
        networks.append(load_network("ppo", run / "model" / "model.zip").state_dict())
    assert any(not (networks[0][k] == networks[1][k]).all() for k in networks[0])
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["ppo-plain-s0", "ppo-plain-s1"]


@pytest.mark.slow
def test_a_failing_run_is_reported_and_the_other_finishes(tmp_path, monkeypatch):
    from agents.training.seeds import train_runs

    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    (tmp_path / "tiny.yml").write_text(TINY)
    good = replace(config_from(ARGS), name="good", progress_bar=False)
    bad = replace(good, name="bad", seed=1, base="no_such_module:factory")  # fails on the worker, building its env
    lines = []
    outcomes = train_runs([bad, good], runs_dir=tmp_path / "runs", report=lines.append)
    assert [o.name for o in outcomes] == ["bad", "good"]
    assert "cannot import module 'no_such_module'" in outcomes[0].error
    assert outcomes[0].run_dir is None and not (tmp_path / "runs" / "bad").exists()
    assert outcomes[1].error is None and (outcomes[1].run_dir / "model" / "model.zip").is_file()
    assert any(line.startswith("bad: failed") and "no_such_module" in line for line in lines)
    assert [p.name for p in (tmp_path / "runs").iterdir()] == ["good"]


def test_per_scenario_takes_the_seeds_runs_as_one_glob(tmp_path, monkeypatch, capsys):
    from research.per_scenario import _expanded
    from research.per_scenario import main as per_scenario

    monkeypatch.chdir(tmp_path)
    for seed in (1, 0, 10):
        (tmp_path / "runs" / f"ppo-plain-s{seed}" / "model").mkdir(parents=True)
    (tmp_path / "runs" / "sac-plain-s0" / "model").mkdir(parents=True)
    assert _expanded(["runs/ppo-plain-s*/model", "ppo-residual-all"]) == [
        "runs/ppo-plain-s0/model",
        "runs/ppo-plain-s1/model",
        "runs/ppo-plain-s10/model",
        "ppo-residual-all",
    ]
    with pytest.raises(SystemExit) as exit_:
        per_scenario(["--seeds", "td3=runs/td3-plain-s*/model"])
    assert exit_.value.code == 2 and "'runs/td3-plain-s*/model' matches no model folder" in capsys.readouterr().err
