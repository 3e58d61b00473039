"""The simulator's state: where each named array lives in its buffers.

The state lives in three buffers, one per dtype (float64, int64 and the
float32 command history); the named arrays (``x``, ``ix``, ``ref``, ...) are
views into them, and a header at the start of the int64 buffer tells the
kernels (:mod:`sbw_gym.kernels`) where each one starts. A step is one call
with four array arguments (the three buffers and the observation array),
since the dispatch of a compiled function costs about 0.1 us per array
argument.

:class:`sbw_gym.simulator.Simulator` lays the buffers out with
:func:`buffer` and writes the header; the kernels find the arrays again with
:func:`views`, which they inline.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Rows of the outcome block, what a step reports, one entry per env in each:
# true angle and applied current, the delay of the last command, the
# reference now, the last reward, the control step as a float and the age of
# the measurement the policy sees (s; 0 without a sensor link). Row-major
# per field, so that the vector env reads each one contiguously and the
# single env all of its own with one call.
DELTA, APPLIED, COMMAND_DELAY, REFERENCE, REWARD, ELAPSED, AGE = range(7)
OUTCOME = 7
#: The outcome rows by name: the true angle (rad), the applied current (A), the command delay (s), the
#: reference (rad), the step's reward, the steps elapsed and the measurement's age (s) (the names of the
#: vector env's infos).
OUTCOME_FIELDS = ("angle", "current", "delay", "reference", "reward", "elapsed", "measurement_age")
# Columns of the float state: the true rate, the measured angle now and one
# control period earlier, the episode's base delay, the running metrics, and
# the last angle whose tanh was taken with that tanh (a wheel that sticks
# keeps its angle, and the tanh is a tenth of a step's cost).
RATE, MEASURED, PREVIOUS, BASE_DELAY = range(4)
SUM_ABS, MAX_ABS, SUM_SQ, SUM_CURRENT_SQ, SATURATED = range(4, 9)
TANH_ANGLE, TANH = 9, 10
# The network's (:mod:`sbw_gym.network`): command packets lost and dropped as
# stale; the delay (s) of the last command packet the actuator received (what
# it reports back); with a sensor link, the measurement the policy sees, the
# one a period before it and the delay report that came with it; with horizon
# packets, the control step of the packet the actuator plays (-1: none yet).
LOST, STALE, ECHO, SEEN_ANGLE, SEEN_PREVIOUS, SEEN_ECHO, HELD = range(11, 18)
FLOAT_COLUMNS = 18
# Columns of the integer state: control step, the delay line's queue (head,
# length), the write position of the command history ring, and with a sensor
# link the index of the measurement the policy sees.
STEP, QUEUE, HISTORY, SEEN = 0, 1, 3, 4
INT_COLUMNS = 5
# Entries of the settings vector, which starts the float64 buffer; the
# plant's coefficients (:mod:`sbw_gym.plant`, ``PLANT_SIZE`` of them) follow it.
PERIOD, MAX_CURRENT, FILTER_GAIN, ERROR_WEIGHT, EFFORT_WEIGHT, SUBSTEP_SECONDS = range(6)
SETTINGS = 6
# The header of the int64 buffer: sizes, then where each array starts in its buffer.
ROWS, CAPACITY, HISTORY_LENGTH, PREVIEW, WITH_DELAY, SUBSTEPS = range(6)
REF_ROWS, NOISE_ROWS, DELAY_ROWS, PLANT_ROWS, PLANT_SIZE = range(6, 11)
ACTIONS_AT, OUT_AT, X_AT, QUEUE_AT, REF_AT, NOISE_AT, PLANTS_AT, IX_AT, DELAYS_AT = range(11, 20)
# The network's: entries per command packet (1: a plain command), whether the
# observation reports the network, the rows of the sensor link's arrivals (1:
# no sensor link), the slots of the sensor ring and of the horizon packets'.
HORIZON, WITH_NETWORK, SEEN_ROWS, SENSOR_SLOTS, PACKET_SLOTS = range(20, 25)
SENSOR_AT, PACKETS_AT, HELD_AT, SEEN_AT = range(25, 29)
HEADER = 29


@njit(cache=True, inline="always", _nrt=False)
def views(fa, ia):
    """The named arrays, as views into the float64 and int64 buffers."""
    n = ia[ROWS]
    capacity = ia[CAPACITY]
    size = ia[PLANT_SIZE]
    p = fa[:SETTINGS]
    plant = fa[SETTINGS : SETTINGS + size]
    actions = fa[ia[ACTIONS_AT] : ia[ACTIONS_AT] + n * ia[HORIZON]]
    out = fa[ia[OUT_AT] : ia[OUT_AT] + OUTCOME * n].reshape((OUTCOME, n))
    x = fa[ia[X_AT] : ia[X_AT] + n * FLOAT_COLUMNS].reshape((n, FLOAT_COLUMNS))
    queue = fa[ia[QUEUE_AT] : ia[QUEUE_AT] + n * capacity * 3].reshape((n, capacity, 3))
    ref = fa[ia[REF_AT] : ia[REF_AT] + ia[REF_ROWS] * n].reshape((ia[REF_ROWS], n))
    noise = fa[ia[NOISE_AT] : ia[NOISE_AT] + ia[NOISE_ROWS] * n].reshape((ia[NOISE_ROWS], n))
    plants = fa[ia[PLANTS_AT] : ia[PLANTS_AT] + ia[PLANT_ROWS] * size].reshape((ia[PLANT_ROWS], size))
    ix = ia[ia[IX_AT] : ia[IX_AT] + n * INT_COLUMNS].reshape((n, INT_COLUMNS))
    delays = ia[ia[DELAYS_AT] : ia[DELAYS_AT] + ia[DELAY_ROWS] * n].reshape((ia[DELAY_ROWS], n))
    return p, plant, actions, out, x, queue, ref, noise, plants, ix, delays


@njit(cache=True, inline="always", _nrt=False)
def network_views(fa, ia):
    """The network's arrays: the sensor ring, the horizon packets in flight, the one played, the arrivals.

    ``sensor`` (N, slots, 2) holds each step's measurement and delay report;
    ``packets`` (N, slots, horizon) the commands of the packets in flight by
    the step they were sent at; ``held`` (N, horizon) the packet the actuator
    plays; ``seen`` (steps, N) the index of the newest measurement the
    controller has at each step.
    """
    n = ia[ROWS]
    horizon = ia[HORIZON]
    sensor = fa[ia[SENSOR_AT] : ia[SENSOR_AT] + n * ia[SENSOR_SLOTS] * 2].reshape((n, ia[SENSOR_SLOTS], 2))
    packets = fa[ia[PACKETS_AT] : ia[PACKETS_AT] + n * ia[PACKET_SLOTS] * horizon].reshape(
        (n, ia[PACKET_SLOTS], horizon)
    )
    held = fa[ia[HELD_AT] : ia[HELD_AT] + n * horizon].reshape((n, horizon))
    seen = ia[ia[SEEN_AT] : ia[SEEN_AT] + ia[SEEN_ROWS] * n].reshape((ia[SEEN_ROWS], n))
    return sensor, packets, held, seen


def buffer(sizes: dict[str, int], dtype: type) -> tuple[np.ndarray, dict[str, slice]]:
    """One zeroed buffer holding arrays of the given sizes back to back, and each one's slice of it."""
    ends = np.cumsum(list(sizes.values())).tolist()
    slices = {name: slice(end - size, end) for (name, size), end in zip(sizes.items(), ends, strict=True)}
    return np.zeros(ends[-1], dtype=dtype), slices
