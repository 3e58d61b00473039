from __future__ import annotations

import json

import pytest

from agents.registry import MODELS_DIR
from baselines.presets import BENCH, SIM
from leaderboard.about import KINDS, describe
from leaderboard.policies import registered_policies
from leaderboard.results import validate
from leaderboard.runner import results_document
from tests.leaderboard.conftest import P, tiny_suite


def test_a_baseline_is_described_by_its_docstring_and_both_tunings():
    block = describe("imc-allpole", "baselines.factories:imc_allpole")
    assert block["kind"] == "baseline" and block["privileged"] is False
    assert block["description"] == "The paper's IMC_d: 2DOF IMC with the all-pole delay approximation."
    assert block["source"] == "baselines/factories.py"
    by_plant = {t["plant"]: t for t in block["tuning"]}
    assert by_plant["sim"]["kwargs"] == SIM["imc-allpole"].kwargs
    assert by_plant["bench"]["kwargs"] == BENCH["imc-allpole"].kwargs
    assert by_plant["sim"]["source"].startswith("Table 4")


def test_the_oracle_is_privileged():
    oracle = describe("lqr-delay-oracle", "baselines.factories:lqr_delay_oracle")
    assert oracle["privileged"] is True
    assert oracle["description"].endswith("(privileged: it needs the env's observe_delay=True).")
    assert describe("lqr", "baselines.factories:lqr")["privileged"] is False


def test_an_agent_is_described_by_its_metadata():
    meta = json.loads((MODELS_DIR / "ppo-residual-all" / "metadata.json").read_text())
    block = describe("sb3-ppo-residual-all", "agent:ppo-residual-all")
    assert block["kind"] == "agent"
    assert block["source"] == "agents/models/ppo-residual-all/metadata.json"
    training = block["training"]
    assert training["command"] == meta["command"] and training["command"].startswith("sbw-train ")
    assert training["env_id"] == meta["env_id"] and training["timesteps"] == meta["timesteps"]
    assert training["agent"]["base"] == meta["agent"]["base"]
    assert meta["env_id"] in block["description"] and "PPO" in block["description"]


def test_a_user_policy_and_a_broken_one():
    block = describe("prop", f"{P}:proportional")
    assert block["kind"] == "user" and block["source"] == "tests/leaderboard/policies.py"
    broken = describe("nope", "no_such_package.mod:make")
    assert broken["kind"] == "user" and broken["description"].startswith("cannot be imported: ")


def test_every_shipped_policy_gets_a_valid_block_in_the_results_document():
    policies = registered_policies()
    document = results_document(tiny_suite(), policies, {}, {})
    validate(document)  # the schema accepts the blocks
    assert sorted(document["about"]) == sorted(policies)
    assert {b["kind"] for b in document["about"].values()} <= set(KINDS)
    assert json.loads(json.dumps(document["about"])) == document["about"]  # plain JSON, so it round-trips
    assert results_document(tiny_suite(), policies, {}, {})["about"] == document["about"]  # deterministic


def test_the_schema_rejects_a_malformed_block():
    document = results_document(tiny_suite(), {"prop": f"{P}:proportional"}, {}, {})
    document["about"]["prop"]["kind"] = "wizard"
    with pytest.raises(ValueError, match=r"about\.prop\.kind"):
        validate(document)
    del document["about"]["prop"]["kind"]
    with pytest.raises(ValueError, match="kind"):
        validate(document)
