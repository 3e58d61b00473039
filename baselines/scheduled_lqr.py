"""The predictor LQR scheduled on the delay: told it (an oracle), estimating it online, or reading timestamps.

:class:`~baselines.lqr.PredictorLQR` carries its state estimate over a fixed
design delay N. Here N is per row and per step:

``schedule="oracle"``
    N = the episode's true base delay, read from the observation's ``delay``
    field (the env's ``observe_delay=True``). Privileged information: no real
    car knows its delay; this controller shows how much of the gap between the
    LQR designed for the nominal delay and a perfectly informed one is there to
    be closed. It knows the base delay, not each command's jitter.
``schedule="estimate"``
    N = the lag that best explains how the measured angle answered the
    commands sent, among 20 to 150 ms (or the range given): one observer per
    candidate lag runs beside the others (the predictor LQR's steady-state
    Kalman filter, fed with the command that lag ago), each keeps a running mean
    square of its innovations (time constant ``estimator_time``), and the
    controller follows the candidate with the least, switching only when it is
    under ``hysteresis`` times the current one's (a multiple-model estimate).
    The switch costs no transient: the chosen candidate's observer has tracked
    the plant all along. No privileged information: the commands are the
    controller's own, the angle the measured one. With ``lag_bias`` the
    controller runs the candidate that many seconds longer than the chosen
    one (its observer and its prediction horizon), the longest at most. With
    ``lag_spacing`` the candidates are that many seconds apart (fewer
    observers, a coarser estimate).

``schedule="timestamps"``
    N = the loop's delay as the packets' timestamps tell it, read from the
    observation's ``measurement_age`` and ``command_delay`` fields (the env's
    ``observe_network=True``): N = (age + command delay) / T, to the nearest
    period. Not privileged: every networked controller can read when the
    measurement it holds was taken, and the actuator's report of how long its
    last command packet took (the report rides on the sensor packets, so it
    is as old as the measurement). The sensor link's delay is handled by
    adding it to the command link's: for a linear plant a delay ``a`` on the
    measurement and ``tau`` on the command act on the loop as one input delay
    ``a + tau`` (the measured angle is the output of the same plant with its
    input delayed by ``a + tau``), so the observer, fed with the command that
    many periods ago, tracks the angle as it was ``a`` ago, and the
    prediction carries it to when the command arrives. The reference is
    known now, not ``a`` ago, so the target leads it by the command link's
    delay alone, ``(tau / T + 1) T``. A measurement is new when its age has
    not grown by a period since the last step (a held one's grows by exactly
    T): while sensor packets are lost or late the observer runs on its model
    alone (no measurement update) and N stays at the last new measurement's
    age plus the command delay, so that the observer's frame, the angle ``a``
    ago, does not slide with a measurement that is merely held. This
    schedule has no compiled kernel: it is stepped through the array code.
    The command delay is the running mean of the reports (time constant
    ``estimator_time``, from the first report on): a packet's own delay
    jitters, and a lag that jumped with each report would leave the observer
    no consistent model (measured on the quick suite's jitter scenario, 90
    +- 30 ms per command, 2 seeds: 107 mrad on each report, 14.0 on their
    mean, the LQR 10.4; the per-command jitter is still this schedule's weak
    spot); with a fixed delay the mean is that delay, exactly.

The gain K, the observer and the feedforward are the predictor LQR's (its
tuning, the presets' ``lqr``); only the observer's input lag and the prediction
horizon follow N.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from baselines import lqr as _lqr_module
from baselines.lqr import PredictorLQR, act_row, measure_row
from baselines.policy import positive
from baselines.state_space import float32_rounded
from sbw_gym.config import delay_steps
from sbw_gym.kernels import held_step, held_step_fingerprint
from sbw_gym.state import views

__all__ = ["SCHEDULES", "TIMESTAMPS", "DelayScheduledLQR"]

SCHEDULES = ("oracle", "estimate", "timestamps")
#: The observation fields of the timestamps schedule (the env's ``observe_network=True``).
TIMESTAMPS = ("measurement_age", "command_delay")


class DelayScheduledLQR(PredictorLQR):
    """:class:`~baselines.lqr.PredictorLQR` whose prediction horizon follows the true or an estimated delay.

    Parameters
    ----------
    schedule
        ``"oracle"`` (read the true base delay from the observation's ``delay``
        field), ``"estimate"`` (estimate it online) or ``"timestamps"`` (read
        the loop's delay from the packets' timestamps); see the module docstring.
    delay_range
        (low, high) s: the candidate delays of the estimate, and the range the
        oracle's delay is clipped to (default 0.02-0.15 s, the randomized ids').
    estimator_time
        Time constant (s) of the estimate's running means (default 0.5 s).
    hysteresis
        The estimate switches to the best candidate when its score is under this
        multiple of the current one's (default 0.5).
    lag_bias
        Seconds added to the estimated lag, rounded to candidates (default 0;
        the estimate's schedule only).
    lag_spacing
        Seconds between candidate lags, rounded to control periods, one at least
        (default 5 ms: 27 observers over 20-150 ms, where 1 ms takes 131 and
        scores alike, ``research/delay_estimate/lag-spacing.txt``; the estimate's
        schedule only).
    **kwargs
        The predictor LQR's tuning and design inputs (see :class:`~baselines.lqr.PredictorLQR`);
        ``delay`` is the nominal delay the estimate starts from.
    """

    def __init__(
        self,
        schedule: str = "estimate",
        delay_range: tuple[float, float] = (0.02, 0.15),
        estimator_time: float = 0.5,
        hysteresis: float = 0.5,
        lag_bias: float = 0.0,
        lag_spacing: float = 0.005,
        **kwargs: object,
    ) -> None:
        if schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {SCHEDULES}, got {schedule!r}")
        extra = {"oracle": ("delay",), "timestamps": TIMESTAMPS}.get(schedule, ())
        self.fields = ("reference", "angle", "commands", *extra)
        try:
            super().__init__(**kwargs)
        except ValueError as error:
            if schedule == "oracle" and "'delay'" in str(error):
                raise ValueError(
                    "schedule 'oracle' reads the true delay: build it for an env made with observe_delay=True"
                ) from error
            if schedule == "timestamps" and "'measurement_age'" in str(error):
                raise ValueError(
                    "schedule 'timestamps' reads the packets' timestamps: build it for an env made with "
                    "observe_network=True"
                ) from error
            raise
        design = self.design
        low, high = (positive("delay_range low", delay_range[0]), positive("delay_range high", delay_range[1]))
        T = design.control_period
        self.schedule = schedule
        if isinstance(lag_spacing, bool) or not isinstance(lag_spacing, (int, float)) or not 0 < lag_spacing < high:
            raise ValueError(
                f"lag_spacing must be a number of seconds in (0, delay_range high = {high!r}), got {lag_spacing!r}"
            )
        self.lag_spacing = float(lag_spacing)
        self._stride = max(1, delay_steps(self.lag_spacing, T)) if schedule == "estimate" else 1
        self.lags = np.arange(max(1, delay_steps(low, T)), delay_steps(high, T) + 1, self._stride)
        if self.lags[-1] + 2 > design.layout.history_length:
            raise ValueError(
                f"delay_range high must leave two commands of the observation's history_length "
                f"({design.layout.history_length} x {T:g} s), got {high!r}"
            )
        self._leak = T / positive("estimator_time", estimator_time)
        self.hysteresis = positive("hysteresis", hysteresis)
        if isinstance(lag_bias, bool) or not isinstance(lag_bias, (int, float)) or not 0 <= lag_bias < 1:
            raise ValueError(f"lag_bias must be a number of seconds in [0, 1), got {lag_bias!r}")
        self.lag_bias = float(lag_bias)
        self._bias = round(delay_steps(self.lag_bias, T) / self._stride)  # in candidates
        self._measured = int(np.flatnonzero(self._c)[0])  # the observer state the sensor reads (c is a unit row)
        longest = int(self.lags[-1])
        powers = [np.eye(2)]
        for _ in range(longest):
            powers.append(self._phi @ powers[-1])
        # rounded to float32 as the predictor LQR's design is (baselines.state_space.float32_rounded)
        self._powers = float32_rounded(np.stack(powers))  # Phi^j, j = 0 .. longest
        self._spreads = float32_rounded(np.stack([p @ self._gamma for p in powers[:longest]]))  # Phi^j Gamma
        nominal = int(self.lags[np.argmin(np.abs(self.lags - self._lag))])  # the candidate nearest the design's
        candidates = len(self.lags) if schedule == "estimate" else 0
        self._initial.update(
            commands=np.zeros(longest + 1),
            lag=np.array([float(nominal)]),  # the lag the controller runs
            chosen=np.array([float(nominal)]),  # the estimate's choice, which its hysteresis holds to
            # One observer per candidate lag (the estimate's bank), and each one's innovation score;
            # a small prior for the nominal lag wins until the angle has answered some command.
            priors=np.zeros((len(self._c), candidates)),
            estimates=np.zeros((len(self._c), candidates)),
            score=1e-18 * ((self.lags[:candidates] - nominal) / max(candidates, 1)) ** 2,
        )
        if schedule == "timestamps":
            # The last step's measurement age, whether this step's measurement is new, the last new one's age.
            # and the running mean of the actuator's delay reports, from the first (whether one has come yet).
            self._initial.update(
                age=np.array([np.inf]),
                fresh=np.ones(1),
                fresh_age=np.zeros(1),
                report=np.zeros(1),
                reported=np.zeros(1),
            )

    def compiled_kernel(self):
        """:meth:`current` and :meth:`applied` compiled (the fast-path hook), and the whole hold in one call."""
        if len(self._c) >= 8 or self.schedule == "timestamps":  # the observer's sums in plain order are numpy's
            return None  # only below 8 terms; the timestamps schedule runs the array code alone
        layout, state, params = self.design.layout, self._state, self.design.params
        oracle = self.schedule == "oracle"
        settings = (
            layout.index("reference"), layout.index("angle"), layout.index("delay") if oracle else -1, oracle,
            self.max_current, self.control_period, self.extrapolate, self.friction_compensation, params.stiffness,
            params.damping, params.input_gain, params.friction_current, self.gain, self._c, self.observer_gain,
            self._measured, self._leak, self.hysteresis, self._bias, self._stride, self.lags, self._powers,
            self._spreads, self._a, self._b,
        )  # fmt: skip
        arrays = tuple(state[name] for name in _STATE)
        return _scheduled_actions, (settings, arrays), _scheduled_hold

    def _lag_of(self, fields, state) -> np.ndarray:
        """Each row's lag N (control periods) for this step; the estimate also measures its bank."""
        if self.schedule == "oracle":
            lag = np.rint(fields["delay"] / self.control_period)
            return np.clip(lag, self.lags[0], self.lags[-1]).astype(np.int64)
        if self.schedule == "timestamps":
            age = fields["measurement_age"]
            fresh = age < state["age"][:, 0] + 0.5 * self.control_period
            state["age"][:, 0] = age
            state["fresh"][:, 0] = fresh
            state["fresh_age"][:, 0] = np.where(fresh, age, state["fresh_age"][:, 0])
            report, mean = fields["command_delay"], state["report"][:, 0]
            first = (report > 0) & (state["reported"][:, 0] == 0)
            state["report"][:, 0] = np.where(first, report, mean + self._leak * (report - mean) * (report > 0))
            state["reported"][:, 0] = np.maximum(state["reported"][:, 0], report > 0)
            lag = np.rint((state["fresh_age"][:, 0] + state["report"][:, 0]) / self.control_period)
            return np.clip(lag, self.lags[0], self.lags[-1]).astype(np.int64)
        used = np.empty(len(fields["angle"]), dtype=np.int64)
        _observe_bank(
            np.ascontiguousarray(fields["angle"], dtype=np.float64), state["priors"], state["estimates"],
            state["score"], state["chosen"][:, 0], state["prior"], self.observer_gain, self._measured, self._leak,
            self.hysteresis, self._bias, int(self.lags[0]), self._stride, used,
        )  # fmt: skip
        return self.lags[used]

    def current(self, fields, state):
        lag = self._lag_of(fields, state)
        x, d = self._measure(fields["angle"], state)
        state["lag"][:, 0] = lag
        p = np.empty((len(lag), 2))
        _predicted_state(np.ascontiguousarray(x), d.copy(), state["commands"], lag, self._powers, self._spreads, p)
        r = fields["reference"]
        rate = self._reference_rate(r, state)
        # The command arrives lead - T from now: the whole lag, or with timestamps the command link's part of it.
        lead = lag + 1 if self.schedule != "timestamps" else np.rint(state["report"][:, 0] / self.control_period) + 1
        return self._law(p, d, r + lead * self.control_period * rate, rate)

    def _measure(self, y, state):
        """The observer's measurement update; with timestamps, on the rows whose measurement is new only."""
        if self.schedule != "timestamps":
            return super()._measure(y, state)
        prior = state["prior"]
        innovation = (y - (prior * self._c).sum(axis=-1)) * state["fresh"][:, 0]
        estimate = prior + np.outer(innovation, self.observer_gain)
        state["estimate"][:] = estimate
        return estimate[:, :2], estimate[:, -1]

    def _delayed(self, commands, state):
        lag = state["lag"][:, 0].astype(np.int64)
        return commands[np.arange(len(lag)), lag]

    def applied(self, current, state):
        super().applied(current, state)
        if self.schedule == "estimate":
            first = int(self.lags[0])
            _advance_bank(state["estimates"], state["priors"], state["commands"], first, self._stride, self._a, self._b)

    def __repr__(self) -> str:
        return f"DelayScheduledLQR({self.schedule!r}, q_angle={self.q_angle:g}, q_rate={self.q_rate:g})"


@njit(cache=True, inline="always", _nrt=False)
def _observe_row(i, y, priors, estimates, score, lag, prior, gain, measured, leak, hysteresis, bias, first, stride):
    """Row ``i``'s candidate observers: their measurement update with the angle ``y`` and innovation scores.

    The bank is laid out (row, state, candidate), so that the loops over the
    candidates run over contiguous memory (and vectorize). ``lag`` is the
    lag the estimate chose last; the candidates' lags are ``first``,
    ``first + stride``, ... Returns the chosen candidate and the one
    ``bias`` candidates longer (at most the last), whose prior becomes the
    controller's own (``prior``).
    """
    for j in range(priors.shape[2]):
        innovation = y - priors[i, measured, j]
        score[i, j] += leak * (innovation * innovation - score[i, j])
    for m in range(priors.shape[1]):
        for j in range(priors.shape[2]):
            estimates[i, m, j] = priors[i, m, j] + (y - priors[i, measured, j]) * gain[m]
    best, least = 0, score[i, 0]  # the first candidate of least score
    for j in range(1, priors.shape[2]):
        if score[i, j] < least:
            best, least = j, score[i, j]
    current = (int(lag) - first) // stride
    # Switch only on clear evidence: the best candidate's score under hysteresis times the current lag's.
    pick = best if score[i, best] < hysteresis * score[i, current] else current
    used = min(pick + bias, priors.shape[2] - 1)
    for m in range(priors.shape[1]):
        prior[i, m] = priors[i, m, used]
    return pick, used


@njit(cache=True, inline="always", _nrt=False)
def _observe_bank(y, priors, estimates, score, chosen, prior, gain, measured, leak, hysteresis, bias, first, stride,
                  used):  # fmt: skip
    """:func:`_observe_row` for every row (a batch is exactly its rows run alone).

    ``chosen`` holds each row's last choice (a lag) and gets the new one; the
    candidates the controller runs go to ``used``.
    """
    for i in range(priors.shape[0]):
        pick, used[i] = _observe_row(
            i, y[i], priors, estimates, score, chosen[i], prior, gain, measured, leak, hysteresis, bias, first, stride
        )
        chosen[i] = first + pick * stride


@njit(cache=True, inline="always", _nrt=False)
def _advance_row(i, estimates, priors, commands, first, stride, a, b):
    """Z <- A z + b u_{k-n}: row ``i``'s candidate observers' time update, with the command their lag n ago (A).

    The candidates' lags are ``first``, ``first + stride``, ...: each
    candidate's command is every ``stride``-th of the row's record, read
    through a view (its index needs no wraparound check). Each sum in the same
    order as ``b[r] u + sum over m of a[r, m] z[m]`` (the zero entries of ``a``
    skipped), with the candidates innermost.
    """
    sent = commands[i, first : first + stride * priors.shape[2] : stride]
    for r in range(priors.shape[1]):
        for j in range(priors.shape[2]):
            priors[i, r, j] = sent[j] * b[r]
        for m in range(priors.shape[1]):
            if a[r, m] != 0.0:
                weight = a[r, m]
                for j in range(priors.shape[2]):
                    priors[i, r, j] += weight * estimates[i, m, j]


@njit(cache=True, inline="always", _nrt=False)
def _advance_bank(estimates, priors, commands, first, stride, a, b):
    """:func:`_advance_row` for every row."""
    for i in range(priors.shape[0]):
        _advance_row(i, estimates, priors, commands, first, stride, a, b)


@njit(cache=True, inline="always", _nrt=False)
def _predicted_row(i, x0, x1, d, commands, n, powers, spreads):
    """P = Phi^N x + sum_{j<N} Phi^j Gamma (u_{k-1-j} + d) for row ``i`` with its lag N (the LQR's step 2).

    The two components' sums run side by side (two independent chains, each
    in the order of ``j``), so that neither waits on the other's additions.
    """
    first = powers[n, 0, 0] * x0 + powers[n, 0, 1] * x1
    second = powers[n, 1, 0] * x0 + powers[n, 1, 1] * x1
    for j in range(n):
        u = commands[i, j] + d
        first += spreads[j, 0] * u
        second += spreads[j, 1] * u
    return first, second


@njit(cache=True, _nrt=False)
def _predicted_state(x, d, commands, lag, powers, spreads, out):
    """:func:`_predicted_row` for every row, each with its own lag."""
    for i in range(x.shape[0]):
        out[i, 0], out[i, 1] = _predicted_row(i, x[i, 0], x[i, 1], d[i], commands, lag[i], powers, spreads)


#: The state arrays the compiled step reads and writes, in its order.
_STATE = ("prior", "estimate", "commands", "reference", "started", "lag", "chosen", "priors", "estimates", "score")


@njit(cache=True, inline="always", _nrt=False)
def _scheduled_actions(obs, settings, arrays, action):
    """:meth:`DelayScheduledLQR.current`, the clip and :meth:`DelayScheduledLQR.applied`, row by row.

    Each row is what the array code does to it (the rows are independent),
    through the same compiled row helpers: its bank observed and its lag
    chosen, the observer's update, the prediction, the law and the clip, the
    bank's time update. A row's bank is still in the cache when it is advanced.
    ``settings`` are the law's constants, ``arrays`` the state (:data:`_STATE`);
    it allocates nothing, so that :func:`_scheduled_hold` inlines it. (Two
    tuples, not forty arguments: Python compiles a call of more than 30 into a
    ``*args`` call, which numba does not inline.)
    """
    (
        ri, yi, di, oracle, limit, period, extrapolate, friction, stiffness, damping, input_gain, friction_current,
        gain, c, observer_gain, measured, leak, hysteresis, bias, stride, lags, powers, spreads, a, b,
    ) = settings  # fmt: skip
    prior, estimate, commands, reference, started, lag_state, chosen, priors, estimates, score = arrays
    nz = c.shape[0]
    for i in range(obs.shape[0]):
        y = np.float64(obs[i, yi])
        if oracle:
            lag = int(min(max(np.rint(np.float64(obs[i, di]) / period), lags[0]), lags[-1]))
        else:
            pick, used = _observe_row(
                i, y, priors, estimates, score, chosen[i, 0], prior, observer_gain, measured, leak, hysteresis, bias,
                lags[0], stride,
            )  # fmt: skip
            chosen[i, 0] = lags[pick]
            lag = lags[used]
        measure_row(prior, estimate, c, observer_gain, i, y)
        lag_state[i, 0] = lag
        p0, p1 = _predicted_row(i, estimate[i, 0], estimate[i, 1], estimate[i, nz - 1], commands, lag, powers, spreads)
        action[i] = act_row(
            i, np.float64(obs[i, ri]), p0, p1, (lag + 1) * period, lag, limit, period, extrapolate, friction,
            stiffness, damping, input_gain, friction_current, gain, a, b, prior, estimate, commands, reference,
            started,
        )  # fmt: skip
        if not oracle:
            _advance_row(i, estimates, priors, commands, lags[0], stride, a, b)


def _compile_hold(fingerprint: int):
    """The scheduled LQR's whole hold in one compiled call (:attr:`sbw_gym.feedback.CompiledLoop.hold`).

    It calls the simulator's compiled step (:func:`sbw_gym.kernels.held_step`,
    linked into it) and inlines the LQR's row helpers, so it closes over
    ``fingerprint`` (:func:`sbw_gym.kernels.held_step_fingerprint` with
    :mod:`baselines.lqr` added), which numba keys its cache on.
    """

    @njit(cache=True, _nrt=False)
    def hold(fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards, offsets, add, sent, trace, action,
             arguments):  # fmt: skip
        """Each step what ``Simulator.step_compiled`` does: the law on the observations, offsets, the simulator's step.

        The law reads the observations in place (each as float64), not a copy.
        """
        if fingerprint < 0:
            return 0
        actions = views(fa, ia)[2]
        settings, arrays = arguments
        for step in range(repeats):
            _scheduled_actions(obs, settings, arrays, action)
            for i in range(action.shape[0]):
                actions[i] = min(max(action[i] + offsets[i], -1.0), 1.0) if add else action[i]
                sent[step, i] = actions[i]
            if held_step(fa, ia, hist, obs, max_angle, episode_steps, rewards, trace, step):
                return step + 1
        return repeats

    return hold


_scheduled_hold = _compile_hold(held_step_fingerprint(_lqr_module))
