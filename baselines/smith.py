"""A Smith predictor around the paper's PID.

::

    e' = r - y - (G_i_hat u - G_i_hat e^{-tau_hat s} u)

The PID acts on the error of the predicted, delay-free output: with a
matched model the loop it sees is G_i(s) without the delay, so it can be
tuned for the delay-free plant, and the delay only shifts the response. The
delay-free model output is the zero-order-hold discretization of G_i (exact
for held commands); its delayed copy is the same output ``round(tau_hat/T)``
samples earlier, kept in a buffer. The model is driven by the clipped
commands, so the prediction stays exact when the PID saturates.
"""

from __future__ import annotations

import control as ct
import numpy as np

from baselines.imc import plant_model
from baselines.pid import PID
from baselines.policy import make_design
from baselines.state_space import DiscreteFilter
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams

__all__ = ["SmithPID"]


class SmithPID(PID):
    """PID (:class:`baselines.pid.PID`) acting on the Smith-predicted error.

    Parameters are those of :class:`~baselines.pid.PID`; the design delay
    ``delay`` and the nominal ``params`` set the predictor's model.
    """

    def __init__(
        self,
        P: float = 42.48,
        I: float = 507.4,
        D: float = 0.0,
        N: float = 100.0,
        *,
        params: str | SteerByWireParams = "sim",
        delay: float = 0.09,
        control_period: float = 1e-3,
        max_current: float = 60.0,
        layout: ObservationLayout | None = None,
        anti_windup: bool = True,
    ) -> None:
        design = make_design(params, delay, control_period, max_current, layout)
        self._model = DiscreteFilter.from_system(
            ct.sample_system(plant_model(design.params), design.control_period, method="zoh")
        )
        self._lag = design.delay_steps
        super().__init__(
            P,
            I,
            D,
            N,
            params=design.params,
            delay=design.delay,
            control_period=design.control_period,
            max_current=design.max_current,
            layout=design.layout,
            anti_windup=anti_windup,
        )

    def initial_state(self) -> dict[str, np.ndarray]:
        """The PID's state, the model's state and the buffer of model outputs (rad)."""
        return {**super().initial_state(), "model": self._model.initial_state(), "outputs": np.zeros(self._lag + 1)}

    def error(self, fields, state) -> np.ndarray:
        outputs = state["outputs"]
        outputs[:, 1:] = outputs[:, :-1]
        outputs[:, 0] = self._model.output(state["model"], np.zeros(len(fields["angle"])))
        # outputs[:, 0] is the delay-free prediction of y(t_k), outputs[:, lag] the delayed model of it.
        return fields["reference"] - fields["angle"] - (outputs[:, 0] - outputs[:, self._lag])

    def applied(self, current, state):
        self._model.advance(state["model"], current)
