"""Reference front-wheel angles: ramp, sine, chirp, step, random, and user signals.

A reference is anything with ``sample(t) -> angles`` (rad) for an array of
times (s). The environment samples it once per episode on the control grid, so
a reference costs nothing per step.

The paper gives its references only as figures without amplitudes; the named
presets below are our reconstruction, each documented with its reasoning.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = [
    "PRESET_REFERENCES",
    "Chirp",
    "Ramp",
    "RandomReference",
    "Reference",
    "Samples",
    "Signal",
    "Sine",
    "Step",
    "make_reference",
    "sample_reference",
]


@runtime_checkable
class Reference(Protocol):
    """A deterministic reference signal ``t (s) -> front-wheel angle (rad)``."""

    def sample(self, t: np.ndarray) -> np.ndarray:
        """The reference at the times ``t``."""
        ...


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _finite(name: str, value: float) -> None:
    _require(isinstance(value, (int, float)) and math.isfinite(value), f"{name} must be finite, got {value!r}")


@dataclass(frozen=True)
class Ramp:
    """From 0 at ``start`` s, rise with ``slope`` rad/s for ``ramp_time`` s, then hold."""

    slope: float
    ramp_time: float
    start: float = 0.0

    def __post_init__(self) -> None:
        _finite("slope", self.slope)
        _require(self.ramp_time > 0, f"ramp_time must be > 0 s, got {self.ramp_time!r}")
        _require(self.start >= 0, f"start must be >= 0 s, got {self.start!r}")

    def sample(self, t: np.ndarray) -> np.ndarray:
        return self.slope * np.clip(np.asarray(t, float) - self.start, 0.0, self.ramp_time)


@dataclass(frozen=True)
class Sine:
    """``amplitude * sin(2 pi frequency t)``, starting at 0 rad."""

    amplitude: float
    frequency: float

    def __post_init__(self) -> None:
        _finite("amplitude", self.amplitude)
        _require(self.frequency > 0, f"frequency must be > 0 Hz, got {self.frequency!r}")

    def sample(self, t: np.ndarray) -> np.ndarray:
        return self.amplitude * np.sin(2 * np.pi * self.frequency * np.asarray(t, float))


@dataclass(frozen=True)
class Chirp:
    """A sine whose frequency sweeps linearly from ``f0`` to ``f1`` Hz over ``duration`` s.

    Past ``duration`` the frequency stays at ``f1`` (the phase stays continuous).
    """

    amplitude: float
    f0: float
    f1: float
    duration: float

    def __post_init__(self) -> None:
        _finite("amplitude", self.amplitude)
        _require(self.f0 > 0 and self.f1 > 0, f"f0 and f1 must be > 0 Hz, got {self.f0!r}, {self.f1!r}")
        _require(self.duration > 0, f"duration must be > 0 s, got {self.duration!r}")

    def sample(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        rate = (self.f1 - self.f0) / self.duration
        tc = np.minimum(t, self.duration)
        phase = self.f0 * tc + 0.5 * rate * tc**2 + self.f1 * (t - tc)
        return self.amplitude * np.sin(2 * np.pi * phase)


@dataclass(frozen=True)
class Step:
    """0 rad before ``time`` s, ``amplitude`` rad from then on."""

    amplitude: float
    time: float = 0.0

    def __post_init__(self) -> None:
        _finite("amplitude", self.amplitude)
        _require(self.time >= 0, f"time must be >= 0 s, got {self.time!r}")

    def sample(self, t: np.ndarray) -> np.ndarray:
        return np.where(np.asarray(t, float) >= self.time, float(self.amplitude), 0.0)


@dataclass(frozen=True)
class Signal:
    """Any callable ``t -> rad``: vectorized if it accepts an array, else called per sample."""

    function: Callable[..., object]

    def sample(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, float)
        try:
            values = np.asarray(self.function(t), dtype=float)
        except (TypeError, ValueError):
            values = None
        if values is None or values.shape != t.shape:
            values = np.array([float(self.function(float(ti))) for ti in t])
        return values


@dataclass(frozen=True)
class Samples:
    """A recorded reference: ``values[j]`` is the angle at ``j * period`` s, held after the end."""

    values: tuple[float, ...]
    period: float

    def __post_init__(self) -> None:
        _require(len(self.values) > 0, "reference samples must not be empty")
        _require(self.period > 0, f"sample period must be > 0 s, got {self.period!r}")

    def sample(self, t: np.ndarray) -> np.ndarray:
        index = np.clip(np.floor(np.asarray(t, float) / self.period + 1e-9).astype(int), 0, len(self.values) - 1)
        return np.asarray(self.values, float)[index]


@dataclass(frozen=True)
class RandomReference:
    """A seeded generator of references for training: a new signal every episode.

    Each draw picks a kind uniformly from ``kinds``, a sign (+ or -), an
    amplitude uniformly in ``amplitude`` (rad) and, for the periodic kinds, a
    frequency uniformly in ``frequency`` (Hz). A ramp reaches its amplitude in
    a time uniform in ``ramp_time`` (s) and holds it; a step jumps at a time
    uniform in ``step_time`` (s); a chirp sweeps from the low frequency bound
    to the drawn frequency over ``chirp_duration`` (s).

    The defaults cover the paper's references with margin: amplitudes up to
    0.3 rad (the bench's 0.1-0.3 rad range) and frequencies under 2 Hz, the
    band a driver steers in.
    """

    kinds: tuple[str, ...] = ("ramp", "sine", "chirp", "step")
    amplitude: tuple[float, float] = (0.05, 0.3)
    frequency: tuple[float, float] = (0.1, 1.5)
    ramp_time: tuple[float, float] = (0.5, 2.0)
    step_time: tuple[float, float] = (0.2, 1.0)
    chirp_duration: float = 5.0

    KINDS = ("ramp", "sine", "chirp", "step")

    def __post_init__(self) -> None:
        _require(len(self.kinds) > 0, "kinds must not be empty")
        for kind in self.kinds:
            _require(kind in self.KINDS, f"kinds must be drawn from {self.KINDS}, got {kind!r}")
        for name in ("amplitude", "frequency", "ramp_time", "step_time"):
            low, high = getattr(self, name)
            _require(0 < low <= high, f"{name} must be a range 0 < low <= high, got {(low, high)!r}")

    def draw(self, rng: np.random.Generator) -> Reference:
        """One reference, drawn from ``rng``."""
        kind = self.kinds[int(rng.integers(len(self.kinds)))]
        sign = 1.0 if rng.random() < 0.5 else -1.0
        amplitude = sign * rng.uniform(*self.amplitude)
        if kind == "ramp":
            ramp_time = rng.uniform(*self.ramp_time)
            return Ramp(slope=amplitude / ramp_time, ramp_time=ramp_time)
        if kind == "sine":
            return Sine(amplitude=amplitude, frequency=rng.uniform(*self.frequency))
        if kind == "chirp":
            return Chirp(amplitude, self.frequency[0], rng.uniform(*self.frequency), self.chirp_duration)
        return Step(amplitude=amplitude, time=rng.uniform(*self.step_time))


PRESET_REFERENCES: dict[str, Reference | RandomReference] = {
    # Fig. 3: a ramp tracked during 0-1 s, then held. 0.25 rad/s gives the
    # reported maximum errors their size (a causal controller lags a*tau =
    # 0.0225 rad at 90 ms, just under IMC_d's reported 0.024 rad).
    "paper-ramp": Ramp(slope=0.25, ramp_time=1.0),
    # Figs. 9-11 give no amplitudes. The bench ramp's slope drops to 0 at 2 s;
    # 0.15 rad/s to 0.3 rad keeps IMC_d's reported 0.018 rad max error above
    # the a*tau = 0.012 rad floor at 80 ms.
    "bench-ramp": Ramp(slope=0.15, ramp_time=2.0),
    # 0.2 rad at 0.5 Hz: the delay alone costs about A*2*pi*f*tau = 0.05 rad,
    # the size of IMC_d's reported 0.054 rad maximum.
    "bench-sine": Sine(amplitude=0.2, frequency=0.5),
    # 0.2 rad swept 0.1-0.6 Hz over 5 s: a little faster than the sine at its
    # end, as the reported chirp maximum (0.064 rad) is a little above the sine's.
    "bench-chirp": Chirp(amplitude=0.2, f0=0.1, f1=0.6, duration=5.0),
    # The training distribution of the randomized environment.
    "random": RandomReference(),
}


def make_reference(reference: object, period: float, argument: str = "reference") -> Reference | RandomReference:
    """Turn a preset name, reference object, callable or array into a reference.

    An array holds samples ``period`` s apart (the control period), from t = 0.
    """
    if isinstance(reference, str):
        if reference not in PRESET_REFERENCES:
            raise ValueError(f"{argument} must be one of {sorted(PRESET_REFERENCES)}, got {reference!r}")
        return PRESET_REFERENCES[reference]
    if isinstance(reference, RandomReference) or isinstance(reference, Reference):
        return reference
    if callable(reference):
        return Signal(reference)
    if isinstance(reference, (list, tuple, np.ndarray)):
        values = np.asarray(reference, dtype=float)
        if values.ndim != 1:
            raise ValueError(f"{argument} as an array must be 1-D, got shape {values.shape}")
        return Samples(tuple(values.tolist()), period=period)
    raise TypeError(
        f"{argument} must be a preset name {sorted(PRESET_REFERENCES)}, a reference object, "
        f"a callable t -> rad or a 1-D array, got {type(reference).__name__}"
    )


def sample_reference(reference: Reference, t: np.ndarray, argument: str = "reference") -> np.ndarray:
    """Sample ``reference`` at ``t`` and check that every value is a finite angle."""
    values = np.asarray(reference.sample(t), dtype=float)
    if values.shape != t.shape:
        raise ValueError(f"{argument} returned shape {values.shape} for {t.shape[0]} sample times")
    if not np.all(np.isfinite(values)):
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise ValueError(f"{argument} returned a non-finite value {float(values[bad])!r} at t = {t[bad]:g} s")
    if np.any(np.abs(values) > np.pi):
        bad = int(np.flatnonzero(np.abs(values) > np.pi)[0])
        raise ValueError(f"{argument} must stay within +-pi rad, got {float(values[bad])!r} at t = {t[bad]:g} s")
    return values
