"""A predictor-based discrete LQR: optimal state feedback on the state tau ahead.

The plant (eq. 8) as a physical state space x = (delta, delta'), discretized
once with the zero-order hold (exact for held commands), with a constant
input disturbance d standing for friction and model error::

    x_{k+1} = Phi x_k + Gamma (u_{k-N} + d_k),   d_{k+1} = d_k,   y_k = delta_k

1. A steady-state Kalman filter (current-estimator form) estimates (x_k, d_k)
   from the measured angle and the controller's own past commands.
2. The known commands still in the delay line carry the estimate N = tau/T
   steps ahead: p_k = Phi^N x_k + sum_i Phi^i Gamma (u_{k-1-i} + d_k), the state
   that u_k starts to act on (the reduction of a delayed system to a
   delay-free one).
3. u_k = u_ff(r*) - d_k - K (p_k - x*(r*)), K the discrete LQR gain
   (``ct.dlqr``) of the delay-free pair (Phi, Gamma) with weights
   Q = diag(q_angle, q_rate), R = 1 A^-2, and x*(r*), u_ff(r*) the steady
   state that holds the target r* (moving at its rate).
4. The target r* is the reference extrapolated linearly over the delay,
   r_k + (N + 1) T (r_k - r_{k-1}) / T: without preview the controller must
   guess where the reference will be when its command arrives (the IMC_d
   design does the same through its (tau s + 1) lead).

With a filtered sensor (the bench: ``params.sensor_filter_time_constant``
T_f > 0) the observer also models the sensor: its state gains the measured
angle y, sampled as the env's sensor samples it,
y_{k+1} = y_k + g (delta_{k+1} + v_{k+1} - y_k), g = 1 - exp(-T/T_f), with
the sensor's white noise v (std ``measurement_noise``) entering through the
filter as process noise of std g * std(v); the prediction then covers only the
transport delay, N = tau_t/T (the design inputs' ``transport_steps``; the
identified delay tau_hat = tau_t + T_f counts the filter as a delay T_f), since
what is tracked is the true angle, not the measured one. Without a filter the
transport delay is the whole delay.

The disturbance state gives integral action on the measured angle (offset-free
tracking under friction). Commands are clipped at the current limit before
they enter the delay-line buffer, so the prediction stays exact in saturation
and nothing winds up.
"""

from __future__ import annotations

import control as ct
import numpy as np
from numba import njit
from scipy.linalg import solve_discrete_are

from baselines.policy import Controller, make_design, non_negative, positive
from baselines.state_space import float32_rounded, row_products
from sbw_gym.config import DEFAULT_CONTROL_PERIOD, DEFAULT_MAX_CURRENT
from sbw_gym.kernels import held_step, held_step_fingerprint
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams
from sbw_gym.state import views

__all__ = ["EXACT_SENSOR_NOISE", "PredictorLQR", "plant_state_space"]

#: The measurement noise (rad) the Kalman filter assumes when the nominal sensor is exact.
EXACT_SENSOR_NOISE = 1e-4


def plant_state_space(params: SteerByWireParams) -> ct.StateSpace:
    """G_i(s) as x = (delta rad, delta' rad/s), input current (A), output delta."""
    a = np.array([[0.0, 1.0], [-params.stiffness / params.mass, -params.damping / params.mass]])
    b = np.array([[0.0], [params.input_gain / params.mass]])
    return ct.ss(a, b, np.array([[1.0, 0.0]]), np.array([[0.0]]))


def _observer(
    phi: np.ndarray, gamma: np.ndarray, filter_gain: float, process_noise: float, measurement_noise: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, L) of the steady-state Kalman filter (current-estimator form) of z = (delta, delta', [y], d).

    y, the filtered measurement, is a state only when ``filter_gain`` g > 0;
    otherwise the angle is measured directly with noise ``measurement_noise``.
    """
    if filter_gain > 0:
        # y_{k+1} = (1 - g) y_k + g (delta_{k+1} + v): delta_{k+1} is the first row of the plant update.
        a = np.zeros((4, 4))
        a[:2, :2], a[:2, 3] = phi, gamma
        a[2, :2], a[2, 2], a[2, 3] = filter_gain * phi[0], 1.0 - filter_gain, filter_gain * gamma[0]
        a[3, 3] = 1.0
        b = np.r_[gamma, filter_gain * gamma[0], 0.0]
        c = np.array([0.0, 0.0, 1.0, 0.0])
        noise = np.diag([1e-12, 1e-12, (filter_gain * measurement_noise) ** 2, process_noise**2])
        # y is measured exactly (the noise went in through the filter); a small R keeps the Riccati equation regular.
        r = (0.1 * filter_gain * measurement_noise) ** 2
    else:
        a = np.zeros((3, 3))
        a[:2, :2], a[:2, 2], a[2, 2] = phi, gamma, 1.0
        b = np.r_[gamma, 0.0]
        c = np.array([1.0, 0.0, 0.0])
        noise = np.diag([1e-12, 1e-12, process_noise**2])
        r = measurement_noise**2
    cov = solve_discrete_are(a.T, c[:, None], noise, np.array([[r]]))
    return a, b, c, cov @ c / (c @ cov @ c + r)


@njit(cache=True, inline="always")
def _delay_line_block(commands, i, d, spread, j, start, n):
    """The ``pairwise_sum`` of numpy over at most 128 terms (commands[i, k] + d) * spread[j, k], k from ``start``."""
    if n < 8:
        s = -0.0
        for k in range(start, start + n):
            s += (commands[i, k] + d) * spread[j, k]
        return s
    r0, r1, r2, r3, r4, r5, r6, r7 = (
        (commands[i, start + 0] + d) * spread[j, start + 0], (commands[i, start + 1] + d) * spread[j, start + 1],
        (commands[i, start + 2] + d) * spread[j, start + 2], (commands[i, start + 3] + d) * spread[j, start + 3],
        (commands[i, start + 4] + d) * spread[j, start + 4], (commands[i, start + 5] + d) * spread[j, start + 5],
        (commands[i, start + 6] + d) * spread[j, start + 6], (commands[i, start + 7] + d) * spread[j, start + 7],
    )  # fmt: skip
    k = start + 8
    last = start + n - n % 8
    while k < last:
        r0 += (commands[i, k + 0] + d) * spread[j, k + 0]
        r1 += (commands[i, k + 1] + d) * spread[j, k + 1]
        r2 += (commands[i, k + 2] + d) * spread[j, k + 2]
        r3 += (commands[i, k + 3] + d) * spread[j, k + 3]
        r4 += (commands[i, k + 4] + d) * spread[j, k + 4]
        r5 += (commands[i, k + 5] + d) * spread[j, k + 5]
        r6 += (commands[i, k + 6] + d) * spread[j, k + 6]
        r7 += (commands[i, k + 7] + d) * spread[j, k + 7]
        k += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while k < start + n:
        s += (commands[i, k] + d) * spread[j, k]
        k += 1
    return s


@njit(cache=True, inline="always", _nrt=False)
def _delay_line_sum(commands, i, d, spread, j, n, frames, values):
    """sum_k (commands[i, k] + d) * spread[j, k] over the first ``n`` commands, in numpy's pairwise order.

    numpy adds fewer than 8 terms left to right, up to 128 in 8 interleaved
    partial sums combined as a tree, and more as the sum of two halves (its
    ``pairwise_sum``); the halves are walked here with an explicit stack
    (``frames`` (depth, 3) int64, ``values`` (depth,) float64), so that
    :meth:`PredictorLQR.current`'s array code and this loop agree bit for bit.
    """
    top, count = 0, 0
    frames[0, 0], frames[0, 1], frames[0, 2] = 0, n, 0
    while top >= 0:
        start, size, visits = frames[top, 0], frames[top, 1], frames[top, 2]
        if size <= 128:
            values[count] = _delay_line_block(commands, i, d, spread, j, start, size)
            count += 1
            top -= 1
            continue
        half = size // 2
        half -= half % 8
        frames[top, 2] = visits + 1
        if visits == 0:
            top += 1
            frames[top, 0], frames[top, 1], frames[top, 2] = start, half, 0
        elif visits == 1:
            top += 1
            frames[top, 0], frames[top, 1], frames[top, 2] = start + half, size - half, 0
        else:
            count -= 1
            values[count - 1] = values[count - 1] + values[count]
            top -= 1
    return values[0]


@njit(cache=True, inline="always", _nrt=False)
def _lqr_actions(
    obs, ri, yi, limit, period, horizon, extrapolate, friction, stiffness, damping, input_gain, friction_current,
    gain, c, observer_gain, phi_n, spread, a, b, prior, estimate, commands, reference, started, frames, values, action,
):  # fmt: skip
    """:meth:`PredictorLQR.current`, the clip and :meth:`PredictorLQR.applied` for every row, in the same order.

    ``frames`` (64, 3) int64 and ``values`` (64,) are the delay-line sum's scratch (enough halving for any
    delay line that fits in memory). Inlined into :func:`_compile_hold`'s kernel; it allocates nothing.
    """
    nz = c.shape[0]
    lag = commands.shape[1] - 1
    for i in range(obs.shape[0]):
        measure_row(prior, estimate, c, observer_gain, i, np.float64(obs[i, yi]))
        d = estimate[i, nz - 1]
        p0 = estimate[i, 0] * phi_n[0, 0] + estimate[i, 1] * phi_n[0, 1]
        p1 = estimate[i, 0] * phi_n[1, 0] + estimate[i, 1] * phi_n[1, 1]
        if lag > 0:
            p0 = p0 + _delay_line_sum(commands, i, d, spread, 0, lag, frames, values)
            p1 = p1 + _delay_line_sum(commands, i, d, spread, 1, lag, frames, values)
        else:
            p0, p1 = p0 + 0.0, p1 + 0.0
        action[i] = act_row(
            i, np.float64(obs[i, ri]), p0, p1, horizon, lag, limit, period, extrapolate, friction, stiffness, damping,
            input_gain, friction_current, gain, a, b, prior, estimate, commands, reference, started,
        )  # fmt: skip


@njit(cache=True, inline="always", _nrt=False)
def measure_row(prior, estimate, c, observer_gain, i, y):
    """Step 1 for row ``i`` (:meth:`PredictorLQR._measure`): the observer's update with the measured angle ``y``."""
    innovation = prior[i, 0] * c[0]
    for m in range(1, c.shape[0]):
        innovation += prior[i, m] * c[m]
    innovation = y - innovation
    for m in range(c.shape[0]):
        estimate[i, m] = prior[i, m] + innovation * observer_gain[m]


@njit(cache=True, inline="always", _nrt=False)
def act_row(
    i, r, p0, p1, horizon, lag, limit, period, extrapolate, friction, stiffness, damping, input_gain,
    friction_current, gain, a, b, prior, estimate, commands, reference, started,
):  # fmt: skip
    """Step 3 and :meth:`PredictorLQR.applied` for row ``i``; returns its action (the clipped command / limit).

    From the reference ``r`` now and the predicted state ``(p0, p1)``: the
    reference's rate, the law aiming ``horizon`` (s) ahead, the clip; then the
    command line shifted and the observer's time update with the command
    ``lag`` periods old.
    """
    nz = estimate.shape[1]
    previous = reference[i, 0] if started[i, 0] > 0 else r
    rate = (r - previous) / period if extrapolate else 0.0
    reference[i, 0], started[i, 0] = r, 1.0
    target = r + horizon * rate
    feedforward = (stiffness * target + damping * rate) / input_gain
    if friction:
        feedforward = feedforward + friction_current * np.sign(rate)
    u = feedforward - estimate[i, nz - 1] - ((p0 - target) * gain[0] + (p1 - rate) * gain[1])
    applied = min(max(u, -limit), limit)
    for k in range(commands.shape[1] - 1, 0, -1):
        commands[i, k] = commands[i, k - 1]
    commands[i, 0] = applied
    for j in range(nz):
        s = estimate[i, 0] * a[j, 0]
        for m in range(1, nz):
            s += estimate[i, m] * a[j, m]
        prior[i, j] = s + commands[i, lag] * b[j]
    return applied / limit


def _compile_hold(fingerprint: int):
    """The LQR's whole hold in one compiled call (:attr:`sbw_gym.feedback.CompiledLoop.hold`).

    It calls the simulator's compiled step (:func:`sbw_gym.kernels.held_step`, a
    module global: a compiled function in its closure would keep it out of
    numba's cache), whose machine code numba links into it; so it closes over
    ``fingerprint`` (:func:`sbw_gym.kernels.held_step_fingerprint`), which
    numba keys its cache on: an edit of the simulator recompiles it.
    """

    @njit(cache=True, _nrt=False)
    def hold(fa, ia, hist, obs, repeats, max_angle, episode_steps, rewards, offsets, add, sent, trace, action,
             arguments):  # fmt: skip
        """Each step what ``Simulator.step_compiled`` does: the LQR on the observations, offsets, the simulator's step.

        The LQR reads the observations in place (each as float64), not a copy.
        """
        if fingerprint < 0:
            return 0
        actions = views(fa, ia)[2]
        (
            ri,
            yi,
            limit,
            period,
            horizon,
            extrapolate,
            friction,
            stiffness,
            damping,
            input_gain,
            friction_current,
            gain,
            c,
            observer_gain,
            phi_n,
            spread,
            a,
            b,
            prior,
            estimate,
            commands,
            reference,
            started,
            frames,
            values,
        ) = arguments  # fmt: skip  (an inlined call takes no *arguments)
        for step in range(repeats):
            _lqr_actions(
                obs, ri, yi, limit, period, horizon, extrapolate, friction, stiffness, damping, input_gain,
                friction_current, gain, c, observer_gain, phi_n, spread, a, b, prior, estimate, commands, reference,
                started, frames, values, action,
            )  # fmt: skip
            for i in range(action.shape[0]):
                actions[i] = min(max(action[i] + offsets[i], -1.0), 1.0) if add else action[i]
                sent[step, i] = actions[i]
            if held_step(fa, ia, hist, obs, max_angle, episode_steps, rewards, trace, step):
                return step + 1
        return repeats

    return hold


_lqr_hold = _compile_hold(held_step_fingerprint())


class PredictorLQR(Controller):
    """Discrete LQR on the delay-compensated (predicted) state with a disturbance observer.

    Parameters
    ----------
    q_angle
        State weight on the angle error (A^2/rad^2).
    q_rate
        State weight on the angle-rate error (A^2 s^2/rad^2).
    process_noise
        Kalman design: std of the disturbance's random walk per step (A).
    measurement_noise
        Kalman design: std of the angle sensor's white noise (rad); None
        (default) takes the nominal ``params.sensor_noise_std``, or 1e-4 rad
        for an exact sensor (a small value that keeps the filter well posed).
    extrapolate
        Aim at the reference extrapolated over the delay (default True).
    friction_compensation
        Add the nominal Coulomb friction current in the direction the
        reference moves (default True); the observer handles the rest.
    params, delay, transport_delay, control_period, max_current, layout
        Design inputs (see :class:`baselines.imc.IMC2DOF`); the prediction
        covers the transport delay (``design.transport_steps``).
    """

    fields = ("reference", "angle")

    def __init__(
        self,
        q_angle: float = 1e6,
        q_rate: float = 1e2,
        process_noise: float = 0.1,
        measurement_noise: float | None = None,
        extrapolate: bool = True,
        friction_compensation: bool = True,
        *,
        params: str | SteerByWireParams = "sim",
        delay: float | None = None,
        transport_delay: float | None = None,
        control_period: float = DEFAULT_CONTROL_PERIOD,
        max_current: float = DEFAULT_MAX_CURRENT,
        layout: ObservationLayout | None = None,
    ) -> None:
        design = make_design(params, delay, control_period, max_current, layout, transport_delay=transport_delay)
        self.q_angle, self.q_rate = positive("q_angle", q_angle), non_negative("q_rate", q_rate)
        self.process_noise = positive("process_noise", process_noise)
        if measurement_noise is None:
            measurement_noise = design.params.sensor_noise_std or EXACT_SENSOR_NOISE
        self.measurement_noise = positive("measurement_noise", measurement_noise)
        self.extrapolate = bool(extrapolate)
        self.friction_compensation = bool(friction_compensation)
        T = design.control_period
        p = design.params
        # Every matrix of the design is rounded to float32 (baselines.state_space.float32_rounded): the same on
        # every CPU, where BLAS and LAPACK would leave last bits that the closed loop grows into the scores.
        plant = ct.sample_system(plant_state_space(p), T, method="zoh")
        phi, gamma = float32_rounded(plant.A), float32_rounded(np.asarray(plant.B)[:, 0])
        self._phi, self._gamma = phi, gamma
        gain, _, _ = ct.dlqr(phi, gamma[:, None], np.diag([self.q_angle, self.q_rate]), np.array([[1.0]]))
        self.gain = float32_rounded(np.asarray(gain)[0])
        self._a, self._b, self._c, self.observer_gain = (
            float32_rounded(m)
            for m in _observer(phi, gamma, design.sensor_filter_gain, self.process_noise, self.measurement_noise)
        )
        # The observer models the sensor filter (if any): the prediction covers the transport delay alone.
        self._lag = N = design.transport_steps
        powers = [np.eye(2)]
        for _ in range(N):
            powers.append(phi @ powers[-1])
        self._phi_n = float32_rounded(powers[N])
        self._spread = float32_rounded(
            np.stack([powers[i] @ gamma for i in range(N)], axis=1) if N else np.zeros((2, 0))
        )
        self._horizon = (N + 1) * T
        super().__init__(
            design,
            {
                "prior": np.zeros(len(self._c)),  # predicted (delta, delta', [y], d) at t_k before measuring y_k
                "estimate": np.zeros(len(self._c)),
                "commands": np.zeros(N + 1),  # u_{k-1}, ..., u_{k-1-N} (A); after applied(): u_k, ..., u_{k-N}
                "reference": np.zeros(1),
                "started": np.zeros(1),
            },
        )

    def current(self, fields, state):
        x, d = self._measure(fields["angle"], state)
        N = self._lag
        p = row_products(x, self._phi_n) + row_products(state["commands"][:, :N] + d[:, None], self._spread)
        r = fields["reference"]
        rate = self._reference_rate(r, state)
        return self._law(p, d, r + self._horizon * rate, rate)

    def _measure(self, y: np.ndarray, state: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Step 1: the observer's measurement update; the estimated state x (N, 2) and disturbance d (N,)."""
        prior = state["prior"]
        estimate = prior + np.outer(y - (prior * self._c).sum(axis=-1), self.observer_gain)
        state["estimate"][:] = estimate
        return estimate[:, :2], estimate[:, -1]

    def _reference_rate(self, r: np.ndarray, state: dict[str, np.ndarray]) -> np.ndarray:
        """The reference's rate over the last period (0 at an episode's start, or without extrapolation)."""
        previous = np.where(state["started"][:, 0] > 0, state["reference"][:, 0], r)
        rate = (r - previous) / self.control_period if self.extrapolate else np.zeros_like(r)
        state["reference"][:, 0], state["started"][:, 0] = r, 1.0
        return rate

    def _law(self, p: np.ndarray, d: np.ndarray, target: np.ndarray, rate: np.ndarray) -> np.ndarray:
        """Step 3: u = u_ff(r*) - d - K (p - x*(r*)) for the predicted state ``p`` and the target ``target``."""
        params = self.design.params
        feedforward = (params.stiffness * target + params.damping * rate) / params.input_gain
        if self.friction_compensation:
            # The datasheet Coulomb friction, pushed along the reference's motion.
            feedforward = feedforward + params.friction_current * np.sign(rate)
        error = p - np.stack([target, rate], axis=1)
        return feedforward - d - (error * self.gain).sum(axis=-1)

    def compiled_kernel(self):
        """:meth:`current` and :meth:`applied` compiled (the fast-path hook), and the whole hold in one call."""
        if len(self._c) >= 8:  # the observer's sums in plain order are numpy's only below 8 terms
            return None
        layout, state, params = self.design.layout, self._state, self.design.params
        return _lqr_actions, (
            layout.index("reference"), layout.index("angle"), self.max_current, self.control_period,
            self._horizon, self.extrapolate, self.friction_compensation, params.stiffness, params.damping,
            params.input_gain, params.friction_current, self.gain, self._c, self.observer_gain, self._phi_n,
            self._spread, self._a, self._b, state["prior"], state["estimate"], state["commands"],
            state["reference"], state["started"], np.empty((64, 3), dtype=np.int64), np.empty(64),
        ), _lqr_hold  # fmt: skip

    def applied(self, current, state):
        commands = state["commands"]
        commands[:, 1:] = commands[:, :-1]
        commands[:, 0] = current
        state["prior"][:] = row_products(state["estimate"], self._a) + np.outer(self._delayed(commands, state), self._b)

    def _delayed(self, commands: np.ndarray, state: dict[str, np.ndarray]) -> np.ndarray:
        """The command (A) the observer's model applies now: the one ``N`` periods old, shape (N_envs,)."""
        return commands[:, self._lag]

    def __repr__(self) -> str:
        return f"PredictorLQR(q_angle={self.q_angle:g}, q_rate={self.q_rate:g}, delay={self.design.delay:g})"
