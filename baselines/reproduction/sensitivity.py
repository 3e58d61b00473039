"""What the paper leaves open, one factor at a time: how far each reading moves the 90 ms errors.

A :class:`Reading` is one way of filling in what the paper does not state
about its Fig. 3 simulation: the ramp (slope and duration), the friction
magnitude, the control period, the solver step, the current limit, and the
friction law. The default reading is the registered ``SteerByWire-v1`` env.
:func:`run_sensitivity` moves one factor of :data:`FACTORS` at a time away
from the default, under each friction law, and scores every reading by how
close it puts the five controllers' maximum and mean errors to the paper's
(:data:`baselines.reproduction.paper.SIM_RESULTS`). A second round starts
from the best reading so found and moves each other factor once more.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import gymnasium as gym

from baselines.reproduction.experiments import SIM_ID, Run, friction_kwargs, run_settings
from baselines.reproduction.paper import SIM_RESULTS
from sbw_gym.config import FRICTION_LAWS, EnvConfig, non_negative, positive
from sbw_gym.references import Ramp

__all__ = [
    "FACTORS",
    "TOLERANCE",
    "Factor",
    "Fit",
    "Reading",
    "Sensitivity",
    "deviations",
    "run_sensitivity",
]

#: "Within" the paper's number: a relative difference of at most this.
TOLERANCE = 0.15


@dataclass(frozen=True)
class Reading:
    """One reading of the paper's simulation (the quantities it leaves open).

    Attributes
    ----------
    law
        Friction law (``"stick-slip"``, the env's default, or ``"coulomb"``, the paper's eq. 2).
    slope, ramp_time
        The Fig. 3 ramp: rad/s, and s before it holds.
    friction_scale
        The plant's Coulomb friction torque as a multiple of Table 2's xi_f = 3.04 N m
        (the controllers' design model has no friction, so it is unchanged).
    control_period, physics_step
        The controller's sample time and the plant solver's step (s).
    max_current
        Current limit (A).
    """

    law: str
    slope: float
    ramp_time: float
    friction_scale: float
    control_period: float
    physics_step: float
    max_current: float

    def __post_init__(self) -> None:
        if self.law not in FRICTION_LAWS:
            raise ValueError(f"law must be one of {', '.join(map(repr, FRICTION_LAWS))}, got {self.law!r}")
        non_negative("friction_scale", self.friction_scale)
        for name in ("slope", "ramp_time", "control_period", "physics_step", "max_current"):
            positive(name, getattr(self, name))

    @classmethod
    def default(cls, law: str) -> Reading:
        """The registered simulation env's reading, under ``law``."""
        config = EnvConfig.from_kwargs(**gym.spec(SIM_ID).kwargs)
        ramp = config.reference
        if not isinstance(ramp, Ramp):
            raise TypeError(f"{SIM_ID}'s reference must be a Ramp, got {type(ramp).__name__}")
        return cls(law, ramp.slope, ramp.ramp_time, 1.0, config.control_period, config.physics_step, config.max_current)

    @classmethod
    def registered(cls, env_id: str) -> Reading:
        """The reading a registered simulation id (e.g. ``"sbw_gym/SteerByWire-v2"``) makes, friction law included.

        Its friction magnitude is counted from ``SteerByWire-v1``'s plant.
        """
        config = EnvConfig.from_kwargs(**gym.spec(env_id).kwargs)
        ramp = config.reference
        if not isinstance(ramp, Ramp):
            raise TypeError(f"{env_id}'s reference must be a Ramp, got {type(ramp).__name__}")
        scale = config.params.friction_torque / EnvConfig.from_kwargs(**gym.spec(SIM_ID).kwargs).params.friction_torque
        return cls(
            config.friction, ramp.slope, ramp.ramp_time, scale, config.control_period, config.physics_step,
            config.max_current,
        )  # fmt: skip

    def env_kwargs(self, episode_duration: float | None = None) -> dict:
        """The simulation env's keyword arguments for this reading."""
        spec = dict(gym.spec(SIM_ID).kwargs)
        config = EnvConfig.from_kwargs(**spec)
        plant = replace(config.params, friction_torque=config.params.friction_torque * self.friction_scale)
        kwargs = {
            **spec,
            **friction_kwargs(self.law),
            "params": plant,
            "nominal_params": config.nominal_params,
            "reference": Ramp(slope=self.slope, ramp_time=self.ramp_time),
            "control_period": self.control_period,
            "physics_step": self.physics_step,
            "max_current": self.max_current,
        }
        if episode_duration is not None:
            kwargs["episode_duration"] = episode_duration
        return kwargs

    def changes(self, other: Reading) -> dict[str, float | str]:
        """The fields in which this reading differs from ``other``."""
        return {name: getattr(self, name) for name in FIELDS if getattr(self, name) != getattr(other, name)}


#: The fields of a reading, in the order the report lists them.
FIELDS = ("law", "slope", "ramp_time", "friction_scale", "control_period", "physics_step", "max_current")


@dataclass(frozen=True)
class Factor:
    """A quantity the paper leaves open, the levels tried (beside the default's) and what the paper says of it."""

    name: str
    field: str
    levels: tuple[float, ...]
    unit: str
    paper: str


FACTORS: tuple[Factor, ...] = (
    Factor(
        "ramp slope",
        "slope",
        (0.15, 0.175, 0.2, 0.225, 0.275, 0.3),
        "rad/s",
        "the text gives no slope; a causal controller lags at least slope x tau, which IMC_d's reported "
        "0.024 rad bounds by 0.27 rad/s",
    ),
    Factor(
        "ramp duration",
        "ramp_time",
        (1.5, 2.0),
        "s",
        "the text tracks the ramp during 0-1 s and reports a settled error over 2-5 s, so the ramp "
        "ends between 1 and 2 s",
    ),
    Factor(
        "friction magnitude",
        "friction_scale",
        (0.5, 0.75, 1.25, 1.5),
        "x xi_f",
        "Table 2 gives xi_f = 3.04 N m; how the Simulink model applies it is not shown",
    ),
    Factor("control period", "control_period", (5e-4,), "s", "the controllers' sample time is not given"),
    Factor(
        "solver step",
        "physics_step",
        (5e-4, 2.5e-4, 2e-5, 1e-5),
        "s",
        "the Simulink solver and its step are not given (under eq. 2 the wheel creeps inside the friction band "
        "at a speed of order the step)",
    ),
    Factor("current limit", "max_current", (40.0, 1000.0), "A", "no current limit is given"),
)


def deviations(errors: Mapping[str, tuple[float, float]]) -> dict[tuple[str, str], float]:
    """(controller, "max" | "mean") -> ours / paper - 1, for each controller the paper reports at 90 ms."""
    return {
        (name, metric): errors[name][index] / SIM_RESULTS[name][index] - 1
        for name in SIM_RESULTS
        if name in errors
        for index, metric in ((0, "max"), (1, "mean"))
    }


@dataclass(frozen=True)
class Fit:
    """One reading's errors at 90 ms, and how close they are to the paper's.

    ``factor`` is the name of the factor moved (None for the default reading; with :data:`AROUND` appended
    in the second round).
    """

    reading: Reading
    factor: str | None
    runs: dict[str, Run]

    @property
    def errors(self) -> dict[str, tuple[float, float]]:
        """Controller -> (max, mean) error (rad)."""
        return {name: (run.max_error, run.mean_error) for name, run in self.runs.items()}

    @property
    def deviations(self) -> dict[tuple[str, str], float]:
        """(controller, metric) -> ours / paper - 1."""
        return deviations(self.errors)

    @property
    def worst(self) -> float:
        """The largest |ours / paper - 1| of the paper's numbers."""
        return max(abs(d) for d in self.deviations.values())

    @property
    def within(self) -> int:
        """How many of the paper's numbers lie within :data:`TOLERANCE`."""
        return sum(abs(d) <= TOLERANCE for d in self.deviations.values())

    @property
    def all_within(self) -> bool:
        """Whether every one of the paper's numbers lies within :data:`TOLERANCE`."""
        return self.within == len(self.deviations)


@dataclass
class Sensitivity:
    """Every reading tried: by law the default and one factor moved at a time; then around the best of those."""

    factors: tuple[Factor, ...]
    laws: tuple[str, ...]
    fits: list[Fit] = field(default_factory=list)

    def default(self, law: str) -> Fit:
        """The default reading's fit under ``law``."""
        return next(f for f in self.fits if f.factor is None and f.reading.law == law)

    def of_factor(self, factor: str, law: str) -> list[Fit]:
        """The fits that move ``factor`` under ``law``, by level."""
        return [f for f in self.fits if f.factor == factor and f.reading.law == law]

    def fit_of(self, reading: Reading) -> Fit | None:
        """The first fit of ``reading``, or None if it was not tried."""
        return next((f for f in self.fits if f.reading == reading), None)

    def around(self) -> list[Fit]:
        """The second round's fits (each other factor moved from the best first-round reading)."""
        return [f for f in self.fits if f.factor is not None and f.factor.endswith(AROUND)]

    @property
    def best(self) -> Fit:
        """The best-supported reading: most of the paper's numbers within tolerance, fewest changes, least worst."""
        return min(self.fits, key=_score)


def _score(fit: Fit) -> tuple[int, int, float]:
    """Smaller is better supported: most numbers within tolerance, then fewest changes, then smallest worst deviation.

    The changes are counted from the default reading of the fit's own law: a
    reading that needs fewer assumptions beyond the paper's text comes first.
    """
    return (-fit.within, len(fit.reading.changes(Reading.default(fit.reading.law))), fit.worst)


def run_sensitivity(
    controllers: Sequence[str],
    laws: Sequence[str],
    factors: Sequence[Factor] = FACTORS,
    episode_duration: float | None = None,
    log: Callable[[str], object] = print,
) -> Sensitivity:
    """Run the default reading and each factor's levels, one at a time, under each law; then around the best.

    The second round starts from the best reading of the first (when it is
    not a default) and moves each of the other factors once more from there,
    under that reading's law.
    """
    study = Sensitivity(tuple(factors), tuple(laws))

    def fit(reading: Reading, factor: str | None) -> Fit:
        runs = run_settings(list(controllers), reading.env_kwargs(episode_duration), record=True)
        # The settled error needs the trajectory; the study keeps only the metrics.
        result = Fit(reading, factor, {name: replace(run, trajectory=None) for name, run in runs.items()})
        study.fits.append(result)
        return result

    for law in laws:
        base = Reading.default(law)
        log(f"sensitivity, friction {law!r}: default reading and {sum(len(f.levels) for f in factors)} others")
        fit(base, None)
        for factor in factors:
            for level in factor.levels:
                fit(replace(base, **{factor.field: level}), factor.name)
    first = min(study.fits, key=_score)
    if first.factor is not None:
        moved = first.reading.changes(Reading.default(first.reading.law))
        others = [f for f in factors if f.field not in moved]
        log(f"sensitivity: around the best reading {moved}, {sum(len(f.levels) for f in others)} more")
        for factor in others:
            for level in factor.levels:
                fit(replace(first.reading, **{factor.field: level}), f"{factor.name}{AROUND}")
    return study


#: Appended to a factor's name for the fits of the second round (around the best first-round reading).
AROUND = ", around the best"
