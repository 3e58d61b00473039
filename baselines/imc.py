"""Two-degree-of-freedom internal model control (the paper's Fig. 2).

::

    u = Q_r r - Q_d (y - yhat),    yhat = G_i_hat(s) G_d_hat(s) u

For the paper's own controller (IMC_d) and for the Pade and Taylor variants
the internal model is the nominal G_i(s) (eq. 8) followed by the exact design
delay, G_d_hat = e^{-tau_hat s}: a buffer of the controller's own past
commands (after clipping at the current limit, so the model sees exactly what
reached the plant; this is also the standard IMC anti-windup). The filters
use a rational approximation of the delay (Table 3):

    Q_r = M_-^{-1} F_r,  F_r = 1/(lambda_r s + 1)^n     (21)-(22)
    Q_d = M_-^{-1} F_d,  F_d = 1/(lambda_d s + 1)^m     (24)-(25)

with M_- the minimum-phase part of G_i(s) * approx(s). With a matched linear
model the closed loop is y = M Q_r r + (1 - M Q_d) D (eq. 15), for the
all-pole approximation y = (tau s + 1) e^{-tau s} / (lambda_r s + 1)^n r.

The paper's IMC_nd (``approximation="none"``)
----------------------------------------------
Section 4.1 compares IMC_d with "the 2DOF IMC whose nominal model does not
contain the delay element" (名义模型不含延迟环节的 2DOF IMC), and says of it:
"its tracking controller, compared with eq. (21), lacks the delay term
tau s + 1; likewise its disturbance-rejection controller, compared with
eq. (24), also lacks the delay term tau s + 1; the filter orders are
m = 2, n = 2, which make the controllers' relative degree zero; the optimal
filter parameters are lambda_r = 0.0005, lambda_d = 0.5". The nominal model
of Fig. 2 is G_i_hat G_d_hat, so without the delay element the internal model
is G_i alone: yhat = G_i u, the current command with no delay, and the
filters are designed on M_- = G_i. The paper's explanation of IMC_nd's
result (after Fig. 3) rests on exactly that mismatch: "in addition, the 2DOF
IMC whose nominal model does not contain the delay shows a large
steady-state error over 2-5 s, about -0.0070 rad; this is because the
nominal model does not take the delay element into account and does not
match the actual model, which causes a large error".

So ``IMC2DOF("none")`` has a delay-free internal model
(``model_delay=False`` is its default). On the linear plant the loop is then
y = e^{-tau s} F_r r / (1 - F_d (1 - e^{-tau s})), offset-free (F_d(0) = 1),
with the model error y - yhat = G_i (e^{-tau s} - 1) u fed back through Q_d
whenever u changes (tests/baselines/test_imc.py holds the discrete loop to
python-control's interconnection). Its error after the paper ramp, beside the
paper's -0.0070 rad, is measured by ``sbw-reproduce``
(results/reproduction/REPORT.md). ``IMC2DOF("none", model_delay=True)`` is a
different controller, not the paper's: delay-free filters around the exact
delayed internal model (registered as ``imc-nodelay-filters``).

Discretization
--------------
Q_r and Q_d are designed in continuous time and discretized
once at the control period with Tustin's bilinear transform
(``method="tustin"``): it maps the stable continuous poles into the unit disc
and keeps the DC gain, and it treats the filter input as varying linearly
between samples, as the sampled reference and model error do. The
zero-order hold is wrong for these biproper, plant-inverting filters: it
assumes a staircase input, whose steps the filters' high-frequency gain
(up to 6e5 A/rad for lambda = 0.5 ms) turns into large current spikes
(measured on the matched linear plant: 0.15 rad closed-loop discrepancy
for all-pole, divergence for Taylor). With Tustin the closed loop matches
the continuous design delayed by half a sample (the hold's lag) to 3e-5 rad
on the paper ramp for every approximation; the first-order hold gives
0.2-1.5 mrad (see tests/baselines/test_imc.py).
The internal model G_i is discretized with the zero-order hold, which is
exact: the env holds each command over the control period.

The three discrete systems run as one linear law (:class:`sbw_gym.feedback.LinearFeedback`,
state (x_r, x_d, x_m), the model fed the own command a delay back, or the
current command for a delay-free model), stepped by
compiled code; :meth:`IMC2DOF.feedback_loop` hands the law and its state to the
env, which runs it through a residual agent's whole hold.
"""

from __future__ import annotations

import control as ct
import numpy as np

from baselines.delay_approximations import APPROXIMATIONS, delay_approximation, minimum_phase_part
from baselines.policy import Controller, DesignInputs, make_design, positive
from baselines.state_space import DiscreteFilter
from sbw_gym import feedback
from sbw_gym.config import DEFAULT_CONTROL_PERIOD, DEFAULT_MAX_CURRENT
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams

__all__ = ["DISCRETIZATION", "IMC2DOF", "imc_filters", "model_delay_default", "plant_model"]

#: How Q_r and Q_d are discretized (see the module docstring).
DISCRETIZATION = "tustin"


def model_delay_default(approximation: str) -> bool:
    """Whether the paper's controller with this approximation delays its internal model (all but ``"none"``)."""
    return approximation != "none"


def plant_model(params: SteerByWireParams) -> ct.TransferFunction:
    """G_i(s) = K0*Keq / (Mr s^2 + Br s + K0*rho_f/Ls), eq. 8 (current in A to angle in rad)."""
    num, den = params.transfer_function_coefficients()
    return ct.tf(num, den)


def _tf_coefficients(system: ct.TransferFunction) -> tuple[np.ndarray, np.ndarray]:
    return (
        np.atleast_1d(np.squeeze(system.num[0][0])).astype(float),
        np.atleast_1d(np.squeeze(system.den[0][0])).astype(float),
    )


def _relative_degree(system: ct.TransferFunction) -> int:
    num, den = _tf_coefficients(system)
    return len(np.trim_zeros(den, "f")) - len(np.trim_zeros(num, "f"))


def imc_filters(
    params: SteerByWireParams,
    delay: float,
    approximation: str,
    lambda_r: float,
    lambda_d: float,
    n: int | None = None,
    m: int | None = None,
) -> tuple[ct.TransferFunction, ct.TransferFunction]:
    """The continuous filters (Q_r, Q_d) of eqs. 21-25 for the given approximation.

    ``n`` and ``m`` default to the relative degree of M_-, the smallest orders
    that make Q_r and Q_d proper (3 for all-pole and Pade, 2 for Taylor and
    none, as in Table 4).

    >>> q_r, q_d = imc_filters(SteerByWireParams(), 0.09, "all-pole", 0.0055, 0.4)
    >>> [round(float(q(0).real), 4) for q in (q_r, q_d)]  # 1 / G_i(0) = K0*rho_f/Ls / (K0*Keq)
    [80.7494, 80.7494]
    """
    if approximation not in APPROXIMATIONS:
        raise ValueError(f"approximation must be one of {sorted(APPROXIMATIONS)}, got {approximation!r}")
    lambda_r = positive("lambda_r", lambda_r)
    lambda_d = positive("lambda_d", lambda_d)
    minimum_phase = plant_model(params) * minimum_phase_part(delay_approximation(approximation, delay))
    degree = _relative_degree(minimum_phase)
    orders = {}
    for name, value in (("n", n), ("m", m)):
        if value is None:
            value = degree
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < degree:
            raise ValueError(
                f"{name} must be an integer >= {degree} (the relative degree of M_- for "
                f"approximation {approximation!r}, so that Q is proper), got {value!r}"
            )
        orders[name] = int(value)
    num, den = _tf_coefficients(minimum_phase)
    filters = []
    for lam, order in ((lambda_r, orders["n"]), (lambda_d, orders["m"])):
        filt_den = np.array([1.0])
        for _ in range(order):
            filt_den = np.polymul(filt_den, [lam, 1.0])
        filters.append(ct.tf(den, np.polymul(num, filt_den)))
    return filters[0], filters[1]


def _law(
    q_r: DiscreteFilter, q_d: DiscreteFilter, model: DiscreteFilter, design: DesignInputs, lag: int
) -> feedback.LinearFeedback:
    """The controller as one linear law, its state z = (x_r, x_d, x_m) those of Q_r, Q_d and the model.

    ::

        u = C_r x_r + D_r r - (C_d x_d + D_d (y - C_m x_m))
        x_r+ = A_r x_r + B_r r,  x_d+ = A_d x_d + B_d (y - C_m x_m),  x_m+ = A_m x_m + B_m u_{k-lag}

    (the internal model's output yhat = C_m x_m: it is strictly proper, its
    state holding the commands up to u_{k-1-lag}). ``lag`` is the internal
    model's delay in control periods: the design delay's, or 0 for a
    delay-free model.
    """
    nr, nd, nm = q_r.order, q_d.order, model.order
    rows_r, rows_d, rows_m = slice(0, nr), slice(nr, nr + nd), slice(nr + nd, nr + nd + nm)
    A = np.zeros((nr + nd + nm, nr + nd + nm))
    A[rows_r, rows_r] = q_r.A
    A[rows_d, rows_d] = q_d.A
    A[rows_d, rows_m] = -np.outer(q_d.B, model.C)
    A[rows_m, rows_m] = model.A
    B = np.zeros((nr + nd + nm, 3))
    B[rows_r, 0] = q_r.B
    B[rows_d, 1] = q_d.B
    B[rows_m, 2] = model.B
    C = np.concatenate([q_r.C, -q_d.C, q_d.D * model.C])
    layout = design.layout
    return feedback.LinearFeedback(
        A, B, C, np.array([q_r.D, -q_d.D]), lag, design.max_current,
        reference_index=layout["reference"].start, angle_index=layout["angle"].start,
    )  # fmt: skip


class IMC2DOF(Controller):
    """The paper's 2DOF IMC with a chosen delay approximation (Fig. 2, Table 3).

    Parameters
    ----------
    approximation
        ``"all-pole"`` (the paper's IMC_d), ``"pade"``, ``"taylor"`` or
        ``"none"`` (the paper's IMC_nd: neither the filters nor the internal
        model contain the delay).
    lambda_r, lambda_d
        Time constants (s, > 0) of the tracking and disturbance filters F_r, F_d.
    n, m
        Their orders; default the smallest making Q_r, Q_d proper.
    params, delay, control_period, max_current, layout
        Design inputs: nominal parameters, design delay tau_hat (s, >= 0: the
        whole identified input-to-measurement delay, a sensor filter counted
        as a delay of its time constant; the internal model's buffer holds
        ``delay / control_period`` commands, to the nearest), sample time (s),
        current limit (A), observation layout (default: the env's default
        layout for that delay). Use :meth:`from_env` to take them from an
        env's nominal model.
    transport_delay
        Instead of ``delay``, the transport delay alone (s); the design delay
        is then it plus the sensor lag of ``params`` (see
        :func:`baselines.policy.design_inputs`).
    discretization
        ``ct.sample_system`` method for Q_r and Q_d (default ``"tustin"``).
    model_delay
        Whether the internal model delays the commands by the design delay
        (True or False). Default (None): True for every approximation but
        ``"none"``, False for it, as the paper defines its controllers.

    Examples
    --------
    >>> imc = IMC2DOF("all-pole", lambda_r=0.0055, lambda_d=0.4)
    >>> imc.predict(np.zeros(imc.design.layout.size))[0]
    array([0.])
    """

    fields = ("reference", "angle")

    def __init__(
        self,
        approximation: str = "all-pole",
        lambda_r: float = 0.0055,
        lambda_d: float = 0.4,
        n: int | None = None,
        m: int | None = None,
        *,
        params: str | SteerByWireParams = "sim",
        delay: float | None = None,
        transport_delay: float | None = None,
        control_period: float = DEFAULT_CONTROL_PERIOD,
        max_current: float = DEFAULT_MAX_CURRENT,
        layout: ObservationLayout | None = None,
        discretization: str = DISCRETIZATION,
        model_delay: bool | None = None,
    ) -> None:
        design = make_design(params, delay, control_period, max_current, layout, transport_delay=transport_delay)
        if model_delay is None:
            model_delay = model_delay_default(approximation)
        if not isinstance(model_delay, bool):
            raise ValueError(f"model_delay must be True, False or None, got {model_delay!r}")
        self.approximation = approximation
        self.model_delay = model_delay
        self.q_r, self.q_d = imc_filters(design.params, design.delay, approximation, lambda_r, lambda_d, n, m)
        self.lambda_r, self.lambda_d = float(lambda_r), float(lambda_d)
        self.discretization = discretization
        T = design.control_period
        q_r = DiscreteFilter.from_system(ct.sample_system(self.q_r, T, method=discretization))
        q_d = DiscreteFilter.from_system(ct.sample_system(self.q_d, T, method=discretization))
        model = DiscreteFilter.from_system(ct.sample_system(plant_model(design.params), T, method="zoh"))
        self.feedback_law = _law(q_r, q_d, model, design, design.delay_steps if model_delay else 0)
        self._loop: feedback.FeedbackLoop | None = None
        super().__init__(design, {**self.feedback_law.initial_state(), "inputs": np.zeros(2)})

    def current(self, fields, state):
        r, y = fields["reference"], fields["angle"]
        state["inputs"][:, 0] = r
        state["inputs"][:, 1] = y
        return feedback.command(self.feedback_law, state["z"], r, y)

    def applied(self, current, state):
        inputs = state["inputs"]
        feedback.advance(self.feedback_law, state["z"], state["commands"], inputs[:, 0], inputs[:, 1], current)

    def feedback_loop(self, num_envs: int, episode_start: np.ndarray) -> feedback.FeedbackLoop:
        """The law with its state for ``num_envs`` rows (those of ``episode_start`` reset), for the env to step.

        The env's ``step_held(..., feedback=loop)`` then moves this controller's
        own state on, as :meth:`predict` at every step would.
        """
        self._prepare(num_envs, episode_start)
        z, commands = self._state["z"], self._state["commands"]
        if self._loop is None or self._loop.z is not z:  # built once per batch of state arrays
            self._loop = feedback.FeedbackLoop(self.feedback_law, z, commands)
        return self._loop

    def __repr__(self) -> str:
        unusual = model_delay_default(self.approximation) != self.model_delay
        return (
            f"IMC2DOF({self.approximation!r}, lambda_r={self.lambda_r:g}, lambda_d={self.lambda_d:g}, "
            f"delay={self.design.delay:g}" + (f", model_delay={self.model_delay})" if unusual else ")")
        )
