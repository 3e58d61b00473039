"""The environment's arguments, validated in one place.

The single and the vector environment take the same keyword arguments; both
turn them into a :class:`EnvConfig` here, so every bad input gets the same
clear error whichever env it is given to. Numbers may be Python's or numpy's
scalars (``np.float32``, ``np.int64``, ``np.bool_`` for a flag); bools are not
numbers here.

What can be simulated
---------------------
Beyond each argument's own range, the env refuses, at construction, what its
numerics cannot carry, so that no accepted configuration can hang, overflow or
leave its observation space later (each bound is tested at its edge):

- the plant's reach per span, ``rho * physics_step * m`` with
  ``rho = sqrt(stiffness/mass) + damping/mass`` and m the tabulated span
  length, at most :data:`sbw_gym.plant.MAX_REACH` (700): beyond it the
  discretization's series loop overflows and never ends (the paper's plant,
  rho = 52.2 1/s, takes physics steps up to 13.4 s; at a mass of 1e-5 kg,
  rho = 3.0e7 1/s, up to 23.5 us);
- the angle one control period can reach from ``max_angle``:
  ``max_angle + control_period * max_rate + 10 * sensor_noise_std <= pi``, the
  observation's bound on the angle, which must hold on the terminating step
  too (``max_rate`` is :func:`sbw_gym.plant.max_rate`, a proven bound on the
  wheel's speed under ``max_current``; ten standard deviations of the
  Gaussian sensor noise are exceeded with probability 1.5e-23 per sample).
  The paper's plant at the 1 ms period and ``max_angle=1`` takes up to
  58,000 A; at 60 A, ``max_angle`` up to 3.075 rad (3.065 with the bench's
  1 mrad of noise);
- sums over an episode that stay float64: ``max_current**2 * episode_steps``
  (the effort metric) and ``(2 pi error_weight + effort_weight) *
  episode_steps`` (the return) at most half of 1.8e308;
- physics steps per control period (``substeps``, ``control_period /
  physics_step``) at most :data:`MAX_SUBSTEPS` (65,536): a period's work grows
  with them, even integrated exactly (a span covers at most 64), and beyond
  that a control step would take milliseconds, an episode minutes;
- physics steps per episode, ``(episode_steps + history_length + 2) *
  substeps``, at most 2**53, the integers float64 holds exactly (the delay
  line keeps arrival steps as floats);
- ``control_period >= 2 pi / 3.4e38 s`` (1.85e-38 s): the observation's
  ``angle_rate`` bound, ``2 pi / control_period``, must be a float32;
- the longest delay (``delay`` plus ``delay_jitter``) within the command
  history, ``history_length * control_period``;
- with ``randomize_params``, each of these for every corner of the factor
  box (each bound is monotone in each factor, so the corners are the
  extremes), so that ``reset`` can never draw a plant it cannot simulate.
"""

from __future__ import annotations

import difflib
import inspect
import itertools
import math
import numbers
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from sbw_gym.delay import DelayModel
from sbw_gym.links import Network
from sbw_gym.network import can_bus, loss_channel
from sbw_gym.nominal import NominalModel
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams, get_params
from sbw_gym.plant import MAX_REACH, PlantCoefficients, max_rate, plant_reach, plant_rho, table_length
from sbw_gym.references import RandomReference, Reference, make_reference

__all__ = [
    "DEFAULT_CONTROL_PERIOD",
    "DEFAULT_DELAY",
    "DEFAULT_EPISODE_DURATION",
    "DEFAULT_EPISODE_STEPS",
    "DEFAULT_HISTORY_LENGTH",
    "DEFAULT_MAX_CURRENT",
    "FRICTION_LAWS",
    "MAX_PHYSICS_STEPS",
    "MAX_SUBSTEPS",
    "MIN_CONTROL_PERIOD",
    "NOISE_SIGMAS",
    "RANDOMIZABLE_PARAMS",
    "EnvConfig",
    "UnknownArgumentError",
    "check_argument_names",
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


# The numerics' limits (the module docstring derives each).
MAX_PHYSICS_STEPS = 2**53
"""Physics steps an episode may span: arrival steps are floats in the delay line, exact up to 2**53."""
MAX_SUBSTEPS = 2**16
"""Physics steps per control period: a period costs work in proportion (a span of at most 64 at a time)."""
MIN_CONTROL_PERIOD = 2 * math.pi / float(np.finfo(np.float32).max)
"""The shortest control period (s): the ``angle_rate`` bound 2 pi / control_period must be a float32."""
NOISE_SIGMAS = 10.0
"""Standard deviations of sensor noise kept between the angle a step can reach and pi."""
_SUM_LIMIT = sys.float_info.max / 2


class UnknownArgumentError(TypeError):
    """An argument the env does not take; the message names it and the closest accepted name.

    A ``TypeError``, as Python's own for an unexpected keyword argument, so
    callers that catch that keep working.
    """


def check_argument_names(arguments: Iterable[str], also: Iterable[str] = ()) -> None:
    """Raise :class:`UnknownArgumentError` for a name that is neither an env argument nor in ``also``.

    The env arguments are those of :meth:`EnvConfig.from_kwargs`; ``also``
    adds an env's own (``render_mode``, ``num_envs``, ...).
    """
    accepted = [name for name in inspect.signature(EnvConfig.from_kwargs).parameters if name != "cls"]
    accepted += list(also)
    for name in arguments:
        if name not in accepted:
            close = difflib.get_close_matches(name, accepted, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise UnknownArgumentError(f"unknown env argument {name!r}; {hint}accepted: {', '.join(sorted(accepted))}")


def history_steps(delay: float, control_period: float) -> int:
    """Past commands (>= 1) an observation needs so that a command sent ``delay`` s ago is still in it."""
    return max(1, math.ceil(delay / control_period - 1e-9))


def delay_steps(delay: float, control_period: float) -> int:
    """``delay`` (s) in whole control periods, to the nearest: the lag a controller's buffer of commands has."""
    return round(delay / control_period)


def _is_real(value: object) -> bool:
    """Whether ``value`` is a real number (Python's or numpy's), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def positive(name: str, value: object) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name`` unless it is finite and > 0."""
    if not _is_real(value):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def non_negative(name: str, value: object) -> float:
    """``value`` as a float, or a ``ValueError`` naming ``name`` unless it is finite and >= 0."""
    if not _is_real(value):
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


def _integer(name: str, value: object, minimum: int) -> int:
    """``value`` as an int (numpy's integers too, not bools), or a ``ValueError`` unless it is >= ``minimum``."""
    if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _flag(name: str, value: object) -> bool:
    """``value`` as a bool (``np.bool_`` too), or a ``TypeError``."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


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


def _max_current(plant: SteerByWireParams, rate: float) -> float:
    """The largest current (A) at which :func:`sbw_gym.plant.max_rate` is at most ``rate`` (0 if none is)."""
    force = max(rate * plant.damping / plant.mass, rate * rate / (4.0 * math.pi))
    return max(
        0.0, (force - (plant.stiffness * math.pi + plant.friction_force) / plant.mass) * plant.mass / plant.input_gain
    )


def _whole_ratio(numerator: float, denominator: float) -> int | None:
    ratio = numerator / denominator
    if not ratio <= MAX_PHYSICS_STEPS:
        return None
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
    network: Network = field(default_factory=Network)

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
        packet_loss: object = 0.0,
        sensor_delay: float | tuple[float, float] = 0.0,
        sensor_delay_jitter: float = 0.0,
        sensor_packet_loss: object = 0.0,
        bus_load: float | None = None,
        bus_priority: float = 0.5,
        bus_bitrate: float = 1e6,
        horizon: int = 1,
        observe_network: bool = False,
    ) -> EnvConfig:
        """Validate the env's keyword arguments (see :class:`sbw_gym.env.SteerByWireEnv`)."""
        resolved = get_params(params, "params")
        nominal = resolved if nominal_params is None else get_params(nominal_params, "nominal_params")
        delay_model = DelayModel.from_arguments(delay, delay_jitter)
        try:
            sensor_model = DelayModel.from_arguments(sensor_delay, sensor_delay_jitter)
        except (TypeError, ValueError) as error:
            raise type(error)(str(error).replace("delay", "sensor_delay")) from None
        control_period = positive("control_period", control_period)
        if control_period < MIN_CONTROL_PERIOD:
            raise ValueError(
                f"control_period must be >= {MIN_CONTROL_PERIOD:.6g} s (2 pi / control_period, the angle_rate "
                f"observation's bound, must be a float32), got {control_period!r}"
            )
        physics_step = positive("physics_step", physics_step)
        if not control_period / physics_step <= MAX_SUBSTEPS * (1 + 1e-9):
            raise ValueError(
                f"physics_step must be >= control_period / {MAX_SUBSTEPS} = {control_period / MAX_SUBSTEPS:.6g} s "
                f"(a control period takes work in proportion to its physics steps), got {physics_step!r}"
            )
        substeps = _whole_ratio(control_period, physics_step)
        if substeps is None:
            raise ValueError(
                f"physics_step must divide control_period a whole number of times, "
                f"got physics_step={physics_step!r}, control_period={control_period!r}"
            )
        episode_duration = positive("episode_duration", episode_duration)
        if not episode_duration / physics_step <= MAX_PHYSICS_STEPS:
            raise ValueError(
                f"episode_duration must be at most 2**53 physics steps, {MAX_PHYSICS_STEPS * physics_step:.6g} s "
                f"at physics_step={physics_step!r} s, got {episode_duration!r}"
            )
        episode_steps = _whole_ratio(episode_duration, control_period)
        if episode_steps is None:
            raise ValueError(
                f"episode_duration must be a whole number (>= 1) of control periods, "
                f"got episode_duration={episode_duration!r}, control_period={control_period!r}"
            )
        if aligning not in ("tanh", "linear"):
            raise ValueError(f"aligning must be 'tanh' or 'linear', got {aligning!r}")
        if history_length is None:
            history_length = DEFAULT_HISTORY_LENGTH
        history_length = _integer("history_length", history_length, 1)
        network = Network(
            sensor_delay=sensor_model,
            sensor_loss=loss_channel("sensor_packet_loss", sensor_packet_loss),
            command_loss=loss_channel("packet_loss", packet_loss),
            bus=can_bus(bus_load, bus_priority, bus_bitrate, control_period=control_period),
            horizon=_integer("horizon", horizon, 1),
            observe=_flag("observe_network", observe_network),
        )
        bus = network.bus_worst_case(control_period)
        on_bus = f", bus worst case {bus:g} s" if network.bus is not None else ""
        for name, longest in (("delay", delay_model.max_delay + bus), ("sensor_delay", network.max_sensor_delay(
                control_period))):  # fmt: skip
            # ceil(ratio - 1e-9) <= history_length, as history_steps, without overflowing for an enormous delay.
            ratio = longest / control_period
            if not ratio - 1e-9 <= history_length:
                needed = f"pass history_length >= {history_steps(longest, control_period)}" if (
                    ratio <= MAX_PHYSICS_STEPS) else "a delay that long cannot be held"  # fmt: skip
                raise ValueError(
                    f"{name}: the longest delay ({longest:g} s, base plus jitter{on_bus}) must fit in the "
                    f"observation's history_length={history_length} commands of {control_period:g} s "
                    f"(at most {history_length * control_period:g} s); {needed}"
                )
        if network.horizon > history_length:
            raise ValueError(
                f"horizon must be an integer in [1, history_length={history_length}] (commands per packet), "
                f"got {horizon!r}"
            )
        if (episode_steps + history_length + 2) * substeps > MAX_PHYSICS_STEPS:
            raise ValueError(
                f"episode_duration, history_length, physics_step: an episode must span at most 2**53 physics steps "
                f"((episode_steps + history_length + 2) * substeps), got ({episode_steps} + {history_length} + 2) "
                f"* {substeps}"
            )
        preview_steps = _integer("preview_steps", preview_steps, 0)
        config = cls(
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
            layout=ObservationLayout(
                history_length, preview_steps, _flag("observe_delay", observe_delay), network.observe
            ),
            error_weight=non_negative("error_weight", error_weight),
            effort_weight=non_negative("effort_weight", effort_weight),
            randomize_params=_randomization(randomize_params),
            network=network,
        )
        config._check_simulable()
        return config

    def extreme_plants(self) -> list[tuple[dict[str, float], SteerByWireParams]]:
        """``params`` at every corner of the ``randomize_params`` box (just ``params`` without one), with the factors.

        Every bound the env checks is monotone in each factor, so these are
        the plants that decide whether every drawn plant can be simulated.
        """
        if not self.randomize_params:
            return [({}, self.params)]
        names = [name for name, _, _ in self.randomize_params]
        plants = []
        for corner in itertools.product(*((low, high) for _, low, high in self.randomize_params)):
            factors = dict(zip(names, corner, strict=True))
            try:
                plants.append((factors, self.params.scaled(**factors)))
            except ValueError as error:
                raise ValueError(f"randomize_params: the factors {factors} give no valid plant: {error}") from None
        return plants

    def _check_simulable(self) -> None:
        """Refuse what the numerics cannot carry (the module docstring derives each bound)."""
        plants = self.extreme_plants()
        randomized = bool(self.randomize_params)
        where = " (the randomize_params corner {factors})" if randomized else ""
        h = self.physics_step
        length = table_length(self.params, h, self.substeps)
        for factors, plant in plants:
            reach = plant_reach(plant, h, length)
            if not reach <= MAX_REACH:
                accepted = MAX_REACH / (plant_rho(plant) * length)
                raise ValueError(
                    f"params, physics_step{', randomize_params' if randomized else ''}: the plant's reach per span, "
                    f"rho*physics_step*m = {reach:.9g} with rho = sqrt(stiffness/mass) + damping/mass = "
                    f"{plant_rho(plant):.6g} 1/s{where.format(factors=factors)} and m = {length}, must be at most "
                    f"{MAX_REACH:g} (its discretization would overflow); this plant takes physics_step <= "
                    f"{accepted:.6g} s"
                )
        # The angle a control period can reach from max_angle, with the sensor's noise, within pi.
        noise = NOISE_SIGMAS * self.params.sensor_noise_std
        rates = [max_rate(plant, self.max_current) for _, plant in plants]
        worst = int(np.argmax(rates))
        reach = self.max_angle + self.control_period * rates[worst] + noise
        if not reach <= math.pi:
            room = (math.pi - self.max_angle - noise) / self.control_period
            currents = [_max_current(plant, room) for _, plant in plants]
            current = min(currents) if room > 0 else 0.0
            angle = math.pi - noise - self.control_period * rates[worst]
            options = []
            if current > 0:
                options.append(f"max_current <= {current:.6g} A at this max_angle")
            if angle > 0:
                options.append(f"max_angle <= {angle:.6g} rad at this max_current")
            options = " or ".join(options) or "a shorter control_period or a smaller sensor_noise_std"
            raise ValueError(
                f"max_current, max_angle: the angle one control period can reach from max_angle, max_angle + "
                f"control_period * max_rate + {NOISE_SIGMAS:g} sensor_noise_std = {self.max_angle:g} + "
                f"{self.control_period:g} * {rates[worst]:.6g} + {noise:g} = {reach:.6g} rad"
                f"{where.format(factors=plants[worst][0])}, must stay within the observation's pi rad; "
                f"accepted: {options}"
            )
        steps = self.episode_steps
        if not self.max_current * self.max_current * steps <= _SUM_LIMIT:
            raise ValueError(
                f"max_current must be <= sqrt(1.8e308 / 2 / episode_steps) = {math.sqrt(_SUM_LIMIT / steps):.6g} A "
                f"(the episode's sum of squared currents must stay finite), got {self.max_current!r}"
            )
        per_step = 2 * math.pi * self.error_weight + self.effort_weight
        if not per_step * steps <= _SUM_LIMIT:
            raise ValueError(
                f"error_weight, effort_weight: an episode's return, up to (2 pi error_weight + effort_weight) * "
                f"episode_steps = {per_step * steps:.6g}, must be at most 1.8e308 / 2; accepted: error_weight <= "
                f"{max(0.0, (_SUM_LIMIT / steps - self.effort_weight) / (2 * math.pi)):.6g} at this effort_weight"
            )
        if randomized:
            # Each corner's coefficients, as reset will compute them: refused now if they would overflow then.
            for factors, plant in plants:
                try:
                    PlantCoefficients.discretize(plant, h, self.friction, self.aligning, length)
                except ValueError as error:
                    raise ValueError(f"randomize_params: the corner {factors}: {error}") from None

    @property
    def max_command_delay(self) -> float:
        """The longest delay any command packet can have (s): base plus jitter, plus the bus's worst case."""
        return self.delay.max_delay + self.network.bus_worst_case(self.control_period)

    @property
    def delay_steps_max(self) -> int:
        """The longest command delay in physics steps, rounded up (>= 1)."""
        return history_steps(self.max_command_delay, self.physics_step)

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
        """The documented nominal model of this configuration.

        Its transport delay is the command link's nominal delay; the sensor
        link's and the bus's are the network's (``network`` of the model), which a
        design may add to it (their sum is the loop's delay, for a linear plant).
        """
        return NominalModel(
            params=self.nominal_params,
            transport_delay=self.delay.nominal,
            sensor_lag=self.nominal_params.sensor_filter_time_constant,
            delay_range=(max(0.0, self.delay.low - self.delay.jitter), self.max_command_delay),
            control_period=self.control_period,
            max_current=self.max_current,
            layout=self.layout,
            network=self.network,
        )
