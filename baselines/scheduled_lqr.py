"""The predictor LQR scheduled on the delay: told it (an oracle), or estimating it online.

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
    controller's own, the angle the measured one.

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
from sbw_gym.config import delay_steps
from sbw_gym.kernels import held_step, held_step_fingerprint
from sbw_gym.state import views

__all__ = ["SCHEDULES", "DelayScheduledLQR"]

SCHEDULES = ("oracle", "estimate")


class DelayScheduledLQR(PredictorLQR):
    """:class:`~baselines.lqr.PredictorLQR` whose prediction horizon follows the true or an estimated delay.

    Parameters
    ----------
    schedule
        ``"oracle"`` (read the true base delay from the observation's ``delay``
        field) or ``"estimate"`` (estimate it online); see the module docstring.
    delay_range
        (low, high) s: the candidate delays of the estimate, and the range the
        oracle's delay is clipped to (default 0.02-0.15 s, the randomized ids').
    estimator_time
        Time constant (s) of the estimate's running means (default 0.5 s).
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
        **kwargs: object,
    ) -> None:
        if schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {SCHEDULES}, got {schedule!r}")
        self.fields = ("reference", "angle", "commands") + (("delay",) if schedule == "oracle" else ())
        try:
            super().__init__(**kwargs)
        except ValueError as error:
            if schedule == "oracle" and "'delay'" in str(error):
                raise ValueError(
                    "schedule 'oracle' reads the true delay: build it for an env made with observe_delay=True"
                ) from error
            raise
        design = self.design
        low, high = (positive("delay_range low", delay_range[0]), positive("delay_range high", delay_range[1]))
        T = design.control_period
        self.schedule = schedule
        self.lags = np.arange(max(1, delay_steps(low, T)), delay_steps(high, T) + 1)
        if self.lags[-1] + 2 > design.layout.history_length:
            raise ValueError(
                f"delay_range high must leave two commands of the observation's history_length "
                f"({design.layout.history_length} x {T:g} s), got {high!r}"
            )
        self._leak = T / positive("estimator_time", estimator_time)
        self.hysteresis = positive("hysteresis", hysteresis)
        self._measured = int(np.flatnonzero(self._c)[0])  # the observer state the sensor reads (c is a unit row)
        longest = int(self.lags[-1])
        powers = [np.eye(2)]
        for _ in range(longest):
            powers.append(self._phi @ powers[-1])
        self._powers = np.stack(powers)  # Phi^j, j = 0 .. longest
        self._spreads = np.stack([p @ self._gamma for p in powers[:longest]])  # Phi^j Gamma, j < longest
        nominal = int(np.clip(self._lag, self.lags[0], self.lags[-1]))
        candidates = len(self.lags) if schedule == "estimate" else 0
        self._initial.update(
            commands=np.zeros(longest + 1),
            lag=np.array([float(nominal)]),
            # One observer per candidate lag (the estimate's bank), and each one's innovation score;
            # a small prior for the nominal lag wins until the angle has answered some command.
            priors=np.zeros((len(self._c), candidates)),
            estimates=np.zeros((len(self._c), candidates)),
            score=1e-18 * ((self.lags[:candidates] - nominal) / max(candidates, 1)) ** 2,
        )

    def compiled_kernel(self):
        """:meth:`current` and :meth:`applied` compiled (the fast-path hook), and the whole hold in one call."""
        if len(self._c) >= 8:  # the observer's sums in plain order are numpy's only below 8 terms
            return None
        layout, state, params = self.design.layout, self._state, self.design.params
        oracle = self.schedule == "oracle"
        settings = (
            layout.index("reference"), layout.index("angle"), layout.index("delay") if oracle else -1, oracle,
            self.max_current, self.control_period, self.extrapolate, self.friction_compensation, params.stiffness,
            params.damping, params.input_gain, params.friction_current, self.gain, self._c, self.observer_gain,
            self._measured, self._leak, self.hysteresis, self.lags, self._powers, self._spreads, self._a, self._b,
        )  # fmt: skip
        arrays = tuple(state[name] for name in _STATE)
        return _scheduled_actions, (settings, arrays, _scratch(len(state["prior"]))), _scheduled_hold

    def _lag_of(self, fields, state) -> np.ndarray:
        """Each row's lag N (control periods) for this step; the estimate also measures its bank."""
        if self.schedule == "oracle":
            lag = np.rint(fields["delay"] / self.control_period)
            return np.clip(lag, self.lags[0], self.lags[-1]).astype(np.int64)
        chosen = np.empty(len(fields["angle"]), dtype=np.int64)
        _observe_bank(
            np.ascontiguousarray(fields["angle"], dtype=np.float64), state["priors"], state["estimates"],
            state["score"], state["lag"][:, 0], state["prior"], self.observer_gain, self._measured, self._leak,
            self.hysteresis, int(self.lags[0]), chosen,
        )  # fmt: skip
        return self.lags[chosen]

    def current(self, fields, state):
        lag = self._lag_of(fields, state)
        x, d = self._measure(fields["angle"], state)
        state["lag"][:, 0] = lag
        p = np.empty((len(lag), 2))
        _predicted_state(np.ascontiguousarray(x), d.copy(), state["commands"], lag, self._powers, self._spreads, p)
        r = fields["reference"]
        rate = self._reference_rate(r, state)
        return self._law(p, d, r + (lag + 1) * self.control_period * rate, rate)

    def _delayed(self, commands, state):
        lag = state["lag"][:, 0].astype(np.int64)
        return commands[np.arange(len(lag)), lag]

    def applied(self, current, state):
        super().applied(current, state)
        if self.schedule == "estimate":
            _advance_bank(state["estimates"], state["priors"], state["commands"], self.lags, self._a, self._b)

    def __repr__(self) -> str:
        return f"DelayScheduledLQR({self.schedule!r}, q_angle={self.q_angle:g}, q_rate={self.q_rate:g})"


@njit(cache=True, inline="always", _nrt=False)
def _observe_bank(y, priors, estimates, score, lag, prior, gain, measured, leak, hysteresis, first, chosen):
    """Every candidate observer's measurement update and innovation score; each row's chosen candidate.

    Row by row, so a batch is exactly its rows run alone. The bank is laid out
    (row, state, candidate), so that the loops over the candidates run over
    contiguous memory (and vectorize). The chosen candidate's prior becomes
    the controller's own (``prior``), its index goes to ``chosen``.
    """
    for i in range(priors.shape[0]):
        for j in range(priors.shape[2]):
            innovation = y[i] - priors[i, measured, j]
            score[i, j] += leak * (innovation * innovation - score[i, j])
        for m in range(priors.shape[1]):
            for j in range(priors.shape[2]):
                estimates[i, m, j] = priors[i, m, j] + (y[i] - priors[i, measured, j]) * gain[m]
        best = 0
        for j in range(1, priors.shape[2]):
            if score[i, j] < score[i, best]:
                best = j
        current = int(lag[i]) - first
        # Switch only on clear evidence: the best candidate's score under hysteresis times the current lag's.
        pick = best if score[i, best] < hysteresis * score[i, current] else current
        chosen[i] = pick
        for m in range(priors.shape[1]):
            prior[i, m] = priors[i, m, pick]


@njit(cache=True, inline="always", _nrt=False)
def _advance_bank(estimates, priors, commands, lags, a, b):
    """Z <- A z + b u_{k-n}: every candidate observer's time update, with the command its lag n ago (A).

    Each sum in the same order as ``b[r] u + sum over m of a[r, m] z[m]``
    (the zero entries of ``a`` skipped), with the candidates innermost.
    """
    for i in range(priors.shape[0]):
        for r in range(priors.shape[1]):
            for j in range(priors.shape[2]):
                priors[i, r, j] = commands[i, lags[j]] * b[r]
            for m in range(priors.shape[1]):
                if a[r, m] != 0.0:
                    weight = a[r, m]
                    for j in range(priors.shape[2]):
                        priors[i, r, j] += weight * estimates[i, m, j]


@njit(cache=True, inline="always", _nrt=False)
def _predicted_state(x, d, commands, lag, powers, spreads, out):
    """P = Phi^N x + sum_{j<N} Phi^j Gamma (u_{k-1-j} + d), row by row with each row's own lag N (the LQR's step 2)."""
    for i in range(x.shape[0]):
        n = lag[i]
        for r in range(2):
            total = powers[n, r, 0] * x[i, 0] + powers[n, r, 1] * x[i, 1]
            for j in range(n):
                total += spreads[j, r] * (commands[i, j] + d[i])
            out[i, r] = total


#: The state arrays the compiled step reads and writes, in its order.
_STATE = ("prior", "estimate", "commands", "reference", "started", "lag", "priors", "estimates", "score")


def _scratch(n: int) -> tuple[np.ndarray, ...]:
    """The compiled step's scratch for ``n`` rows: lags, candidates, angles, states, disturbances, predictions."""
    return (
        np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64), np.empty(n), np.empty((n, 2)), np.empty(n),
        np.empty((n, 2)),
    )  # fmt: skip


@njit(cache=True, inline="always", _nrt=False)
def _scheduled_actions(obs, settings, arrays, scratch, action):
    """:meth:`DelayScheduledLQR.current`, the clip and :meth:`DelayScheduledLQR.applied`, in the same order.

    Each of the array code's steps runs over every row before the next (the
    rows are independent), through the same compiled helpers where it has them.
    ``settings`` are the law's constants, ``arrays`` the state (:data:`_STATE`),
    ``scratch`` per-row buffers (:func:`_scratch`): it allocates nothing, so
    that :func:`_scheduled_hold` inlines it. (Three tuples, not forty
    arguments: Python compiles a call of more than 30 into a ``*args`` call,
    which numba does not inline.)
    """
    (
        ri, yi, di, oracle, limit, period, extrapolate, friction, stiffness, damping, input_gain, friction_current,
        gain, c, observer_gain, measured, leak, hysteresis, lags, powers, spreads, a, b,
    ) = settings  # fmt: skip
    prior, estimate, commands, reference, started, lag_state, priors, estimates, score = arrays
    lag, chosen, y, x, d, p = scratch
    n, nz = obs.shape[0], c.shape[0]
    if oracle:
        for i in range(n):
            lag[i] = int(min(max(np.rint(obs[i, di] / period), lags[0]), lags[-1]))
    else:
        for i in range(n):
            y[i] = obs[i, yi]
        _observe_bank(
            y, priors, estimates, score, lag_state[:, 0], prior, observer_gain, measured, leak, hysteresis, lags[0],
            chosen,
        )  # fmt: skip
        for i in range(n):
            lag[i] = lags[chosen[i]]
    for i in range(n):
        measure_row(prior, estimate, c, observer_gain, i, obs[i, yi])
        lag_state[i, 0] = lag[i]
    for i in range(n):
        x[i, 0], x[i, 1], d[i] = estimate[i, 0], estimate[i, 1], estimate[i, nz - 1]
    _predicted_state(x, d, commands, lag, powers, spreads, p)
    for i in range(n):
        action[i] = act_row(
            i, obs[i, ri], p[i, 0], p[i, 1], (lag[i] + 1) * period, lag[i], limit, period, extrapolate, friction,
            stiffness, damping, input_gain, friction_current, gain, a, b, prior, estimate, commands, reference,
            started,
        )  # fmt: skip
    if not oracle:
        _advance_bank(estimates, priors, commands, lags, a, b)


def _compile_hold(fingerprint: int):
    """The scheduled LQR's whole hold in one compiled call (:attr:`sbw_gym.feedback.CompiledLoop.hold`).

    It inlines the simulator's step and the LQR's row helpers, so it closes
    over ``fingerprint`` (:func:`sbw_gym.kernels.held_step_fingerprint` with
    :mod:`baselines.lqr` added), which numba keys its cache on.
    """

    @njit(cache=True, _nrt=False)
    def hold(fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards, offsets, add, sent, trace, batch, action,
             arguments):  # fmt: skip
        """Each step what ``Simulator.step_compiled`` does: observations in, the law, offsets, the simulator's step."""
        if fingerprint < 0:
            return 0
        actions = views(fa, ia)[2]
        settings, arrays, scratch = arguments
        for step in range(repeats):
            for i in range(batch.shape[0]):
                for j in range(batch.shape[1]):
                    batch[i, j] = obs[i, j]
            _scheduled_actions(batch, settings, arrays, scratch, action)
            for i in range(action.shape[0]):
                actions[i] = min(max(action[i] + offsets[i], -1.0), 1.0) if add else action[i]
                sent[step, i] = actions[i]
            if held_step(fa, ia, hist, obs, max_angle, episode_steps, rewards, trace, step):
                return step + 1
        return repeats

    return hold


_scheduled_hold = _compile_hold(held_step_fingerprint(_lqr_module))
