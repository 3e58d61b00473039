"""Building an ensemble from agents' folders, ``research.agents_v3.ensemble``."""

from __future__ import annotations

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.ensemble import DecisionMean
from research.agents_v3.ensemble import ensemble_meta, main

EVERY = agents.MODELS_DIR / "ppo-residual-every"


def test_the_ensemble_s_metadata_acts_on_the_mean_and_sums_the_members_training():
    meta = json.loads((EVERY / "metadata.json").read_text())
    built = ensemble_meta([meta, meta], ["member-1", "member-2"], ["a", "b"])
    assert built["agent"]["members"] == ["member-1", "member-2"]
    assert built["agent"]["normalize_obs"] is False and "plants" not in built["agent"]
    assert built["agent"]["supervisor"] == meta["agent"]["supervisor"]
    assert built["timesteps"] == 2 * meta["timesteps"] and built["seed"] == [meta["seed"]] * 2
    other = {**meta, "agent": {**meta["agent"], "base": "baselines.factories:lqr"}}
    with pytest.raises(ValueError, match=r"agents must share their acting settings: b differs from a in \['base'\]"):
        ensemble_meta([meta, other], ["member-1", "member-2"], ["a", "b"])
    # The bench's supervisor and filter may differ: the ensemble picks its own.
    filtered = {**meta, "agent": {**meta["agent"], "supervisor": None, "correction_filter": {"time_constant": 0.04}}}
    ensemble_meta([meta, filtered], ["member-1", "member-2"], ["a", "b"], ("supervisor", "correction_filter"))


def test_an_agent_without_a_bench_network_is_one_line(tmp_path, capsys):
    bare = tmp_path / "bare"
    shutil.copytree(EVERY, bare, ignore=shutil.ignore_patterns("bench"))
    meta = json.loads((bare / "metadata.json").read_text())
    meta["agent"].pop("plants")
    (bare / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(SystemExit) as exit_:
        main([str(EVERY), str(bare), "--out", str(tmp_path / "out")])
    assert exit_.value.code == 2
    assert f"agents must have a bench network (agent.plants.bench), {bare} has none" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_an_ensemble_of_one_agent_twice_is_written_whole_and_acts_as_that_agent(tmp_path, capsys):
    out = tmp_path / "pair"
    assert main([str(EVERY), str(EVERY), "--out", str(out), "--episodes", "2", "--filters", "0,0.05"]) == 0
    assert "| on | 0.05 |" in capsys.readouterr().out
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["agent"]["members"] == ["member-1", "member-2"] and "check" in meta
    env = gym.make("sbw_gym/SteerByWireJitter-v1")
    ensemble = agents.load(str(out), env)
    assert isinstance(ensemble.model, DecisionMean)
    obs, _ = env.reset(seed=3)
    alone = agents.registry.load_own("ppo-residual-every", env)
    np.testing.assert_array_equal(ensemble.predict(obs[None])[0], alone.predict(obs[None])[0])
