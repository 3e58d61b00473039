"""The network group: policies that need env arguments get them, and the figure of error against loss."""

from __future__ import annotations

import pytest

from leaderboard.behaviour import assess_entry
from leaderboard.network_plot import draw_network_figure, loss_sweep, network_figure
from leaderboard.policies import env_arguments, is_privileged, scenario_env_kwargs
from leaderboard.runner import run_suite
from leaderboard.suite import DEFAULT_SUITE, Scenario, Suite
from leaderboard.table import leaderboard_markdown
from sbw_gym.registration import NETWORK

PNG = b"\x89PNG\r\n\x1a\n"
PACKETS = "baselines.factories:lqr_packets"
TIMESTAMPS = "baselines.factories:lqr_timestamps"


def _network(loss: float, load: float | None) -> Scenario:
    return Scenario(
        f"network/random/loss{loss:g}-bus{load}", "network", "sim", "random", NETWORK["delay"], seeds=(0, 1),
        episode_duration=0.3, packet_loss=loss, loss_burst=4.0, sensor_delay=NETWORK["sensor_delay"], bus_load=load,
        bus_priority=0.25,
    )  # fmt: skip


TINY = Suite("tiny-network", "t1", (_network(0.0, 0.4), _network(0.2, 0.4), _network(0.05, None)))


def test_a_policy_gets_its_env_arguments_and_is_not_privileged_by_them():
    scenario = DEFAULT_SUITE.scenario("network/random/loss0.1-bus0.4")
    assert env_arguments(PACKETS) == {"horizon": 200} and env_arguments(TIMESTAMPS) == {"observe_network": True}
    assert scenario_env_kwargs(PACKETS, scenario) == {**scenario.env_kwargs(), "horizon": 200}
    assert scenario_env_kwargs(TIMESTAMPS, scenario)["observe_network"] is True
    assert scenario_env_kwargs("baselines.factories:lqr_delay_oracle", scenario)["observe_delay"] is True
    assert not is_privileged(PACKETS) and not is_privileged(TIMESTAMPS)
    assert env_arguments("nowhere:x") == {}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    policies = {"lqr": "baselines.factories:lqr", "lqr-packets": PACKETS, "lqr-timestamps": TIMESTAMPS}
    return run_suite(TINY, policies, tmp_path_factory.mktemp("network"), progress=False, use_cache=False).document


def test_the_network_baselines_run_in_the_leaderboard_and_the_table_has_the_group(run):
    assert run["failures"] == []
    assert {(e["policy"], e["scenario"]) for e in run["episodes"]} == {
        (p, s.name) for p in ("lqr", "lqr-packets", "lqr-timestamps") for s in TINY.scenarios
    }
    table = leaderboard_markdown(run)
    assert "network (n=" in table and "`lqr-packets` †" not in table


def test_a_horizon_policy_has_a_behaviour_fingerprint_of_its_packets():
    fingerprint, batched, reason = assess_entry(PACKETS, TINY)
    assert reason is None and batched and len(fingerprint) == 16
    assert assess_entry("baselines.factories:lqr", TINY)[0] != fingerprint


def test_the_figure_draws_error_against_loss_per_family(run, tmp_path):
    names, load = loss_sweep(run["suite"]["scenarios"])
    assert load == 0.4 and sorted(names.values()) == [0.0, 0.2]
    figure = draw_network_figure(run, ["lqr-timestamps", "lqr", "lqr-packets"])
    (axis,) = figure.axes
    assert axis.get_title(loc="left").startswith("classical baselines; mean and 95% interval over 2 seeds")
    drawn = {line.get_gid(): list(line.get_xdata()) for line in axis.get_lines() if line.get_gid()}
    assert set(drawn) == {"lqr", "lqr-packets", "lqr-timestamps"}
    assert all(len(x) == 2 for x in drawn.values())
    assert network_figure(run, tmp_path / "network.png", ["lqr", "lqr-packets", "lqr-timestamps"])
    assert (tmp_path / "network.png").read_bytes().startswith(PNG)
    # A suite without a loss sweep draws nothing.
    plain = {**run, "suite": Suite("one", "1", (_network(0.05, None),)).to_dict()}
    assert network_figure(plain, tmp_path / "none.png", ["lqr"]) is False and not (tmp_path / "none.png").exists()


def test_the_network_baselines_build_for_every_scenario_of_the_suite():
    """One horizon fits every scenario: the packet LQR's command sits at its design delay's entry, up to 150 ms."""
    from leaderboard.jobs import policy_for
    from sbw_gym import SteerByWireVectorEnv

    for scenario in DEFAULT_SUITE.scenarios:
        for entry in (PACKETS, TIMESTAMPS):
            env = SteerByWireVectorEnv(num_envs=1, **scenario_env_kwargs(entry, scenario))
            observation, _ = env.reset(seed=0)
            actions, _ = policy_for(entry, env).predict(observation)
            assert actions.shape == (1, env.horizon), (entry, scenario.name)
