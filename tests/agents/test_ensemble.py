"""Ensembles of trained models: the mean decision, the shipped folder (``sbw-ensemble``) and its refusals."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.ensemble import NetworkEnsemble
from agents.make_ensemble import main as make_ensemble
from agents.policy import AgentPolicy, normalized
from agents.registry import ModelFileError, load_network
from agents.train import main as train_main
from agents.warm_start import check_compatible
from sbw_gym.evaluation import evaluate
from tests.agents.conftest import write_yaml


@pytest.fixture(scope="module")
def members(tmp_path_factory):
    """Two residual PPO models of one configuration (seeds 0 and 1) and one of another history."""
    root = tmp_path_factory.mktemp("members")
    folders = {}
    for name, seed, history in (("s0", 0, 150), ("s1", 1, 150), ("other", 0, 100)):
        out = root / name
        yaml = write_yaml(root, 0.0, history)
        args = ["--algo", "ppo", "--hyperparams", str(yaml), "--residual", "--seed", str(seed)]
        args += ["--out", str(out), "--log-dir", str(root / f"{name}-logs"), "--eval-freq", "10000"]
        assert train_main([*args, "--eval-episodes", "2", "--no-progress-bar"]) == 0
        folders[name] = out
    return folders


def network_and_statistics(folder):
    policy = agents.load(str(folder))
    return policy.network, policy.statistics


def test_ensemble_decision_is_the_mean_of_the_members(members):
    pairs = [network_and_statistics(members["s0"]), network_and_statistics(members["s1"])]
    features = np.random.default_rng(0).normal(size=(6, pairs[0][1][0].size))
    decisions, _ = NetworkEnsemble(pairs).predict(features)
    alone = [net.predict(normalized(features, stats), deterministic=True)[0].reshape(-1) for net, stats in pairs]
    assert not np.allclose(alone[0], alone[1])  # the seeds learned different networks
    np.testing.assert_allclose(decisions.reshape(-1), (alone[0] + alone[1]) / 2, rtol=1e-6)


def test_ensemble_of_one_acts_as_its_member(members):
    member = agents.load(str(members["s0"]))
    single = AgentPolicy(
        NetworkEnsemble([(member.network, member.statistics)]),
        member.features,
        None,
        base=member.base,
        residual_scale=member.residual_scale or 0.2,
    )
    kwargs = {**gym.spec("sbw_gym/SteerByWireRandom-v1").kwargs, "episode_duration": 0.3}
    a = evaluate(single, seeds=(3, 4), env_kwargs=kwargs)
    b = evaluate(agents.load(str(members["s0"])), seeds=(3, 4), env_kwargs=kwargs)
    assert [r.metrics for r in a] == [r.metrics for r in b]


def test_ensemble_refuses_no_members_and_recurrent_ones():
    with pytest.raises(ValueError, match="at least one"):
        NetworkEnsemble([])

    class Recurrent:
        lstm_hidden_state_shape = (1, 1, 8)

    with pytest.raises(ValueError, match="feed-forward"):
        NetworkEnsemble([(Recurrent(), None)])


@pytest.fixture(scope="module")
def shipped(members, tmp_path_factory):
    """The two seeds built into a models folder as ``ensemble``."""
    models = tmp_path_factory.mktemp("models")
    out = models / "ensemble"
    assert make_ensemble(["--out", str(out), "--eval-episodes", "2", str(members["s0"]), str(members["s1"])]) == 0
    return models


def test_built_ensemble_is_listed_loads_and_replays_its_check_episode(members, shipped):
    assert agents.available(shipped) == ["ensemble"]
    meta = agents.read_metadata("ensemble", shipped)
    assert [m["seed"] for m in meta["members"]] == [0, 1] and meta["seed"] == [0, 1]
    assert meta["command"].startswith("sbw-ensemble --out")
    for key in ("timesteps", "wall_time_s", "versions", "validation", "check"):
        assert key in meta
    assert meta["timesteps"] == sum(agents.read_metadata(str(members[s]))["timesteps"] for s in ("s0", "s1"))
    policy = agents.load("ensemble", models_dir=shipped)
    assert isinstance(policy.network, NetworkEnsemble) and len(policy.network) == 2
    check = meta["check"]
    env_kwargs = {**gym.spec(check["env_id"]).kwargs, **meta["env_kwargs"]}
    result = evaluate(policy, seeds=(check["seed"],), env_kwargs=env_kwargs)[0]
    assert result.metrics._asdict() == pytest.approx(check["metrics"], rel=1e-6)
    # each member is a copy of its source model
    for index, source in enumerate((members["s0"], members["s1"])):
        copied = load_network("ppo", shipped / "ensemble" / f"member-{index}" / "model.zip").state_dict()
        original = load_network("ppo", source / "model.zip").state_dict()
        assert all(np.array_equal(copied[k].numpy(), original[k].numpy()) for k in original)


def test_rebuilding_replaces_the_folder_whole(members, shipped, tmp_path):
    models = tmp_path / "models"
    out = models / "ensemble"
    for order in ((members["s0"], members["s1"]), (members["s1"], members["s0"])):
        assert make_ensemble(["--out", str(out), "--eval-episodes", "2", *map(str, order)]) == 0
    assert [m["seed"] for m in agents.read_metadata(str(out))["members"]] == [1, 0]
    assert sorted(p.name for p in models.iterdir()) == ["ensemble"]  # nothing left beside it


@pytest.mark.parametrize(
    ("case", "error", "message"),
    [
        ("one member", ValueError, "at least two"),
        ("another history", ValueError, "members must share design"),
        ("not a model", ValueError, "model folders with a metadata.json"),
        ("an ensemble", ValueError, "is an ensemble"),
        ("missing file", ModelFileError, "model.zip is missing"),
    ],
)
def test_bad_members_are_refused_and_leave_no_folder(members, shipped, tmp_path, case, error, message):
    broken = tmp_path / "broken"
    if case == "missing file":
        broken.mkdir()
        (broken / "metadata.json").write_text((members["s1"] / "metadata.json").read_text())
    named = {
        "one member": [members["s0"]],
        "another history": [members["s0"], members["other"]],
        "not a model": [members["s0"], tmp_path],
        "an ensemble": [members["s0"], shipped / "ensemble"],
        "missing file": [members["s0"], broken],
    }[case]
    out = tmp_path / "models" / "ensemble"
    with pytest.raises(error, match=message):
        make_ensemble(["--out", str(out), "--eval-episodes", "2", *map(str, named)])
    assert not out.exists() and not (out.parent.exists() and list(out.parent.iterdir()))


def test_eval_episodes_out_of_range_is_named(members, tmp_path):
    with pytest.raises(ValueError, match=r"eval_episodes must be in \[1, 50\]"):
        make_ensemble(["--out", str(tmp_path / "e"), "--eval-episodes", "0", str(members["s0"]), str(members["s1"])])


def test_a_warm_start_from_an_ensemble_is_refused(shipped):
    meta = json.loads((shipped / "ensemble" / "metadata.json").read_text())
    with pytest.raises(ValueError, match=r"--init must be a single model.*ensemble of 2"):
        check_compatible(shipped / "ensemble", "ppo", meta["agent"])
