"""The baselines that use the network's structure: the packet LQR and the LQR scheduled on the packets' timestamps."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import PRIVILEGED, env_arguments, make_policy
from baselines.packet_lqr import HORIZON, PacketLQR
from baselines.presets import preset_for
from sbw_gym import SteerByWireVectorEnv, nominal_model
from sbw_gym.evaluation import evaluate

RANDOM = {"reference": "random", "episode_duration": 1.0}
#: The fields a real networked controller has: nothing of the env's truth (the ``delay`` field is the oracle's).
PUBLIC = {"reference", "angle", "error", "angle_rate", "commands", "preview", "measurement_age", "command_delay"}


def _errors(name: str, seeds: list[int], **kwargs) -> np.ndarray:
    env = SteerByWireVectorEnv(num_envs=len(seeds), **kwargs, **env_arguments(name))
    return np.array([r.metrics.mean_abs_error for r in evaluate(make_policy(name, env), env=env, seeds=seeds)])


def test_the_network_baselines_ask_for_their_env_arguments_and_nothing_privileged():
    assert env_arguments("lqr-timestamps") == {"observe_network": True}
    assert env_arguments("lqr-packets") == {"horizon": HORIZON}
    assert env_arguments("lqr") == {} and env_arguments("lqr-delay-oracle") == {"observe_delay": True}
    assert not {"lqr-timestamps", "lqr-packets"} & PRIVILEGED
    for name in ("lqr-timestamps", "lqr-packets"):
        env = SteerByWireVectorEnv(num_envs=1, **RANDOM, **env_arguments(name))
        assert set(make_policy(name, env).fields) <= PUBLIC
    with pytest.raises(ValueError, match="schedule 'timestamps' reads the packets' timestamps: build it for an env "
                                         "made with observe_network=True"):  # fmt: skip
        make_policy("lqr-timestamps", SteerByWireVectorEnv(num_envs=1))
    with pytest.raises(ValueError, match="name must be one of"):
        env_arguments("nope")


def test_the_packet_lqr_sends_the_predictor_lqrs_command_where_the_actuator_plays_it():
    """No loss, a fixed delay of N periods: entry N of each packet is the predictor LQR's command, and the loop its."""
    kwargs = {**RANDOM, "delay": 0.04}
    plain = SteerByWireVectorEnv(num_envs=2, **kwargs)
    packets = SteerByWireVectorEnv(num_envs=2, horizon=HORIZON, **kwargs)
    lqr = evaluate(make_policy("lqr", plain), env=plain, seeds=[3, 4], record=True)
    packet = evaluate(make_policy("lqr-packets", packets), env=packets, seeds=[3, 4], record=True)
    for a, b in zip(lqr, packet, strict=True):
        np.testing.assert_array_equal(a.trajectory.current, b.trajectory.current)
        np.testing.assert_array_equal(a.trajectory.angle, b.trajectory.angle)
    # Step by step on the same observations: entries < N are the commands already planned for those periods.
    policy, reference = make_policy("lqr-packets", packets), make_policy("lqr", plain)
    obs, _ = packets.reset(seed=[3, 4])
    n, sent = 40, []
    for k in range(120):
        packet, _ = policy.predict(obs, episode_start=np.full(2, k == 0))
        action, _ = reference.predict(obs, episode_start=np.full(2, k == 0))
        assert packet.shape == (2, HORIZON)
        np.testing.assert_array_equal(packet[:, n], action[:, 0])
        sent.append(action[:, 0])
        if k >= n:
            np.testing.assert_array_equal(packet[:, :n], np.array(sent[k - n : k]).T)
        obs, *_ = packets.step(packet)


def test_the_packet_lqr_bridges_lost_packets_better_than_holding_the_last_command():
    """20% of the command packets lost in bursts of 4, the delay drawn in 20-100 ms: measured over six seeds."""
    kwargs = {**RANDOM, "episode_duration": 2.0, "delay": (0.02, 0.1), "packet_loss": {"loss": 0.2, "burst": 4.0}}
    seeds = list(range(6))
    held, packets = _errors("lqr", seeds, **kwargs), _errors("lqr-packets", seeds, **kwargs)
    assert packets.mean() < 0.97 * held.mean()
    # With no loss the two are within a hair: the gain is the lost packets' bridging.
    lossless = {k: v for k, v in kwargs.items() if k != "packet_loss"}
    assert _errors("lqr-packets", seeds, **lossless).mean() == pytest.approx(
        _errors("lqr", seeds, **lossless).mean(), rel=0.01
    )


def test_the_packet_lqr_refuses_a_horizon_its_command_cannot_reach():
    env = SteerByWireVectorEnv(num_envs=1, delay=0.09)
    with pytest.raises(ValueError, match="horizon must exceed the design's delay of 90 periods"):
        PacketLQR.from_env(env, horizon=90)
    with pytest.raises(ValueError, match="horizon must be an integer >= 1, got 0"):
        PacketLQR.from_env(env, horizon=0)
    with pytest.raises(ValueError, match=r"plan must be one of \('feedforward', 'closed-loop'\), got 'x'"):
        PacketLQR.from_env(env, plan="x")
    closed = PacketLQR.from_env(env, horizon=100, plan="closed-loop", **preset_for("lqr", False).kwargs)
    obs, _ = SteerByWireVectorEnv(num_envs=1, delay=0.09, horizon=100).reset(seed=0)
    assert closed.predict(obs)[0].shape == (1, 100)


def test_the_timestamp_lqr_schedules_the_delay_the_packets_report():
    """A fixed command delay and no sensor link: once the actuator's first report is back, N is that delay."""
    env = SteerByWireVectorEnv(num_envs=2, delay=0.07, observe_network=True, **RANDOM)
    policy = make_policy("lqr-timestamps", env)
    layout = nominal_model(env).layout
    obs, _ = env.reset(seed=[0, 1])
    lags = []
    for k in range(200):
        action, _ = policy.predict(obs, episode_start=np.full(2, k == 0))
        lags.append(policy._state["lag"][:, 0].copy())
        obs, *_ = env.step(action)
    lags = np.array(lags)
    reported = np.flatnonzero(obs[:, layout.index("command_delay")] > 0)
    assert len(reported) == 2
    assert (lags[80:] == 70).all()  # the report arrives with the first command, 70 periods in
    assert (lags[:70] == 20).all()  # before it: the shortest candidate (no report yet, the age is 0)


def test_the_timestamp_lqr_adds_the_sensor_links_delay_and_skips_held_measurements():
    """With a sensor link N is the new measurement's age plus the command delay; a held one updates nothing."""
    kwargs = {**RANDOM, "delay": 0.05, "sensor_delay": 0.012, "sensor_packet_loss": {"loss": 0.3, "burst": 3.0}}
    env = SteerByWireVectorEnv(num_envs=1, observe_network=True, **kwargs)
    policy = make_policy("lqr-timestamps", env)
    layout = nominal_model(env).layout
    obs, _ = env.reset(seed=2)
    ages, lags, fresh = [], [], []
    for k in range(400):
        ages.append(obs[0, layout.index("measurement_age")])
        action, _ = policy.predict(obs, episode_start=np.array([k == 0]))
        lags.append(policy._state["lag"][0, 0])
        fresh.append(policy._state["fresh"][0, 0])
        obs, *_ = env.step(action)
    ages, lags, fresh = np.array(ages), np.array(lags), np.array(fresh, dtype=bool)
    held = np.r_[False, np.isclose(ages[1:], ages[:-1] + 1e-3)]
    assert held.any() and (fresh == ~held).all()
    late = np.arange(400) > 100
    assert (lags[late & fresh] == 62).all()  # 12 ms of age + 50 ms of command delay
    assert (lags[late] == 62).all()  # a held measurement keeps the last new one's lag


def test_the_timestamp_lqr_beats_the_nominal_lqr_on_the_network_id():
    """Told each episode's loop delay by its timestamps, the LQR tracks better than designed for the middle one."""
    from sbw_gym.registration import NETWORK

    seeds = list(range(4))
    kwargs = {**NETWORK, "episode_duration": 2.0}
    assert _errors("lqr-timestamps", seeds, **kwargs).mean() < _errors("lqr", seeds, **kwargs).mean()
