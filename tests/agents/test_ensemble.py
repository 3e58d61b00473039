"""An ensemble agent (:mod:`agents.ensemble`): the mean of its members' decisions, each on its own statistics."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.ensemble import DecisionMean, check_members
from agents.registry import MODELS_DIR, ModelFileError, load_network
from agents.saved import load_saved
from tests.agents.conftest import closed_loop

EVERY = MODELS_DIR / "ppo-residual-every"


def _member(folder: Path, into: Path) -> None:
    """Model folder ``folder``'s network, statistics and metadata (without ``plants``) as the member ``into``."""
    into.mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.pkl"):
        shutil.copy(folder / name, into / name)
    meta = json.loads((folder / "metadata.json").read_text())
    meta["agent"].pop("plants", None)
    (into / "metadata.json").write_text(json.dumps(meta))


def _ensemble(tmp_path: Path, *members: Path, **agent: object) -> Path:
    """An ensemble of ``members`` acting with the shipped ``ppo-residual-every``'s settings (and ``agent``)."""
    folder = tmp_path / "ensemble"
    names = [f"member-{i + 1}" for i in range(len(members))]
    for member, name in zip(members, names, strict=True):
        _member(member, folder / name)
    meta = json.loads((EVERY / "metadata.json").read_text())
    meta["agent"].pop("plants")
    meta["agent"].update(members=names, normalize_obs=False, **agent)
    (folder / "metadata.json").write_text(json.dumps(meta))
    return folder


@pytest.mark.parametrize("loader", [agents.load, load_saved], ids=["agents.load", "load_saved"])
def test_an_ensemble_of_one_network_twice_acts_as_that_network_alone_bit_for_bit(tmp_path, loader):
    folder = _ensemble(tmp_path, EVERY, EVERY)
    env = gym.make("sbw_gym/SteerByWireJitter-v1")
    alone = agents.registry.load_own("ppo-residual-every", env)
    np.testing.assert_array_equal(closed_loop(loader(str(folder), env), env), closed_loop(alone, env))


def test_an_ensemble_decides_the_mean_of_its_members_as_sb3_decides_them():
    """Two networks (the shipped agent's own and its bench network), each on its own statistics, against SB3's
    ``VecNormalize.normalize_obs`` and ``PPO.predict`` (float32) for each."""
    import pickle

    from stable_baselines3 import PPO

    folders = [EVERY, EVERY / "bench"]
    mean = DecisionMean(
        [
            (load_network("ppo", f / "model.zip"), agents.registry._normalization(f / "vecnormalize.pkl"))
            for f in folders
        ]
    )
    rng = np.random.default_rng(0)
    features = rng.normal(scale=3.0, size=(64, mean.networks[0].observation_space.shape[0])).astype(np.float32)
    expected = []
    for folder in folders:
        with (folder / "vecnormalize.pkl").open("rb") as handle:
            statistics = pickle.load(handle)
        model = PPO.load(folder / "model.zip", device="cpu")
        expected.append(model.predict(statistics.normalize_obs(features), deterministic=True)[0])
    decided, _ = mean.predict(features)
    assert decided.dtype == np.float32 and decided.shape == expected[0].shape
    np.testing.assert_allclose(decided, (expected[0] + expected[1]) / 2, atol=1e-6)
    # The two members differ on these features, so the mean is neither of them.
    assert np.abs(expected[0] - expected[1]).max() > 1e-2


def test_an_ensemble_decides_deterministically_only():
    network = load_network("ppo", EVERY / "model.zip")
    mean = DecisionMean([(network, None), (network, None)], name="pair")
    with pytest.raises(ValueError, match=r"deterministic: 'pair' is an ensemble.*got deterministic=False"):
        mean.predict(np.zeros((1, network.observation_space.shape[0]), np.float32), deterministic=False)
    with pytest.raises(ValueError, match=r"members: 'pair' needs two or more networks, got 1"):
        DecisionMean([(network, None)], name="pair")


@pytest.mark.parametrize(
    ("members", "message"),
    [
        ("member-1", "m/metadata.json: agent.members must list two or more member subfolders, got 'member-1'"),
        (["member-1"], "m/metadata.json: agent.members must list two or more member subfolders, got ['member-1']"),
        (["member-1", "../other"], "m/metadata.json: agent.members must be subfolder names, got '../other'"),
        (["a", "a"], "m/metadata.json: agent.members must name each subfolder once, got ['a', 'a']"),
    ],
)
def test_a_bad_members_list_is_one_line_naming_the_file_and_the_accepted_values(members, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        check_members(members, "m/metadata.json")


def test_a_member_missing_or_of_another_design_is_named(tmp_path):
    env = gym.make("sbw_gym/SteerByWireJitter-v1")
    folder = _ensemble(tmp_path, EVERY, EVERY)
    meta = json.loads((folder / "member-2" / "metadata.json").read_text())
    meta["agent"]["design"]["past"] = 0
    (folder / "member-2" / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"member-2/metadata.json: a member's agent.design must be the ensemble's"):
        agents.load(str(folder), env)
    shutil.rmtree(folder / "member-2")
    with pytest.raises(ModelFileError, match=r"model file .*member-2/metadata.json is missing"):
        agents.load(str(folder), env)


def test_the_shipped_pair_acts_on_the_bench_with_its_bench_ensemble():
    """``ppo-residual-pair``'s ``bench/`` is an ensemble too: its members' bench networks, averaged."""
    pair = MODELS_DIR / "ppo-residual-pair"
    bench, sim = gym.make("sbw_gym/SteerByWireBench-v1"), gym.make("sbw_gym/SteerByWire-v2")
    on_bench = closed_loop(agents.load("ppo-residual-pair", bench), bench)
    np.testing.assert_array_equal(on_bench, closed_loop(agents.load(str(pair / "bench"), bench), bench))
    assert np.abs(on_bench - closed_loop(agents.registry.load_own("ppo-residual-pair", bench), bench)).max() > 1e-3
    assert isinstance(agents.load("ppo-residual-pair", sim).model, DecisionMean)
