"""Every shipped model loads and replays the check episode recorded in its metadata."""

from __future__ import annotations

import gymnasium as gym
import pytest

import agents
from agents.residual import design_env
from sbw_gym.evaluation import evaluate


@pytest.mark.parametrize("name", agents.available())
def test_shipped_model_replays_its_check_episode(name):
    meta = agents.read_metadata(name)
    check = meta["check"]
    env_kwargs = {**gym.spec(check["env_id"]).kwargs, **meta.get("env_kwargs", {})}
    env = design_env(check["env_id"], meta.get("env_kwargs"))  # a residual agent's base is designed for it
    result = evaluate(agents.load(name, env), seeds=(check["seed"],), env_kwargs=env_kwargs)[0]
    # The tolerance, from the spread measured across instruction sets (research/cpu/spread.txt): since agents act in
    # float64 and the LQRs' designs are rounded to float32, the stand-ins for other CPUs give the same bits; before,
    # they moved these metrics by up to 1.9e-5 (relative). 1e-6 is 19 times finer than that spread, so its return
    # fails here, and a billion times coarser than the float64-sized differences (1e-15) left where nothing grows them.
    # A record made before the episode metrics counted packets holds the paper's metrics only: those are compared.
    metrics = result.metrics._asdict()
    assert {name: metrics[name] for name in check["metrics"]} == pytest.approx(check["metrics"], rel=1e-6)


@pytest.mark.parametrize("name", agents.available())
def test_shipped_model_is_small_and_documented(name):
    folder = agents.MODELS_DIR / name
    assert sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) < 5_000_000  # an ensemble's members too
    meta = agents.read_metadata(name)
    for key in ("command", "seed", "timesteps", "wall_time_s", "versions", "validation"):
        assert key in meta


def test_factory_form_builds_the_same_policy_for_an_env():
    names = agents.available()
    if not names:
        pytest.skip("no shipped model")
    for name in names:
        build = agents.factory(name)
        assert build.env_arguments == agents.env_arguments(name)
        env = gym.make_vec(
            "sbw_gym/SteerByWireRandom-v1", num_envs=2, vectorization_mode="vector_entry_point", **build.env_arguments
        )
        a = evaluate(build(env), env=env, seeds=(1, 2))
        b = evaluate(agents.make(env, name=name), env=env, seeds=(1, 2))
        assert [r.metrics for r in a] == [r.metrics for r in b]


def test_an_agent_sending_horizon_packets_names_the_env_arguments_it_needs():
    """Only the interface arguments of a model's env_kwargs (what it sends and sees) are env arguments it needs."""
    meta = {"env_kwargs": {"horizon": 120, "observe_network": True, "delay": 0.05}}
    from unittest import mock

    with mock.patch("agents.registry.read_metadata", return_value=meta):
        assert agents.env_arguments("any") == {"horizon": 120, "observe_network": True}
    with mock.patch("agents.registry.read_metadata", return_value={"env_kwargs": {}}):
        assert agents.env_arguments("any") == {}


@pytest.mark.parametrize("name", [n for n in agents.available() if agents.env_arguments(n)])
def test_a_model_needing_env_arguments_refuses_an_env_without_them(name):
    """Made on a scenario's env alone, an agent that sends horizon packets says which argument it needs."""
    arguments = agents.env_arguments(name)
    env = gym.make_vec("sbw_gym/SteerByWireNetwork-v1", num_envs=1, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=rf"sends packets of {arguments['horizon']} command\(s\) but the env takes 1"):
        agents.load(name, env)
    env = gym.make_vec(
        "sbw_gym/SteerByWireNetwork-v1", num_envs=1, vectorization_mode="vector_entry_point", **arguments
    )
    assert agents.load(name, env).plan.horizon == arguments["horizon"]
