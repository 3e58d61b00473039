from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.plants import check_plants, plant_network
from agents.registry import MODELS_DIR, ModelFileError
from agents.saved import load_saved
from tests.agents.conftest import closed_loop

SOURCE = "m/metadata.json"
META = {"agent": {"plants": {"bench": "bench"}}}


def test_the_bench_plant_gets_its_network_and_every_other_plant_the_model_s_own():
    assert plant_network(META, gym.make("sbw_gym/SteerByWireBench-v1"), SOURCE) == "bench"
    assert plant_network(META, gym.make("sbw_gym/SteerByWireBenchRandom-v1"), SOURCE) == "bench"
    # The paper's plant, a randomized plant whose nominal model is the paper's, and no env at all.
    assert plant_network(META, gym.make("sbw_gym/SteerByWire-v2"), SOURCE) is None
    assert plant_network(META, gym.make("sbw_gym/SteerByWireRandomAll-v1"), SOURCE) is None
    assert plant_network(META, None, SOURCE) is None
    assert plant_network({"agent": {}}, gym.make("sbw_gym/SteerByWireBench-v1"), SOURCE) is None


@pytest.mark.parametrize(
    ("plants", "message"),
    [
        (["bench"], "m/metadata.json: agent.plants must map a plant preset to a subfolder, got ['bench']"),
        ({"rig": "rig"}, "m/metadata.json: agent.plants keys must be plant presets ['bench', 'sim'], got 'rig'"),
        ({"bench": "../other"}, "m/metadata.json: agent.plants['bench'] must be a subfolder name, got '../other'"),
        ({"bench": ".."}, "m/metadata.json: agent.plants['bench'] must be a subfolder name, got '..'"),
        ({"bench": ""}, "m/metadata.json: agent.plants['bench'] must be a subfolder name, got ''"),
    ],
)
def test_a_bad_plants_block_is_one_line_naming_the_file_and_the_accepted_values(plants, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        check_plants(plants, SOURCE)


def _model(tmp_path: Path, own: str, bench: str | None) -> Path:
    """A model folder: shipped model ``own``'s network, and shipped model ``bench``'s as its bench network."""
    folder = tmp_path / "composite"
    shutil.copytree(MODELS_DIR / own, folder)
    if bench is not None:
        shutil.copytree(MODELS_DIR / bench, folder / "bench")
        meta = json.loads((folder / "metadata.json").read_text())
        meta["agent"]["plants"] = {"bench": "bench"}
        (folder / "metadata.json").write_text(json.dumps(meta))
    return folder


@pytest.mark.parametrize("loader", [agents.load, load_saved], ids=["agents.load", "load_saved"])
def test_a_model_acts_with_its_bench_network_on_the_bench_and_with_its_own_elsewhere(tmp_path, loader):
    folder = _model(tmp_path, "ppo-residual-all", "ppo-residual-lqr")
    bench, sim = gym.make("sbw_gym/SteerByWireBench-v1"), gym.make("sbw_gym/SteerByWire-v2")
    composite_bench = closed_loop(loader(str(folder), bench), bench)
    np.testing.assert_array_equal(composite_bench, closed_loop(agents.load("ppo-residual-lqr", bench), bench))
    # The bench network differs from the model's own there, so the test tells the two apart.
    assert np.abs(composite_bench - closed_loop(agents.load("ppo-residual-all", bench), bench)).max() > 1e-3
    np.testing.assert_array_equal(
        closed_loop(loader(str(folder), sim), sim), closed_loop(agents.load("ppo-residual-all", sim), sim)
    )


def test_the_shipped_every_condition_agent_acts_on_the_bench_with_its_bench_network():
    bench = gym.make("sbw_gym/SteerByWireBench-v1")
    np.testing.assert_array_equal(
        closed_loop(agents.load("ppo-residual-every", bench), bench),
        closed_loop(agents.load(str(MODELS_DIR / "ppo-residual-every" / "bench"), bench), bench),
    )
    assert agents.load("ppo-residual-every", bench).correction_filter is not None


def test_a_missing_bench_network_is_a_model_file_error_naming_its_file(tmp_path):
    folder = _model(tmp_path, "ppo-residual-all", "ppo-residual-lqr")
    (folder / "bench" / "metadata.json").unlink()
    with pytest.raises(ModelFileError, match=re.escape(f"model file {folder / 'bench' / 'metadata.json'} is missing")):
        agents.load(str(folder), gym.make("sbw_gym/SteerByWireBench-v1"))
    agents.load(str(folder), gym.make("sbw_gym/SteerByWire-v2"))  # the paper's plant never reads it


def test_load_own_acts_with_the_model_s_own_network_on_every_plant_and_the_settings_given(tmp_path):
    from agents.registry import load_own

    bench = gym.make("sbw_gym/SteerByWireBench-v1")
    own = tmp_path / "own"
    shutil.copytree(MODELS_DIR / "ppo-residual-every", own, ignore=shutil.ignore_patterns("bench"))
    meta = json.loads((own / "metadata.json").read_text())
    del meta["agent"]["plants"]
    (own / "metadata.json").write_text(json.dumps(meta))
    np.testing.assert_array_equal(
        closed_loop(load_own("ppo-residual-every", bench), bench), closed_loop(agents.load(str(own), bench), bench)
    )
    policy = load_own("ppo-residual-every", bench, supervisor=None, correction_filter={"time_constant": 0.05})
    assert policy.supervisor is None and policy.correction_filter.time_constant == 0.05
