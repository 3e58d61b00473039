"""A batch of steer-by-wire plants behind their delay lines: the one physics kernel's state and its steps.

Both environments step this simulator: the vector env with N rows, the single
env as the batch of one. Each step is one call of a compiled kernel
(:mod:`sbw_gym.kernels`) that runs the whole control step for every row
(delay line, plant, sensor, reward, metrics and the next observation) on the
state buffers laid out as :mod:`sbw_gym.state` describes.

All randomness of an episode (base delay, reference, jitter, sensor noise
and, with ``randomize_params``, the plant's parameters) is drawn at reset
from the row's generator, so a step is deterministic and a row's episode is
the same whichever batch it runs in.

A batch of at least :data:`PARALLEL_ROWS` rows takes its single steps
(:meth:`Simulator.step`) on every core numba has
(:func:`sbw_gym.kernels.advance_parallel`: the rows cut into one run per
thread; rows share nothing, so the result is the same bit for bit); smaller
batches, the single env's and those of training and scoring, and every hold
(:meth:`Simulator.step_held` and its kin) on one.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from sbw_gym.config import EnvConfig
from sbw_gym.delay import DelayModel
from sbw_gym.feedback import CompiledLoop, FeedbackLoop
from sbw_gym.kernels import (
    advance,
    advance_feedback,
    advance_held,
    advance_once,
    advance_parallel,
    conclude,
    observe,
    take_actions,
)
from sbw_gym.links import power_of_two
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.plant import PlantCoefficients, coefficient_count, table_length
from sbw_gym.references import RandomReference, make_reference, sample_reference
from sbw_gym.state import (
    ACTIONS_AT,
    BASE_DELAY,
    CAPACITY,
    COMMAND_DELAY,
    DELAY_ROWS,
    DELAYS_AT,
    DELTA,
    FILTER_GAIN,
    FLOAT_COLUMNS,
    HEADER,
    HELD,
    HELD_AT,
    HISTORY_LENGTH,
    HORIZON,
    INT_COLUMNS,
    IX_AT,
    LOST,
    MAX_ABS,
    MEASURED,
    NOISE_AT,
    NOISE_ROWS,
    OUT_AT,
    OUTCOME,
    PACKET_SLOTS,
    PACKETS_AT,
    PLANT_ROWS,
    PLANT_SIZE,
    PLANTS_AT,
    PREVIEW,
    PREVIOUS,
    QUEUE_AT,
    REF_AT,
    REF_ROWS,
    REFERENCE,
    ROWS,
    SATURATED,
    SEEN_ANGLE,
    SEEN_AT,
    SEEN_PREVIOUS,
    SEEN_ROWS,
    SENSOR_AT,
    SENSOR_SLOTS,
    SETTINGS,
    STALE,
    STEP,
    SUBSTEPS,
    SUM_ABS,
    SUM_CURRENT_SQ,
    SUM_SQ,
    WITH_DELAY,
    WITH_NETWORK,
    X_AT,
    buffer,
)

__all__ = ["PARALLEL_ROWS", "Simulator"]

#: Batches of at least this many rows step on all of numba's threads (one per core by default).
PARALLEL_ROWS = 1024


class Simulator:
    """N plants with their delay lines, references and sensors, stepped together."""

    def __init__(self, config: EnvConfig, num_envs: int) -> None:
        self.config = config
        self.num_envs = num_envs
        self._threads = numba.get_num_threads() if num_envs >= PARALLEL_ROWS else 1
        c = config
        n = num_envs
        steps = c.episode_steps
        # Every plant's table spans the same lengths, those the configured plant needs.
        self._table_length = table_length(c.params, c.physics_step, c.substeps)
        size = coefficient_count(self._table_length)
        coefficients = PlantCoefficients.discretize(
            c.params, c.physics_step, c.friction, c.aligning, self._table_length
        ).vector
        tf = c.params.sensor_filter_time_constant
        settings = [
            c.control_period,
            c.max_current,
            1.0 - math.exp(-c.control_period / tf) if tf > 0 else 0.0,
            c.error_weight,
            c.effort_weight,
            c.physics_step,
        ]
        capacity = c.queue_capacity
        history = c.layout.history_length
        # Per-episode signals are stored time-major (a row per step, a column
        # per env), so that one step reads them contiguously across envs. One
        # spare step each, so that a finished env that the vector env steps
        # once more before its autoreset stays inside its arrays.
        ref_rows = steps + c.layout.preview_steps + 2
        noise_rows = steps + 2 if c.params.sensor_noise_std > 0 else 1
        network = c.network
        delay_rows = steps + 1 if c.delay.jitter > 0 or network.per_packet else 1
        seen_rows = steps + 2 if network.sensor_link else 1
        sensor_slots = network.sensor_slots(c.control_period)
        horizon = network.horizon
        packet_slots = power_of_two(capacity + 1) if horizon > 1 else 0
        # Each row's own plant coefficients only when the plant is drawn per episode.
        plant_rows = n if c.randomize_params else 0
        floats = {"settings": SETTINGS, "plant": size, "actions": n * horizon, "outcome": OUTCOME * n,
                  "x": n * FLOAT_COLUMNS, "queue": n * capacity * 3, "ref": ref_rows * n, "noise": noise_rows * n,
                  "plants": plant_rows * size, "sensor": n * sensor_slots * 2, "packets": n * packet_slots * horizon,
                  "held": n * horizon}  # fmt: skip
        ints = {"header": HEADER, "ix": n * INT_COLUMNS, "delays": delay_rows * n, "seen": seen_rows * n}
        self._floats, float_views = buffer(floats, np.float64)
        self._ints, int_views = buffer(ints, np.int64)
        header = {
            ROWS: n, CAPACITY: capacity, HISTORY_LENGTH: history, SUBSTEPS: c.substeps,
            PREVIEW: c.layout.preview_steps, WITH_DELAY: int(c.layout.observe_delay),
            REF_ROWS: ref_rows, NOISE_ROWS: noise_rows, DELAY_ROWS: delay_rows, PLANT_ROWS: plant_rows,
            PLANT_SIZE: size,
            ACTIONS_AT: float_views["actions"].start, OUT_AT: float_views["outcome"].start,
            X_AT: float_views["x"].start,
            QUEUE_AT: float_views["queue"].start, REF_AT: float_views["ref"].start,
            NOISE_AT: float_views["noise"].start, PLANTS_AT: float_views["plants"].start,
            IX_AT: int_views["ix"].start, DELAYS_AT: int_views["delays"].start,
            HORIZON: horizon, WITH_NETWORK: int(network.observe), SEEN_ROWS: seen_rows, SENSOR_SLOTS: sensor_slots,
            PACKET_SLOTS: packet_slots, SENSOR_AT: float_views["sensor"].start,
            PACKETS_AT: float_views["packets"].start, HELD_AT: float_views["held"].start,
            SEEN_AT: int_views["seen"].start,
        }  # fmt: skip
        for index, value in header.items():
            self._ints[index] = value
        self.settings = self._floats[float_views["settings"]]
        # The plant's coefficients (every row's unless drawn per episode).
        self.plant = self._floats[float_views["plant"]]
        # One command per row, or with horizon packets a row of commands per row.
        self.actions = self._floats[float_views["actions"]]
        if horizon > 1:
            self.actions = self.actions.reshape(n, horizon)
        self.outcome = self._floats[float_views["outcome"]].reshape(OUTCOME, n)
        self._no_trace = np.empty((0, OUTCOME, n))
        self.x = self._floats[float_views["x"]].reshape(n, FLOAT_COLUMNS)
        # The delay lines: ring buffers of (current, arrival physics step, lag) triples.
        self.queue = self._floats[float_views["queue"]].reshape(n, capacity, 3)
        self.ref = self._floats[float_views["ref"]].reshape(ref_rows, n)
        self.noise = self._floats[float_views["noise"]].reshape(noise_rows, n)
        self.plants = self._floats[float_views["plants"]].reshape(plant_rows, size)
        # The plant each row's episode simulates (drawn at reset with ``randomize_params``).
        self.row_params = [c.params] * n
        self.ix = self._ints[int_views["ix"]].reshape(n, INT_COLUMNS)
        self.delays = self._ints[int_views["delays"]].reshape(delay_rows, n)
        # With a sensor link, the newest measurement each step sees (:mod:`sbw_gym.links`); its ring.
        self.seen = self._ints[int_views["seen"]].reshape(seen_rows, n)
        self.sensor = self._floats[float_views["sensor"]].reshape(n, sensor_slots, 2)
        self.settings[:] = settings
        self.plant[:] = coefficients
        # The command history, a ring of each row's last actions (float32 like
        # the observation), newest at ``ix[:, HISTORY]``.
        self.hist = np.zeros((n, 2 * history), dtype=np.float32)
        self.obs = np.zeros((n, c.layout.size), dtype=np.float32)
        self._times = np.arange(ref_rows) * c.control_period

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
        if c.network.active:
            seconds = np.full(self.delays.shape[0], base) if jittered is None else jittered
            lags, seen = c.network.draw(rng, seconds, c.physics_step, c.substeps, c.control_period, self.seen.shape[0])
            self.delays[:, i] = lags
            if seen is not None:
                self.seen[:, i] = seen
        if c.randomize_params:
            # Drawn last, so that the other draws of a seed do not depend on whether the plant is randomized.
            self.row_params[i] = c.draw_params(rng)
            self.plants[i] = PlantCoefficients.discretize(
                self.row_params[i], c.physics_step, c.friction, c.aligning, self._table_length
            ).vector
        x = self.x[i]
        x[:] = 0.0
        x[BASE_DELAY] = base
        x[MEASURED] = x[PREVIOUS] = 0.0 if self.settings[FILTER_GAIN] > 0 else self.noise[0, i]
        x[SEEN_ANGLE] = x[SEEN_PREVIOUS] = x[MEASURED]
        x[HELD] = -1.0
        self.sensor[i] = 0.0
        self.sensor[i, 0, 0] = x[MEASURED]
        error = abs(self.ref[0, i])
        x[SUM_ABS] = x[MAX_ABS] = error
        x[SUM_SQ] = error * error
        self.outcome[:, i] = 0.0
        lag = self.delays[0, i]
        self.outcome[COMMAND_DELAY, i] = float(lag) * c.physics_step if lag >= 0 else math.nan
        self.outcome[REFERENCE, i] = self.ref[0, i]
        self.ix[i] = 0
        self.hist[i] = 0.0
        observe(self._floats, self._ints, self.hist, self.obs, i)

    def step(self, actions: np.ndarray) -> None:
        """Advance every row one control period; ``actions`` is float64 of shape (N,).

        Passing :attr:`actions` itself, after writing into it, saves a copy.
        """
        if actions is not self.actions:
            self.actions[:] = actions
        if self._threads > 1:
            advance_parallel(self._floats, self._ints, self.hist, self.obs, self._threads)
        else:
            advance(self._floats, self._ints, self.hist, self.obs)

    def step_held(
        self, repeats: int, max_angle: float, episode_steps: int, rewards: np.ndarray, trace: np.ndarray | None = None
    ) -> int:
        """Up to ``repeats`` steps under :attr:`actions`, stopping after one in which a row ends.

        Each row's rewards are added to ``rewards`` (float64, shape (N,)); returns the steps taken.
        With ``trace`` (float64, (repeats, OUTCOME, N)), each step's :attr:`outcome` goes to ``trace[step]``.
        """
        return int(
            advance_held(
                self._floats, self._ints, self.hist, self.obs, repeats, max_angle, episode_steps, rewards,
                self._trace(trace),
            )
        )  # fmt: skip

    def _trace(self, trace: np.ndarray | None) -> np.ndarray:
        """``trace``, or an array with no steps: the kernels record nothing."""
        return self._no_trace if trace is None else trace

    def step_feedback(
        self,
        repeats: int,
        max_angle: float,
        episode_steps: int,
        rewards: np.ndarray,
        offsets: np.ndarray,
        loop: FeedbackLoop,
        sent: np.ndarray,
        trace: np.ndarray | None = None,
    ) -> int:
        """:meth:`step_held` with each step's actions from ``loop``'s law plus ``offsets`` (float64, (N,)).

        The loop's state moves on in place and the actions taken go to
        ``sent[:steps]`` (float64, (repeats, N)); returns the steps taken.
        """
        law = loop.law
        return int(
            advance_feedback(
                self._floats, self._ints, self.hist, self.obs, repeats, max_angle, episode_steps, rewards, offsets,
                (law.A, law.B, law.C, law.D, law.limit, law.reference_index, law.angle_index),
                (loop.z, loop.commands, np.empty(law.order)), sent, self._trace(trace),
            )
        )  # fmt: skip

    def step_compiled(
        self,
        repeats: int,
        max_angle: float,
        episode_steps: int,
        rewards: np.ndarray,
        offsets: np.ndarray,
        loop: CompiledLoop,
        sent: np.ndarray,
        trace: np.ndarray | None = None,
    ) -> int:
        """:meth:`step_feedback` with each step's actions from a compiled controller plus ``offsets``.

        Each step the controller's function reads the observations (as float64,
        as its ``predict`` would) and writes its actions; with ``offsets`` all
        zero they are applied as they are, else ``clip(action + offset, -1, 1)``.
        """
        function, arguments = loop.function, loop.arguments
        action = np.empty(self.actions.shape[0])
        add = bool(offsets.any())
        trace = self._trace(trace)
        if loop.hold is not None:
            return int(
                loop.hold(
                    self._floats, self._ints, self.hist, self.obs, repeats, max_angle, episode_steps, rewards,
                    offsets, add, sent, trace, action, arguments,
                )
            )  # fmt: skip
        batch = np.empty(self.obs.shape)
        for step in range(repeats):
            batch[...] = self.obs
            function(batch, *arguments, action)
            if add:
                np.clip(action + offsets, -1.0, 1.0, out=self.actions)
            else:
                self.actions[:] = action
            sent[step] = self.actions
            if advance_once(
                self._floats, self._ints, self.hist, self.obs, max_angle, episode_steps, rewards, trace, step
            ):
                return step + 1
        return repeats

    def renew_observations(self) -> None:
        """Point :attr:`obs` at a fresh array, so that observations handed out before are never overwritten."""
        self.obs = np.empty_like(self.obs)

    def outcomes(self) -> np.ndarray:
        """A fresh copy of :attr:`outcome`: every row's angle, current, command delay, reference, reward, step."""
        return self.outcome.copy()

    def take_actions(self, actions: np.ndarray) -> bool:
        """Copy ``actions`` (float32 or float64, shape (N * horizon,)) into :attr:`actions`; whether all are finite."""
        return take_actions(actions, self.actions.reshape(-1))

    def conclude(
        self, max_angle: float, episode_steps: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """After a step, in one compiled pass: :meth:`outcomes`, and which rows ended in it.

        Returns fresh arrays: the outcomes, then ``terminated`` (the true angle
        beyond ``max_angle``), ``truncated`` (the step count at
        ``episode_steps``) and ``done`` (either), or None for ``done`` when no
        row ended.
        """
        n = self.num_envs
        outcomes = np.empty_like(self.outcome)
        terminated, truncated, done = np.empty(n, bool), np.empty(n, bool), np.empty(n, bool)
        ended = conclude(self.outcome, outcomes, terminated, truncated, done, max_angle, episode_steps)
        return outcomes, terminated, truncated, done if ended else None

    @property
    def steps(self) -> np.ndarray:
        """The control step index of every row (a view)."""
        return self.ix[:, STEP]

    @property
    def angle(self) -> np.ndarray:
        """The true front-wheel angle of every row (rad, a view)."""
        return self.outcome[DELTA]

    def info_row(self, i: int) -> dict[str, float]:
        """Row ``i``'s per-step info, read without array temporaries (the single env's hot path)."""
        angle, current, delay, reference, _, _, age = self.outcome[:, i].tolist()
        return {"delay": delay, "reference": reference, "angle": angle, "current": current, "measurement_age": age}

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
            packets_sent=steps,
            packets_lost=int(x[LOST]),
            packets_stale=int(x[STALE]),
        )
