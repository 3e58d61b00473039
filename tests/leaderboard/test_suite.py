from __future__ import annotations

import gymnasium as gym
import pytest

from leaderboard.suite import (
    DEFAULT_SUITE,
    NETWORK_CONDITIONS,
    PLANTS,
    QUICK_SUITE,
    SUITE_V1,
    SUITE_V2,
    Scenario,
    Suite,
    get_suite,
)
from sbw_gym import PRESETS, SteerByWireVectorEnv, nominal_model
from sbw_gym.registration import ENV_IDS

# Changing the default suite's content changes this fingerprint. Then bump
# DEFAULT_SUITE's version (results record it) and update the pins here.
PUBLISHED = {
    ("sbw-suite", "1"): "30a11b93e9255774",
    ("sbw-suite", "2"): "88cf727354726288",
    ("sbw-suite", "3"): "cbcab515ac3b150a",
}


def test_published_suite_content_is_pinned_to_its_version():
    assert PUBLISHED[(DEFAULT_SUITE.name, DEFAULT_SUITE.version)] == DEFAULT_SUITE.fingerprint()
    assert PUBLISHED[(SUITE_V1.name, SUITE_V1.version)] == SUITE_V1.fingerprint()
    assert PUBLISHED[(SUITE_V2.name, SUITE_V2.version)] == SUITE_V2.fingerprint()
    assert get_suite("sbw-suite") is DEFAULT_SUITE and get_suite("sbw-suite", "1") is SUITE_V1
    assert get_suite("sbw-suite", "2") is SUITE_V2
    with pytest.raises(ValueError, match=r"version of suite 'sbw-suite' must be one of \['1', '2', '3'\], got '4'"):
        get_suite("sbw-suite", "4")


def test_version_2_moves_only_the_paper_group_to_the_registered_paper_env():
    """v2's paper scenarios are sbw_gym/SteerByWire-v2 at each delay; every other scenario is v1's."""
    v1 = {s.name: s for s in SUITE_V1.scenarios if s.group != "paper"}
    v2 = {s.name: s for s in SUITE_V2.scenarios if s.group != "paper"}
    assert v1 == v2
    paper = [s for s in SUITE_V2.scenarios if s.group == "paper"]
    assert [s.delay for s in paper] == [s.delay for s in SUITE_V1.scenarios if s.group == "paper"]
    assert {(s.reference, s.friction) for s in SUITE_V1.scenarios if s.group == "paper"} == {
        ("paper-ramp", "stick-slip")
    }
    registered = gym.make("sbw_gym/SteerByWire-v2").unwrapped.config
    for scenario in paper:
        config = SteerByWireVectorEnv(num_envs=1, **scenario.env_kwargs()).config
        assert config.friction == registered.friction == "coulomb"
        assert config.reference == registered.reference and config.params == registered.params
        assert config.delay.nominal == scenario.delay
    assert Suite.from_dict(SUITE_V1.to_dict()) == SUITE_V1
    assert "friction" not in SUITE_V1.to_dict()["scenarios"][0]


def test_version_3_adds_only_the_network_group_on_the_network_ids_links():
    """v3 is v2 and the network group: the links of SteerByWireNetwork-v1 at the listed loss rates and bus loads."""
    assert DEFAULT_SUITE.scenarios[: len(SUITE_V2.scenarios)] == SUITE_V2.scenarios
    network = DEFAULT_SUITE.scenarios[len(SUITE_V2.scenarios) :]
    assert {s.group for s in network} == {"network"}
    assert [(s.packet_loss, s.bus_load) for s in network] == list(NETWORK_CONDITIONS)
    assert all(len(s.seeds) >= 4 for s in network)  # enough episodes for an interval
    registered = gym.spec("sbw_gym/SteerByWireNetwork-v1").kwargs
    the_id = SteerByWireVectorEnv(num_envs=1, **registered).config.network
    for scenario in network:
        kwargs = scenario.env_kwargs()
        config = SteerByWireVectorEnv(num_envs=1, **kwargs).config
        assert config.delay.nominal == pytest.approx(0.06) and kwargs["delay"] == registered["delay"]
        assert config.network.sensor_delay == the_id.sensor_delay
        if scenario.packet_loss:
            assert config.network.command_loss.stationary_loss == pytest.approx(scenario.packet_loss)
            assert config.network.command_loss.mean_burst == pytest.approx(4.0)
            assert config.network.sensor_loss == config.network.command_loss
        else:
            assert config.network.command_loss is None and config.network.sensor_loss is None
        if scenario.bus_load is None:
            assert config.network.bus is None
        else:
            assert config.network.bus.load == scenario.bus_load and config.network.bus.priority == 0.25
    assert (
        DEFAULT_SUITE.scenario("network/random/loss0.05-bus0.4").env_kwargs()["packet_loss"]
        == (registered["packet_loss"])
    )
    # The network's fields enter a scenario's description only for a networked scenario (v1, v2 unchanged).
    assert "packet_loss" not in SUITE_V2.to_dict()["scenarios"][-1]
    assert DEFAULT_SUITE.to_dict()["scenarios"][-1]["bus_load"] == 0.7
    with pytest.raises(ValueError, match=r"packet_loss must be in \[0, 1\) and loss_burst >= 1"):
        Scenario("a", "g", "sim", "random", 0.09, packet_loss=1.0)


def test_fingerprint_changes_with_any_scenario_field():
    base = DEFAULT_SUITE.scenarios[0]
    changed = Scenario(**{**base.__dict__, "seeds": (0, 1)})
    other = Suite(DEFAULT_SUITE.name, DEFAULT_SUITE.version, (changed, *DEFAULT_SUITE.scenarios[1:]))
    assert other.fingerprint() != DEFAULT_SUITE.fingerprint()


def test_default_suite_covers_the_issue():
    s = DEFAULT_SUITE
    assert set(s.groups) == {"paper", "delay-sweep", "random-delay", "jitter", "bench", "mismatch", "network"}
    assert {sc.reference for sc in s.scenarios} == {
        "paper-ramp-v2",
        "bench-ramp",
        "bench-sine",
        "bench-chirp",
        "random",
    }
    fixed = {round(sc.delay * 1000) for sc in s.scenarios if sc.group == "delay-sweep"}
    assert fixed == {30, 60, 90, 120, 150}
    assert any(sc.delay == (0.02, 0.15) for sc in s.scenarios)
    assert any(sc.delay_jitter > 0 for sc in s.scenarios)
    assert {sc.plant for sc in s.scenarios} == {"sim", "bench", "mismatch-plus", "mismatch-minus"}
    # anything random has several seeds; deterministic scenarios need one
    for sc in s.scenarios:
        random = sc.reference == "random" or isinstance(sc.delay, tuple) or sc.delay_jitter or sc.plant == "bench"
        assert (len(sc.seeds) > 1) == bool(random), sc.name


def test_mismatched_plants_are_20_percent_off_and_controllers_see_the_paper_model():
    sim = PRESETS["sim"]
    plus, minus = PLANTS["mismatch-plus"], PLANTS["mismatch-minus"]
    assert plus.params.mass == pytest.approx(12.0) and minus.params.mass == pytest.approx(8.0)
    assert plus.params.damping == pytest.approx(0.8 * 297.4) and minus.params.damping == pytest.approx(1.2 * 297.4)
    assert plus.params.stiffness == pytest.approx(1.2 * 5060) and minus.params.stiffness == pytest.approx(0.8 * 5060)
    scenario = DEFAULT_SUITE.scenario("mismatch/random/mismatch-plus")
    env = SteerByWireVectorEnv(num_envs=1, **scenario.env_kwargs())
    assert env.config.params == plus.params
    assert nominal_model(env).params == sim


def test_quick_suite_is_a_prefix_subset_of_the_default():
    assert QUICK_SUITE.version == DEFAULT_SUITE.version
    for sc in QUICK_SUITE.scenarios:
        full = DEFAULT_SUITE.scenario(sc.name)
        assert full.seeds[: len(sc.seeds)] == sc.seeds
        assert {**full.__dict__, "seeds": sc.seeds} == sc.__dict__
    assert len(set(sc.group for sc in QUICK_SUITE.scenarios)) == 7


def test_suite_round_trips_through_its_dict():
    assert Suite.from_dict(DEFAULT_SUITE.to_dict()) == DEFAULT_SUITE


def test_bad_scenarios_and_names_are_refused():
    with pytest.raises(ValueError, match="plant must be one of"):
        Scenario("a", "g", "moon", "paper-ramp", 0.09)
    with pytest.raises(ValueError, match="reference must be one of"):
        Scenario("a", "g", "sim", "zigzag", 0.09)
    with pytest.raises(ValueError, match="friction must be one of 'stick-slip', 'coulomb', 'none', got 'sticky'"):
        Scenario("a", "g", "sim", "paper-ramp", 0.09, friction="sticky")
    with pytest.raises(ValueError, match="seeds must be distinct integers >= 0"):
        Scenario("a", "g", "sim", "paper-ramp", 0.09, seeds=(1, 1))
    sc = Scenario("a", "g", "sim", "paper-ramp", 0.09)
    with pytest.raises(ValueError, match="scenario names must be unique"):
        Suite("s", "1", (sc, sc))
    with pytest.raises(ValueError, match="suite must be one of"):
        get_suite("nope")


def test_tracking_plots_use_the_paper_ramp_at_90_ms_and_the_bench_references_on_the_bench():
    names = [s.name for s in DEFAULT_SUITE.tracking_scenarios()]
    assert names == [
        "paper/paper-ramp-v2/90ms",
        "bench/bench-ramp/45ms",
        "bench/bench-sine/45ms",
        "bench/bench-chirp/45ms",
    ]


def test_every_scenario_has_the_observation_space_of_every_registered_id():
    space = gym.make(ENV_IDS[0]).observation_space
    for scenario in DEFAULT_SUITE.scenarios:
        assert SteerByWireVectorEnv(num_envs=1, **scenario.env_kwargs()).single_observation_space == space
