"""The network's pure models against independent answers: loss channels and the CAN bus.

Statistical tolerances are 4 standard errors (a two-sided 4-sigma band: a correct model fails one check with
probability about 6e-5), each standard error derived from the sample size as its comment says; seeds are fixed,
so a run repeats itself exactly.
"""

from __future__ import annotations

import heapq
import itertools
import math
import re

import numpy as np
import pytest

from sbw_gym.network import CanBus, LossChannel, _simulate, can_bus, loss_channel

SIGMAS = 4.0


def _runs(lost: np.ndarray) -> np.ndarray:
    """The lengths of the runs of consecutive True in ``lost``."""
    edges = np.diff(np.concatenate(([0], lost.astype(np.int8), [0])))
    return np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)


def _burst_by_absorption(channel: LossChannel) -> float:
    """The mean burst length from the burst's own chain: an answer independent of the module's formula.

    A burst starts at a loss after a delivered packet; its state then has the law ``alpha``, and it goes on while
    the next packet is lost too (the substochastic matrix ``M = P diag(loss)``): its expected length is
    ``alpha (I - M)^-1 1``.
    """
    p = np.array([[1 - channel.to_bad, channel.to_bad], [channel.to_good, 1 - channel.to_good]])
    loss = np.array([channel.loss_good, channel.loss_bad])
    w, v = np.linalg.eig(p.T)
    pi = np.real(v[:, np.argmin(np.abs(w - 1))])
    pi /= pi.sum()
    alpha = (pi * (1 - loss)) @ p * loss
    alpha /= alpha.sum()
    return float(alpha @ np.linalg.solve(np.eye(2) - p * loss, np.ones(2)))


# ---------------------------------------------------------------------------------------------------------------- loss


@pytest.mark.parametrize("p", [0.01, 0.1, 0.5])
def test_bernoulli_loss_rate_is_within_its_binomial_bound(p):
    n = 200_000
    lost = LossChannel.bernoulli(p).draw(np.random.default_rng(1), n)
    assert lost.dtype == np.bool_ and lost.shape == (n,)
    # binomial: the standard error of the observed rate is sqrt(p (1 - p) / n)
    assert abs(lost.mean() - p) <= SIGMAS * math.sqrt(p * (1 - p) / n)
    # independent: the next packet's loss does not depend on this one's
    both = np.mean(lost[1:] & lost[:-1])
    assert abs(both - p * p) <= SIGMAS * math.sqrt(p * p * (1 - p * p) * (1 + 2 * p) / n)


GE_CHANNELS = [
    LossChannel(to_bad=0.02, to_good=0.25),  # Gilbert: bursts of 4
    LossChannel(to_bad=0.05, to_good=0.5, loss_good=0.0, loss_bad=1.0),
    LossChannel(to_bad=0.03, to_good=0.2, loss_good=0.01, loss_bad=0.7),  # Gilbert-Elliott
    LossChannel(to_bad=0.3, to_good=0.4, loss_good=0.1, loss_bad=0.5),
]


@pytest.mark.parametrize("channel", GE_CHANNELS)
def test_gilbert_elliott_loss_rate_and_burst_length_against_the_formulas(channel):
    bad = channel.to_bad / (channel.to_bad + channel.to_good)
    expected = (1 - bad) * channel.loss_good + bad * channel.loss_bad
    assert channel.stationary_loss == pytest.approx(expected, rel=1e-12)
    assert channel.mean_burst == pytest.approx(_burst_by_absorption(channel), rel=1e-12)

    n = 1_000_000
    lost = channel.draw(np.random.default_rng(2), n)
    # The losses are a function of a stationary two-state chain (eigenvalue lam = 1 - to_bad - to_good) plus
    # independent noise, so Cov(L_0, L_k) = pi_B pi_G (loss_bad - loss_good)^2 lam^k for k >= 1, and the rate's
    # variance is (P(1 - P) + 2 pi_B pi_G dl^2 lam / (1 - lam)) / n.
    lam = 1 - channel.to_bad - channel.to_good
    dl = channel.loss_bad - channel.loss_good
    variance = (expected * (1 - expected) + 2 * bad * (1 - bad) * dl**2 * lam / (1 - lam)) / n
    assert abs(lost.mean() - expected) <= SIGMAS * math.sqrt(variance)

    # Mean burst: the ratio (losses / bursts) over 200 independent episodes, with the ratio estimator's
    # delta-method standard error from the episodes' spread.
    episodes = [channel.draw(np.random.default_rng(100 + r), 20_000) for r in range(200)]
    losses = np.array([e.sum() for e in episodes], dtype=float)
    bursts = np.array([_runs(e).size for e in episodes], dtype=float)
    ratio = losses.sum() / bursts.sum()
    residual = losses - ratio * bursts
    se = math.sqrt(np.var(residual, ddof=1) / len(episodes)) / bursts.mean()
    assert abs(ratio - channel.mean_burst) <= SIGMAS * se


def test_gilbert_bursts_are_geometric():
    channel = LossChannel.bursts(0.1, 3.0)
    runs = _runs(channel.draw(np.random.default_rng(3), 1_000_000))
    # P(length 1) = to_good = 1/3; binomial standard error over the observed bursts
    share = np.mean(runs == 1)
    assert abs(share - 1 / 3) <= SIGMAS * math.sqrt((1 / 3) * (2 / 3) / runs.size)


@pytest.mark.parametrize("loss, burst", [(0.01, 1.0), (0.1, 4.0), (0.3, 2.5), (0.5, 1.0), (2 / 3, 2.0), (0.0, 7.0)])
def test_bursts_round_trips(loss, burst):
    channel = LossChannel.bursts(loss, burst)
    assert channel.stationary_loss == pytest.approx(loss, rel=1e-12, abs=1e-15)
    if loss > 0:
        assert channel.mean_burst == pytest.approx(burst, rel=1e-12)
    assert channel.to_good == pytest.approx(1 / burst)


def test_bernoulli_mean_burst_and_state_independence():
    assert LossChannel.bernoulli(0.2).mean_burst == pytest.approx(1 / 0.8)
    assert math.isnan(LossChannel.bernoulli(0.0).mean_burst)


def test_loss_draw_is_deterministic_and_consumes_the_generator():
    channel = loss_channel("packet_loss", {"loss": 0.05, "burst": 3})
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    assert np.array_equal(channel.draw(a, 5000), channel.draw(b, 5000))
    assert a.random() == b.random()
    assert channel.draw(a, 0).shape == (0,)


# ------------------------------------------------------------------------------------------------------ loss arguments


def test_loss_channel_maps_its_arguments():
    assert loss_channel("packet_loss", 0) is None
    assert loss_channel("packet_loss", np.float32(0.0)) is None
    assert loss_channel("packet_loss", {"loss": 0.0, "burst": 2}) is None
    assert loss_channel("packet_loss", np.float64(0.25)) == LossChannel.bernoulli(0.25)
    assert loss_channel("packet_loss", {"loss": np.float64(0.1), "burst": np.int64(4)}) == LossChannel.bursts(0.1, 4)
    channel = LossChannel(0.1, 0.3, 0.01, 0.9)
    assert loss_channel("packet_loss", channel) is channel


@pytest.mark.parametrize(
    "value, error, names",
    [
        (True, TypeError, "packet_loss"),
        (np.bool_(True), TypeError, "packet_loss"),
        ("0.1", TypeError, "packet_loss"),
        (None, TypeError, "packet_loss"),
        ([0.1, 2], TypeError, "packet_loss"),
        (-0.1, ValueError, "packet_loss"),
        (1.0, ValueError, "packet_loss"),
        (float("nan"), ValueError, "packet_loss"),
        (float("inf"), ValueError, "packet_loss"),
        ({"loss": 0.1}, ValueError, "packet_loss"),
        ({"loss": 0.1, "burst": 2, "x": 1}, ValueError, "packet_loss"),
        ({"loss": 0.1, "burst": 0.5}, ValueError, "packet_loss['burst']"),
        ({"loss": 0.1, "burst": float("inf")}, ValueError, "packet_loss['burst']"),
        ({"loss": 0.1, "burst": True}, ValueError, "packet_loss['burst']"),
        ({"loss": 0.7, "burst": 2}, ValueError, "packet_loss['loss']"),
        ({"loss": -0.1, "burst": 2}, ValueError, "packet_loss['loss']"),
        ({"loss": "a", "burst": 2}, ValueError, "packet_loss['loss']"),
    ],
)
def test_loss_channel_refuses_bad_input_in_one_line(value, error, names):
    with pytest.raises(error) as caught:
        loss_channel("packet_loss", value)
    message = str(caught.value)
    assert names in message and "\n" not in message
    assert any(word in message for word in ("[0, 1)", ">= 1", "keys", "[0, "))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"to_bad": 1.5, "to_good": 0.1}, "to_bad"),
        ({"to_bad": 0.1, "to_good": -0.1}, "to_good"),
        ({"to_bad": 0.1, "to_good": 0.1, "loss_good": float("nan")}, "loss_good"),
        ({"to_bad": 0.1, "to_good": 0.1, "loss_bad": True}, "loss_bad"),
        ({"to_bad": 0.0, "to_good": 0.0}, "to_bad + to_good"),
        ({"to_bad": 1.0, "to_good": 0.0}, "stationary loss"),
        ({"to_bad": 0.1, "to_good": 0.1, "loss_good": 1.0, "loss_bad": 1.0}, "stationary loss"),
    ],
)
def test_a_loss_channel_is_validated_at_construction(kwargs, field):
    with pytest.raises(ValueError, match=re.escape(field)):
        LossChannel(**kwargs)


def test_bursts_and_bernoulli_name_their_arguments():
    with pytest.raises(ValueError, match=r"loss must be .*\[0, 0.5\]"):
        LossChannel.bursts(0.6, 1.0)
    with pytest.raises(ValueError, match="burst must be"):
        LossChannel.bursts(0.1, 0.9)
    with pytest.raises(ValueError, match=r"p must be .*\[0, 1\)"):
        LossChannel.bernoulli(1.0)
    # the limit itself is accepted: the bad state is then left after every packet and entered after every one
    assert LossChannel.bursts(0.5, 1.0).to_bad == 1.0


# ----------------------------------------------------------------------------------------------------------------- bus


def _reference_simulation(periods, phases, higher, transmission, period, n, start):
    """A plain event simulation of the bus, frame by frame with its own identity, from ``start``.

    Every frame of every message is generated; the pending ones wait in a heap ordered by (priority, release):
    background ``0 .. higher - 1``, our sensor, our command, then the rest of the background.
    """
    end = n * period + 1.0
    frames = []
    for i, (p, phase) in enumerate(zip(periods, phases, strict=True)):
        rank = i if i < higher else i + 2
        j = math.ceil((start - phase) / p)
        while phase + j * p < end:
            frames.append((phase + j * p, rank, -1))
            j += 1
    for k in range(math.ceil(start / period), n):
        frames.append((k * period, higher, k))
        frames.append((k * period, higher + 1, k))
    frames.sort()
    sensor, command = np.full(n, np.nan), np.full(n, np.nan)
    pending, t, next_frame = [], start, 0
    while next_frame < len(frames) or pending:
        while next_frame < len(frames) and frames[next_frame][0] <= t:
            release, rank, k = frames[next_frame]
            heapq.heappush(pending, (rank, release, k))
            next_frame += 1
        if not pending:
            t = frames[next_frame][0]
            continue
        rank, release, k = heapq.heappop(pending)
        t += transmission
        if k >= 0 and rank == higher:
            sensor[k] = t - release
        elif k >= 0:
            command[k] = t - release
        if k == n - 1 and rank == higher + 1:
            break
    return sensor, command


@pytest.mark.parametrize(
    "load, priority, period", [(0.1, 0.5, 1e-3), (0.3, 0.5, 1e-3), (0.45, 0.7, 1e-3), (0.6, 0.3, 2e-3)]
)
def test_the_bus_simulation_matches_a_plain_one_started_long_before(load, priority, period):
    # The compiled simulation starts just before the longest busy period; the plain one two seconds before. That
    # they agree checks the event logic and that the warm-up leaves no trace of the start.
    bus = CanBus(load, priority)
    periods, higher = bus.background(period)
    n = 600
    sensor, command = bus.draw(np.random.default_rng(11), n, period)
    phases = np.random.default_rng(11).random(periods.size) * periods
    ref_sensor, ref_command = _reference_simulation(periods, phases, higher, bus.transmission, period, n, -2.0)
    np.testing.assert_allclose(sensor, ref_sensor, rtol=0, atol=1e-9)
    np.testing.assert_allclose(command, ref_command, rtol=0, atol=1e-9)


def test_transmission_time_of_an_8_byte_frame():
    # Davis et al. 2007, eq. (1): (55 + 10 * 8) bits; at 500 kbit/s that is 0.27 ms
    bus = CanBus(0.2)
    assert bus.frame_bits == 55 + 10 * 8
    assert bus.transmission == pytest.approx(0.27e-3, rel=1e-12)
    assert CanBus(0.2, bitrate=1e6).transmission == pytest.approx(0.135e-3, rel=1e-12)


def test_an_idle_bus_delays_by_the_frames_alone():
    # no other traffic: the sensor frame goes at once, the command after it, whatever the period
    for period in (1e-3, 7.3e-3):
        bus = CanBus(0.0)
        sensor, command = bus.draw(np.random.default_rng(0), 100, period)
        assert np.allclose(sensor, 0.27e-3, rtol=0, atol=1e-15) and np.allclose(command, 0.54e-3, rtol=0, atol=1e-15)
        assert bus.mean_delays(period) == pytest.approx((0.27e-3, 0.54e-3))
        # the analysis has no offsets: it cannot tell that the command frame, lower than the sensor's, is never on
        # the bus when the next sensor frame is queued, so it counts one frame of blocking
        assert bus.worst_cases(period) == pytest.approx((0.54e-3, 0.54e-3))


def _episode_means(bus, period, episodes, n):
    means = np.array([[d.mean() for d in bus.draw(np.random.default_rng(s), n, period)] for s in range(episodes)])
    # episodes are independent (own phases), so their means are i.i.d.: standard error = spread / sqrt(episodes)
    return means.mean(axis=0), means.std(axis=0, ddof=1) / math.sqrt(episodes)


@pytest.mark.parametrize("load", [0.1, 0.3, 0.45])
def test_mean_delay_is_exact_without_higher_priority_traffic(load):
    # With no traffic above ours, a sensor frame waits only for the residual of the frame on the bus, and the
    # command for that and the sensor frame: Cobham's W0 = load C / 2 is then exact for any stationary traffic of
    # random phase, given that our frames leave no backlog at the next period (a 9.7 ms period, against a busy
    # period under 1 ms; incommensurate with the background's periods so that an episode samples many phases).
    period = 9.7e-3
    bus = CanBus(load, priority=0.0)
    mean, se = _episode_means(bus, period, 200, 500)
    assert np.all(np.abs(mean - bus.mean_delays(period)) <= SIGMAS * se + 1e-12)


@pytest.mark.parametrize("load, priority", [(0.1, 0.5), (0.3, 0.5), (0.3, 1.0), (0.45, 0.5), (0.45, 1.0)])
def test_mean_delay_bounds_the_periodic_traffic_as_poisson_would(load, priority):
    # With traffic above ours, the formula is the Poisson (M/G/1) answer. Superposed periodic streams of random
    # phase are less bursty than Poisson, and the M/D/1 wait bounds the N*D/D/1 wait from above (Roberts and
    # Virtamo 1991), so the formula is an upper bound, within 4 standard errors; Palm-Khintchine makes it close.
    # How close is measured, not derived: within 5% at the loads here (docs/network.md tabulates it).
    period = 9.7e-3
    bus = CanBus(load, priority)
    mean, se = _episode_means(bus, period, 200, 500)
    formula = np.array(bus.mean_delays(period))
    assert np.all(mean <= formula + SIGMAS * se)
    assert np.all(mean >= 0.95 * formula - SIGMAS * se)
    assert bus.mean_delay(period) == pytest.approx(formula.mean())


def test_delay_grows_with_load_and_with_the_traffic_above_ours():
    period = 1e-3
    loads, shares = (0.05, 0.2, 0.4), (0.0, 0.5, 1.0)
    for share in shares:
        formula = [CanBus(load, share).mean_delay(period) for load in loads]
        assert np.all(np.diff(formula) > 0)
        simulated = [_episode_means(CanBus(load, share), period, 40, 1000) for load in loads]
        for (low, low_se), (high, high_se) in itertools.pairwise(simulated):
            assert np.all(high - low > SIGMAS * np.hypot(low_se, high_se))
    for load in loads:
        formula = [CanBus(load, share).mean_delay(period) for share in shares]
        assert np.all(np.diff(formula) > 0)
        simulated = [_episode_means(CanBus(load, share), period, 40, 1000) for share in shares]
        # the sensor frame goes first of ours; for the command, more traffic above ours always costs
        for (low, low_se), (high, high_se) in itertools.pairwise(simulated):
            assert high[1] - low[1] > SIGMAS * math.hypot(low_se[1], high_se[1])


@pytest.mark.parametrize(
    "load, priority, period",
    [(0.1, 0.5, 1e-3), (0.3, 0.5, 1e-3), (0.3, 1.0, 1e-3), (0.45, 0.5, 1e-3), (0.45, 1.0, 1e-3), (0.3, 0.5, 9.7e-3)],
)
def test_sampled_delays_never_exceed_the_worst_case_which_is_reached(load, priority, period):
    bus = CanBus(load, priority)
    worst = bus.worst_cases(period)
    assert bus.worst_case(period) == max(worst)
    for seed in range(30):
        sensor, command = bus.draw(np.random.default_rng(seed), 2000, period)
        assert sensor.max() <= worst[0] + 1e-12 and command.max() <= worst[1] + 1e-12
        assert np.all(sensor >= bus.transmission - 1e-15) and np.all(command >= 2 * bus.transmission - 1e-15)
    # Davis's analysis is exact for CAN: the critical instant reaches it. At our release k = 50 every message
    # above ours is released too, and one below ours has just begun; the command then waits for all of it.
    periods, higher = bus.background(period)
    t0, eps = 50 * period, 1e-7
    phases = np.array(
        [(t0 if i < higher else t0 - eps if i == higher else t0 + p / 2) % p for i, p in enumerate(periods)]
    )
    sensor, command = _simulate(periods, phases, higher, bus.transmission, period, 400, 1.0)
    assert command.max() == pytest.approx(worst[1], abs=2 * eps)
    if higher < periods.size:  # the sensor is blocked by a lower frame too
        assert sensor.max() == pytest.approx(worst[0], abs=2 * eps)


def test_an_overloaded_bus_is_refused():
    # our two 0.27 ms frames every 1 ms take 0.54 of the bus: a load of 0.46 would fill it
    bus = CanBus(0.46)
    refusal = re.escape("bus_load must be < 1 - 0.54 = 0.46 so that the bus is not overloaded")
    for method in (bus.mean_delay, bus.worst_case, bus.check):
        with pytest.raises(ValueError, match=refusal):
            method(1e-3)
    with pytest.raises(ValueError, match=re.escape("bus_load must be < 1 - 0.54")):
        bus.draw(np.random.default_rng(0), 10, 1e-3)
    with pytest.raises(ValueError, match=re.escape("bus_load must be < 1 - 0.54")):
        can_bus(0.46, 0.5, 500e3, control_period=1e-3)
    assert can_bus(0.45, 0.5, 500e3, control_period=1e-3) == CanBus(0.45)
    assert CanBus(0.46, bitrate=1e6).worst_case(1e-3) > 0  # half the frame time: room enough


def test_bus_draw_is_deterministic():
    bus = CanBus(0.3, 0.4)
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    first, second = bus.draw(a, 5000, 1e-3), bus.draw(b, 5000, 1e-3)
    for x, y in zip(first, second, strict=True):
        assert x.dtype == np.float64 and x.shape == (5000,)
        assert np.array_equal(x, y)
    assert a.random() == b.random()
    other = bus.draw(np.random.default_rng(6), 5000, 1e-3)
    assert not np.array_equal(first[0], other[0])


# ------------------------------------------------------------------------------------------------------- bus arguments


def test_can_bus_maps_its_arguments():
    assert can_bus(None, 0.5, 500e3) is None
    assert can_bus(None, "anything", None) is None  # no bus: the other two are not used
    bus = can_bus(np.float32(0.25), np.float64(0.5), np.int64(1_000_000))
    assert bus == CanBus(float(np.float32(0.25)), 0.5, 1e6)
    assert type(bus.load) is float and type(bus.bitrate) is float


@pytest.mark.parametrize(
    "load, priority, bitrate, name",
    [
        (True, 0.5, 500e3, "bus_load"),
        ("0.3", 0.5, 500e3, "bus_load"),
        (-0.1, 0.5, 500e3, "bus_load"),
        (1.0, 0.5, 500e3, "bus_load"),
        (float("nan"), 0.5, 500e3, "bus_load"),
        (0.3, -0.1, 500e3, "bus_priority"),
        (0.3, 1.5, 500e3, "bus_priority"),
        (0.3, None, 500e3, "bus_priority"),
        (0.3, False, 500e3, "bus_priority"),
        (0.3, 0.5, 0, "bus_bitrate"),
        (0.3, 0.5, -5.0, "bus_bitrate"),
        (0.3, 0.5, float("inf"), "bus_bitrate"),
        (0.3, 0.5, "500k", "bus_bitrate"),
    ],
)
def test_can_bus_refuses_bad_input_in_one_line(load, priority, bitrate, name):
    with pytest.raises(ValueError) as caught:
        can_bus(load, priority, bitrate)
    message = str(caught.value)
    assert message.startswith(name + " must be") and "\n" not in message
    assert any(word in message for word in ("[0, 1)", "[0, 1]", "> 0"))


@pytest.mark.parametrize("period", [0.0, -1e-3, float("nan"), "1ms"])
def test_a_bad_control_period_is_refused(period):
    with pytest.raises(ValueError, match="control_period must be"):
        CanBus(0.2).mean_delay(period)


@pytest.mark.parametrize("frame_bits", [0, 1.5, True])
def test_frame_bits_must_be_a_whole_number(frame_bits):
    with pytest.raises(ValueError, match="frame_bits"):
        CanBus(0.2, frame_bits=frame_bits)
