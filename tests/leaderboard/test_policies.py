from __future__ import annotations

import numpy as np
import pytest

from leaderboard.policies import (
    PolicyError,
    build_policy,
    check_policy,
    load_factory,
    parse_policy_argument,
    registered_policies,
)
from tests.leaderboard.conftest import P


def test_parse_policy_argument():
    assert parse_policy_argument("a.b:c") == ("a.b:c", "a.b:c")
    assert parse_policy_argument("mine=a.b:c.d") == ("mine", "a.b:c.d")
    for bad in ("a.b", "a.b:", ":c", "x=a b:c", "bad name=a:b"):
        with pytest.raises(ValueError, match="--policy"):
            parse_policy_argument(bad)


def test_every_baseline_and_agent_is_registered_under_a_stable_name(monkeypatch):
    import agents
    import baselines

    monkeypatch.setattr(agents, "available", lambda: ["ppo-plain"])
    policies = registered_policies()
    for name, entry in baselines.POLICIES.items():
        assert policies[name] == entry
    assert policies["ppo-plain"] == "agent:ppo-plain"
    assert not any(name.startswith("sb3-") for name in policies)
    assert list(policies)[: len(baselines.POLICIES)] == list(baselines.POLICIES)


def test_agent_entries_load_the_model_for_the_env(monkeypatch):
    import agents

    calls = []
    monkeypatch.setattr(agents, "load", lambda name, env=None: calls.append((name, env)) or "model")
    assert load_factory("agent:ppo-plain")("the env") == "model"
    assert calls == [("ppo-plain", "the env")]


def test_build_and_check_report_the_reason():
    from sbw_gym import SteerByWireVectorEnv

    env = SteerByWireVectorEnv(num_envs=3)
    obs, _ = env.reset(seed=0)
    actions = check_policy(build_policy(f"{P}:proportional", env), obs)
    assert actions.shape == (3, 1) and np.all(np.abs(actions) <= 1)
    with pytest.raises(PolicyError, match="factory raised RuntimeError: this factory always fails"):
        build_policy(f"{P}:raises", env)
    with pytest.raises(PolicyError, match=r"predict returned actions of shape \(3, 2\), expected \(3, 1\)"):
        check_policy(build_policy(f"{P}:wrong_shape", env), obs)

    class NoTuple:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros((len(observation), 1))

    with pytest.raises(PolicyError, match=r"predict must return \(actions, state\), got a ndarray"):
        check_policy(NoTuple(), obs)
    with pytest.raises(PolicyError, match="without a predict"):
        build_policy("builtins:id", env)
