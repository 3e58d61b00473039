"""The network inside the compiled step, against theory and against replays written independently of the kernel.

The models themselves (loss channels, the CAN bus) are tested in
``test_network_models.py``; these tests check what the env makes of them. Every
statistical tolerance is four standard errors of the sample it is measured on.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sbw_gym  # noqa: F401  (registers the ids)
from sbw_gym.env import SteerByWireEnv
from sbw_gym.network import LossChannel
from sbw_gym.registration import ENV_IDS
from sbw_gym.vector_env import SteerByWireVectorEnv

T = 1e-3  # the default control period


def _run(env, actions, seed=0):
    """Step ``env`` through ``actions`` (one row per step); the infos and observations of every step."""
    obs, _ = env.reset(seed=seed)
    infos, observations = [], [obs]
    for action in actions:
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        observations.append(obs)
        if terminated or truncated:
            break
    return infos, np.array(observations)


def _sine(steps, horizon=1):
    k = np.arange(steps)[:, None] + np.arange(horizon)[None, :]
    return (0.4 * np.sin(2 * np.pi * 1.3 * k * T)).astype(np.float32)


@pytest.mark.parametrize("env_id", ["sbw_gym/SteerByWire-v2", "sbw_gym/SteerByWireJitter-v1"])
def test_packet_loss_loses_that_share_of_the_command_packets(env_id):
    p, n = 0.2, 5000
    env = gym.make(env_id, packet_loss=p)
    infos, _ = _run(env, _sine(n))
    metrics = infos[-1]["episode_metrics"]
    assert metrics["packets_sent"] == n
    lost = sum(math.isnan(info["delay"]) for info in infos)
    assert lost == metrics["packets_lost"]
    assert abs(lost / n - p) < 4 * math.sqrt(p * (1 - p) / n)


@pytest.mark.parametrize("env_id", [env_id for env_id in ENV_IDS if "Network" not in env_id])
def test_a_network_that_is_off_changes_nothing(env_id):
    # every network argument at its "off" value, passed explicitly: the same trajectory to the bit
    off = {"packet_loss": 0.0, "sensor_delay": 0.0, "sensor_packet_loss": {"loss": 0.0, "burst": 3.0},
           "bus_load": None, "horizon": 1}  # fmt: skip
    plain, plain_obs = _run(gym.make(env_id), _sine(400))
    quiet, quiet_obs = _run(gym.make(env_id, **off), _sine(400))
    np.testing.assert_array_equal(plain_obs, quiet_obs)
    assert [i["current"] for i in plain] == [i["current"] for i in quiet]


def test_a_lost_command_leaves_the_last_one_applied():
    # no delay: the plant applies this step's command unless its packet was lost, then the newest one that was not
    env = SteerByWireEnv(delay=0.0, packet_loss=0.5)
    actions = np.linspace(-0.9, 0.9, 300, dtype=np.float32)[:, None]
    infos, _ = _run(env, actions)
    held = 0.0
    for action, info in zip(actions[:, 0], infos, strict=False):
        if not math.isnan(info["delay"]):
            held = float(action) * env.config.max_current
        assert info["current"] == pytest.approx(held, rel=1e-6)


def test_stale_packets_are_never_applied():
    # each command encodes the step it was sent at, so the applied current tells which packet acts: it may hold,
    # never go back to an older packet, under jitter that reorders packets and losses on top
    steps = 3000
    env = SteerByWireEnv(delay=0.09, delay_jitter=0.03, packet_loss={"loss": 0.2, "burst": 3.0}, episode_duration=3.0)
    actions = (np.arange(steps, dtype=np.float32) / steps)[:, None]
    infos, _ = _run(env, actions)
    applied = np.array([info["current"] for info in infos])
    assert np.all(np.diff(applied) >= 0)
    metrics = infos[-1]["episode_metrics"]
    assert metrics["packets_stale"] > 100 and metrics["packets_lost"] > 100


def test_horizon_packets_play_entry_by_entry():
    # an independent replay: packet m (sent at t_m, arriving d later unless lost) plays entry min(k - m, K - 1) at
    # t_k once it is the newest packet to have arrived
    K, d, steps = 4, 0.0025, 400
    env = SteerByWireEnv(delay=d, horizon=K, packet_loss=0.4)
    values = (np.arange(steps)[:, None] * K + np.arange(K)[None, :]) / (steps * K)
    infos, _ = _run(env, values.astype(np.float32))
    lost = np.array([math.isnan(info["delay"]) for info in infos])
    arrival = np.where(lost, np.inf, np.arange(steps) * T + d)
    for k, info in enumerate(infos):
        now = (k + 1) * T + 1e-12  # the current acting at t_k+1
        arrived = np.flatnonzero(arrival <= now)
        if arrived.size == 0:
            expected = 0.0
        else:
            m = arrived.max()
            expected = np.float32(values[m, min(k + 1 - m, K - 1)]) * env.config.max_current
        assert info["current"] == pytest.approx(expected, rel=1e-6, abs=1e-9), k
    assert lost.sum() > 100


def test_the_sensor_link_shows_the_measurement_of_its_delay_ago():
    # 4.5 ms, read at the next control instant: the angle observed at t_k is the true angle of t_k-5
    env = SteerByWireEnv(params="sim", sensor_delay=0.0045, observe_network=True)
    infos, obs = _run(env, _sine(200))
    layout = env.nominal_model.layout
    true = np.array([0.0] + [info["angle"] for info in infos])
    seen = obs[:, layout.index("angle")]
    np.testing.assert_array_equal(seen[5:], true[:-5].astype(np.float32))
    assert [info["measurement_age"] for info in infos[10:]] == [pytest.approx(0.005)] * len(infos[10:])
    assert np.allclose(obs[10:, layout.index("measurement_age")], 0.005)


def test_lost_measurements_age_geometrically():
    # Bernoulli loss p on the sensor link, no delay: the age in periods is the run of losses before now,
    # P(age >= m) = p^m, mean p / (1 - p), variance p / (1 - p)^2 (samples correlated over runs: 4 SE of the
    # i.i.d. case times sqrt((1 + p) / (1 - p)), the run's autocorrelation)
    p, n = 0.3, 5000
    env = SteerByWireEnv(sensor_packet_loss=p, reference="random")
    infos, _ = _run(env, _sine(n))
    ages = np.array([info["measurement_age"] for info in infos]) / T
    mean = p / (1 - p)
    se = math.sqrt(p) / (1 - p) / math.sqrt(n) * math.sqrt((1 + p) / (1 - p))
    assert abs(ages.mean() - mean) < 4 * se
    assert np.all(np.abs(ages - np.round(ages)) < 1e-9)


def test_burst_loss_in_the_env_has_the_channels_rate_and_bursts():
    channel = LossChannel.bursts(0.1, 5.0)
    lost = []
    for seed in range(6):
        infos, _ = _run(SteerByWireEnv(packet_loss=channel), _sine(5000), seed=seed)
        lost.append([math.isnan(info["delay"]) for info in infos])
    lost = np.array(lost)
    runs = [len(run) for row in lost for run in "".join("x" if x else "." for x in row).split(".") if run]
    # a Gilbert channel's loss count has variance n p (1 - p) (1 + 2 (1 - q - r)/(q + r)) with q, r its transitions
    q, r = channel.to_bad, channel.to_good
    n = lost.size
    se = math.sqrt(0.1 * 0.9 * (1 + 2 * (1 - q - r) / (q + r)) / n)
    assert abs(lost.mean() - 0.1) < 4 * se
    # burst lengths are geometric with mean 5: standard deviation sqrt(5 * 4)
    assert abs(np.mean(runs) - 5.0) < 4 * math.sqrt(20.0 / len(runs))


def test_the_bus_delays_commands_by_its_queueing_mean():
    # no delay of its own: a command's delay is the bus's alone; at priority 0 (ours the highest) the M/G/1 mean
    # is exact (test_network_models). The other traffic's phases are drawn per episode and its pattern repeats
    # every 100 ms, so episodes, not packets, are the independent samples: 4 SE of 60 episodes' means. A 1 us
    # physics step resolves the delay.
    env = SteerByWireEnv(delay=0.0, bus_load=0.4, bus_priority=0.0, control_period=0.01, physics_step=1e-6,
                         episode_duration=2.0)  # fmt: skip
    means, every = [], []
    for seed in range(60):
        infos, _ = _run(env, _sine(200), seed=seed)
        delays = [info["delay"] for info in infos]
        means.append(np.mean(delays))
        every += delays
    bus = env.config.network.bus
    expected = bus.mean_delays(0.01)[1]
    assert abs(np.mean(means) - expected) < 4 * np.std(means) / math.sqrt(len(means)) + 1e-6
    assert max(every) <= bus.worst_case(0.01) + 1e-6
    assert min(every) >= 2 * bus.transmission - 1e-6  # after the sensor's frame, queued first


def test_the_actuator_reports_the_delay_of_the_packets_it_receives():
    env = SteerByWireEnv(delay=0.02, observe_network=True)
    _, obs = _run(env, _sine(60))
    reported = obs[:, env.nominal_model.layout.index("command_delay")]
    assert np.all(reported[:20] == 0.0)  # nothing has arrived in the first 20 ms
    np.testing.assert_allclose(reported[21:], 0.02, rtol=1e-6)


@pytest.mark.parametrize("kwargs", [{}, {"horizon": 5, "observe_network": True}])
def test_the_network_id_passes_gymnasiums_checker(kwargs):
    env = gym.make("sbw_gym/SteerByWireNetwork-v1", **kwargs)
    check_env(env.unwrapped)
    assert env.action_space.shape == (kwargs.get("horizon", 1),)


def test_a_rows_network_episode_is_the_same_in_any_batch():
    kwargs = {**gym.spec("sbw_gym/SteerByWireNetwork-v1").kwargs, "horizon": 3, "observe_network": True}
    venv = SteerByWireVectorEnv(num_envs=3, **kwargs)
    single = SteerByWireEnv(**kwargs)
    actions = _sine(300, 3)
    obs, _ = venv.reset(seed=[7, 8, 9])
    rows = [obs[1]]
    for action in actions:
        obs, *_ = venv.step(np.repeat(action[None, :], 3, axis=0))
        rows.append(obs[1])
    _, alone = _run(single, actions, seed=8)
    np.testing.assert_array_equal(np.array(rows), alone)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"horizon": 0}, r"horizon must be an integer >= 1"),
        ({"horizon": 201}, r"horizon must be an integer in \[1, history_length=200\]"),
        ({"packet_loss": 1.2}, r"packet_loss"),
        ({"sensor_packet_loss": -0.1}, r"sensor_packet_loss"),
        ({"bus_load": 0.9}, r"bus_load"),
        ({"bus_load": 0.2, "bus_priority": 2.0}, r"bus_priority"),
        ({"sensor_delay": -1.0}, r"sensor_delay"),
        ({"sensor_delay": 0.3}, r"sensor_delay: the longest delay"),
        ({"observe_network": "yes"}, r"observe_network must be True or False"),
    ],
)
def test_bad_network_arguments_are_one_line_errors(kwargs, message):
    with pytest.raises((ValueError, TypeError), match=message) as error:
        SteerByWireEnv(**kwargs)
    assert "\n" not in str(error.value)


def test_a_horizon_action_of_the_wrong_shape_is_refused():
    env = SteerByWireEnv(horizon=3)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(3,\)"):
        env.step(np.zeros(1, np.float32))
    venv = SteerByWireVectorEnv(num_envs=2, horizon=3)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 3\)"):
        venv.step(np.zeros((2, 1), np.float32))


def test_evaluate_scores_a_policy_that_sends_horizon_packets():
    # a plan of K commands per step through evaluate, against the same policy stepped by hand in the single env
    from sbw_gym.evaluation import evaluate

    K = 4

    class Planner:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            error = obs[:, 2:3].astype(np.float64)
            return np.clip(3.0 * error * np.linspace(1.0, 0.5, K)[None, :], -1, 1), state

        def reset(self):
            pass

    kwargs = {"delay": 0.03, "packet_loss": {"loss": 0.2, "burst": 3.0}, "horizon": K, "episode_duration": 0.5}
    result = evaluate(Planner(), seeds=(4,), env_kwargs=kwargs)[0]
    env = SteerByWireEnv(**kwargs)
    obs, _ = env.reset(seed=4)
    done = False
    while not done:
        action, _ = Planner().predict(obs[None, :])
        obs, _, terminated, truncated, info = env.step(action[0])
        done = terminated or truncated
    assert result.metrics._asdict() == pytest.approx(info["episode_metrics"], rel=1e-12)
