"""The predictor LQR as a packet-based predictive controller: it sends its plan for the next K periods.

On a network that loses command packets, an actuator that holds its last
command applies, through a burst of losses, a command older and older than
the one the controller meant. Packet-based networked predictive control
(Liu, Xia, Chen, Rees and Hu, IEEE Trans. Industrial Electronics 54, 2007;
Zhao, Liu and Rees, IEEE Trans. Control Systems Technology 17, 2009) sends
instead, in every packet, commands for the K control periods from the one it
is sent in: the env's ``horizon=K`` (:mod:`sbw_gym.links`), whose actuator
plays entry ``j`` of the newest packet it holds while that packet is ``j``
periods old. Entry ``j`` of packet ``k`` is therefore the command for the
actuator's period ``k + j``, whatever the packet's delay: a late packet plays
the entry for the period it arrives in (the timestamps line the commands up
with time, at the actuator), and a lost one is bridged by the plan in the
packet before it.

The plan is the predictor LQR's (:class:`~baselines.lqr.PredictorLQR`),
designed for the nominal delay of N periods, for which its command ``u_k``
is meant to act from period ``k + N``:

1. entries ``j < N``, the periods before ``u_k`` can act, are the commands
   the controller already planned for them, its delay line
   ``u_{k+j-N}`` (what it assumes the plant gets then);
2. entry ``N`` is ``u_k``, exactly the predictor LQR's command (with a fixed
   delay of N periods and no loss the actuator plays it in period
   ``k + N``, and the two controllers run the same loop);
3. entries ``N + i`` are its prediction of the commands it will send, by
   one of two plans (``plan``):

   ``"feedforward"`` (the default)
       ``u_k`` with its feedforward moved along the reference:
       ``u_{k,i} = u_k + (k_s / k_u) i T r'``, the feedback correction and the
       disturbance estimate held (``k_s`` the aligning stiffness, ``k_u`` the
       current's gain: the steady state that follows a ramp);
   ``"closed-loop"``
       its nominal closed loop rolled forward: the state the command
       ``u_{k,i}`` starts from, ``p_{i+1} = Phi p_i + Gamma (u_{k,i} + d_k)``,
       and the law on it, ``u_{k,i+1} = u_ff(r*_{i+1}) - d_k - K (p_{i+1} -
       x*(r*_{i+1}))``;

   each command clipped at the current limit.

Over the horizon the disturbance estimate ``d_k`` is held, and the reference
is assumed to keep moving at its last rate ``r'``: the target of ``u_{k,i}``
is ``u_k``'s moved on by ``i T r'`` (the linear extrapolation the predictor
LQR already makes over the delay; without preview nothing better is known of
the reference's future).

Why the feedforward plan: the closed-loop roll predicts the next commands
better a few periods out, but the LQR's high gain turns the nominal model's
error (stick-slip friction, the tanh aligning torque) into commands the plant
then gets open loop; measured by hand on random references (8 seeds, 3 s),
with 20% of the packets lost in bursts of 4, the closed-loop plan's mean error
was 12.0 mrad at a fixed 60 ms (hold last: 8.0, the feedforward plan 8.0), and
84 mrad with the delay drawn in 20-100 ms (hold last 6.6, the feedforward
plan 6.2), where packets slower than the design's delay play its far entries
at every period.

A packet faster than the design's N periods plays an entry of the delay line,
the command the controller planned for that period: the loop's delay is then
N, not shorter, and the controller's model of it is exact. A slower one plays
a plan entry made for that period from older information. The controller's
record of its commands (the delay line its prediction runs over) keeps what
it planned for each period; when a packet is lost or late, the entry the
actuator plays in its place is the one planned for that period a packet
earlier, the controller's best prediction of it.

The horizon (:data:`HORIZON`) is chosen from the network's worst case: the
packet that arrives last must still cover the period it arrives in, and then
a burst of lost packets after it. In the leaderboard's network group (the
network id's links, ``sbw_gym.registration.NETWORK``) a command packet takes
at most 100 ms (the actuator ECU's latency) plus the bus's worst case, 4.9 ms
at 70% load (Davis et al.), 105 periods at 1 kHz; losses come in bursts of 4
on average, geometric (a burst is longer than ``n`` packets with probability
``(3/4)**n``), and 27 more periods bridge any burst up to 27 packets, all but
one burst in 2,300 (``0.75**27``: once in ten 5 s episodes at 20% loss):
132 periods. One policy runs every scenario of the suite, whose longest
delay is 150 ms (the delay sweep), where its command sits at entry 150; so
``K = 200``, the observation's whole history (the env's largest horizon),
which covers both. The plan beyond what a packet is ever played for costs
next to nothing: it is one vectorized line.
"""

from __future__ import annotations

import numpy as np

from baselines.lqr import PredictorLQR
from baselines.state_space import row_products

__all__ = ["HORIZON", "PLANS", "PacketLQR"]

#: The plans of the commands after the one now (see the module docstring).
PLANS = ("feedforward", "closed-loop")
#: Commands per packet of the shipped packet LQR (see the module docstring).
HORIZON = 200


class PacketLQR(PredictorLQR):
    """:class:`~baselines.lqr.PredictorLQR` that sends its predicted command sequence as a horizon packet.

    Parameters
    ----------
    horizon
        Commands per packet K, more than the design's delay in periods: the
        env must send horizon packets of the same length (``horizon=K``); the
        actions then have shape (K,) for one observation and (N, K) for a batch.
    plan
        How the entries after the command now are predicted: ``"feedforward"``
        (default) or ``"closed-loop"`` (see the module docstring).
    **kwargs
        The predictor LQR's tuning and design inputs (see :class:`~baselines.lqr.PredictorLQR`).
    """

    #: Stepped through the array code: the env's feedback holds send one command per packet.
    compiled = False

    def __init__(self, horizon: int = HORIZON, plan: str = "feedforward", **kwargs: object) -> None:
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {horizon!r}")
        if plan not in PLANS:
            raise ValueError(f"plan must be one of {PLANS}, got {plan!r}")
        super().__init__(**kwargs)
        if horizon <= self._lag:
            raise ValueError(
                f"horizon must exceed the design's delay of {self._lag} periods (its command acts from then), "
                f"got {horizon!r}"
            )
        self.horizon = int(horizon)
        self.plan = plan
        self._initial["plan"] = np.zeros(self.horizon)  # the last packet's commands (A)

    def current(self, fields, state):
        x, d = self._measure(fields["angle"], state)
        N = self._lag
        commands = state["commands"]
        p = row_products(x, self._phi_n) + row_products(commands[:, :N] + d[:, None], self._spread)
        r = fields["reference"]
        rate = self._reference_rate(r, state)
        target = r + self._horizon * rate
        first = self._law(p, d, target, rate)
        plan = state["plan"]
        limit = self.max_current
        if N:
            plan[:, :N] = commands[:, N - 1 :: -1]  # u_{k-N} .. u_{k-1}, planned for periods k .. k+N-1
        plan[:, N] = np.clip(first, -limit, limit)
        step = self.control_period * rate
        if self.plan == "feedforward":
            params = self.design.params
            ahead = np.arange(1, self.horizon - N)
            drift = (params.stiffness / params.input_gain) * step[:, None] * ahead
            plan[:, N + 1 :] = np.clip(first[:, None] + drift, -limit, limit)
            return first
        for j in range(N + 1, self.horizon):
            p = row_products(p, self._phi) + np.outer(plan[:, j - 1] + d, self._gamma)
            target = target + step
            plan[:, j] = np.clip(self._law(p, d, target, rate), -limit, limit)
        return first

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """The horizon packet for one observation ``(obs_dim,)`` -> ``(K,)``, or a batch -> ``(N, K)``.

        Entry N (the design's delay in periods) is the predictor LQR's action; see
        :meth:`~baselines.policy.Controller.predict`.
        """
        super().predict(observation, state, episode_start, deterministic)
        packet = self._state["plan"] / self.max_current
        return (packet[0] if np.ndim(observation) == 1 else packet.copy()), None

    def __repr__(self) -> str:
        return (
            f"PacketLQR(horizon={self.horizon}, plan={self.plan!r}, q_angle={self.q_angle:g}, "
            f"delay={self.design.delay:g})"
        )
