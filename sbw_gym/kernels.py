"""The compiled step kernels: one call runs a whole control step for every row.

Both environments step these kernels through :class:`sbw_gym.simulator.Simulator`:
the vector env with N rows, the single env as the batch of one. The control
step itself (delay line, plant, sensor, reward, metrics and the next
observation, for every row) is compiled once, as :func:`_advance_rows`, and
every kernel calls it: :func:`advance` for one step, :func:`advance_parallel`
on numba's threads, :func:`held_step` (alias :func:`advance_once`) for one
step of a hold, :func:`advance_held` and :func:`advance_feedback` for a hold
(several steps under the same actions, or under a linear law's) in one call;
:func:`observe` writes one row's observation after its reset. Each takes the
state buffers of :mod:`sbw_gym.state` and finds the named arrays in them with
:func:`sbw_gym.state.views`. :func:`take_actions` and :func:`conclude` take a
step's actions in and its outcomes out, one pass each.

Calling the one compiled step rather than inlining it into each kernel (and
into the controllers' holds, :mod:`baselines.lqr`) cuts a first run's
compilation about fourfold: a cold quick leaderboard took 430 s of CPU with
the step inlined into seven kernels, 97 s with it called. Numba's own passes
over each inlined copy were the cost; LLVM still optimizes the step's code
linked into each caller, which is cheap. The results are the same bit for
bit (nothing here lets numba or LLVM reassociate or fuse floating point
operations, so where the code lands does not change the arithmetic).

The kernels run without numba's reference counting (``_nrt=False``): they
allocate nothing, and the counting would otherwise cost an atomic increment
and decrement for every array handed to a helper, in every row, which is
more than the rest of a row's work.

Numba's on-disk cache checks only the file of the kernel itself, not those of
the helpers it inlines or calls; so the kernels are built by
:func:`_compile_step` and :func:`_compile_kernels` under a hash of the source
of every module they inline from (:func:`_source_fingerprint`), and editing
any of them recompiles. A kernel reaches another as a module global, never
through its closure: numba pickles closure values into the cache key, and a
compiled function pickles with an identity new in every process, so a kernel
that closed over another would never be found in the cache again.
:func:`uncached` tells, without compiling, which kernels a run will have to compile.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import math
import sys
from collections.abc import Iterable

import numpy as np
from numba import njit, prange
from numba.core.dispatcher import Dispatcher

from sbw_gym import delay as _delay_module
from sbw_gym import feedback as _feedback_module
from sbw_gym import plant as _plant_module
from sbw_gym import state as _state_module
from sbw_gym.delay import next_arrival, pop_arrived, push_command
from sbw_gym.feedback import advance_row, command_row
from sbw_gym.plant import aligning_remainder, plant_segment
from sbw_gym.state import (
    AGE,
    APPLIED,
    BASE_DELAY,
    COMMAND_DELAY,
    DELTA,
    ECHO,
    EFFORT_WEIGHT,
    ELAPSED,
    ERROR_WEIGHT,
    FILTER_GAIN,
    HELD,
    HISTORY,
    HISTORY_LENGTH,
    HORIZON,
    LOST,
    MAX_ABS,
    MAX_CURRENT,
    MEASURED,
    PERIOD,
    PREVIEW,
    PREVIOUS,
    QUEUE,
    RATE,
    REFERENCE,
    REWARD,
    ROWS,
    SATURATED,
    SEEN,
    SEEN_ANGLE,
    SEEN_ECHO,
    SEEN_PREVIOUS,
    STALE,
    STEP,
    SUBSTEP_SECONDS,
    SUBSTEPS,
    SUM_ABS,
    SUM_CURRENT_SQ,
    SUM_SQ,
    TANH,
    TANH_ANGLE,
    WITH_DELAY,
    WITH_NETWORK,
    network_views,
    views,
)

__all__ = [
    "advance",
    "advance_feedback",
    "advance_held",
    "advance_once",
    "advance_parallel",
    "cached",
    "conclude",
    "held_step",
    "held_step_fingerprint",
    "observe",
    "take_actions",
    "uncached",
]

#: The modules whose compiled helpers the kernels inline, hashed into their cache key.
_INLINED = (_delay_module, _feedback_module, _plant_module, _state_module)
_NEVER = np.iinfo(np.int64).max


def _source_fingerprint() -> int:
    """A hash of the modules whose compiled helpers the kernels inline.

    Numba's cache checks only the kernel's own file, so a kernel cached before
    an edit of ``delay.py``, ``feedback.py``, ``plant.py`` or ``state.py``
    would be loaded stale. The kernels close over this number, and numba keys
    its cache on closure values.
    """
    return _hash_sources(_INLINED)


@functools.cache
def held_step_fingerprint(*modules: object) -> int:
    """:func:`_source_fingerprint` with this module's own source added, and that of ``modules``.

    The cache key of a kernel elsewhere that inlines :func:`held_step` (a
    controller's hold, e.g. :mod:`baselines.lqr`): numba's check of that
    kernel's own file would not see this one go stale. ``modules`` are the
    other modules whose compiled helpers that kernel inlines.
    """
    return _hash_sources((*_INLINED, sys.modules[__name__], *modules))


def _hash_sources(modules: tuple) -> int:
    """A 56-bit hash of the modules' sources (of their names, for a module installed without sources)."""
    digest = hashlib.sha256()
    for module in modules:
        try:
            digest.update(inspect.getsource(module).encode())
        except OSError:  # installed without sources: nothing to edit, nothing to go stale
            digest.update(module.__name__.encode())
    return int.from_bytes(digest.digest()[:7], "little")


def cached(function: object) -> bool:
    """Whether calling the compiled ``function`` compiles nothing: it is compiled, or in numba's on-disk cache.

    Read from numba's cache index (its key: this CPU, the function's code and
    closure values, its file's time stamp), without compiling; any signature
    counts. False for anything else, or when the index cannot be read.
    """
    if not isinstance(function, Dispatcher):
        return False
    if function.signatures:
        return True
    try:  # numba's own index, read the way its cache reads it (no public interface says this much)
        cache = function._cache
        _, magic, code = cache._index_key(None, function.targetctx.codegen())
        index = cache._cache_file._load_index()
    except Exception:
        return False
    return any(isinstance(key, tuple) and key[1:] == (magic, code) for key in index)


def uncached(functions: Iterable[object] | None = None) -> tuple[str, ...]:
    """The names of the compiled ``functions`` (default: this module's kernels) a first call would compile.

    See :func:`cached`; anything else in ``functions`` is not compiled by numba and is left out.
    """
    functions = _KERNELS if functions is None else tuple(functions)
    return tuple(
        f.py_func.__qualname__.rsplit(".", 1)[-1] for f in functions if isinstance(f, Dispatcher) and not cached(f)
    )


@njit(cache=True, inline="always", _nrt=False)
def _write_observation(
    i, k, r, y, previous, base_delay, hist, history, pos, ref, obs, preview, with_delay, period, network, age, echo
):  # fmt: skip
    """Row ``i``'s observation at step ``k``, from its measured angle ``y`` now and ``previous``.

    Its command history starts at ``pos`` in the ring. With ``network``, the
    measurement's ``age`` and the actuator's delay report ``echo`` (s) end it,
    the age capped at the history's span. The scalars come in as arguments
    rather than from the state array: the compiler cannot tell the arrays
    apart, so it would reload every state entry after each store.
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
    at = 4 + history + preview
    if with_delay:
        obs[i, at] = base_delay
        at += 1
    if network:
        obs[i, at] = min(age, history * period)
        obs[i, at + 1] = echo


@njit(cache=True, inline="always", _nrt=False)
def _receive(packets, held_packet, i, held, sent, slots):
    """The horizon packet sent at step ``sent`` reaches row ``i``'s actuator: the packet it then plays.

    A packet newer than the one played (``held``) replaces it: its commands
    are copied out of the slot they wait in, which a later packet reuses.
    """
    if sent != held:
        slot = int(sent) & (slots - 1)
        for j in range(held_packet.shape[1]):
            held_packet[i, j] = packets[i, slot, j]
        held = sent
    return held


@njit(cache=True, inline="always", _nrt=False)
def _collect(out, ix, rewards, max_angle, episode_steps):
    """After a step of a hold: add each row's reward to ``rewards``; whether a row's episode ended."""
    ended = False
    for i in range(rewards.shape[0]):
        rewards[i] += out[REWARD, i]
        if abs(out[DELTA, i]) > max_angle or ix[i, STEP] >= episode_steps:
            ended = True
    return ended


@njit(cache=True, inline="always", _nrt=False)
def _record(trace, step, out):
    """After a step of a hold: each row's outcome to ``trace[step]``, unless ``trace`` is empty (no recording)."""
    if trace.shape[0] > 0:
        for r in range(out.shape[0]):
            for i in range(out.shape[1]):
                trace[step, r, i] = out[r, i]


def _compile_step(fingerprint: int) -> tuple:
    """The control step itself, compiled once and called by every kernel; and :func:`held_step` on it.

    Both close over ``fingerprint`` only (numba keys its cache on closure
    values); the kernels reach them as module globals, never as closure
    variables: a dispatcher in a closure is pickled into the caller's cache
    key with an identity new in every process, so the caller would never
    be found in the cache again.
    """

    @njit(cache=True, _nrt=False)
    def advance_rows(fa, ia, hist, obs, first, stop):
        """One control step for the rows ``first`` to ``stop - 1``: actions in [-1, 1] in; rewards, observations out.

        Rows share nothing, so any split of them steps the same.
        """
        if fingerprint < 0:
            return
        p, plant, actions, out, x, queue, ref, noise, plants, ix, delays = views(fa, ia)
        sensor, packets, held_packet, seen = network_views(fa, ia)
        history = ia[HISTORY_LENGTH]
        preview = ia[PREVIEW]
        with_delay = ia[WITH_DELAY] != 0
        substeps = ia[SUBSTEPS]
        horizon = ia[HORIZON]
        network = ia[WITH_NETWORK] != 0
        sensor_link = seen.shape[0] > 1
        slots = packets.shape[1]
        sensor_slots = sensor.shape[1]  # both rings' sizes are powers of two: a slot is a mask, not a division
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
        for i in range(first, stop):
            k = ix[i, STEP]
            head = ix[i, QUEUE]
            length = ix[i, QUEUE + 1]
            pos = ix[i, HISTORY] - 1
            delta = out[DELTA, i]
            rate = x[i, RATE]
            applied = out[APPLIED, i]
            previous = x[i, MEASURED]
            echo = x[i, ECHO]
            held = x[i, HELD]
            a = min(1.0, max(-1.0, actions[i * horizon]))
            current = a * max_current
            if pos < 0:
                pos += history
            hist[i, pos] = a
            hist[i, pos + history] = a
            start = k * substeps
            lag = delays[k, i] if jitter else delays[0, i]
            if lag >= 0:
                value = current
                if horizon > 1:
                    # The packet's commands wait in the slot of the step it was sent at; it travels as that step.
                    slot = k & (slots - 1)
                    for j in range(horizon):
                        packets[i, slot, j] = min(1.0, max(-1.0, actions[i * horizon + j])) * max_current
                    value = float(k)
                pending = length + 1
                length = push_command(queue, i, head, length, value, start + lag, lag)
                x[i, STALE] += pending - length
            else:
                x[i, LOST] += 1.0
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
                    if horizon > 1:
                        head, length, sent, echo = pop_arrived(queue, i, head, length, start + s, held, echo)
                        held = _receive(packets, held_packet, i, held, sent, slots)
                        applied = held_packet[i, min(k - int(held), horizon - 1)]
                    else:
                        head, length, applied, echo = pop_arrived(queue, i, head, length, start + s, applied, echo)
                    arrival = next_arrival(queue, i, head, length, _NEVER)
                # (arrival times are whole physics steps held as floats in the queue)
                end = substeps if arrival - start >= substeps else int(arrival - start)
                delta, rate = plant_segment(delta, rate, applied, end - s, anchor, remainder, slope, c)
                s = end
            k += 1
            # What has arrived by t_k+1 acts from t_k+1 on (the applied current is right-continuous).
            if start + substeps >= arrival:
                if horizon > 1:
                    head, length, sent, echo = pop_arrived(queue, i, head, length, start + substeps, held, echo)
                    held = _receive(packets, held_packet, i, held, sent, slots)
                else:
                    head, length, applied, echo = pop_arrived(queue, i, head, length, start + substeps, applied, echo)
            if horizon > 1 and held >= 0.0:
                # A packet plays entry j in the j-th control period after it was sent, its last one after that.
                applied = held_packet[i, min(k - int(held), horizon - 1)]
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
            x[i, ECHO] = echo
            x[i, HELD] = held
            # What the policy sees: this measurement, or over a sensor link the newest one that has arrived.
            y = measured
            before = previous
            report = echo * seconds
            age = 0.0
            if sensor_link:
                slot = k & (sensor_slots - 1)
                sensor[i, slot, 0] = measured
                sensor[i, slot, 1] = report
                newest = seen[k, i]
                if newest != ix[i, SEEN]:
                    ix[i, SEEN] = newest
                    at = newest & (sensor_slots - 1)
                    x[i, SEEN_ANGLE] = sensor[i, at, 0]
                    x[i, SEEN_PREVIOUS] = (
                        sensor[i, (newest - 1) & (sensor_slots - 1), 0] if newest > 0 else sensor[i, at, 0]
                    )
                    x[i, SEEN_ECHO] = sensor[i, at, 1]
                y = x[i, SEEN_ANGLE]
                before = x[i, SEEN_PREVIOUS]
                report = x[i, SEEN_ECHO]
                age = (k - newest) * period
            out[DELTA, i] = delta
            out[APPLIED, i] = applied
            out[COMMAND_DELAY, i] = lag * seconds if lag >= 0 else math.nan
            out[REFERENCE, i] = r
            out[REWARD, i] = -error_weight * error - effort_weight * a * a
            out[ELAPSED, i] = k
            out[AGE, i] = age
            ix[i, STEP] = k
            ix[i, QUEUE] = head
            ix[i, QUEUE + 1] = length
            ix[i, HISTORY] = pos
            _write_observation(
                i, k, r, y, before, base_delay, hist, history, pos, ref, obs, preview, with_delay, period, network,
                age, report,
            )  # fmt: skip

    @njit(cache=True, _nrt=False)
    def held_step(fa, ia, hist, obs, max_angle, episode_steps, rewards, trace, step):
        """One control step of a hold under the actions in the buffer; whether a row ended in it.

        Its outcome goes to ``trace[step]`` (unless ``trace`` has no steps), its
        rewards are added to ``rewards``. Also what a controller's own hold
        kernel calls at each step (that kernel keyed on :func:`held_step_fingerprint`).
        """
        if fingerprint < 0:
            return False
        _, _, _, out, _, _, _, _, _, ix, _ = views(fa, ia)
        # np.int64(0), not 0: a literal would compile the step once more, for the literal's own type
        _advance_rows(fa, ia, hist, obs, np.int64(0), ia[ROWS])
        _record(trace, step, out)
        return _collect(out, ix, rewards, max_angle, episode_steps)

    return advance_rows, held_step


_advance_rows, held_step = _compile_step(_source_fingerprint())
#: One control step of a hold (:func:`held_step`), the kernel the simulator calls between a compiled controller's.
advance_once = held_step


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
        p, _, _, out, x, _, ref, _, _, ix, _ = views(fa, ia)
        k = ix[i, STEP]
        _write_observation(
            i, k, ref[k, i], x[i, MEASURED], x[i, PREVIOUS], x[i, BASE_DELAY], hist, ia[HISTORY_LENGTH],
            ix[i, HISTORY], ref, obs, ia[PREVIEW], ia[WITH_DELAY] != 0, p[PERIOD], ia[WITH_NETWORK] != 0,
            out[AGE, i], x[i, SEEN_ECHO],
        )  # fmt: skip

    @njit(cache=True, _nrt=False)
    def advance(fa, ia, hist, obs):
        """One control step for every row."""
        if fingerprint < 0:
            return
        _advance_rows(fa, ia, hist, obs, np.int64(0), ia[ROWS])

    @njit(cache=True, parallel=True, _nrt=False)
    def advance_parallel(fa, ia, hist, obs, blocks):
        """:func:`advance` with the rows cut into ``blocks`` contiguous runs, stepped on numba's threads."""
        if fingerprint < 0:
            return
        n = ia[ROWS]
        size = (n + blocks - 1) // blocks
        for b in prange(blocks):
            _advance_rows(fa, ia, hist, obs, b * size, min(n, (b + 1) * size))

    @njit(cache=True, _nrt=False)
    def advance_held(fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards, trace):
        """Up to ``repeats`` control steps under the same actions, each row's rewards summed into ``rewards``.

        Stops after the first step in which a row ends (its true angle beyond
        ``max_angle`` or its step count at ``episode_steps``); returns the steps
        taken. Each step's outcome goes to ``trace[step]`` (shape (repeats,
        OUTCOME, N)), unless ``trace`` has no steps.
        """
        if fingerprint < 0:
            return 0
        for step in range(repeats):
            if held_step(fa, ia, hist, obs, max_angle, episode_steps, rewards, trace, step):
                return step + 1
        return repeats

    @njit(cache=True, _nrt=False)
    def advance_feedback(
        fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards, offsets, law, loop, sent, trace
    ):  # fmt: skip
        """:func:`advance_held` (``trace`` included) with each step's actions from a linear law plus ``offsets``.

        ``law`` is (A, B, C, D, limit, reference column, angle column), ``loop``
        (z, commands, scratch) its rows' state; the actions taken go to
        ``sent[step]``.
        """
        if fingerprint < 0:
            return 0
        A, B, C, D, limit, ri, yi = law
        z, commands, scratch = loop
        actions = views(fa, ia)[2]
        for step in range(repeats):
            for i in range(actions.shape[0]):
                r = np.float64(obs[i, ri])
                y = np.float64(obs[i, yi])
                u = command_row(C, D, limit, z, i, r, y)
                advance_row(A, B, z, commands, i, r, y, u, scratch)
                a = min(1.0, max(-1.0, u / limit + offsets[i]))
                actions[i] = a
                sent[step, i] = a
            if held_step(fa, ia, hist, obs, max_angle, episode_steps, rewards, trace, step):
                return step + 1
        return repeats

    @njit(cache=True, _nrt=False)
    def take_actions(actions, target):
        """``actions`` (shape (N,), any float) into ``target`` (float64) in one pass; whether every one is finite."""
        if fingerprint < 0:
            return False
        finite = True
        for i in range(target.shape[0]):
            a = np.float64(actions[i])
            target[i] = a
            finite &= math.isfinite(a)
        return finite

    @njit(cache=True, _nrt=False)
    def conclude(out, outcomes, terminated, truncated, done, max_angle, episode_steps):
        """After a step: ``out`` copied to ``outcomes``, and which rows ended; whether any did.

        A row is ``terminated`` when its true angle is beyond ``max_angle``,
        ``truncated`` when its step count has reached ``episode_steps``, and
        ``done`` when either.
        """
        if fingerprint < 0:
            return False
        for r in range(out.shape[0]):
            for i in range(out.shape[1]):
                outcomes[r, i] = out[r, i]
        ended = False
        for i in range(out.shape[1]):
            beyond = abs(out[DELTA, i]) > max_angle
            late = out[ELAPSED, i] >= episode_steps
            terminated[i] = beyond
            truncated[i] = late
            done[i] = beyond or late
            ended |= beyond or late
        return ended

    return advance, advance_parallel, observe, advance_held, advance_feedback, take_actions, conclude


advance, advance_parallel, observe, advance_held, advance_feedback, take_actions, conclude = _compile_kernels(
    _source_fingerprint()
)
#: Every kernel a run may call (the step they share first).
_KERNELS = (_advance_rows, held_step, advance, advance_parallel, observe, advance_held, advance_feedback, take_actions,
            conclude)  # fmt: skip
