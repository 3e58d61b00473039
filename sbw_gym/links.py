"""The two links of a networked steer-by-wire car, per episode: when each packet arrives, and which never do.

Semantics
---------
Every control period ``k`` two packets cross the network:

- the **sensor packet** (sensor -> controller) carries the measurement taken
  at ``t_k``, and with it the actuator's report of the delay of the last
  command packet it received. It arrives after the sensor link's delay
  (``sensor_delay``, ``sensor_delay_jitter``, plus the bus's), and the
  controller reads it at the first control instant at or after its arrival.
  The policy sees the newest measurement that has arrived: an older one that
  arrives later is stale and ignored, and a lost one is never seen. The
  measurement taken at reset is known (the car starts at rest);
- the **command packet** (controller -> actuator) carries the command of step
  ``k`` (or, with ``horizon > 1``, the commands for steps ``k .. k+K-1``: a
  *horizon packet*). It arrives after the command link's delay (``delay``,
  ``delay_jitter``, plus the bus's); the actuator applies a packet only if it
  was sent after the one it holds (a stale packet is dropped), and holds the
  last command, or plays the horizon packet's next entry, while nothing newer
  arrives.

Loss on each link (``packet_loss``, ``sensor_packet_loss``) and the CAN bus
that both links share (``bus_load``, ``bus_priority``, ``bus_bitrate``) are
the models of :mod:`sbw_gym.network`. All of an episode's packets are drawn
at reset, after the other draws of the episode (so that a seed draws the same
reference, jitter and noise with the network on or off) and only for what is
on: with no loss, no bus and no sensor delay nothing is drawn, and every
trajectory is the plain delay line's, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbw_gym.delay import DelayModel
from sbw_gym.network import CanBus, LossChannel

__all__ = ["Network", "power_of_two"]

#: The delay line's mark for a command packet that never arrives (lost).
LOST = -1
#: A link without delay.
NO_DELAY = DelayModel(0.0, 0.0)


@dataclass(frozen=True)
class Network:
    """The sensor link's delay and loss, the command link's loss, the shared bus and the packets' form."""

    sensor_delay: DelayModel = NO_DELAY
    sensor_loss: LossChannel | None = None
    command_loss: LossChannel | None = None
    bus: CanBus | None = None
    horizon: int = 1
    observe: bool = False

    @property
    def sensor_link(self) -> bool:
        """Whether the policy's measurement can be older than this control step's."""
        return self.sensor_delay.max_delay > 0 or self.sensor_loss is not None or self.bus is not None

    @property
    def per_packet(self) -> bool:
        """Whether command packets differ beyond the jitter: some are lost, or the bus delays each its own."""
        return self.command_loss is not None or self.bus is not None

    @property
    def active(self) -> bool:
        """Whether anything is drawn per episode beyond the plain delay line's."""
        return self.sensor_link or self.per_packet

    def bus_worst_case(self, control_period: float) -> float:
        """The longest delay the bus adds to a packet (s; 0 without a bus)."""
        return 0.0 if self.bus is None else self.bus.worst_case(control_period)

    def max_sensor_delay(self, control_period: float) -> float:
        """The longest a sensor packet can take (s)."""
        return self.sensor_delay.max_delay + self.bus_worst_case(control_period)

    def sensor_slots(self, control_period: float) -> int:
        """Measurements the sensor ring keeps (a power of two): every one that can still arrive, the one before it."""
        if not self.sensor_link:
            return 1
        return power_of_two(math.ceil(self.max_sensor_delay(control_period) / control_period - 1e-9) + 3)

    def draw(
        self,
        rng: np.random.Generator,
        command_seconds: np.ndarray,
        physics_step: float,
        substeps: int,
        control_period: float,
        measurements: int,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """One episode's packets: each command packet's lag, and the measurement the policy sees at each step.

        ``command_seconds`` holds each command packet's delay (s) without the
        bus (its base and jitter). Returns the lags in physics steps
        (:data:`LOST` for a lost packet), and, with a sensor link, for each of
        ``measurements`` control steps the index of the newest measurement
        that has arrived by then (else None). Draws, in order: the sensor
        link's base delay and jitter, its losses, the command link's losses,
        the bus.
        """
        commands = command_seconds.shape[0]
        sensor_seconds = None
        sensor_lost = None
        if self.sensor_link:
            base = self.sensor_delay.draw_base(rng)
            jittered = self.sensor_delay.draw_commands(rng, base, measurements)
            sensor_seconds = np.full(measurements, base) if jittered is None else jittered
            if self.sensor_loss is not None:
                sensor_lost = self.sensor_loss.draw(rng, measurements)
        command_lost = None if self.command_loss is None else self.command_loss.draw(rng, commands)
        if self.bus is not None:
            on_sensor, on_command = self.bus.draw(rng, max(commands, measurements), control_period)
            sensor_seconds = sensor_seconds + on_sensor[:measurements]
            command_seconds = command_seconds + on_command[:commands]
        lags = np.round(command_seconds / physics_step).astype(np.int64)
        if command_lost is not None:
            lags[command_lost] = LOST
        if sensor_seconds is None:
            return lags, None
        return lags, _newest_arrived(sensor_seconds, sensor_lost, physics_step, substeps)


def power_of_two(n: int) -> int:
    """The least power of two >= ``n`` (>= 1): a ring of that size finds a slot with a mask, not a division."""
    return 1 << max(0, n - 1).bit_length()


def _newest_arrived(seconds: np.ndarray, lost: np.ndarray | None, physics_step: float, substeps: int) -> np.ndarray:
    """For each control step, the index of the newest measurement that has arrived (0 when none has).

    Measurement j, taken at physics step ``j * substeps`` and delayed by its
    lag (rounded to the physics step), is read at the first control step at
    or after its arrival.
    """
    n = seconds.shape[0]
    lags = np.round(seconds / physics_step).astype(np.int64)
    readable = np.arange(n) + -(-lags // substeps)
    if lost is not None:
        readable[lost] = n
    readable[0] = 0
    newest = np.full(n + 1, -1, dtype=np.int64)
    np.maximum.at(newest, np.minimum(readable, n), np.arange(n))
    return np.maximum.accumulate(newest[:n])
