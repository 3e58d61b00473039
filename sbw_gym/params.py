"""Physical parameters of the steer-by-wire actuator, with the paper's presets.

Every number here is cited to the reference paper (Du, Chen, Liu, Chen, "2DOF
Internal Model Control for Steer-by-wire Systems with Time Delay", 2021): the
table or equation it comes from, or, where the paper is silent, the reason it
was chosen. The documentation tables are generated from these fields
(:func:`parameter_table`), so the docs cannot drift from the code.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field

__all__ = ["PRESETS", "SteerByWireParams", "get_params", "parameter_table"]


def _is_real(value: object) -> bool:
    """Whether ``value`` is a real number (numpy's included), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _param(default: float, unit: str, doc: str) -> float:
    return field(default=default, metadata={"unit": unit, "doc": doc})


@dataclass(frozen=True)
class SteerByWireParams:
    """Steering actuator and angle sensor, in SI units.

    The plant, in the front-wheel angle ``delta`` (rad) with the motor current
    ``i`` (A) as input (paper eqs. 1-9)::

        Mr*delta'' + Br*delta' + (K0*rho_f/Ls)*tanh(delta)
            + (K0*xi_f/Ls)*sign(delta') = K0*Keq*i(t - tau)

    Every field takes a real number (numpy's scalars too, stored as a
    float; not a bool), finite, and so must be the equation's coefficients
    per unit mass. Which plants the env can simulate also depends on its
    physics step (:mod:`sbw_gym.config` derives the bound).

    Examples
    --------
    >>> p = SteerByWireParams()
    >>> round(p.input_gain, 2), round(p.stiffness, 1)
    (62.66, 5060.0)
    """

    mass: float = _param(10.0, "kg", "Mr, equivalent mass of the actuator (Table 2)")
    damping: float = _param(297.4, "N*s/m", "Br, equivalent damping (Table 2)")
    current_gain: float = _param(6.192, "N/A", "Keq, motor current to rack force (Table 2)")
    wheel_ratio: float = _param(10.12, "rad/m", "K0, rack displacement to wheel angle (Table 2)")
    lever_arm: float = _param(0.3, "m", "Ls, steering-linkage lever arm (Table 2)")
    friction_torque: float = _param(3.04, "N*m", "xi_f, Coulomb friction torque (Table 2)")
    aligning_coefficient: float = _param(
        150.0, "N*m", "rho_f, aligning-torque coefficient, CarSim at 10 m/s (Table 1, eq. 3)"
    )
    sensor_noise_std: float = _param(
        0.0, "rad", "standard deviation of white noise on the measured angle (0: exact sensor)"
    )
    sensor_filter_time_constant: float = _param(0.0, "s", "first-order low-pass on the measured angle (0: no filter)")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not _is_real(value) or not math.isfinite(value):
                raise ValueError(f"{f.name} must be a finite number, got {value!r}")
            positive = not f.name.startswith(("sensor_", "friction", "aligning"))
            if positive and value <= 0:
                raise ValueError(f"{f.name} must be > 0, got {value!r}")
            if not positive and value < 0:
                raise ValueError(f"{f.name} must be >= 0, got {value!r}")
            # numpy scalars (np.float32, np.int64) as Python floats, so that arithmetic stays float64.
            object.__setattr__(self, f.name, float(value))
        # The equation's coefficients per unit mass (and rho, their speed) must be floats too.
        derived = {
            "stiffness/mass": self.stiffness / self.mass,
            "damping/mass": self.damping / self.mass,
            "input_gain/mass": self.input_gain / self.mass,
            "friction_force/mass": self.friction_force / self.mass,
        }
        derived["rho"] = math.sqrt(derived["stiffness/mass"]) + derived["damping/mass"]
        for name, value in derived.items():
            if not math.isfinite(value):
                raise ValueError(f"SteerByWireParams: {name} overflows (got {value!r}) for {self!r}")

    @property
    def input_gain(self) -> float:
        """K0*Keq (rad*N/(m*A)): the numerator of G_i(s), eq. 8 (62.66)."""
        return self.wheel_ratio * self.current_gain

    @property
    def stiffness(self) -> float:
        """K0*rho_f/Ls: the aligning stiffness at small angles, eq. 8 (5060)."""
        return self.wheel_ratio * self.aligning_coefficient / self.lever_arm

    @property
    def friction_force(self) -> float:
        """K0*xi_f/Ls: the Coulomb friction term of the delta equation (102.5)."""
        return self.wheel_ratio * self.friction_torque / self.lever_arm

    @property
    def friction_current(self) -> float:
        """The current (A) whose force equals the Coulomb friction (about 1.64 A)."""
        return self.friction_force / self.input_gain

    def transfer_function_coefficients(self) -> tuple[list[float], list[float]]:
        """Numerator and denominator of G_i(s) = K0*Keq/(Mr s^2 + Br s + K0*rho_f/Ls), eq. 8."""
        return [self.input_gain], [self.mass, self.damping, self.stiffness]

    def scaled(self, **factors: float) -> SteerByWireParams:
        """A copy with the named fields multiplied by the given factors.

        >>> SteerByWireParams().scaled(mass=1.2).mass
        12.0
        """
        unknown = set(factors) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise ValueError(f"scaled: unknown parameter(s) {sorted(unknown)}")
        return dataclasses.replace(self, **{name: getattr(self, name) * k for name, k in factors.items()})


PRESETS: dict[str, SteerByWireParams] = {
    # Simulation study, section 4.1: Tables 1 and 2, an exact sensor.
    "sim": SteerByWireParams(),
    # The bench (section 5): the identified model (33) has the same G_i(s) as
    # Table 2, and its 80 ms delay is 45 ms of transport (eq. 32) plus about
    # 35 ms from the low-pass filter on the noisy rack-displacement sensor. The
    # paper gives no noise level; 1 mrad (0.06 deg) before the filter is the
    # order of a rack-position sensor's resolution through K0.
    "bench": SteerByWireParams(sensor_noise_std=1e-3, sensor_filter_time_constant=0.035),
}


def get_params(params: str | SteerByWireParams, argument: str = "params") -> SteerByWireParams:
    """Resolve a preset name or pass a :class:`SteerByWireParams` through."""
    if isinstance(params, SteerByWireParams):
        return params
    if isinstance(params, str):
        if params not in PRESETS:
            raise ValueError(f"{argument} must be one of {sorted(PRESETS)}, got {params!r}")
        return PRESETS[params]
    raise TypeError(
        f"{argument} must be a preset name {sorted(PRESETS)} or a SteerByWireParams, got {type(params).__name__}"
    )


def parameter_table() -> str:
    """The presets as a Markdown table (Parameter | sim | bench | Unit | Description).

    The README's parameter table is this table (a test holds them equal).
    """
    names = list(PRESETS)
    rows = [
        "| Parameter | " + " | ".join(f"`{n}`" for n in names) + " | Unit | Description |",
        "|---|" + "---|" * len(names) + "---|---|",
    ]
    for f in dataclasses.fields(SteerByWireParams):
        values = " | ".join(f"{getattr(PRESETS[n], f.name):g}" for n in names)
        rows.append(f"| `{f.name}` | {values} | {f.metadata['unit']} | {f.metadata['doc']} |")
    return "\n".join(rows)
