"""The environment's arguments, validated in one place.

The single and the vector environment take the same keyword arguments; both
turn them into a :class:`EnvConfig` here, so every bad input gets the same
clear error whichever env it is given to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbw_gym.delay import DelayModel
from sbw_gym.nominal import NominalModel
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams, get_params
from sbw_gym.references import RandomReference, Reference, make_reference

__all__ = [
    "DEFAULT_CONTROL_PERIOD",
    "DEFAULT_DELAY",
    "DEFAULT_EPISODE_DURATION",
    "DEFAULT_EPISODE_STEPS",
    "DEFAULT_HISTORY_LENGTH",
    "DEFAULT_MAX_CURRENT",
    "FRICTION_LAWS",
    "RANDOMIZABLE_PARAMS",
    "EnvConfig",
    "delay_steps",
    "history_steps",
    "non_negative",
    "positive",
]

# The paper gives no current limit. Holding 0.5 rad takes about 37 A and the
# paper's IMC tunings peak near 40 A on its references; 60 A leaves them
# unsaturated while still bounding what an RL agent can command.
DEFAULT_MAX_CURRENT = 60.0

# The paper's dSPACE bench samples at 1 kHz; its simulation study (sec. 4.1) uses a 90 ms delay and runs 5 s.
DEFAULT_CONTROL_PERIOD = 1e-3
DEFAULT_DELAY = 0.09
DEFAULT_EPISODE_DURATION = 5.0
DEFAULT_EPISODE_STEPS = round(DEFAULT_EPISODE_DURATION / DEFAULT_CONTROL_PERIOD)
"""The registered time limit: the default episode at the default control period."""

# Every registered id and every leaderboard scenario shares one observation
# space, so that a policy trained on one acts on all: 200 past commands, 200 ms
# at the 1 ms control period, cover the longest delay any of them uses (150 ms
# drawn per episode; 90 +- 30 ms of jitter; 150 + 30 ms for random delay with
# jitter) with room to spare.
DEFAULT_HISTORY_LENGTH = 200


def history_steps(delay: float, control_period: float) -> int:
    """Past commands (>= 1) an observation needs so that a command sent ``delay`` s ago is still in it."""
    return max(1, math.ceil(delay / control_period - 1e-9))


def delay_steps(delay: float, control_period: float) -> int:
    """``delay`` (s) in whole control periods, to the nearest: the lag a controller's buffer of commands has."""
    return round(delay / control_period)


def positive(name: str, value: object) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name`` unless it is finite and > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def non_negative(name: str, value: object) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name`` unless it is finite and >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return value


# The friction laws the plant offers (see :mod:`sbw_gym.plant`), the default first;
# True and False are accepted as aliases of "stick-slip" and "none".
FRICTION_LAWS = ("stick-slip", "coulomb", "none")


def _friction(value: object) -> str:
    """``friction`` as one of :data:`FRICTION_LAWS`, or a ``ValueError`` naming the accepted values."""
    if value is True:
        return "stick-slip"
    if value is False:
        return "none"
    if isinstance(value, str) and value in FRICTION_LAWS:
        return value
    raise ValueError(
        f"friction must be one of {', '.join(repr(law) for law in FRICTION_LAWS)} "
        f"(or True / False for 'stick-slip' / 'none'), got {value!r}"
    )


def _max_angle(value: object) -> float:
    value = positive("max_angle", value)
    if value > math.pi:
        raise ValueError(f"max_angle must be in (0, pi] rad, got {value!r}")
    return value


# The parameters of the plant's equation, which ``randomize_params`` may scale
# per episode (the sensor's are fixed by the preset).
RANDOMIZABLE_PARAMS = (
    "mass", "damping", "current_gain", "wheel_ratio", "lever_arm", "friction_torque", "aligning_coefficient",
)  # fmt: skip


def _randomization(value: object) -> tuple[tuple[str, float, float], ...]:
    """``randomize_params`` as sorted (name, low, high) factor ranges, or a ``ValueError`` naming the problem."""
    if value is None:
        return ()
    if not isinstance(value, dict):
        raise ValueError(f"randomize_params must be a dict {{name: (low, high)}} or None, got {value!r}")
    ranges = []
    for name in sorted(value):
        if name not in RANDOMIZABLE_PARAMS:
            raise ValueError(f"randomize_params: {name!r} is not one of {', '.join(RANDOMIZABLE_PARAMS)}")
        bounds = value[name]
        if not isinstance(bounds, (tuple, list)) or len(bounds) != 2:
            raise ValueError(f"randomize_params[{name!r}] must be a (low, high) pair of factors, got {bounds!r}")
        low = positive(f"randomize_params[{name!r}] low", bounds[0])
        high = positive(f"randomize_params[{name!r}] high", bounds[1])
        if low > high:
            raise ValueError(f"randomize_params[{name!r}] must have low <= high, got {bounds!r}")
        ranges.append((name, low, high))
    return tuple(ranges)


def _whole_ratio(numerator: float, denominator: float) -> int | None:
    ratio = numerator / denominator
    whole = round(ratio)
    return whole if whole >= 1 and abs(ratio - whole) <= 1e-9 * max(1.0, ratio) else None


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an environment, validated and resolved."""

    params: SteerByWireParams
    nominal_params: SteerByWireParams
    delay: DelayModel
    reference: Reference | RandomReference
    control_period: float
    physics_step: float
    substeps: int
    episode_steps: int
    max_current: float
    max_angle: float
    friction: str
    aligning: str
    layout: ObservationLayout
    error_weight: float
    effort_weight: float
    randomize_params: tuple[tuple[str, float, float], ...] = ()

    @classmethod
    def from_kwargs(
        cls,
        params: str | SteerByWireParams = "sim",
        nominal_params: str | SteerByWireParams | None = None,
        delay: float | tuple[float, float] = DEFAULT_DELAY,
        delay_jitter: float = 0.0,
        reference: object = "paper-ramp",
        control_period: float = DEFAULT_CONTROL_PERIOD,
        physics_step: float = 1e-4,
        episode_duration: float = DEFAULT_EPISODE_DURATION,
        max_current: float = DEFAULT_MAX_CURRENT,
        max_angle: float = 1.0,
        friction: str | bool = "stick-slip",
        aligning: str = "tanh",
        history_length: int | None = None,
        preview_steps: int = 0,
        observe_delay: bool = False,
        error_weight: float = 10.0,
        effort_weight: float = 0.0,
        randomize_params: dict[str, tuple[float, float]] | None = None,
    ) -> EnvConfig:
        """Validate the env's keyword arguments (see :class:`sbw_gym.env.SteerByWireEnv`)."""
        resolved = get_params(params, "params")
        nominal = resolved if nominal_params is None else get_params(nominal_params, "nominal_params")
        delay_model = DelayModel.from_arguments(delay, delay_jitter)
        control_period = positive("control_period", control_period)
        physics_step = positive("physics_step", physics_step)
        substeps = _whole_ratio(control_period, physics_step)
        if substeps is None:
            raise ValueError(
                f"physics_step must divide control_period a whole number of times, "
                f"got physics_step={physics_step!r}, control_period={control_period!r}"
            )
        episode_steps = _whole_ratio(positive("episode_duration", episode_duration), control_period)
        if episode_steps is None:
            raise ValueError(
                f"episode_duration must be a whole number (>= 1) of control periods, "
                f"got episode_duration={episode_duration!r}, control_period={control_period!r}"
            )
        if aligning not in ("tanh", "linear"):
            raise ValueError(f"aligning must be 'tanh' or 'linear', got {aligning!r}")
        if history_length is None:
            history_length = DEFAULT_HISTORY_LENGTH
        if not isinstance(history_length, int) or isinstance(history_length, bool) or history_length < 1:
            raise ValueError(f"history_length must be an integer >= 1, got {history_length!r}")
        needed = history_steps(delay_model.max_delay, control_period)
        if needed > history_length:
            raise ValueError(
                f"delay: the longest delay ({delay_model.max_delay:g} s, base plus jitter) must fit in the "
                f"observation's history_length={history_length} commands of {control_period:g} s "
                f"(at most {history_length * control_period:g} s); pass history_length >= {needed}"
            )
        if not isinstance(preview_steps, int) or isinstance(preview_steps, bool) or preview_steps < 0:
            raise ValueError(f"preview_steps must be an integer >= 0, got {preview_steps!r}")
        if not isinstance(observe_delay, bool):
            raise TypeError(f"observe_delay must be True or False, got {observe_delay!r}")
        return cls(
            params=resolved,
            nominal_params=nominal,
            delay=delay_model,
            reference=make_reference(reference, control_period),
            control_period=control_period,
            physics_step=physics_step,
            substeps=substeps,
            episode_steps=episode_steps,
            max_current=positive("max_current", max_current),
            max_angle=_max_angle(max_angle),
            friction=_friction(friction),
            aligning=aligning,
            layout=ObservationLayout(history_length, preview_steps, observe_delay),
            error_weight=non_negative("error_weight", error_weight),
            effort_weight=non_negative("effort_weight", effort_weight),
            randomize_params=_randomization(randomize_params),
        )

    @property
    def delay_steps_max(self) -> int:
        """The longest delay in physics steps, rounded up (>= 1)."""
        return history_steps(self.delay.max_delay, self.physics_step)

    @property
    def queue_capacity(self) -> int:
        """How many commands can be in flight at once."""
        return self.delay_steps_max // self.substeps + 2

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Low and high bounds of the observation."""
        return self.layout.bounds(self.control_period)

    def draw_params(self, rng: np.random.Generator) -> SteerByWireParams:
        """One episode's plant: ``params`` with each ``randomize_params`` factor drawn uniformly."""
        factors = {name: rng.uniform(low, high) for name, low, high in self.randomize_params}
        return self.params.scaled(**factors)

    def nominal_model(self) -> NominalModel:
        """The documented nominal model of this configuration."""
        return NominalModel(
            params=self.nominal_params,
            transport_delay=self.delay.nominal,
            sensor_lag=self.nominal_params.sensor_filter_time_constant,
            delay_range=(max(0.0, self.delay.low - self.delay.jitter), self.delay.max_delay),
            control_period=self.control_period,
            max_current=self.max_current,
            layout=self.layout,
        )
