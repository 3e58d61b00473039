"""A batch of steer-by-wire plants behind their delay lines: the one physics kernel.

Both environments step this simulator: the vector env with N rows, the single
env as the batch of one. The compiled :func:`advance` kernel runs the whole
control step for every row (delay line, plant, sensor, reward, metrics and the
next observation), so one step costs one call into compiled code.

All randomness of an episode (base delay, reference, jitter, sensor noise
and, with ``randomize_params``, the plant's parameters) is drawn at reset
from the row's generator, so a step is deterministic and a row's episode is
the same whichever batch it runs in.

The state lives in three buffers, one per dtype (float64, int64 and the
float32 command history); the named arrays (``x``, ``ix``, ``ref``, ...) are
views into them, and a header at the start of the int64 buffer tells the
kernel where each one starts. A step is one call with four array arguments
(the three buffers and the observation array), since the dispatch of a
compiled function costs about 0.1 us per array argument.

The kernels run without numba's reference counting (``_nrt=False``): they
allocate nothing, and the counting would otherwise cost an atomic increment
and decrement for every array handed to an inlined helper, in every row,
which is more than the rest of a row's work.
"""

from __future__ import annotations

import hashlib
import inspect
import math

import numpy as np
from numba import njit

from sbw_gym import delay as _delay_module
from sbw_gym import feedback as _feedback_module
from sbw_gym import plant as _plant_module
from sbw_gym.config import EnvConfig
from sbw_gym.delay import DelayModel, next_arrival, pop_arrived, push_command
from sbw_gym.feedback import CompiledLoop, FeedbackLoop, advance_row, command_row
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.plant import PlantCoefficients, aligning_remainder, coefficient_count, plant_segment, table_length
from sbw_gym.references import RandomReference, make_reference, sample_reference

__all__ = ["Simulator"]

# Rows of the outcome block, what a step reports, one entry per env in each:
# true angle and applied current, the delay of the last command, the
# reference now, the last reward and the control step as a float. Row-major
# per field, so that the vector env reads each one contiguously and the
# single env all of its own with one call.
DELTA, APPLIED, COMMAND_DELAY, REFERENCE, REWARD, ELAPSED = range(6)
OUTCOME = 6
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
_NEVER = np.iinfo(np.int64).max


def _source_fingerprint() -> int:
    """A hash of the modules whose compiled helpers the kernels inline.

    Numba's cache checks only the kernel's own file, so a kernel cached before
    an edit of ``plant.py`` or ``delay.py`` would be loaded stale. The kernels
    close over this number, and numba keys its cache on closure values.
    """
    digest = hashlib.sha256()
    for module in (_delay_module, _feedback_module, _plant_module):
        try:
            digest.update(inspect.getsource(module).encode())
        except OSError:  # installed without sources: nothing to edit, nothing to go stale
            digest.update(module.__name__.encode())
    return int.from_bytes(digest.digest()[:7], "little")


@njit(cache=True, inline="always", _nrt=False)
def _views(fa, ia):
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


@njit(cache=True, inline="always", _nrt=False)
def _write_observation(i, k, r, y, previous, base_delay, hist, history, pos, ref, obs, preview, with_delay, period):
    """Row ``i``'s observation at step ``k``, from its measured angle ``y`` now and ``previous``.

    Its command history starts at ``pos`` in the ring. The scalars come in as
    arguments rather than from the state array: the compiler cannot tell the
    arrays apart, so it would reload every state entry after each store.
    """
    obs[i, 0] = r
    obs[i, 1] = y
    obs[i, 2] = r - y
    obs[i, 3] = (y - previous) / period
    # Through row slices, so that the indices are provably non-negative: the
    # copy then vectorizes instead of gathering with wraparound checks.
    commands = hist[i, pos : pos + history]
    out = obs[i, 4 : 4 + history]
    for j in range(history):
        out[j] = commands[j]
    for j in range(preview):
        obs[i, 4 + history + j] = ref[k + 1 + j, i]
    if with_delay:
        obs[i, 4 + history + preview] = base_delay


@njit(cache=True, inline="always", _nrt=False)
def _advance(fa, ia, hist, obs):
    """One control step for every row: actions in [-1, 1] in; rewards, metrics, observations out.

    Inlined into both step kernels, so that neither calls the other: a kernel
    that calls another compiled kernel is not found in numba's cache again.
    """
    p, plant, actions, out, x, queue, ref, noise, plants, ix, delays = _views(fa, ia)
    history = ia[HISTORY_LENGTH]
    preview = ia[PREVIEW]
    with_delay = ia[WITH_DELAY] != 0
    substeps = ia[SUBSTEPS]
    jitter = delays.shape[0] > 1
    noisy = noise.shape[0] > 1
    randomized = plants.shape[0] > 0
    max_current = p[MAX_CURRENT]
    gain = p[FILTER_GAIN]
    period = p[PERIOD]
    seconds = p[SUBSTEP_SECONDS]
    error_weight = p[ERROR_WEIGHT]
    effort_weight = p[EFFORT_WEIGHT]
    # Each row's state is read into locals once and written back once.
    for i in range(actions.shape[0]):
        k = ix[i, STEP]
        head = ix[i, QUEUE]
        length = ix[i, QUEUE + 1]
        pos = ix[i, HISTORY] - 1
        delta = out[DELTA, i]
        rate = x[i, RATE]
        applied = out[APPLIED, i]
        previous = x[i, MEASURED]
        a = min(1.0, max(-1.0, actions[i]))
        current = a * max_current
        if pos < 0:
            pos += history
        hist[i, pos] = a
        hist[i, pos + history] = a
        start = k * substeps
        lag = delays[k, i] if jitter else delays[0, i]
        length = push_command(queue, i, head, length, current, start + lag)
        arrival = next_arrival(queue, i, head, length, _NEVER)
        c = plants[i] if randomized else plant
        anchor = delta
        t = x[i, TANH]
        if anchor != x[i, TANH_ANGLE]:
            t = math.tanh(anchor)
            x[i, TANH_ANGLE] = anchor
            x[i, TANH] = t
        remainder, slope = aligning_remainder(anchor, t, c)
        # The period in spans of constant applied current, split where a command arrives.
        s = 0
        while s < substeps:
            if start + s >= arrival:
                head, length, applied = pop_arrived(queue, i, head, length, start + s, applied)
                arrival = next_arrival(queue, i, head, length, _NEVER)
            # (arrival times are whole physics steps held as floats in the queue)
            end = substeps if arrival - start >= substeps else int(arrival - start)
            delta, rate = plant_segment(delta, rate, applied, end - s, anchor, remainder, slope, c)
            s = end
        k += 1
        # What has arrived by t_k+1 acts from t_k+1 on (the applied current is right-continuous).
        if start + substeps >= arrival:
            head, length, applied = pop_arrived(queue, i, head, length, start + substeps, applied)
        raw = delta + (noise[k, i] if noisy else 0.0)
        measured = previous + gain * (raw - previous) if gain > 0.0 else raw
        r = ref[k, i]
        error = abs(r - delta)
        x[i, SUM_ABS] += error
        x[i, MAX_ABS] = max(x[i, MAX_ABS], error)
        x[i, SUM_SQ] += error * error
        x[i, SUM_CURRENT_SQ] += current * current
        if abs(a) >= 1.0:
            x[i, SATURATED] += 1.0
        base_delay = x[i, BASE_DELAY]
        x[i, PREVIOUS] = previous
        x[i, MEASURED] = measured
        x[i, RATE] = rate
        out[DELTA, i] = delta
        out[APPLIED, i] = applied
        out[COMMAND_DELAY, i] = lag * seconds
        out[REFERENCE, i] = r
        out[REWARD, i] = -error_weight * error - effort_weight * a * a
        out[ELAPSED, i] = k
        ix[i, STEP] = k
        ix[i, QUEUE] = head
        ix[i, QUEUE + 1] = length
        ix[i, HISTORY] = pos
        _write_observation(
            i, k, r, measured, previous, base_delay, hist, history, pos, ref, obs, preview, with_delay, period
        )


@njit(cache=True, inline="always", _nrt=False)
def _collect(out, ix, rewards, max_angle, episode_steps):
    """After a step of a hold: add each row's reward to ``rewards``; whether a row's episode ended."""
    ended = False
    for i in range(rewards.shape[0]):
        rewards[i] += out[REWARD, i]
        if abs(out[DELTA, i]) > max_angle or ix[i, STEP] >= episode_steps:
            ended = True
    return ended


def _compile_kernels(fingerprint: int) -> tuple:
    """The step and reset kernels, cached under ``fingerprint`` (their only closure variable).

    Each kernel reads ``fingerprint`` once, so that it is a closure variable
    and hence part of numba's cache key; the test on it compiles away.
    """

    @njit(cache=True, _nrt=False)
    def observe(fa, ia, hist, obs, i):
        """Write row ``i``'s observation for its current step."""
        if fingerprint < 0:
            return
        p, _, _, _, x, _, ref, _, _, ix, _ = _views(fa, ia)
        k = ix[i, STEP]
        _write_observation(
            i, k, ref[k, i], x[i, MEASURED], x[i, PREVIOUS], x[i, BASE_DELAY], hist, ia[HISTORY_LENGTH],
            ix[i, HISTORY], ref, obs, ia[PREVIEW], ia[WITH_DELAY] != 0, p[PERIOD],
        )  # fmt: skip

    @njit(cache=True, _nrt=False)
    def advance(fa, ia, hist, obs):
        """One control step for every row (:func:`_advance`)."""
        if fingerprint < 0:
            return
        _advance(fa, ia, hist, obs)

    @njit(cache=True, _nrt=False)
    def advance_held(fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards):
        """Up to ``repeats`` control steps under the same actions, each row's rewards summed into ``rewards``.

        Stops after the first step in which a row ends (its true angle beyond
        ``max_angle`` or its step count at ``episode_steps``); returns the steps taken.
        """
        if fingerprint < 0:
            return 0
        _, _, _, out, _, _, _, _, _, ix, _ = _views(fa, ia)
        for step in range(repeats):
            _advance(fa, ia, hist, obs)
            if _collect(out, ix, rewards, max_angle, episode_steps):
                return step + 1
        return repeats

    @njit(cache=True, _nrt=False)
    def advance_once(fa, ia, hist, obs, max_angle, episode_steps, rewards):
        """One control step (:func:`_advance`), its rewards added to ``rewards``; whether a row ended in it."""
        if fingerprint < 0:
            return False
        _, _, _, out, _, _, _, _, _, ix, _ = _views(fa, ia)
        _advance(fa, ia, hist, obs)
        return _collect(out, ix, rewards, max_angle, episode_steps)

    @njit(cache=True, _nrt=False)
    def advance_feedback(fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards, offsets, law, loop, sent):
        """:func:`advance_held` with each step's actions from a linear law plus ``offsets``.

        ``law`` is (A, B, C, D, limit, reference column, angle column), ``loop``
        (z, commands, scratch) its rows' state; the actions taken go to
        ``sent[step]``.
        """
        if fingerprint < 0:
            return 0
        A, B, C, D, limit, ri, yi = law
        z, commands, scratch = loop
        _, _, actions, out, _, _, _, _, _, ix, _ = _views(fa, ia)
        for step in range(repeats):
            for i in range(actions.shape[0]):
                r = np.float64(obs[i, ri])
                y = np.float64(obs[i, yi])
                u = command_row(C, D, limit, z, i, r, y)
                advance_row(A, B, z, commands, i, r, y, u, scratch)
                a = min(1.0, max(-1.0, u / limit + offsets[i]))
                actions[i] = a
                sent[step, i] = a
            _advance(fa, ia, hist, obs)
            if _collect(out, ix, rewards, max_angle, episode_steps):
                return step + 1
        return repeats

    return advance, observe, advance_held, advance_once, advance_feedback


advance, observe, advance_held, advance_once, advance_feedback = _compile_kernels(_source_fingerprint())


def _buffer(sizes: dict[str, int], dtype: type) -> tuple[np.ndarray, dict[str, slice]]:
    """One zeroed buffer holding arrays of the given sizes back to back, and each one's slice of it."""
    ends = np.cumsum(list(sizes.values())).tolist()
    slices = {name: slice(end - size, end) for (name, size), end in zip(sizes.items(), ends, strict=True)}
    return np.zeros(ends[-1], dtype=dtype), slices


class Simulator:
    """N plants with their delay lines, references and sensors, stepped together."""

    def __init__(self, config: EnvConfig, num_envs: int) -> None:
        self.config = config
        self.num_envs = num_envs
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
        delay_rows = steps + 1 if c.delay.jitter > 0 else 1
        # Each row's own plant coefficients only when the plant is drawn per episode.
        plant_rows = n if c.randomize_params else 0
        floats = {"settings": SETTINGS, "plant": size, "actions": n, "outcome": OUTCOME * n, "x": n * FLOAT_COLUMNS,
                  "queue": n * capacity * 2, "ref": ref_rows * n, "noise": noise_rows * n,
                  "plants": plant_rows * size}  # fmt: skip
        ints = {"header": HEADER, "ix": n * INT_COLUMNS, "delays": delay_rows * n}
        self._floats, float_views = _buffer(floats, np.float64)
        self._ints, int_views = _buffer(ints, np.int64)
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
        }  # fmt: skip
        for index, value in header.items():
            self._ints[index] = value
        self.settings = self._floats[float_views["settings"]]
        # The plant's coefficients (every row's unless drawn per episode).
        self.plant = self._floats[float_views["plant"]]
        self.actions = self._floats[float_views["actions"]]
        self.outcome = self._floats[float_views["outcome"]].reshape(OUTCOME, n)
        self.x = self._floats[float_views["x"]].reshape(n, FLOAT_COLUMNS)
        # The delay lines: ring buffers of (current, arrival physics step) pairs.
        self.queue = self._floats[float_views["queue"]].reshape(n, capacity, 2)
        self.ref = self._floats[float_views["ref"]].reshape(ref_rows, n)
        self.noise = self._floats[float_views["noise"]].reshape(noise_rows, n)
        self.plants = self._floats[float_views["plants"]].reshape(plant_rows, size)
        # The plant each row's episode simulates (drawn at reset with ``randomize_params``).
        self.row_params = [c.params] * n
        self.ix = self._ints[int_views["ix"]].reshape(n, INT_COLUMNS)
        self.delays = self._ints[int_views["delays"]].reshape(delay_rows, n)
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
        error = abs(self.ref[0, i])
        x[SUM_ABS] = x[MAX_ABS] = error
        x[SUM_SQ] = error * error
        self.outcome[:, i] = 0.0
        self.outcome[COMMAND_DELAY, i] = float(self.delays[0, i]) * c.physics_step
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
        advance(self._floats, self._ints, self.hist, self.obs)

    def step_held(self, repeats: int, max_angle: float, episode_steps: int, rewards: np.ndarray) -> int:
        """Up to ``repeats`` steps under :attr:`actions`, stopping after one in which a row ends.

        Each row's rewards are added to ``rewards`` (float64, shape (N,)); returns the steps taken.
        """
        return int(
            advance_held(self._floats, self._ints, self.hist, self.obs, repeats, max_angle, episode_steps, rewards)
        )

    def step_feedback(
        self,
        repeats: int,
        max_angle: float,
        episode_steps: int,
        rewards: np.ndarray,
        offsets: np.ndarray,
        loop: FeedbackLoop,
        sent: np.ndarray,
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
                (loop.z, loop.commands, np.empty(law.order)), sent,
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
    ) -> int:
        """:meth:`step_feedback` with each step's actions from a compiled controller plus ``offsets``.

        Each step the controller's function reads the observations (as float64,
        as its ``predict`` would) and writes its actions; with ``offsets`` all
        zero they are applied as they are, else ``clip(action + offset, -1, 1)``.
        """
        function, arguments = loop.function, loop.arguments
        batch = np.empty(self.obs.shape)
        action = np.empty(self.actions.shape[0])
        add = bool(offsets.any())
        for step in range(repeats):
            batch[...] = self.obs
            function(batch, *arguments, action)
            if add:
                np.clip(action + offsets, -1.0, 1.0, out=self.actions)
            else:
                self.actions[:] = action
            sent[step] = self.actions
            if advance_once(self._floats, self._ints, self.hist, self.obs, max_angle, episode_steps, rewards):
                return step + 1
        return repeats

    def renew_observations(self) -> None:
        """Point :attr:`obs` at a fresh array, so that observations handed out before are never overwritten."""
        self.obs = np.empty_like(self.obs)

    def outcomes(self) -> np.ndarray:
        """A fresh copy of :attr:`outcome`: every row's angle, current, command delay, reference, reward, step."""
        return self.outcome.copy()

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
        angle, current, delay, reference = self.outcome[:4, i].tolist()
        return {"delay": delay, "reference": reference, "angle": angle, "current": current}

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
