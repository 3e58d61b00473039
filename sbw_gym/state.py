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
# reference now, the last reward and the control step as a float. Row-major
# per field, so that the vector env reads each one contiguously and the
# single env all of its own with one call.
DELTA, APPLIED, COMMAND_DELAY, REFERENCE, REWARD, ELAPSED = range(6)
OUTCOME = 6
#: The outcome rows by name: the true angle (rad), the applied current (A), the command delay (s), the
#: reference (rad), the step's reward and the steps elapsed (the names of the vector env's infos).
OUTCOME_FIELDS = ("angle", "current", "delay", "reference", "reward", "elapsed")
# Columns of the float state: the true rate, the measured angle now and one
# control period earlier, the episode's base delay, the running metrics, and
# the last angle whose tanh was taken with that tanh (a wheel that sticks
# keeps its angle, and the tanh is a tenth of a step's cost).
RATE, MEASURED, PREVIOUS, BASE_DELAY = range(4)
SUM_ABS, MAX_ABS, SUM_SQ, SUM_CURRENT_SQ, SATURATED = range(4, 9)
TANH_ANGLE, TANH = 9, 10
FLOAT_COLUMNS = 11
# Columns of the integer state: control step, the delay line's queue (head,
# length), and the write position of the command history ring.
STEP, QUEUE, HISTORY = 0, 1, 3
INT_COLUMNS = 4
# Entries of the settings vector, which starts the float64 buffer; the
# plant's coefficients (:mod:`sbw_gym.plant`, ``PLANT_SIZE`` of them) follow it.
PERIOD, MAX_CURRENT, FILTER_GAIN, ERROR_WEIGHT, EFFORT_WEIGHT, SUBSTEP_SECONDS = range(6)
SETTINGS = 6
# The header of the int64 buffer: sizes, then where each array starts in its buffer.
ROWS, CAPACITY, HISTORY_LENGTH, PREVIEW, WITH_DELAY, SUBSTEPS = range(6)
REF_ROWS, NOISE_ROWS, DELAY_ROWS, PLANT_ROWS, PLANT_SIZE = range(6, 11)
ACTIONS_AT, OUT_AT, X_AT, QUEUE_AT, REF_AT, NOISE_AT, PLANTS_AT, IX_AT, DELAYS_AT = range(11, 20)
HEADER = 20


@njit(cache=True, inline="always", _nrt=False)
def views(fa, ia):
    """The named arrays, as views into the float64 and int64 buffers."""
    n = ia[ROWS]
    capacity = ia[CAPACITY]
    size = ia[PLANT_SIZE]
    p = fa[:SETTINGS]
    plant = fa[SETTINGS : SETTINGS + size]
    actions = fa[ia[ACTIONS_AT] : ia[ACTIONS_AT] + n]
    out = fa[ia[OUT_AT] : ia[OUT_AT] + OUTCOME * n].reshape((OUTCOME, n))
    x = fa[ia[X_AT] : ia[X_AT] + n * FLOAT_COLUMNS].reshape((n, FLOAT_COLUMNS))
    queue = fa[ia[QUEUE_AT] : ia[QUEUE_AT] + n * capacity * 2].reshape((n, capacity, 2))
    ref = fa[ia[REF_AT] : ia[REF_AT] + ia[REF_ROWS] * n].reshape((ia[REF_ROWS], n))
    noise = fa[ia[NOISE_AT] : ia[NOISE_AT] + ia[NOISE_ROWS] * n].reshape((ia[NOISE_ROWS], n))
    plants = fa[ia[PLANTS_AT] : ia[PLANTS_AT] + ia[PLANT_ROWS] * size].reshape((ia[PLANT_ROWS], size))
    ix = ia[ia[IX_AT] : ia[IX_AT] + n * INT_COLUMNS].reshape((n, INT_COLUMNS))
    delays = ia[ia[DELAYS_AT] : ia[DELAYS_AT] + ia[DELAY_ROWS] * n].reshape((ia[DELAY_ROWS], n))
    return p, plant, actions, out, x, queue, ref, noise, plants, ix, delays


def buffer(sizes: dict[str, int], dtype: type) -> tuple[np.ndarray, dict[str, slice]]:
    """One zeroed buffer holding arrays of the given sizes back to back, and each one's slice of it."""
    ends = np.cumsum(list(sizes.values())).tolist()
    slices = {name: slice(end - size, end) for (name, size), end in zip(sizes.items(), ends, strict=True)}
    return np.zeros(ends[-1], dtype=dtype), slices
