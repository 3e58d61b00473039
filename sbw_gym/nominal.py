"""The nominal model an environment documents for controller design.

A controller is designed from what an engineer would know of the plant: its
datasheet parameters, the identified delay (the transport delay and the
sensor's lag, apart), the control period and the current limit, plus the
observation layout to read its measurements from. This record
is that knowledge, and the only thing of an environment a controller may read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sbw_gym.links import Network
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams

__all__ = ["NominalModel", "nominal_model"]


@dataclass(frozen=True)
class NominalModel:
    """What a controller designer knows of an environment.

    Attributes
    ----------
    params
        The plant's datasheet parameters (may differ from the simulated plant).
    transport_delay
        The transport delay (s) from a command to the plant: the middle of the
        base delay range.
    sensor_lag
        The time constant (s) of the nominal first-order sensor filter
        (``params.sensor_filter_time_constant``); 0 without a filter.
    delay_range
        The (shortest, longest) delay any command can have (s).
    control_period
        The sample time of observations and actions (s).
    max_current
        The current (A) that the action +1 commands.
    layout
        Where each field lies in the observation.
    network
        The links between sensor, controller and actuator (:class:`sbw_gym.links.Network`): the sensor
        link's delay, the losses, the bus, the packets' horizon.
    """

    params: SteerByWireParams
    transport_delay: float
    sensor_lag: float
    delay_range: tuple[float, float]
    control_period: float
    max_current: float
    layout: ObservationLayout
    network: Network = field(default_factory=Network)

    @property
    def delay(self) -> float:
        """The identified input-to-measurement delay (s): ``transport_delay + sensor_lag``.

        A first-order lag of time constant T_f looks like a delay T_f (the
        paper's bench model, eq. 33): this is the delay a design that does not
        model the sensor filter (the IMC) is built with.
        """
        return self.transport_delay + self.sensor_lag


def nominal_model(env: object) -> NominalModel:
    """The nominal model of a (possibly wrapped) single or vector environment."""
    getter = getattr(env, "get_wrapper_attr", None)
    try:
        model = getter("nominal_model") if getter is not None else getattr(env, "nominal_model", None)
    except AttributeError:
        model = None
    if not isinstance(model, NominalModel):
        raise TypeError(f"env must be an sbw_gym environment with a nominal_model, got {type(env).__name__}")
    return model
