"""The benchmark suite: fixed, named, versioned scenarios built from ``sbw_gym``.

A :class:`Scenario` is one environment configuration (plant, delay,
reference) and the seeds its episodes reset with; all of a scenario's seeds
run as one batch in the vector env. Scenarios belong to a *group*, the unit
the leaderboard aggregates and ranks over.

The default suite, ``sbw-suite`` version 3 (:data:`DEFAULT_SUITE`):

============  ===============================================================  =======
group         scenarios                                                        seeds
============  ===============================================================  =======
paper         the paper's simulation study as ``sbw_gym/SteerByWire-v2``       1 each
              (Tables 1-2 plant, exact sensor, eq. 2 Coulomb friction, the     (no
              Fig. 3 ramp at 0.175 rad/s): at 30, 60, 90, 120 and 150 ms       randomness)
              (Fig. 4), each controller designed for the scenario's delay
delay-sweep   seeded random references at 30, 60, 90, 120 and 150 ms           8 each
random-delay  random references, base delay drawn per episode in 20-150 ms     16
jitter        random references, 90 ms +- 30 ms per command                    16
bench         the bench plant (45 ms transport + 35 ms sensor low-pass +       4 each
              noise): bench-ramp, bench-sine, bench-chirp (Figs. 9-11)
mismatch      random references at 90 ms on the two mismatched plants below    8 each
network       random references on the links of ``SteerByWireNetwork-v1``      8 each
              (command delay 20-100 ms, sensor link 5-20 ms, both on a CAN
              bus, losses on both links in bursts of 4): loss rates 0, 5, 10,
              20% at the id's 40% bus load, and 5% with no bus and at 70%
              (:data:`NETWORK_CONDITIONS`)
============  ===============================================================  =======

That is 23 scenarios and 153 episodes per policy. Version 2
(:data:`SUITE_V2`, kept and pinned) is the same without the network group.
Version 1 (:data:`SUITE_V1`, kept and pinned) is version 2 but for the paper group: the
reading of ``sbw_gym/SteerByWire-v1`` (stick-slip friction, the ramp at
0.25 rad/s), which puts one of the paper's ten 90 ms numbers within 15%
where v2's reading puts all ten and reproduces its claims C1-C6
(``results/reproduction/REPORT.md``). Every (policy, scenario)
pair costs about the same (the per-step Python overhead of one batched
episode, whatever the batch size), so the suite keeps the pairs few and the
seeds many.

Seeds are ``0 .. n-1`` in every scenario, so the random references of seed
``s`` are the same signals at every delay (common random numbers: the delay
sweep compares delays, not draws).

The mismatched plants (:data:`PLANTS`) keep the paper's parameters as the
nominal model (``nominal_params``, what controllers are designed from) while
the simulated plant has mass and aligning stiffness 20% higher and damping 20%
lower ("mismatch-plus": a slower, less damped, stiffer plant) or the opposite
("mismatch-minus").

Changing any scenario changes the suite's content; :meth:`Suite.fingerprint`
hashes it, and a test pins the fingerprint of each published version, so the
suite cannot change without its version changing.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from sbw_gym.config import DEFAULT_DELAY, DEFAULT_EPISODE_DURATION, FRICTION_LAWS
from sbw_gym.params import PRESETS, SteerByWireParams
from sbw_gym.references import PRESET_REFERENCES
from sbw_gym.registration import ENV_KWARGS, NETWORK

__all__ = [
    "DEFAULT_SUITE",
    "NETWORK_CONDITIONS",
    "PLANTS",
    "PUBLISHED_SUITES",
    "QUICK_SUITE",
    "REFERENCES",
    "SUITES",
    "SUITE_V1",
    "SUITE_V2",
    "Plant",
    "Scenario",
    "Suite",
    "get_suite",
]

#: The paper's simulation at the reading the reproduction supports best: its ramp and friction law.
_PAPER_V2 = ENV_KWARGS["SteerByWire-v2"]

#: The references a scenario may name: the env's presets and the paper ramp of ``sbw_gym/SteerByWire-v2``.
REFERENCES = {**PRESET_REFERENCES, "paper-ramp-v2": _PAPER_V2["reference"]}

#: The friction law a scenario has unless it names one (the env's default).
_DEFAULT_FRICTION = FRICTION_LAWS[0]


@dataclass(frozen=True)
class Plant:
    """A simulated plant and the nominal model its controllers are told about."""

    params: SteerByWireParams
    nominal_params: SteerByWireParams
    description: str


_PLUS = {"mass": 1.2, "damping": 0.8, "aligning_coefficient": 1.2}
_MINUS = {"mass": 0.8, "damping": 1.2, "aligning_coefficient": 0.8}

PLANTS: dict[str, Plant] = {
    "sim": Plant(PRESETS["sim"], PRESETS["sim"], "the paper's simulation plant (Tables 1-2), exact sensor"),
    "bench": Plant(PRESETS["bench"], PRESETS["bench"], "the bench: sensor noise behind a 35 ms low-pass (section 5)"),
    "mismatch-plus": Plant(
        PRESETS["sim"].scaled(**_PLUS),
        PRESETS["sim"],
        "sim plant with mass x1.2, damping x0.8, aligning coefficient x1.2; nominal model = sim",
    ),
    "mismatch-minus": Plant(
        PRESETS["sim"].scaled(**_MINUS),
        PRESETS["sim"],
        "sim plant with mass x0.8, damping x1.2, aligning coefficient x0.8; nominal model = sim",
    ),
}


def _delay_label(delay: float | tuple[float, float], jitter: float) -> str:
    if isinstance(delay, tuple):
        label = f"{round(delay[0] * 1000)}-{round(delay[1] * 1000)}ms"
    else:
        label = f"{round(delay * 1000)}ms"
    if jitter:
        label = label[:-2] + f"+-{round(jitter * 1000)}ms"
    return label


@dataclass(frozen=True)
class Scenario:
    """One environment configuration and the seeds of its episodes.

    Attributes
    ----------
    name
        Unique within a suite, ``group/reference/condition`` by convention.
    group
        The aggregation group.
    plant
        A key of :data:`PLANTS`.
    reference
        A key of :data:`REFERENCES`.
    delay
        Fixed base delay (s), or a ``(low, high)`` range drawn per episode.
    delay_jitter
        Per-command jitter (s, uniform +-).
    seeds
        The episodes' reset seeds.
    episode_duration
        Episode length (s); the suites use the env's 5 s, tests shorten it.
    friction
        The plant's friction law, one of :data:`sbw_gym.config.FRICTION_LAWS`.
    packet_loss
        The stationary share of packets lost on each link (command and sensor),
        in [0, 1): 0 for none.
    loss_burst
        The mean length of a burst of losses (packets, >= 1; a Gilbert-Elliott
        channel, ``sbw_gym.network.LossChannel.bursts``).
    sensor_delay
        The sensor link's delay (s), or a (low, high) range drawn per episode.
    bus_load
        The CAN bus's load by the other ECUs' traffic (``bus_load`` of the
        env), or None for no bus.
    bus_priority
        The share of that traffic above ours.
    """

    name: str
    group: str
    plant: str
    reference: str
    delay: float | tuple[float, float]
    delay_jitter: float = 0.0
    seeds: tuple[int, ...] = (0,)
    episode_duration: float = DEFAULT_EPISODE_DURATION
    friction: str = _DEFAULT_FRICTION
    packet_loss: float = 0.0
    loss_burst: float = 1.0
    sensor_delay: float | tuple[float, float] = 0.0
    bus_load: float | None = None
    bus_priority: float = 0.5

    def __post_init__(self) -> None:
        if not self.name or not self.group:
            raise ValueError(f"scenario name and group must be non-empty, got {self.name!r}, {self.group!r}")
        if self.plant not in PLANTS:
            raise ValueError(f"scenario {self.name!r}: plant must be one of {sorted(PLANTS)}, got {self.plant!r}")
        if self.reference not in REFERENCES:
            raise ValueError(
                f"scenario {self.name!r}: reference must be one of {sorted(REFERENCES)}, got {self.reference!r}"
            )
        if self.friction not in FRICTION_LAWS:
            raise ValueError(
                f"scenario {self.name!r}: friction must be one of {', '.join(map(repr, FRICTION_LAWS))}, "
                f"got {self.friction!r}"
            )
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or any(s < 0 for s in self.seeds):
            raise ValueError(f"scenario {self.name!r}: seeds must be distinct integers >= 0, got {self.seeds!r}")
        for name in ("delay", "sensor_delay"):
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        if not 0 <= self.packet_loss < 1 or self.loss_burst < 1:
            raise ValueError(
                f"scenario {self.name!r}: packet_loss must be in [0, 1) and loss_burst >= 1, "
                f"got {self.packet_loss!r}, {self.loss_burst!r}"
            )

    @property
    def networked(self) -> bool:
        """Whether the scenario has a network beyond the delay line: losses, a sensor link or a bus."""
        return bool(self.packet_loss) or self.sensor_delay != 0.0 or self.bus_load is not None

    def network_kwargs(self) -> dict[str, Any]:
        """The env's network arguments of this scenario ({} without a network)."""
        if not self.networked:
            return {}
        loss = {"loss": self.packet_loss, "burst": self.loss_burst} if self.packet_loss else 0.0
        kwargs = {"packet_loss": loss, "sensor_packet_loss": loss, "sensor_delay": self.sensor_delay}
        if self.bus_load is not None:
            kwargs.update(bus_load=self.bus_load, bus_priority=self.bus_priority)
        return kwargs

    @property
    def fixed_delay(self) -> float | None:
        """The base delay (s) if it is the same every episode, else None."""
        return None if isinstance(self.delay, tuple) else float(self.delay)

    @property
    def condition(self) -> str:
        """A short label of the delay, e.g. ``90ms``, ``20-150ms``, ``90+-30ms``."""
        return _delay_label(self.delay, self.delay_jitter)

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :class:`sbw_gym.SteerByWireVectorEnv` for this scenario."""
        plant = PLANTS[self.plant]
        return {
            "params": plant.params,
            "nominal_params": plant.nominal_params,
            "delay": self.delay,
            "delay_jitter": self.delay_jitter,
            "reference": self.reference if self.reference in PRESET_REFERENCES else REFERENCES[self.reference],
            "episode_duration": self.episode_duration,
            "friction": self.friction,
            **self.network_kwargs(),
        }

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (the form results files record).

        The friction law only when not the default, the network's fields only for a networked scenario: a
        scenario without either has the description it had before they existed (and its suite the fingerprint).
        """
        data = {
            "name": self.name,
            "group": self.group,
            "plant": self.plant,
            "reference": self.reference,
            "delay": list(self.delay) if isinstance(self.delay, tuple) else self.delay,
            "delay_jitter": self.delay_jitter,
            "seeds": list(self.seeds),
            "episode_duration": self.episode_duration,
        }
        if self.friction != _DEFAULT_FRICTION:
            data["friction"] = self.friction
        if self.networked:
            sensor = self.sensor_delay
            data.update(
                packet_loss=self.packet_loss,
                loss_burst=self.loss_burst,
                sensor_delay=list(sensor) if isinstance(sensor, tuple) else sensor,
                bus_load=self.bus_load,
                bus_priority=self.bus_priority,
            )
        return data


@dataclass(frozen=True)
class Suite:
    """A named, versioned, ordered set of scenarios."""

    name: str
    version: str
    scenarios: tuple[Scenario, ...]

    def __post_init__(self) -> None:
        names = [s.name for s in self.scenarios]
        if not names:
            raise ValueError(f"suite {self.name!r} has no scenarios")
        if len(set(names)) != len(names):
            raise ValueError(f"suite {self.name!r}: scenario names must be unique, got {names}")

    @property
    def groups(self) -> tuple[str, ...]:
        """The groups, in order of first appearance."""
        return tuple(dict.fromkeys(s.group for s in self.scenarios))

    @property
    def episodes(self) -> int:
        """Episodes per policy."""
        return sum(len(s.seeds) for s in self.scenarios)

    def scenario(self, name: str) -> Scenario:
        """The scenario called ``name``."""
        for s in self.scenarios:
            if s.name == name:
                return s
        raise ValueError(f"suite {self.name!r} has no scenario {name!r}")

    def tracking_scenarios(self) -> tuple[Scenario, ...]:
        """One scenario per named (non-random) reference, for tracking plots.

        The first with that reference, a fixed delay and no jitter, preferring the default 90 ms.
        """
        chosen: dict[str, Scenario] = {}
        for s in self.scenarios:
            if s.reference == "random" or s.fixed_delay is None or s.delay_jitter:
                continue
            earlier = chosen.get(s.reference)
            if earlier is None or (s.fixed_delay == DEFAULT_DELAY and earlier.fixed_delay != DEFAULT_DELAY):
                chosen[s.reference] = s
        return tuple(chosen.values())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description, with the content fingerprint."""
        return {
            "name": self.name,
            "version": self.version,
            "fingerprint": self.fingerprint(),
            "scenarios": [s.to_dict() for s in self.scenarios],
        }

    def fingerprint(self) -> str:
        """A hash of the scenarios and plants: changes whenever the content does."""
        plants = sorted({s.plant for s in self.scenarios})
        content = {
            "scenarios": [s.to_dict() for s in self.scenarios],
            "plants": {p: [repr(PLANTS[p].params), repr(PLANTS[p].nominal_params)] for p in plants},
            "references": {r: repr(REFERENCES[r]) for r in sorted({s.reference for s in self.scenarios})},
        }
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Suite:
        """Rebuild a suite from :meth:`to_dict` output."""
        scenarios = []
        for s in data["scenarios"]:
            s = dict(s)
            s["seeds"] = tuple(s["seeds"])
            scenarios.append(Scenario(**s))
        return cls(data["name"], str(data["version"]), tuple(scenarios))


_SWEEP_DELAYS = (0.03, 0.06, 0.09, 0.12, 0.15)
_RANDOM_DELAY = (0.02, 0.15)


def _scenario(
    group: str,
    plant: str,
    reference: str,
    delay: float | tuple[float, float],
    seeds: int,
    jitter: float = 0.0,
    condition: str | None = None,
    friction: str = _DEFAULT_FRICTION,
) -> Scenario:
    label = condition or _delay_label(delay, jitter)
    name = f"{group}/{reference}/{label}"
    return Scenario(name, group, plant, reference, delay, jitter, tuple(range(seeds)), friction=friction)


#: The network group's links: the network id's (``sbw_gym.registration.NETWORK``) at other loss rates and loads.
_NETWORK = NETWORK
#: The network group's (loss rate, bus load) pairs: the loss rates at the network id's load, then the loads
#: (none, the id's, near the bus's limit of 0.73 at 1 Mbit/s and 1 kHz) at its loss rate.
NETWORK_CONDITIONS = ((0.0, 0.4), (0.05, 0.4), (0.1, 0.4), (0.2, 0.4), (0.05, None), (0.05, 0.7))


def _network_scenario(loss: float, load: float | None, seeds: int) -> Scenario:
    bus = "nobus" if load is None else f"bus{load:g}"
    name = f"network/random/loss{loss:g}-{bus}"
    return Scenario(
        name, "network", _NETWORK["params"], _NETWORK["reference"], _NETWORK["delay"], seeds=tuple(range(seeds)),
        packet_loss=loss, loss_burst=_NETWORK["packet_loss"]["burst"], sensor_delay=_NETWORK["sensor_delay"],
        bus_load=load, bus_priority=_NETWORK["bus_priority"],
    )  # fmt: skip


def _default_scenarios(version: int) -> tuple[Scenario, ...]:
    if version == 1:
        scenarios = [_scenario("paper", "sim", "paper-ramp", d, 1) for d in _SWEEP_DELAYS]
    else:
        friction = _PAPER_V2["friction"]
        scenarios = [_scenario("paper", "sim", "paper-ramp-v2", d, 1, friction=friction) for d in _SWEEP_DELAYS]
    scenarios += [_scenario("delay-sweep", "sim", "random", d, 8) for d in _SWEEP_DELAYS]
    scenarios += [
        _scenario("random-delay", "sim", "random", _RANDOM_DELAY, 16),
        _scenario("jitter", "sim", "random", 0.09, 16, jitter=0.03),
    ]
    scenarios += [_scenario("bench", "bench", r, 0.045, 4) for r in ("bench-ramp", "bench-sine", "bench-chirp")]
    scenarios += [
        _scenario("mismatch", plant, "random", 0.09, 8, condition=plant) for plant in PLANTS if "mis" in plant
    ]
    if version >= 3:
        scenarios += [_network_scenario(loss, load, 8) for loss, load in NETWORK_CONDITIONS]
    return tuple(scenarios)


#: Version 1: the paper group at ``sbw_gym/SteerByWire-v1``'s reading (published; kept to reproduce its results).
SUITE_V1 = Suite("sbw-suite", "1", _default_scenarios(1))
#: Version 2: the paper group at ``sbw_gym/SteerByWire-v2``'s reading, the other groups as in v1 (published).
SUITE_V2 = Suite("sbw-suite", "2", _default_scenarios(2))
#: Version 3, the default: version 2 and the network group.
DEFAULT_SUITE = Suite("sbw-suite", "3", _default_scenarios(3))


def _subset(suite: Suite, name: str, picks: Sequence[tuple[str, int]]) -> Suite:
    chosen = []
    for scenario_name, seeds in picks:
        s = suite.scenario(scenario_name)
        chosen.append(Scenario(**{**s.__dict__, "seeds": s.seeds[:seeds]}))
    return Suite(name, suite.version, tuple(chosen))


#: A first look and CI: one scenario of each group, with the first seeds of
#: the default suite's scenarios (so its numbers are a subset of a default run's).
QUICK_SUITE = _subset(
    DEFAULT_SUITE,
    "sbw-suite-quick",
    [
        ("paper/paper-ramp-v2/90ms", 1),
        ("delay-sweep/random/150ms", 2),
        ("random-delay/random/20-150ms", 4),
        ("jitter/random/90+-30ms", 2),
        ("bench/bench-sine/45ms", 2),
        ("mismatch/random/mismatch-plus", 2),
        ("network/random/loss0.05-bus0.4", 2),
    ],
)

SUITES: dict[str, Suite] = {DEFAULT_SUITE.name: DEFAULT_SUITE, QUICK_SUITE.name: QUICK_SUITE}

#: Every published suite by (name, version).
PUBLISHED_SUITES: dict[tuple[str, str], Suite] = {
    (suite.name, suite.version): suite for suite in (SUITE_V1, SUITE_V2, DEFAULT_SUITE, QUICK_SUITE)
}


def get_suite(name: str, version: str | None = None) -> Suite:
    """The published suite called ``name``: its current version, or ``version`` (e.g. ``"1"``)."""
    if name not in SUITES:
        raise ValueError(f"suite must be one of {sorted(SUITES)}, got {name!r}")
    if version is None:
        return SUITES[name]
    versions = sorted(v for n, v in PUBLISHED_SUITES if n == name)
    if (name, version) not in PUBLISHED_SUITES:
        raise ValueError(f"version of suite {name!r} must be one of {versions}, got {version!r}")
    return PUBLISHED_SUITES[(name, version)]
