"""The delayed steer-by-wire environment (a single plant)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sbw_gym.config import EnvConfig, check_argument_names
from sbw_gym.nominal import NominalModel
from sbw_gym.simulator import Simulator
from sbw_gym.state import STEP

__all__ = ["SteerByWireEnv", "action_value", "action_values"]


def action_values(action: object, horizon: int) -> np.ndarray:
    """A horizon packet's ``horizon`` entries as float64; a clear error for a wrong shape or a non-finite value."""
    array = np.asarray(action, dtype=float) if not isinstance(action, str) else None
    if array is None or array.shape not in ((horizon,), (1, horizon)):
        shape = "a string" if array is None else f"shape {array.shape}"
        raise ValueError(f"action must have shape ({horizon},) (a horizon packet), got {shape}")
    array = array.reshape(horizon)
    if not np.isfinite(array).all():
        raise ValueError(f"action must be finite numbers in [-1, 1], got {array.tolist()}")
    return array


def action_value(action: object) -> float:
    """The single action entry as a float; a clear error for a wrong shape or a non-finite value."""
    if type(action) is np.ndarray and action.shape == (1,):
        value = float(action.item())
    else:
        array = np.asarray(action, dtype=float) if not isinstance(action, str) else None
        if array is None or array.size != 1 or array.ndim > 1:
            shape = "a string" if array is None else f"shape {array.shape}"
            raise ValueError(f"action must have shape (1,), got {shape}")
        value = float(array.reshape(-1)[0])
    if not math.isfinite(value):
        raise ValueError(f"action must be a finite number in [-1, 1], got {value!r}")
    return value


class SteerByWireEnv(gym.Env):
    r"""Track a front-wheel angle through a steer-by-wire actuator whose current arrives late.

    ## Description

    The steering actuator of a steer-by-wire car (motor, reducer, rack and
    pinion, steering linkage) from Du, Chen, Liu and Chen, "2DOF Internal
    Model Control for Steer-by-wire Systems with Time Delay" (2021), in the
    front-wheel angle :math:`\delta` (rad), driven by the motor current
    :math:`i` (A) that the controller commanded :math:`\tau` earlier:

    .. math::
        M_r \ddot\delta + B_r \dot\delta + \frac{K_0 \rho_f}{L_s}\tanh\delta
        + \frac{K_0 \xi_f}{L_s}\operatorname{sign}\dot\delta = K_0 K_{eq}\, i(t - \tau)

    The goal is to make :math:`\delta` follow a reference angle (a ramp,
    sine, chirp, step, random or your own signal). Parameters come from the
    paper's Tables 1-2 (:class:`sbw_gym.params.SteerByWireParams`).

    Friction, the ``friction`` argument (details in :mod:`sbw_gym.plant`):

    - ``"stick-slip"`` (default): a wheel at rest stays at rest while the
      drive :math:`|K_0 K_{eq} i - (K_0\rho_f/L_s)\tanh\delta|` is inside
      the friction band :math:`K_0\xi_f/L_s` (about 1.64 A of current), and a
      period is split where the velocity reaches zero, so friction alone
      never reverses the wheel. This is the equation's (Filippov) solution,
      integrated exactly between the instants where a command arrives or the
      velocity reaches zero (the tanh linearized per control period), so
      ``physics_step`` only sets the delay's resolution.
    - ``"coulomb"``: the paper's eq. (2) as written, sign(0) = 0, with the
      sign taken at the start of each physics step h and held over it. A
      wheel at rest feels no friction, so any drive moves it: inside the band
      the velocity chatters around zero (amplitude of order
      :math:`(K_0\xi_f/L_s M_r) h`) and the wheel creeps towards the
      frictionless balance at a speed proportional to h (half the friction
      current from rest: 0.49 mrad after 1 s at h = 0.1 ms, 0.25 at 0.05 ms,
      0.13 at 0.025 ms). The scheme is first order in h and converges, as h
      shrinks, to the ``"stick-slip"`` solution: the law models the paper's
      fixed-step simulation of eq. (2), not a different continuous plant.
    - ``"none"``: no friction.

    Timing: observation k is taken at :math:`t_k = k T` (T the control
    period); action k is the command over :math:`[t_k, t_{k+1})` and reaches
    the plant :math:`\tau` later, at physics-step resolution; the reference in
    observation k is :math:`r(t_k)`. See :mod:`sbw_gym.delay` for the delay
    line's semantics (fixed, random per episode, jitter).

    ## Network

    Between the sensor, the controller and the actuator of a real
    steer-by-wire car lies a bus (CAN, CAN FD, FlexRay). The env models its
    two links (:mod:`sbw_gym.links`, the models in :mod:`sbw_gym.network`,
    the manual with a figure in ``docs/network.md``); everything is off by
    default, and off it changes nothing, bit for bit:

    - the **command link** (controller -> actuator): each command is a packet
      delayed by ``delay`` (+- ``delay_jitter``), lost with ``packet_loss``
      (a probability, or ``{"loss": p, "burst": L}`` for a Gilbert-Elliott
      channel losing p of the packets in bursts of L on average, or a
      :class:`sbw_gym.network.LossChannel`); the actuator applies a packet
      only if it was sent after the one it holds (a late, stale packet is
      dropped) and otherwise holds its last command;
    - the **sensor link** (sensor -> controller): the measurement of step k
      reaches the controller ``sensor_delay`` (+- ``sensor_delay_jitter``)
      later, rounded up to a control instant, and may be lost
      (``sensor_packet_loss``); the observation holds the newest measurement
      that has arrived, and ``info["measurement_age"]`` its age (s);
    - the **bus** both links share: with ``bus_load`` (the other ECUs'
      utilization), ``bus_priority`` (the share of that traffic above ours)
      and ``bus_bitrate``, every packet also waits for the bus, longer under
      load and shorter at higher priority (a CAN arbitration model);
    - **horizon packets** (``horizon=K``): the action is K commands, for this
      control period and the K - 1 after it; the actuator plays entry j when
      the packet is j periods old and its last entry after that, until a
      newer packet arrives, so a lost or late packet is bridged by the plan
      in the one before (packet-based predictive control);
    - ``observe_network=True`` appends the measurement's age and the
      actuator's delay report (the delay of the last command packet it had
      received, which packet timestamps tell a real controller) to the
      observation.

    ``info["episode_metrics"]`` counts ``packets_sent``, ``packets_lost`` and
    ``packets_stale`` (command packets dropped as older than one received).

    ## Action Space

    ``Box(-1, 1, (horizon,), float32)``, ``Box(-1, 1, (1,), float32)`` by
    default: the commanded current as a fraction of ``max_current`` (with
    ``horizon > 1``, a horizon packet of commands, see Network). Values
    outside [-1, 1] are clipped; NaN or infinite values raise ``ValueError``.

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | commanded motor current / max_current | -1 | 1 | 1 (x max_current A) |

    ## Observation Space

    A flat float32 ``Box``; the layout (``env.nominal_model.layout``, an
    :class:`sbw_gym.observation.ObservationLayout`) names every slice. With H
    the history length and P the preview steps. H is 200 by default
    (``sbw_gym.config.DEFAULT_HISTORY_LENGTH``) whatever the delay: every
    registered id and every leaderboard scenario has the same observation
    space, so a policy trained on one acts on all. The history must cover the
    longest delay (base plus jitter), which makes the delayed problem Markov;
    a longer delay is refused at construction.

    | Index | Field | Unit | Description |
    |---|---|---|---|
    | 0 | `reference` | rad | reference angle r(t_k) |
    | 1 | `angle` | rad | measured front-wheel angle y(t_k) (noise and filter for the bench preset) |
    | 2 | `error` | rad | r(t_k) - y(t_k) |
    | 3 | `angle_rate` | rad/s | (y(t_k) - y(t_k-1)) / T; 0 at reset |
    | 4 .. 3+H | `commands` | 1 | past actions, newest first: entry j is action k-1-j |
    | 4+H .. 3+H+P | `preview` | rad | r(t_k+1) .. r(t_k+P), only with ``preview_steps`` > 0 |
    | next | `delay` | s | the episode's base delay, only with ``observe_delay=True`` |
    | next | `measurement_age` | s | the age of the measurement in `angle`, capped at H * T, only with ``observe_network=True`` |
    | last | `command_delay` | s | the actuator's report: the delay of the last command packet it had received by then, only with ``observe_network=True`` |

    ## Rewards

    .. math:: r_k = -w_e |r(t_{k+1}) - \delta(t_{k+1})| - w_u a_k^2

    the paper's error measure on the true angle after the step, scaled by
    ``error_weight`` :math:`w_e` (1/rad), minus ``effort_weight`` :math:`w_u`
    times the squared action. Bounds: :math:`r_k \le 0`; while the episode
    runs :math:`|\delta| \le` ``max_angle``, so
    :math:`r_k \ge -w_e(\max|r| + \text{max\_angle}) - w_u`.

    ## Starting State

    The wheel at rest at 0 rad, the plant applying 0 A, the command history
    all zeros and the delay line empty (as if 0 A had been commanded for all
    t < 0). Per episode the base delay (for a range) and the reference (for a
    random reference) are drawn from ``np_random``, and so are the jitter and
    the sensor noise of the whole episode, and with ``randomize_params`` the
    plant's parameters (the drawn plant is ``info["params"]`` at reset).

    ## Episode End

    - Termination: :math:`|\delta| >` ``max_angle`` (a safety limit far
      outside the references).
    - Truncation: after ``episode_duration`` s (5 s, 5000 steps by default;
      the registered time limit). Pass ``max_episode_steps`` to ``gym.make``
      together with a different ``episode_duration``.

    At the last step ``info["episode_metrics"]`` holds the paper's metrics
    over all samples t_0 .. t_end (:class:`sbw_gym.metrics.EpisodeMetrics`).
    Every step ``info`` holds ``delay`` (s, of this step's command; NaN for
    a lost packet), ``reference`` and ``angle`` (rad, at t_{k+1}),
    ``current`` (A, acting on the plant at t_{k+1}) and ``measurement_age``
    (s, of the measurement in the observation; 0 without a sensor link).

    ## Arguments

    | Parameter | Type | Default | Description |
    |---|---|---|---|
    | `params` | str or SteerByWireParams | `"sim"` | plant preset (`"sim"`, `"bench"`) or parameters; with `physics_step`, the plant's reach per span, rho * physics_step * m (rho = sqrt(stiffness/mass) + damping/mass), at most 700 (13.4 s steps for the paper's plant) |
    | `nominal_params` | str, SteerByWireParams or None | `None` | parameters reported to controllers (default: `params`); differ to model a mismatched plant |
    | `delay` | float or (float, float) | `0.09` | delay (s, >= 0), or a (low, high) range drawn uniformly per episode; with the jitter, at most `history_length * control_period` |
    | `delay_jitter` | float | `0.0` | per-command uniform jitter (s, >= 0) around the base delay |
    | `reference` | str, reference, callable or array | `"paper-ramp"` | preset name (`sbw_gym.references.PRESET_REFERENCES`), object with `sample(t)`, `RandomReference`, callable `t -> rad`, or samples at the control period |
    | `control_period` | float | `1e-3` | sample time T (s), as the paper's 1 kHz bench; at least 1.85e-38 s (2 pi / T, the `angle_rate` bound, a float32) |
    | `physics_step` | float | `1e-4` | resolution (s) of the delay (a command arrives on this grid) and the integration step of `friction="coulomb"`; the other laws are integrated exactly between arrivals; must divide `control_period`, at most 65,536 times |
    | `episode_duration` | float | `5.0` | episode length (s), a whole number of control periods; (steps + `history_length` + 2) * physics steps per period at most 2**53 |
    | `max_current` | float | `60.0` | current (A) at action 1; an assumption, the paper gives none; > 0 and at most what keeps the angle within pi on the terminating step (see `max_angle`; 58,000 A for the paper's plant at 1 ms and `max_angle=1`) and `max_current**2 * episode_steps` under 9e307 |
    | `max_angle` | float | `1.0` | safety limit (rad) beyond which the episode terminates; in (0, pi - T * max_rate - 10 sensor_noise_std], where T * max_rate (`sbw_gym.plant.max_rate`) bounds how far one period carries the angle, so that the angle observed on the terminating step stays within pi (3.075 rad at the defaults) |
    | `friction` | str or bool | `"stick-slip"` | `"stick-slip"` (stiction, the Filippov solution), `"coulomb"` (the paper's eq. 2 with sign(0) = 0 at each physics step: no stiction, creeps inside the band at a speed proportional to `physics_step`) or `"none"`; `True` / `False` mean `"stick-slip"` / `"none"` |
    | `aligning` | str | `"tanh"` | `"tanh"` aligning torque or `"linear"` (tanh(d) = d, the design model) |
    | `history_length` | int or None | `None` | past commands in the observation (default 200, shared by every id), >= 1; must cover the longest delay |
    | `preview_steps` | int | `0` | future reference samples in the observation, >= 0 |
    | `observe_delay` | bool | `False` | append the episode's base delay to the observation |
    | `error_weight` | float | `10.0` | reward per rad of absolute error, >= 0; `(2 pi error_weight + effort_weight) * episode_steps` under 9e307 |
    | `effort_weight` | float | `0.0` | reward penalty per squared action, >= 0 |
    | `randomize_params` | dict or None | `None` | `{name: (low, high)}`: per episode, multiply each named plant parameter (`sbw_gym.config.RANDOMIZABLE_PARAMS`) of `params` by a factor (> 0) drawn uniformly from [low, high]; the nominal model stays `nominal_params`; every corner of the box must meet the bounds of `params` and `max_angle` |
    | `packet_loss` | float, dict or LossChannel | `0.0` | command packets lost: a probability in [0, 1), `{"loss": p, "burst": L}` (Gilbert-Elliott bursts of mean length L >= 1), or a `sbw_gym.network.LossChannel` |
    | `sensor_delay` | float or (float, float) | `0.0` | the sensor link's delay (s, >= 0), or a range drawn per episode; with its jitter and the bus, within the history's span |
    | `sensor_delay_jitter` | float | `0.0` | per-measurement uniform jitter (s, >= 0) around the sensor link's delay |
    | `sensor_packet_loss` | float, dict or LossChannel | `0.0` | measurement packets lost, as `packet_loss` |
    | `bus_load` | float or None | `None` | the CAN bus's utilization by other traffic, in [0, 1) with our two messages added below 1; `None`: no bus |
    | `bus_priority` | float | `0.5` | the share of the other traffic with higher priority than ours, in [0, 1] |
    | `bus_bitrate` | float | `1e6` | the bus's bit rate (bit/s; classical CAN's fastest, which a 1 kHz loop needs) |
    | `horizon` | int | `1` | commands per packet (the action's length), in [1, history_length] |
    | `observe_network` | bool | `False` | append the measurement's age and the actuator's delay report to the observation |
    | `render_mode` | str or None | `None` | `"rgb_array"` or `"human"` |

    Numbers may be Python's or numpy's scalars (``np.float32``, ``np.int64``,
    ``np.bool_`` for ``observe_delay``). The bounds beyond each argument's own
    range are what the numerics can carry, derived in :mod:`sbw_gym.config`:
    a configuration outside them is refused at construction (``ValueError``
    naming the arguments and the accepted range), so none accepted can hang,
    overflow or leave the observation space. A misspelt argument raises
    :class:`sbw_gym.config.UnknownArgumentError` (a ``TypeError``) naming the
    closest accepted name.

    ``reset(options=...)`` accepts ``{"delay": s, "reference": ...}`` to fix
    this episode's base delay or reference.

    ## Version History

    - v1, later: the network (see Network; ``SteerByWireNetwork-v1``). With
      it off every trajectory is the same, bit for bit; ``info`` gains
      ``measurement_age`` and the episode metrics the packet counts.
    - v2 (``SteerByWire-v2`` only; every other id stays v1): the paper's
      simulation study at the reading its whole text supports best
      (``results/reproduction/REPORT.md``): the paper's eq. (2) friction,
      ``friction="coulomb"``, and the Fig. 3 ramp at 0.175 rad/s for 1 s, in
      place of v1's stick-slip friction and 0.25 rad/s. The class, its
      arguments, observation and reward are unchanged; ``SteerByWire-v1``
      stays registered for comparison.
    - v1: one observation space for every id: the command history is 200
      entries long whatever the delay (it was ``ceil(max_delay / T)``), and the
      ``delay`` field's upper bound is the history's span. Dynamics and reward
      unchanged. Later in v1: ``friction`` also takes ``"coulomb"`` (the
      paper's sign(0) = 0 law) and names its laws; the default's dynamics are
      unchanged, bit for bit. Later still: the plant is integrated exactly
      between command arrivals and velocity zeros instead of in fixed 0.1 ms
      steps; the equation is the same, and trajectories move by the old
      scheme's error (about 1e-6 rad on 48 A currents, 1e-7 rad in closed
      loop), not to the digit.
    - v0: initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        check_argument_names(kwargs, also=("render_mode",))
        self.config = EnvConfig.from_kwargs(**kwargs)
        self.render_mode = render_mode
        self._sim = Simulator(self.config, 1)
        self._running = False
        self.horizon = self.config.network.horizon
        self.action_space = spaces.Box(-1.0, 1.0, (self.horizon,), np.float32)
        self.observation_space = spaces.Box(*self.config.observation_bounds(), dtype=np.float32)
        self._trace: list[tuple[float, float, float, float]] = []
        self._renderer = None
        self._render_every = max(1, round(1.0 / (self.metadata["render_fps"] * self.config.control_period)))

    @property
    def nominal_model(self) -> NominalModel:
        """The documented nominal model, for controller design."""
        return self.config.nominal_model()

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        sim = self._sim
        sim.reset_row(0, self.np_random, options)
        # What step() reports, as one view: angle, current, delay, reference, reward, step.
        self._outcome = sim.outcome[:, 0]
        self._running = True
        self._trace.clear()
        info = sim.info_row(0)
        if self.config.randomize_params:
            info["params"] = sim.row_params[0]
        if self.render_mode is not None:
            self._record(0.0)
        return sim.obs[0].copy(), info

    def step(self, action: object) -> tuple[np.ndarray, float, bool, bool, dict]:
        if not self._running:
            raise RuntimeError("call reset() before step(), and again after an episode ends")
        sim = self._sim
        if self.horizon == 1:
            a = action_value(action)
            sim.actions[0] = a
        else:
            packet = action_values(action, self.horizon)
            sim.actions[0] = packet
            a = float(packet[0])
        sim.step(sim.actions)
        angle, current, delay, reference, reward, steps, age = self._outcome.tolist()
        config = self.config
        terminated = abs(angle) > config.max_angle
        truncated = steps >= config.episode_steps
        info = {"delay": delay, "reference": reference, "angle": angle, "current": current, "measurement_age": age}
        if terminated or truncated:
            self._running = False
            info["episode_metrics"] = sim.metrics(0)._asdict()
        if self.render_mode is not None:
            self._record(a * self.config.max_current)
            if self.render_mode == "human" and (int(sim.ix[0, STEP]) % self._render_every == 0 or not self._running):
                self.render()
        return sim.obs[0].copy(), reward, terminated, truncated, info

    def _record(self, command: float) -> None:
        sim = self._sim
        self._trace.append((float(sim.ix[0, STEP]) * self.config.control_period, float(sim.ref[sim.ix[0, STEP], 0]),
                            float(sim.angle[0]), command))  # fmt: skip

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from sbw_gym.rendering import TraceRenderer

        if self._renderer is None:
            self._renderer = TraceRenderer(self.render_mode, self.config.max_current)
        return self._renderer.draw(self._trace)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
