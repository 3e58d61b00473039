"""A batch of steer-by-wire plants behind their delay lines: the one physics kernel.

Both environments step this simulator: the vector env with N rows, the single
env as the batch of one. The compiled :func:`advance` kernel runs the whole
control step for every row (delay line, plant, sensor, reward, metrics and the
next observation), so one step costs one call into compiled code.

All randomness of an episode (base delay, reference, jitter and sensor noise)
is drawn at reset from the row's generator, so a step is deterministic and a
row's episode is the same whichever batch it runs in.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sbw_gym.config import EnvConfig
from sbw_gym.delay import DelayModel, next_arrival, pop_arrived, push_command
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.plant import COEFFICIENTS, PlantCoefficients, aligning_remainder, plant_substep
from sbw_gym.references import RandomReference, make_reference, sample_reference

__all__ = ["Simulator"]

# Columns of the float state: true angle and rate, the current the plant
# applies, the measured angle now and one control period earlier, the
# episode's base delay, the last reward, then the running metrics.
DELTA, RATE, APPLIED, MEASURED, PREVIOUS, BASE_DELAY, REWARD = range(7)
SUM_ABS, MAX_ABS, SUM_SQ, SUM_CURRENT_SQ, SATURATED = range(7, 12)
FLOAT_COLUMNS = 12
# Columns of the integer state: control step, the delay line's queue (head,
# length), and the write position of the command history ring.
STEP, QUEUE, HISTORY = 0, 1, 3
# Entries of the settings vector, after the plant coefficients.
PERIOD, MAX_CURRENT, FILTER_GAIN, ERROR_WEIGHT, EFFORT_WEIGHT = range(COEFFICIENTS, COEFFICIENTS + 5)
_NEVER = np.iinfo(np.int64).max


@njit(cache=True, inline="always")
def _observe(i, x, ix, hist, history, ref, obs, preview, with_delay, period):
    k = ix[i, STEP]
    r = ref[k, i]
    y = x[i, MEASURED]
    obs[i, 0] = r
    obs[i, 1] = y
    obs[i, 2] = r - y
    obs[i, 3] = (y - x[i, PREVIOUS]) / period
    pos = ix[i, HISTORY]
    for j in range(history):
        obs[i, 4 + j] = hist[i, pos + j]
    for j in range(preview):
        obs[i, 4 + history + j] = ref[k + 1 + j, i]
    if with_delay:
        obs[i, 4 + history + preview] = x[i, BASE_DELAY]


@njit(cache=True)
def observe(i, x, ix, hist, ref, obs, preview, with_delay, period):
    """Write row ``i``'s observation for its current step."""
    _observe(i, x, ix, hist, hist.shape[1] // 2, ref, obs, preview, with_delay, period)


@njit(cache=True)
def advance(actions, x, ix, qv, qa, hist, ref, delays, noise, obs, p, substeps, preview, with_delay):
    """One control step for every row: actions in [-1, 1] in; rewards, metrics, observations out."""
    history = hist.shape[1] // 2
    max_current = p[MAX_CURRENT]
    gain = p[FILTER_GAIN]
    period = p[PERIOD]
    for i in range(actions.shape[0]):
        k = ix[i, STEP]
        a = min(1.0, max(-1.0, actions[i]))
        current = a * max_current
        pos = ix[i, HISTORY] - 1
        if pos < 0:
            pos += history
        hist[i, pos] = a
        hist[i, pos + history] = a
        ix[i, HISTORY] = pos
        start = k * substeps
        lag = delays[k, i] if delays.shape[0] > 1 else delays[0, i]
        push_command(qv, qa, ix, QUEUE, i, current, start + lag)
        arrival = next_arrival(qa, ix, QUEUE, i, _NEVER)
        delta = x[i, DELTA]
        rate = x[i, RATE]
        applied = x[i, APPLIED]
        anchor = delta
        remainder, slope = aligning_remainder(anchor, p)
        for s in range(substeps):
            if start + s >= arrival:
                applied = pop_arrived(qv, qa, ix, QUEUE, i, start + s, applied)
                arrival = next_arrival(qa, ix, QUEUE, i, _NEVER)
            delta, rate = plant_substep(delta, rate, applied, anchor, remainder, slope, p)
        k += 1
        # What has arrived by t_k+1 acts from t_k+1 on (the applied current is right-continuous).
        if start + substeps >= arrival:
            applied = pop_arrived(qv, qa, ix, QUEUE, i, start + substeps, applied)
        raw = delta + (noise[k, i] if noise.shape[0] > 1 else 0.0)
        measured = x[i, MEASURED]
        x[i, PREVIOUS] = measured
        x[i, MEASURED] = measured + gain * (raw - measured) if gain > 0.0 else raw
        x[i, DELTA] = delta
        x[i, RATE] = rate
        x[i, APPLIED] = applied
        ix[i, STEP] = k
        error = abs(ref[k, i] - delta)
        x[i, SUM_ABS] += error
        x[i, MAX_ABS] = max(x[i, MAX_ABS], error)
        x[i, SUM_SQ] += error * error
        x[i, SUM_CURRENT_SQ] += current * current
        if abs(a) >= 1.0:
            x[i, SATURATED] += 1.0
        x[i, REWARD] = -p[ERROR_WEIGHT] * error - p[EFFORT_WEIGHT] * a * a
        _observe(i, x, ix, hist, history, ref, obs, preview, with_delay, period)


class Simulator:
    """N plants with their delay lines, references and sensors, stepped together."""

    def __init__(self, config: EnvConfig, num_envs: int) -> None:
        self.config = config
        self.num_envs = num_envs
        c = config
        steps = c.episode_steps
        coefficients = PlantCoefficients.discretize(c.params, c.physics_step, c.friction, c.aligning).vector
        tf = c.params.sensor_filter_time_constant
        settings = [
            c.control_period,
            c.max_current,
            1.0 - math.exp(-c.control_period / tf) if tf > 0 else 0.0,
            c.error_weight,
            c.effort_weight,
        ]
        self.params = np.concatenate([coefficients, settings])
        history = c.layout.history_length
        self.x = np.zeros((num_envs, FLOAT_COLUMNS))
        self.ix = np.zeros((num_envs, 4), dtype=np.int64)
        self.qv = np.zeros((num_envs, c.queue_capacity))
        self.qa = np.zeros((num_envs, c.queue_capacity), dtype=np.int64)
        self.hist = np.zeros((num_envs, 2 * history))
        # Per-episode signals are stored time-major (a row per step, a column
        # per env), so that one step reads them contiguously across envs. One
        # spare step each, so that a finished env that the vector env steps
        # once more before its autoreset stays inside its arrays.
        self.ref = np.zeros((steps + c.layout.preview_steps + 2, num_envs))
        self.delays = np.zeros((steps + 1 if c.delay.jitter > 0 else 1, num_envs), dtype=np.int64)
        self.noise = np.zeros((steps + 2 if c.params.sensor_noise_std > 0 else 1, num_envs))
        self.obs = np.zeros((num_envs, c.layout.size), dtype=np.float32)
        self._times = np.arange(self.ref.shape[0]) * c.control_period
        self._preview = c.layout.preview_steps
        self._with_delay = c.layout.observe_delay

    def reset_row(self, i: int, rng: np.random.Generator, options: dict | None = None) -> None:
        """Start a new episode in row ``i``, drawing its randomness from ``rng``."""
        c = self.config
        options = options or {}
        unknown = set(options) - {"delay", "reference"}
        if unknown:
            raise ValueError(f"reset options may be 'delay' and 'reference', got {sorted(unknown)}")
        if "delay" in options:
            base = DelayModel.from_arguments(options["delay"]).low
            delay_model = DelayModel(base, base, c.delay.jitter)
            if delay_model.max_delay > c.delay.max_delay + 1e-12:
                raise ValueError(
                    f"options['delay'] must be at most {c.delay.high} s (the env's history covers that), got {base!r}"
                )
        else:
            delay_model = c.delay
            base = delay_model.draw_base(rng)
        # The plant resolves delays to its physics step; the episode's delay is the one it applies.
        base = round(base / c.physics_step) * c.physics_step
        reference = make_reference(options["reference"], c.control_period) if "reference" in options else c.reference
        if isinstance(reference, RandomReference):
            reference = reference.draw(rng)
        self.ref[:, i] = sample_reference(reference, self._times)
        jittered = delay_model.draw_commands(rng, base, self.delays.shape[0])
        if jittered is None:
            self.delays[:, i] = round(base / c.physics_step)
        else:
            self.delays[:, i] = np.round(jittered / c.physics_step).astype(np.int64)
        if self.noise.shape[0] > 1:
            self.noise[:, i] = rng.normal(0.0, c.params.sensor_noise_std, size=self.noise.shape[0])
        x = self.x[i]
        x[:] = 0.0
        x[BASE_DELAY] = base
        x[MEASURED] = x[PREVIOUS] = 0.0 if self.params[FILTER_GAIN] > 0 else self.noise[0, i]
        error = abs(self.ref[0, i])
        x[SUM_ABS] = x[MAX_ABS] = error
        x[SUM_SQ] = error * error
        self.ix[i] = 0
        self.hist[i] = 0.0
        observe(i, self.x, self.ix, self.hist, self.ref, self.obs, self._preview, self._with_delay, c.control_period)

    def step(self, actions: np.ndarray) -> None:
        """Advance every row one control period; ``actions`` is float64 of shape (N,)."""
        advance(
            actions, self.x, self.ix, self.qv, self.qa, self.hist, self.ref, self.delays, self.noise,
            self.obs, self.params, self.config.substeps, self._preview, self._with_delay,
        )  # fmt: skip

    @property
    def rewards(self) -> np.ndarray:
        """The reward of every row's last step (a view)."""
        return self.x[:, REWARD]

    @property
    def steps(self) -> np.ndarray:
        """The control step index of every row (a view)."""
        return self.ix[:, STEP]

    @property
    def angle(self) -> np.ndarray:
        """The true front-wheel angle of every row (rad, a view)."""
        return self.x[:, DELTA]

    @property
    def applied_current(self) -> np.ndarray:
        """The current acting on every plant now (A, a view)."""
        return self.x[:, APPLIED]

    def reference_now(self) -> np.ndarray:
        """The reference of every row at its current step (rad)."""
        return self.ref[self.ix[:, STEP], np.arange(self.num_envs)]

    def command_delay(self) -> np.ndarray:
        """The delay of the command each row issued last step (s)."""
        if self.delays.shape[0] == 1:
            return self.delays[0] * self.config.physics_step
        k = np.maximum(self.ix[:, STEP] - 1, 0)
        return self.delays[k, np.arange(self.num_envs)] * self.config.physics_step

    def info_row(self, i: int) -> dict[str, float]:
        """Row ``i``'s per-step info, read without array temporaries (the single env's hot path)."""
        k = int(self.ix[i, STEP])
        lag = self.delays[max(k - 1, 0), i] if self.delays.shape[0] > 1 else self.delays[0, i]
        x = self.x[i]
        return {
            "delay": float(lag) * self.config.physics_step,
            "reference": float(self.ref[k, i]),
            "angle": float(x[DELTA]),
            "current": float(x[APPLIED]),
        }

    def metrics(self, i: int) -> EpisodeMetrics:
        """The metrics of row ``i``'s episode so far."""
        x = self.x[i]
        steps = int(self.ix[i, STEP])
        samples = steps + 1
        return EpisodeMetrics(
            max_abs_error=float(x[MAX_ABS]),
            mean_abs_error=float(x[SUM_ABS] / samples),
            rms_error=float(math.sqrt(x[SUM_SQ] / samples)),
            rms_current=float(math.sqrt(x[SUM_CURRENT_SQ] / steps)) if steps else 0.0,
            saturation_fraction=float(x[SATURATED] / steps) if steps else 0.0,
            steps=steps,
        )
