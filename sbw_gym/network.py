"""The network between sensor, controller and actuator: packet loss and a shared CAN bus.

Two links carry one packet per control period each: the sensor packet
(sensor -> controller) and the command packet (controller -> actuator). This
module holds their pure models; every random number of an episode is drawn
at reset, through :meth:`LossChannel.draw` and :meth:`CanBus.draw`.

Loss: the Gilbert-Elliott channel
---------------------------------
A two-state Markov chain, good (G) and bad (B), one step per packet. In state
G a packet is lost with probability ``loss_good``, in B with ``loss_bad``;
between packets the state moves G -> B with probability ``to_bad`` and
B -> G with ``to_good``. The first packet's state is drawn from the stationary
distribution ``pi_B = to_bad / (to_bad + to_good)``, so an episode starts in
the channel's long run. Then (Gilbert 1960, Elliott 1963)

- stationary loss ``P(L) = (1 - pi_B) loss_good + pi_B loss_bad``;
- mean burst length (a burst: a maximal run of consecutive losses)
  ``P(L) / (P(L) - P(L, L))``, where ``P(L, L) = pi D P D 1`` is the long-run
  probability that two consecutive packets are both lost (``P`` the transition
  matrix, ``D = diag(loss_good, loss_bad)``). By ergodicity, losses per burst
  are the rate of losses over the rate at which bursts start, and a burst
  starts at every loss that follows a delivered packet. For independent
  losses (Bernoulli(p)) it is ``1 / (1 - p)``; for Gilbert's channel
  (``loss_good = 0``, ``loss_bad = 1``) it is ``1 / to_good``.

:meth:`LossChannel.bursts` maps a loss rate ``p`` and a mean burst length
``L`` to Gilbert's channel: ``to_good = 1 / L`` and, from
``p = to_bad / (to_bad + to_good)``, ``to_bad = p / (L (1 - p))``; it needs
``to_bad <= 1``, i.e. ``p <= L / (L + 1)``. :meth:`LossChannel.bernoulli`
is Gilbert's channel with ``to_bad = p``, ``to_good = 1 - p``: the next state
is bad with probability ``p`` from either state, so the losses are
independent.

Delay: a CAN bus shared with other ECUs
---------------------------------------
CAN arbitrates by priority and does not preempt: a frame in transmission
finishes, then the highest-priority pending frame goes. Every frame here is
an 8-byte standard data frame, ``frame_bits = 135`` bits with worst-case bit
stuffing and the interframe space (Davis et al. 2007, eq. (1):
``(55 + 10 * 8)`` bit times), so ``C = frame_bits / bitrate``: 0.27 ms at
500 kbit/s.

Our two messages are periodic with the control period ``T``: sensor packet
``k`` and command packet ``k`` are both queued at ``t_k = k T``, the sensor's
ID having the higher priority of the two. They sit at one priority level
between the other ECUs' traffic: a share ``priority`` of the background load
``load`` has higher IDs than ours, the rest lower.

The background is many periodic messages, as automotive CAN traffic is: each
side (higher, lower) is filled with one-frame messages whose periods cycle
through the common CAN periods 10, 20, 50 and 100 ms until the next would
exceed that side's load, and one more message, with the period that makes the
side's utilization exactly its share of ``load``, takes up the remainder.
Within a side, shorter periods have higher priority (deadline-monotonic IDs);
this does not change our delays, since all frames are the same length. Each
background message's phase is drawn uniformly over its period at every reset:
the other ECUs are not synchronized with ours. This model has both references'
answers:

- its superposition of many independent periodic streams is close to Poisson
  (the Palm-Khintchine theorem), so the M/G/1 non-preemptive priority mean
  (Cobham 1954; the model Wang et al. 2013 measured on a CAN bench) holds
  approximately, :meth:`CanBus.mean_delay`;
- it is periodic, so the worst-case response-time analysis of Davis, Burns,
  Bril and Lukkien (2007) bounds every delay exactly,
  :meth:`CanBus.worst_case`.

Poisson background would make the M/G/1 mean exact but leave no finite worst
case, and a bus without one is not what a steer-by-wire designer is given.

:meth:`CanBus.draw` simulates the bus event by event (compiled): our two
messages and every background frame, non-preemptive fixed priority, from a
start early enough that the bus is in its long run at ``t = 0`` (from before
the longest busy period the message set can have, so the schedule from the
first idle instant on is the one an infinitely old bus would have). A packet's
delay is the time from its queuing to the end of its transmission.

The mean delay
~~~~~~~~~~~~~~
Cobham's mean-value analysis, for our pair arriving to the background traffic
treated as Poisson. At a random instant, the frame in transmission has a mean
residual ``W0 = load C / 2`` (deterministic frames: ``E[C^2] / (2 E[C])``
times the utilization), and the higher-priority queue holds a mean work of
``rho_H W_H``, ``W_H = W0 / (1 - rho_H)`` being that class's own wait and
``rho_H = priority * load``. A frame waits for that work and for all the
higher-priority work that arrives meanwhile (a busy period: ``V / (1 - rho_H)``
for initial work ``V``), so

- sensor: ``d_S = W0 / (1 - rho_H)^2 + C``;
- command, which also waits for the sensor frame: ``d_A = W0 / (1 - rho_H)^2
  + C / (1 - rho_H) + C``.

This is the M/G/1 priority formula ``W_p = W0 / ((1 - sigma_{p-1})
(1 - sigma_p))`` for a class of negligible own load, with the sensor frame
added to the command's work. It is exact for Poisson background and a control
period long against the bus's busy periods (our frames then leave no backlog
at the next ``t_k``), and at ``load = 0`` for any period (delays ``C`` and
``2 C``). Two effects move the simulated mean off it. Superposed periodic
streams of random phase are less bursty than Poisson, and the M/D/1 wait
bounds theirs from above (Roberts and Virtamo 1991): with a long period the
formula overestimates, by up to 5% at ``load = 0.45``. With a short period our
own frames (54% of a 500 kbit/s bus at 1 ms) push the other traffic later, so
the next pair more often finds the bus busy: the formula underestimates, by
10% at ``load = 0.3`` and up to threefold for the command at ``load = 0.45``,
``priority = 1``, where the bus is 99% busy. ``docs/network.md`` tabulates the
simulated means against it; for a nominal delay at such loads, average
:meth:`CanBus.draw` instead.

References
----------
- E. N. Gilbert, "Capacity of a burst-noise channel", Bell Syst. Tech. J. 39
  (1960). E. O. Elliott, "Estimates of error rates for codes on burst-noise
  channels", Bell Syst. Tech. J. 42 (1963).
- A. Cobham, "Priority assignment in waiting line problems", Oper. Res. 2 (1954).
- R. I. Davis, A. Burns, R. J. Bril, J. J. Lukkien, "Controller Area Network
  (CAN) schedulability analysis: refuted, revisited and revised", Real-Time
  Systems 35 (2007).
- J. W. Roberts, J. T. Virtamo, "The superposition of periodic cell arrival
  streams in an ATM multiplexer", IEEE Trans. Commun. 39 (1991).
- Wang et al., "Modeling and analysis of online delay of nonperiodic CAN
  message", Mathematical Problems in Engineering (2013).
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["BACKGROUND_PERIODS", "CanBus", "LossChannel", "can_bus", "loss_channel"]

#: The periods (s) the background messages cycle through: common CAN signal periods.
BACKGROUND_PERIODS = (0.010, 0.020, 0.050, 0.100)


def _is_real(value: object) -> bool:
    """Whether ``value`` is a real number (numpy's included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _probability(name: str, value: object) -> float:
    if not _is_real(value) or not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be a probability in [0, 1], got {value!r}")
    return float(value)


# ---------------------------------------------------------------------------------------------------------------- loss


@dataclass(frozen=True)
class LossChannel:
    """Gilbert-Elliott two-state channel.

    Per packet, in state good it is lost with probability ``loss_good``, in bad
    with ``loss_bad``; between packets the state moves good -> bad with
    probability ``to_bad`` and bad -> good with ``to_good``. Validated at
    construction: probabilities in [0, 1], ``to_bad + to_good > 0`` (else the
    stationary state is undefined) and a stationary loss below 1.
    """

    to_bad: float
    to_good: float
    loss_good: float = 0.0
    loss_bad: float = 1.0

    def __post_init__(self) -> None:
        for field in ("to_bad", "to_good", "loss_good", "loss_bad"):
            object.__setattr__(self, field, _probability(f"LossChannel.{field}", getattr(self, field)))
        if self.to_bad + self.to_good <= 0.0:
            raise ValueError(f"LossChannel: to_bad + to_good must be > 0, got {self.to_bad!r} + {self.to_good!r}")
        if self.stationary_loss >= 1.0:
            raise ValueError(f"LossChannel: the stationary loss must be < 1 (some packets delivered), got {self!r}")

    @classmethod
    def bernoulli(cls, p: float) -> LossChannel:
        """Independent losses with probability ``p`` (0 <= p < 1)."""
        if not _is_real(p) or not 0.0 <= p < 1.0:
            raise ValueError(f"p must be a loss probability in [0, 1), got {p!r}")
        return cls(to_bad=float(p), to_good=1.0 - float(p))

    @classmethod
    def bursts(cls, loss: float, burst: float) -> LossChannel:
        """Gilbert's channel with stationary loss ``loss`` and mean burst length ``burst`` packets.

        ``to_good = 1 / burst`` and ``to_bad = loss / (burst (1 - loss))``
        (``loss_good = 0``, ``loss_bad = 1``); accepted: ``burst >= 1`` and
        ``0 <= loss <= burst / (burst + 1)``, where ``to_bad`` reaches 1.
        """
        return _bursts(loss, burst, "loss", "burst")

    @property
    def stationary_bad(self) -> float:
        """The long-run fraction of packets sent in the bad state."""
        return self.to_bad / (self.to_bad + self.to_good)

    @property
    def stationary_loss(self) -> float:
        """The long-run fraction of packets lost."""
        bad = self.stationary_bad
        return (1.0 - bad) * self.loss_good + bad * self.loss_bad

    @property
    def mean_burst(self) -> float:
        """The mean length of a run of consecutive losses (packets); nan if no packet is ever lost.

        Exact for any Gilbert-Elliott channel: ``P(L) / (P(L) - P(L, L))``
        (see the module's docstring).
        """
        lost = self.stationary_loss
        if lost == 0.0:
            return math.nan
        bad = self.stationary_bad
        pi = np.array([1.0 - bad, bad])
        transition = np.array([[1.0 - self.to_bad, self.to_bad], [self.to_good, 1.0 - self.to_good]])
        loss = np.array([self.loss_good, self.loss_bad])
        both = float((pi * loss) @ transition @ loss)
        return lost / (lost - both)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Which of ``n`` consecutive packets are lost: a bool array, True = lost.

        The first packet's state is drawn from the stationary distribution.
        Consumes ``n`` uniforms when the loss is a function of the state
        (Gilbert's and Bernoulli channels), ``2 n`` otherwise.
        """
        states = _markov_states(rng.random(n), self.stationary_bad, self.to_bad, 1.0 - self.to_good)
        if self.loss_good in (0.0, 1.0) and self.loss_bad in (0.0, 1.0):
            return np.where(states, self.loss_bad == 1.0, self.loss_good == 1.0)
        return rng.random(n) < np.where(states, self.loss_bad, self.loss_good)


def _bursts(loss: object, burst: object, loss_name: str, burst_name: str) -> LossChannel:
    if not _is_real(burst) or not 1.0 <= burst < math.inf:
        raise ValueError(f"{burst_name} must be a mean burst length >= 1 packet (finite), got {burst!r}")
    burst = float(burst)
    limit = burst / (burst + 1.0)
    if not _is_real(loss) or not 0.0 <= loss <= limit:
        raise ValueError(
            f"{loss_name} must be a loss rate in [0, {burst_name} / ({burst_name} + 1)] = [0, {limit:.6g}] "
            f"for {burst_name} = {burst:g}, got {loss!r}"
        )
    loss = float(loss)
    # min(): at the limit, rounding may put to_bad a hair above 1.
    return LossChannel(to_bad=min(loss / (burst * (1.0 - loss)), 1.0), to_good=1.0 / burst)


@njit(cache=True)
def _markov_states(uniforms, first_bad, good_to_bad, bad_stays_bad):
    """The states (True = bad) of a two-state chain driven by ``uniforms``, the first from the stationary law."""
    n = uniforms.size
    states = np.empty(n, dtype=np.bool_)
    if n == 0:
        return states
    bad = uniforms[0] < first_bad
    states[0] = bad
    for k in range(1, n):
        bad = uniforms[k] < (bad_stays_bad if bad else good_to_bad)
        states[k] = bad
    return states


def loss_channel(name: str, value: object) -> LossChannel | None:
    """Validate an env argument such as ``packet_loss``.

    ``0`` -> None (no loss: the env then draws no random numbers); a real
    number ``p`` in [0, 1) -> :meth:`LossChannel.bernoulli`; a dict
    ``{"loss": p, "burst": L}`` -> :meth:`LossChannel.bursts`; a
    :class:`LossChannel` -> itself. A channel that never loses a packet is
    None too. numpy scalars are accepted, bools not.

    Examples
    --------
    >>> loss_channel("packet_loss", 0.0) is None
    True
    >>> channel = loss_channel("packet_loss", {"loss": 0.1, "burst": 4})
    >>> round(channel.stationary_loss, 12), round(channel.mean_burst, 12)
    (0.1, 4.0)
    """
    if isinstance(value, LossChannel):
        channel = value
    elif _is_real(value):
        if not 0.0 <= value < 1.0:
            raise ValueError(f"{name} must be a loss probability in [0, 1), got {value!r}")
        channel = LossChannel.bernoulli(float(value))
    elif isinstance(value, dict):
        if set(value) != {"loss", "burst"}:
            raise ValueError(f"{name} as a dict must have exactly the keys 'loss' and 'burst', got {sorted(value)!r}")
        channel = _bursts(value["loss"], value["burst"], f"{name}['loss']", f"{name}['burst']")
    else:
        raise TypeError(
            f"{name} must be a loss probability in [0, 1), a dict {{'loss': p, 'burst': L}} or a LossChannel, "
            f"got {value!r}"
        )
    return None if channel.stationary_loss == 0.0 else channel


# ----------------------------------------------------------------------------------------------------------------- bus


@dataclass(frozen=True)
class CanBus:
    """A CAN bus shared with other ECUs' traffic (see the module's docstring for the model).

    Attributes
    ----------
    load
        Utilization of the bus by the other ECUs' traffic, ``0 <= load < 1``;
        with our two frames per control period added it must stay below 1
        (:meth:`check`).
    priority
        Share of that traffic with higher priority than our two messages, in [0, 1].
    bitrate
        Bit rate (bit/s).
    frame_bits
        Bits of one frame on the bus: an 8-byte standard frame with worst-case
        bit stuffing and the interframe space (Davis et al. 2007, eq. (1)).
    """

    load: float
    priority: float = 0.5
    bitrate: float = 500e3
    frame_bits: int = 135

    def __post_init__(self) -> None:
        _check_bus(self.load, self.priority, self.bitrate, "CanBus.load", "CanBus.priority", "CanBus.bitrate")
        if not isinstance(self.frame_bits, (int, np.integer)) or isinstance(self.frame_bits, bool):
            raise ValueError(f"CanBus.frame_bits must be a whole number of bits >= 1, got {self.frame_bits!r}")
        if self.frame_bits < 1:
            raise ValueError(f"CanBus.frame_bits must be a whole number of bits >= 1, got {self.frame_bits!r}")
        for field in ("load", "priority", "bitrate"):
            object.__setattr__(self, field, float(getattr(self, field)))
        object.__setattr__(self, "frame_bits", int(self.frame_bits))

    @property
    def transmission(self) -> float:
        """One frame's time on the bus (s)."""
        return self.frame_bits / self.bitrate

    def own_load(self, control_period: float) -> float:
        """The bus utilization of our two frames per control period."""
        return 2.0 * self.transmission / control_period

    def check(self, control_period: float, name: str = "bus_load") -> None:
        """Raise ValueError unless the bus stays stable with our two messages every ``control_period`` s."""
        if not _is_real(control_period) or not 0.0 < control_period < math.inf:
            raise ValueError(f"control_period must be a finite number of seconds > 0, got {control_period!r}")
        own = self.own_load(control_period)
        if self.load + own >= 1.0:
            raise ValueError(
                f"{name} must be < 1 - {own:.4g} = {1.0 - own:.4g} so that the bus is not overloaded: our two "
                f"{self.transmission * 1e3:.4g} ms frames every {control_period * 1e3:.4g} ms take {own:.4g} of it, "
                f"got {self.load!r}"
            )

    def mean_delays(self, control_period: float) -> tuple[float, float]:
        """The mean delays (s) of our sensor packet and of our command packet (Cobham's analysis).

        ``d_S = W0 / (1 - rho_H)^2 + C`` and ``d_A = d_S + C / (1 - rho_H)``,
        with ``W0 = load C / 2`` and ``rho_H = priority * load``; see the
        module's docstring for where they are exact.
        """
        self.check(control_period)
        c = self.transmission
        higher = self.priority * self.load
        residual = self.load * c / 2.0
        sensor = residual / (1.0 - higher) ** 2 + c
        return sensor, sensor + c / (1.0 - higher)

    def mean_delay(self, control_period: float) -> float:
        """The mean delay (s) over our packets, sensor and command alike (the mean of :meth:`mean_delays`)."""
        sensor, command = self.mean_delays(control_period)
        return 0.5 * (sensor + command)

    def worst_cases(self, control_period: float) -> tuple[float, float]:
        """The worst-case response times (s) of our sensor and command messages (Davis et al. 2007)."""
        self.check(control_period)
        return self._traffic(control_period).worst_cases

    def worst_case(self, control_period: float) -> float:
        """The worst-case delay (s) of any of our packets: the larger of :meth:`worst_cases`.

        Davis, Burns, Bril, Lukkien (2007), eqs. (15)-(19), with no queuing
        jitter: a bound for the periodic traffic :meth:`draw` simulates,
        whatever the phases, that the critical instant (every higher message
        queued with ours, a lower frame just begun) reaches. The analysis has
        no offsets, so the sensor's bound counts one frame of blocking by our
        own command, which never comes when the bus carries nothing lower.
        """
        return max(self.worst_cases(control_period))

    def background(self, control_period: float) -> tuple[np.ndarray, int]:
        """The other ECUs' messages with our period ``control_period``.

        Returns their periods (s, a read-only array, highest priority first)
        and how many of them have higher priority than ours.
        """
        self.check(control_period)
        traffic = self._traffic(control_period)
        return traffic.periods, traffic.higher

    def _traffic(self, control_period: float) -> _Traffic:
        return _traffic(self.load, self.priority, self.bitrate, self.frame_bits, float(control_period))

    def draw(self, rng: np.random.Generator, n: int, control_period: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-packet bus delays (s, float64, shape (n,)) of the sensor packet and of the command packet.

        Both packets of control period ``k`` are queued at ``t_k = k *
        control_period``, the sensor's first. Draws one uniform per background
        message (its phase); the rest is an exact simulation of the bus.
        """
        self.check(control_period)
        traffic = self._traffic(control_period)
        phases = rng.random(traffic.periods.size) * traffic.periods
        return _simulate(
            traffic.periods, phases, traffic.higher, self.transmission, float(control_period), int(n), traffic.warmup
        )


def _check_bus(
    load: object, priority: object, bitrate: object, load_name: str, priority_name: str, bitrate_name: str
) -> None:
    if not _is_real(load) or not 0.0 <= load < 1.0:
        raise ValueError(
            f"{load_name} must be a bus utilization in [0, 1) (and below 1 with our own two frames added), got {load!r}"
        )
    if not _is_real(priority) or not 0.0 <= priority <= 1.0:
        raise ValueError(
            f"{priority_name} must be the share of the bus load with higher priority than ours, in [0, 1], "
            f"got {priority!r}"
        )
    if not _is_real(bitrate) or not 0.0 < bitrate < math.inf:
        raise ValueError(f"{bitrate_name} must be a finite bit rate > 0 (bit/s), got {bitrate!r}")


def can_bus(load: object, priority: object, bitrate: object, control_period: float | None = None) -> CanBus | None:
    """Validate the env's ``bus_load``, ``bus_priority`` and ``bus_bitrate`` arguments.

    ``load`` None -> None (no bus: no delay added, no random numbers drawn).
    With ``control_period`` (s), also check that the bus is not overloaded by
    our two frames per period (:meth:`CanBus.check`).

    Examples
    --------
    >>> can_bus(None, 0.5, 500e3) is None
    True
    >>> round(can_bus(0.3, 0.5, 500e3).transmission * 1e3, 6)
    0.27
    """
    if load is None:
        return None
    _check_bus(load, priority, bitrate, "bus_load", "bus_priority", "bus_bitrate")
    bus = CanBus(float(load), float(priority), float(bitrate))
    if control_period is not None:
        bus.check(control_period)
    return bus


@dataclass(frozen=True)
class _Traffic:
    """The message set for one bus and control period: what :meth:`CanBus.draw` simulates."""

    periods: np.ndarray  # the background messages' periods (s), highest priority first (read-only)
    higher: int  # how many of them have higher priority than ours
    warmup: float  # the longest busy period of the whole set (s): simulate from before it
    worst_cases: tuple[float, float]  # Davis's bound for our sensor and command messages (s)


def _side(load: float, transmission: float) -> list[float]:
    """Periods of one-frame messages whose utilization is exactly ``load``, cycling :data:`BACKGROUND_PERIODS`."""
    periods: list[float] = []
    left = load
    while True:
        period = BACKGROUND_PERIODS[len(periods) % len(BACKGROUND_PERIODS)]
        if transmission / period > left * (1.0 - 1e-12):
            break
        periods.append(period)
        left -= transmission / period
    if left > 1e-12 * max(load, 1.0):
        periods.append(transmission / left)
    return sorted(periods)


def _ceil(x: float) -> int:
    # a hair of tolerance, so that a whole number computed with rounding error does not count one release more
    return math.ceil(x - 1e-9)


def _fixed_point(start: float, blocking: float, terms: list[tuple[float, float]], shift: float = 0.0) -> float:
    """The least ``w >= start`` with ``w = blocking + sum(ceil((w + shift) / T) C for T, C in terms)``."""
    w = start
    while True:
        new = blocking + sum(_ceil((w + shift) / period) * cost for period, cost in terms)
        if new <= w + 1e-15:
            return w
        w = new


def _davis(blocking: float, own_period: float, cost: float, higher: list[tuple[float, float]], bit: float) -> float:
    """Worst-case response time of a zero-jitter message (Davis et al. 2007, eqs. (15)-(19))."""
    busy = _fixed_point(cost, blocking, [*higher, (own_period, cost)])
    instances = _ceil(busy / own_period)
    worst = 0.0
    w = blocking
    for q in range(instances):
        w = _fixed_point(max(w, blocking + q * cost), blocking + q * cost, higher, shift=bit)
        worst = max(worst, w - q * own_period + cost)
    return worst


@functools.lru_cache(maxsize=64)
def _traffic(load: float, priority: float, bitrate: float, frame_bits: int, control_period: float) -> _Traffic:
    transmission, bit = frame_bits / bitrate, 1.0 / bitrate
    high = _side(priority * load, transmission)
    low = _side((1.0 - priority) * load, transmission)
    periods = np.array(high + low, dtype=np.float64)
    periods.setflags(write=False)
    c = transmission
    every = [(p, c) for p in periods] + [(control_period, c), (control_period, c)]
    warmup = _fixed_point(sum(cost for _, cost in every), 0.0, every)
    above = [(p, c) for p in high]
    sensor = _davis(c, control_period, c, above, bit)  # blocked by the command or a lower frame
    command = _davis(c if low else 0.0, control_period, c, [*above, (control_period, c)], bit)
    return _Traffic(periods, len(high), warmup, (sensor, command))


@njit(cache=True)
def _simulate(periods, phases, higher, transmission, period, n, warmup):
    """Our delays on a non-preemptive fixed-priority bus, event by event.

    Priority order: background messages ``0 .. higher - 1``, our sensor, our
    command, background ``higher ..``. Each message's instances go first in,
    first out. The simulation starts, with an empty bus, at our first release
    at or before ``-warmup``; only packets ``0 .. n - 1`` are recorded. All
    frames take ``transmission``, so which background frame of a side goes
    first changes no time on the bus: only how many of each side are pending
    is kept.
    """
    sensor = np.empty(n)
    command = np.empty(n)
    if n == 0:
        return sensor, command
    m = periods.size
    first = -math.ceil(warmup / period) - 1  # our first packet's index
    start = first * period
    nxt = np.empty(m, dtype=np.int64)  # the index of each background message's next release
    for i in range(m):
        nxt[i] = math.ceil((start - phases[i]) / periods[i])
    pending_high = pending_low = 0
    next_background = start  # no background release before this
    released = first  # the index of our next packet to release
    sent_s = first  # the index of our next sensor packet to send
    sent_c = first
    t = start
    while sent_c < n:
        if t >= next_background:
            next_background = math.inf
            for i in range(m):
                release = phases[i] + nxt[i] * periods[i]
                while release <= t:
                    if i < higher:
                        pending_high += 1
                    else:
                        pending_low += 1
                    nxt[i] += 1
                    release = phases[i] + nxt[i] * periods[i]
                next_background = min(next_background, release)
        while released < n and released * period <= t:
            released += 1
        if pending_high > 0:
            pending_high -= 1
            t += transmission
        elif sent_s < released:
            t += transmission
            if sent_s >= 0:
                sensor[sent_s] = t - sent_s * period
            sent_s += 1
        elif sent_c < sent_s:
            t += transmission
            if sent_c >= 0:
                command[sent_c] = t - sent_c * period
            sent_c += 1
        elif pending_low > 0:
            pending_low -= 1
            t += transmission
        else:  # idle until the next release
            t = min(next_background, released * period if released < n else math.inf)
    return sensor, command
