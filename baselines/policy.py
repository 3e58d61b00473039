"""The policy interface every classical controller shares.

A :class:`Controller` is a Stable-Baselines3 ``PolicyPredictor``::

    action, state = controller.predict(observation, state=None, episode_start=None, deterministic=True)

on one observation (shape ``(obs_dim,)`` -> action ``(1,)``) or a batch from
the vector env (``(N, obs_dim)`` -> ``(N, 1)``). The controller keeps one row
of internal state per env (its filters, its buffer of past commands), sized to
the batch on the first call and whenever N changes, and resets a row wherever
``episode_start`` is true. The returned ``state`` is always None: the state is
the controller's own, as for any non-recurrent SB3 policy.

A subclass gives its per-env initial state (named arrays) to ``__init__`` and
overrides one design hook, :meth:`Controller.current`, which maps the
observation fields it reads (by name, through the env's
:class:`~sbw_gym.observation.ObservationLayout`) and its state to the
commanded motor current in A. The base class turns that into the action
(current / max_current, clipped to [-1, 1]) and calls
:meth:`Controller.applied` with the clipped current, so a controller that
models its own commands (IMC's internal model, the Smith predictor) sees
exactly what reached the plant.

A controller whose law is linear (:class:`sbw_gym.feedback.LinearFeedback`)
overrides a second hook, :meth:`Controller.feedback_loop`, handing the law
and its rows' state to the env; :meth:`Controller.hold` then lets
:func:`sbw_gym.evaluation.evaluate` run it inside the simulator's compiled
step for the whole episode (the hold protocol of :mod:`sbw_gym.evaluation`),
the same arithmetic as :meth:`Controller.predict` at every step. A third
hook, :meth:`Controller.compiled_kernel`, is the same law as
:meth:`Controller.current` in a compiled loop; :meth:`Controller.predict`
runs it, and by default :meth:`Controller.feedback_loop` hands it to the env
(a :class:`sbw_gym.feedback.CompiledLoop`), which calls it at every control
period of a hold: the whole episode with no Python per step. Controllers
with neither hook are stepped through :meth:`Controller.predict`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sbw_gym.config import (
    DEFAULT_CONTROL_PERIOD,
    DEFAULT_DELAY,
    DEFAULT_HISTORY_LENGTH,
    DEFAULT_MAX_CURRENT,
    delay_steps,
    history_steps,
    non_negative,
    positive,
)
from sbw_gym.evaluation import WHOLE_EPISODE, Hold
from sbw_gym.feedback import CompiledLoop, FeedbackLoop
from sbw_gym.nominal import NominalModel, nominal_model
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import SteerByWireParams, get_params

__all__ = ["DESIGN_KEYS", "Controller", "DesignInputs", "design_inputs", "make_design", "non_negative", "positive"]

#: The design inputs every controller takes as keyword arguments (``delay`` or ``transport_delay``, not both).
DESIGN_KEYS = ("params", "delay", "transport_delay", "control_period", "max_current", "layout")


@dataclass(frozen=True)
class DesignInputs:
    """Everything a controller is designed from: the plant's nominal model, as an engineer knows it.

    The delay comes in its two parts, the transport delay and the sensor's
    first-order lag, and one rule says which a controller uses: a controller
    that models the sensor filter itself (the Smith predictor, the LQR)
    predicts over the transport delay alone (:attr:`transport_steps`); one
    that does not (the IMC) designs with the whole identified delay
    (:attr:`delay`, :attr:`delay_steps`), the filter counted as a delay of
    its time constant. Without a filter the two are the same.

    Attributes
    ----------
    params
        Nominal plant parameters (the linear design model G_i(s), eq. 8).
    transport_delay
        Transport delay from a command to the plant (s).
    sensor_lag
        Time constant (s) of the nominal first-order sensor filter
        (``params.sensor_filter_time_constant``); 0 without a filter.
    control_period
        Sample time (s).
    max_current
        Current (A) commanded by the action +1.
    layout
        Where each observation field lies.
    """

    params: SteerByWireParams
    transport_delay: float
    sensor_lag: float
    control_period: float
    max_current: float
    layout: ObservationLayout

    def __post_init__(self) -> None:
        if not isinstance(self.params, SteerByWireParams):
            raise TypeError(f"params must be a SteerByWireParams, got {type(self.params).__name__}")
        if not isinstance(self.layout, ObservationLayout):
            raise TypeError(f"layout must be an ObservationLayout, got {type(self.layout).__name__}")
        non_negative("transport_delay", self.transport_delay)
        non_negative("sensor_lag", self.sensor_lag)
        positive("control_period", self.control_period)
        positive("max_current", self.max_current)

    @property
    def delay(self) -> float:
        """The identified input-to-measurement delay (s): ``transport_delay + sensor_lag``."""
        return self.transport_delay + self.sensor_lag

    @property
    def delay_steps(self) -> int:
        """:attr:`delay` in control periods (to the nearest): the lag of a design that does not model the filter."""
        return delay_steps(self.delay, self.control_period)

    @property
    def transport_steps(self) -> int:
        """:attr:`transport_delay` in control periods (to the nearest): the lag of a design that models the filter.

        Without a sensor filter this is :attr:`delay_steps`.
        """
        return delay_steps(self.transport_delay, self.control_period)

    @property
    def sensor_filter_gain(self) -> float:
        """The gain g of the sampled sensor filter y_k = y_{k-1} + g (delta_k - y_{k-1}); 0 without a filter.

        g = 1 - exp(-T / T_f), the first-order low-pass sampled at the control period.
        """
        tf = self.sensor_lag
        return 1.0 - math.exp(-self.control_period / tf) if tf > 0 else 0.0


def _transport(delay: float | None, transport_delay: float | None, sensor_lag: float) -> float | None:
    """The transport delay (s) that ``delay`` (the identified total) or ``transport_delay`` gives; None for neither.

    The total less the sensor lag, at least 0.
    """
    if transport_delay is not None:
        if delay is not None:
            raise ValueError(
                f"pass delay (the total) or transport_delay, not both; got delay={delay!r}, "
                f"transport_delay={transport_delay!r}"
            )
        return non_negative("transport_delay", transport_delay)
    if delay is not None:
        return max(non_negative("delay", delay) - sensor_lag, 0.0)
    return None


def design_inputs(
    env: object | None = None,
    *,
    params: str | SteerByWireParams | None = None,
    delay: float | None = None,
    transport_delay: float | None = None,
    control_period: float | None = None,
    max_current: float | None = None,
    layout: ObservationLayout | None = None,
) -> DesignInputs:
    """The design inputs from ``sbw_gym.nominal_model(env)``, each overridable; all explicit when ``env`` is None.

    The sensor lag is that of the design's params (the nominal model's unless
    ``params`` is given). The delay may be overridden in either of two ways:
    ``delay``, the total identified input-to-measurement delay, as the
    nominal model's :attr:`~sbw_gym.nominal.NominalModel.delay` (the transport
    delay is then ``delay - sensor_lag``, at least 0), or ``transport_delay``,
    the transport delay alone; not both. Given other ``params`` and neither,
    the identified total stays the nominal model's.
    """
    model: NominalModel | None = nominal_model(env) if env is not None else None
    if model is None:
        missing = [
            name
            for name, value in (
                ("params", params),
                ("delay (or transport_delay)", delay if transport_delay is None else transport_delay),
                ("control_period", control_period),
                ("max_current", max_current),
                ("layout", layout),
            )
            if value is None
        ]
        if missing:
            raise ValueError(f"without an env, pass {', '.join(missing)} explicitly")
    design_params = get_params(params) if params is not None else model.params
    sensor_lag = design_params.sensor_filter_time_constant if params is not None else model.sensor_lag
    transport = _transport(delay, transport_delay, sensor_lag)
    if transport is None:
        same_sensor = sensor_lag == model.sensor_lag
        transport = model.transport_delay if same_sensor else _transport(model.delay, None, sensor_lag)
    return DesignInputs(
        params=design_params,
        transport_delay=transport,
        sensor_lag=sensor_lag,
        control_period=float(control_period) if control_period is not None else model.control_period,
        max_current=float(max_current) if max_current is not None else model.max_current,
        layout=layout if layout is not None else model.layout,
    )


def make_design(
    params: str | SteerByWireParams = "sim",
    delay: float | None = None,
    control_period: float = DEFAULT_CONTROL_PERIOD,
    max_current: float = DEFAULT_MAX_CURRENT,
    layout: ObservationLayout | None = None,
    *,
    transport_delay: float | None = None,
) -> DesignInputs:
    """Design inputs from explicit values; the layout defaults to the env's default for that delay.

    ``delay`` is the total identified delay (default 0.09 s when neither is
    given) and ``transport_delay`` the transport delay alone, as in
    :func:`design_inputs`; the sensor lag is that of ``params``. The defaults
    are those of ``SteerByWire-v1`` (the paper's simulation at 90 ms).
    """
    resolved = get_params(params)
    sensor_lag = resolved.sensor_filter_time_constant
    if delay is None and transport_delay is None:
        delay = DEFAULT_DELAY
    transport = _transport(delay, transport_delay, sensor_lag)
    control_period = positive("control_period", control_period)
    if layout is None:
        layout = ObservationLayout(max(DEFAULT_HISTORY_LENGTH, history_steps(transport + sensor_lag, control_period)))
    return DesignInputs(resolved, transport, sensor_lag, control_period, positive("max_current", max_current), layout)


class Controller:
    """Base class: an SB3 ``PolicyPredictor`` with per-env state, reading fields by name.

    Parameters
    ----------
    design
        The design inputs (see :func:`design_inputs`).
    initial_state
        Name -> the initial value of that state array for one env (any shape);
        the controller holds a batch of each, one row per env.
    """

    #: The observation fields :meth:`current` receives.
    fields: Sequence[str] = ("reference", "angle")
    #: For messages and tables; the factories of :data:`baselines.POLICIES` set the policy's registered name.
    name: str = "controller"
    #: Step through :meth:`compiled_kernel` where the controller has one (False: always the array code).
    compiled: bool = True

    def __init__(self, design: DesignInputs, initial_state: Mapping[str, np.ndarray] | None = None) -> None:
        self.design = design
        for name in self.fields:
            if name not in design.layout:
                raise ValueError(f"{type(self).__name__} reads observation field {name!r}, absent from the layout")
        self._initial = {k: np.asarray(v, dtype=float) for k, v in (initial_state or {}).items()}
        self._state: dict[str, np.ndarray] = {}
        self._num_envs = 0
        self._kernel: tuple | None = None

    @property
    def max_current(self) -> float:
        """Current (A) that the action +1 commands."""
        return self.design.max_current

    @property
    def control_period(self) -> float:
        """Sample time (s)."""
        return self.design.control_period

    def reset(self) -> None:
        """Forget every env's state (the next call starts fresh episodes)."""
        self._state = {}
        self._num_envs = 0

    def _resize(self, num_envs: int) -> None:
        self._state = {k: np.tile(v, (num_envs,) + (1,) * v.ndim) for k, v in self._initial.items()}
        self._num_envs = num_envs
        self._kernel = None  # its arguments are the state arrays just replaced

    def _reset_rows(self, rows: np.ndarray) -> None:
        for name, value in self._state.items():
            value[rows] = self._initial[name]

    def _prepare(self, n: int, episode_start: np.ndarray | None) -> None:
        """State for a batch of ``n``: fresh when the batch size changes, else the rows of ``episode_start`` reset."""
        if n != self._num_envs:
            self._resize(n)
        elif episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.size == 1:
                starts = np.repeat(starts, n)
            if starts.shape != (n,):
                raise ValueError(f"episode_start must have shape ({n},), got {np.shape(episode_start)}")
            if starts.any():
                self._reset_rows(starts)

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """The action for one observation ``(obs_dim,)`` or a batch ``(N, obs_dim)``.

        ``state`` is ignored (the state is internal); rows where ``episode_start``
        is true restart from the initial state. ``deterministic`` is ignored:
        these controllers are deterministic.
        """
        obs = np.asarray(observation, dtype=float)
        size = self.design.layout.size
        if obs.ndim not in (1, 2) or obs.shape[-1] != size:
            raise ValueError(f"observation must have shape ({size},) or (N, {size}), got {obs.shape}")
        single = obs.ndim == 1
        batch = obs.reshape(1, size) if single else obs
        n = batch.shape[0]
        self._prepare(n, episode_start)
        kernel = self._compiled()
        if kernel:
            function, arguments = kernel[:2]
            action = np.empty(n)
            function(batch, *arguments, action)
            return (action.reshape(1) if single else action.reshape(n, 1)), None
        layout = self.design.layout
        fields = {name: batch[:, layout[name]] for name in self.fields}
        fields = {name: (v[:, 0] if v.shape[1] == 1 else v) for name, v in fields.items()}
        current = np.asarray(self.current(fields, self._state), dtype=float).reshape(n)
        limit = self.max_current
        applied = np.clip(current, -limit, limit)
        self.applied(applied, self._state)
        action = applied / limit
        return (action.reshape(1) if single else action.reshape(n, 1)), None

    def _compiled(self) -> tuple:
        """The compiled kernel for the current state arrays, ``()`` without one (or with ``compiled`` False)."""
        if not self.compiled:
            return ()
        if self._kernel is None:
            self._kernel = self.compiled_kernel() or ()
        return self._kernel

    def current(self, fields: Mapping[str, np.ndarray], state: dict[str, np.ndarray]) -> np.ndarray:
        """The design hook: commanded current (A), shape (N,), from the fields read and the state.

        ``fields[name]`` has shape (N,) for one-entry fields, (N, size) otherwise.
        Update ``state`` (arrays with one row per env) in place.
        """
        raise NotImplementedError

    def applied(self, current: np.ndarray, state: dict[str, np.ndarray]) -> None:
        """Called with the current actually commanded (clipped to +-max_current), to update ``state``."""

    def compiled_kernel(self) -> tuple | None:
        """The fast-path hook: ``(function, arguments)`` such that ``function(batch, *arguments, action)`` steps.

        A third entry, optional, is the whole hold as one compiled call
        (:attr:`sbw_gym.feedback.CompiledLoop.hold`).

        ``function`` is compiled code that writes the batch's actions into
        ``action`` (N,) and moves the state on, computing exactly what
        :meth:`current` and :meth:`applied` compute on arrays, in the same
        order of operations, so that both give the same actions bit for bit
        (``tests/baselines/test_compiled.py``); the array code stays the
        readable definition of the law. ``batch`` is (N, obs_dim) float64;
        ``arguments`` may hold the state arrays, since the kernel is asked
        for again whenever they are replaced. None (the default): no fast path.
        """
        return None

    def feedback_loop(self, num_envs: int, episode_start: np.ndarray) -> FeedbackLoop | CompiledLoop | None:
        """The law the env can run at every control period, with this controller's state for ``num_envs`` rows.

        A controller whose law is a :class:`~sbw_gym.feedback.LinearFeedback`
        returns it with the state arrays it steps itself (those of the rows
        of ``episode_start`` reset first), so that the env moving them on in
        place is the same as :meth:`predict` at every step. By default: the
        compiled kernel (:meth:`compiled_kernel`) as a
        :class:`~sbw_gym.feedback.CompiledLoop`, the same function
        :meth:`predict` calls on the same state; None without one (the
        controller is stepped through :meth:`predict`).
        """
        self._prepare(num_envs, episode_start)
        kernel = self._compiled()
        return CompiledLoop(*kernel) if kernel else None

    def hold(self, observation: np.ndarray, episode_start: np.ndarray) -> Hold | None:
        """The hold protocol (:mod:`sbw_gym.evaluation`): the whole episode on the simulator's feedback loop.

        No offset is added to the loop's command; None when the controller
        has no law the env can run (:meth:`feedback_loop`).
        """
        n = len(observation)
        loop = self.feedback_loop(n, episode_start)
        return None if loop is None else Hold(np.zeros(n), WHOLE_EPISODE, loop)

    def held(self, sent: np.ndarray) -> None:
        """After a hold: nothing to do, the env moved the loop's state (this controller's own) on in place."""

    @classmethod
    def from_env(cls, env: object, **overrides: object) -> Controller:
        """A controller designed from ``sbw_gym.nominal_model(env)``.

        ``overrides`` may replace any design input (``params``, ``delay`` or
        ``transport_delay``, ``control_period``, ``max_current``, ``layout``;
        see :func:`design_inputs`) and give the subclass's tuning arguments.
        The constructor is given the design inputs as they are: ``params``,
        ``transport_delay`` (the sensor lag is that of ``params``),
        ``control_period``, ``max_current`` and ``layout``.
        """
        design = {k: overrides.pop(k) for k in DESIGN_KEYS if k in overrides}
        d = design_inputs(env, **design)  # type: ignore[arg-type]
        return cls(
            **overrides,
            params=d.params,
            transport_delay=d.transport_delay,
            control_period=d.control_period,
            max_current=d.max_current,
            layout=d.layout,
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(delay={self.design.delay:g}, control_period={self.control_period:g})"
