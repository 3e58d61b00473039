"""A Smith predictor around the paper's PID.

::

    e' = r - y - (G_i_hat u - G_i_hat e^{-tau_hat s} u)

The PID acts on the error of the predicted, delay-free output: with a
matched model the loop it sees is G_i(s) without the delay, so it can be
tuned for the delay-free plant, and the delay only shifts the response. The
delay-free model output is the zero-order-hold discretization of G_i (exact
for held commands); its delayed copy is the same output tau_hat/T (to the
nearest) samples earlier, kept in a buffer. The model is driven by the clipped
commands, so the prediction stays exact when the PID saturates.

With a filtered sensor (the bench: ``params.sensor_filter_time_constant``
T_f > 0) the model of the measurement is the delayed model output passed
through the same sampled first-order low-pass the sensor applies,
y_k = y_{k-1} + g (x_k - y_{k-1}), g = 1 - exp(-T/T_f), and the buffer holds
only the transport delay tau_t (the design inputs' ``transport_steps``; the
identified delay tau_hat = tau_t + T_f counts the filter as a delay T_f;
without a filter the two are the same). The PID then acts on the predicted
error of the true, unfiltered angle::

    e' = r - y - (G_i_hat u - F_hat e^{-tau_t s} G_i_hat u)
"""

from __future__ import annotations

import control as ct
import numpy as np
from numba import njit

from baselines.imc import plant_model
from baselines.pid import COMPILED_MAX_ORDER, PID, filter_advance, filter_output, pid_current
from baselines.policy import make_design
from baselines.state_space import DiscreteFilter
from sbw_gym.config import DEFAULT_CONTROL_PERIOD, DEFAULT_MAX_CURRENT
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams

__all__ = ["SmithPID"]


@njit(cache=True)
def _smith_actions(
    obs, ri, yi, P, limit, anti_windup, iA, iB, iC, iD, xi, dA, dB, dC, dD, xd,
    mA, mB, mC, mD, xm, outputs, measured, gain, action,
):  # fmt: skip
    """:meth:`SmithPID.error`, the PID and :meth:`SmithPID.applied` for every row, as the array code computes them."""
    lag = outputs.shape[1] - 1
    scratch = np.empty(max(iA.shape[0], dA.shape[0], mA.shape[0], 1))
    for i in range(obs.shape[0]):
        for j in range(lag, 0, -1):
            outputs[i, j] = outputs[i, j - 1]
        outputs[i, 0] = filter_output(mC, mD, xm, i, 0.0)
        if gain > 0:
            measured[i, 0] += gain * (outputs[i, lag] - measured[i, 0])
        else:
            measured[i, 0] = outputs[i, lag]
        e = obs[i, ri] - obs[i, yi] - (outputs[i, 0] - measured[i, 0])
        u = pid_current(P, limit, anti_windup, iA, iB, iC, iD, xi, dA, dB, dC, dD, xd, i, e, scratch)
        applied = min(max(u, -limit), limit)
        filter_advance(mA, mB, xm, i, applied, scratch)
        action[i] = applied / limit


class SmithPID(PID):
    """PID (:class:`baselines.pid.PID`) acting on the Smith-predicted error.

    Parameters are those of :class:`~baselines.pid.PID`; the design delay
    (``delay`` or ``transport_delay``) and the nominal ``params`` set the
    predictor's model.
    """

    def __init__(
        self,
        P: float = 42.48,
        I: float = 507.4,  # noqa: E741 (the Simulink PID block's gain names)
        D: float = 0.0,
        N: float = 100.0,
        *,
        params: str | SteerByWireParams = "sim",
        delay: float | None = None,
        transport_delay: float | None = None,
        control_period: float = DEFAULT_CONTROL_PERIOD,
        max_current: float = DEFAULT_MAX_CURRENT,
        layout: ObservationLayout | None = None,
        anti_windup: bool = True,
    ) -> None:
        design = make_design(params, delay, control_period, max_current, layout, transport_delay=transport_delay)
        self._model = DiscreteFilter.from_system(
            ct.sample_system(plant_model(design.params), design.control_period, method="zoh")
        )
        self._filter_gain = design.sensor_filter_gain
        # The model of the measurement includes the sensor filter (if any): the buffer holds the transport delay.
        self._lag = design.transport_steps
        super().__init__(
            P,
            I,
            D,
            N,
            params=design.params,
            transport_delay=design.transport_delay,
            control_period=design.control_period,
            max_current=design.max_current,
            layout=design.layout,
            anti_windup=anti_windup,
        )

    def initial_state(self) -> dict[str, np.ndarray]:
        """The PID's state, the model's state, the buffer of model outputs and the modelled measurement (rad)."""
        return {
            **super().initial_state(),
            "model": self._model.initial_state(),
            "outputs": np.zeros(self._lag + 1),
            "measured": np.zeros(1),
        }

    def error(self, fields, state) -> np.ndarray:
        outputs = state["outputs"]
        outputs[:, 1:] = outputs[:, :-1]
        outputs[:, 0] = self._model.output(state["model"], np.zeros(len(fields["angle"])))
        # outputs[:, 0] is the delay-free prediction of delta(t_k), outputs[:, lag] the delayed model of it;
        # through the sensor filter (if any) that is the model of the measurement y(t_k).
        measured = state["measured"][:, 0]
        if self._filter_gain > 0:
            measured += self._filter_gain * (outputs[:, self._lag] - measured)
        else:
            measured[:] = outputs[:, self._lag]
        return fields["reference"] - fields["angle"] - (outputs[:, 0] - measured)

    def applied(self, current, state):
        self._model.advance(state["model"], current)

    def compiled_kernel(self):
        """:meth:`error`, the PID and :meth:`applied` in a compiled loop (the Controller's fast-path hook)."""
        if not self._compilable() or self._model.order > COMPILED_MAX_ORDER:
            return None
        layout, model, state = self.design.layout, self._model, self._state
        arguments = (layout.index("reference"), layout.index("angle"), self.P, self.max_current, self.anti_windup)
        model_arguments = (model.A, model.B, model.C, model.D, state["model"], state["outputs"], state["measured"])
        return _smith_actions, arguments + self._filters() + model_arguments + (self._filter_gain,)
