"""A decision's plan of commands, sent as horizon packets: what a policy deciding every few periods sends.

An env made with ``horizon=K`` takes, at every control period, a packet of K
commands: entry j for the period j steps after the packet is sent (the
actuator plays entry j when the packet is j periods old, its last entry after
that; ``docs/network.md``). A policy that decides every ``D`` control periods
outputs one plan for the time from its decision on: entry m is the command (or,
for a residual policy, the correction) for the control periods
``[m R, (m + 1) R)`` after the decision, ``R`` the plan's ``step``. At control
step ``i`` of the decision (``0 <= i < D``) the packet is the plan from
period ``i`` on, K entries, padded with the plan's last entry::

    packet[j] = plan[min((i + j) // R, length - 1)],  j = 0 .. K - 1

With ``R = 1`` and ``length = D + K - 1`` the packet is ``plan[i : i + K]``.
So every packet of a decision gives a period the same command: the actuator
plays, at each period, the plan's entry for that period whatever the age of
the packet that carried it (and after the plan's end, its last entry).

An **aligned** plan (``align=True``) starts where its packets will be played:
``shift`` periods after the decision, ``shift`` the actuator's report of the
last command packet's delay (the observation's ``command_delay``, with
``observe_network=True``) in control periods, rounded::

    packet[j] = plan[clip((i + j - shift) // R, 0, length - 1)]

A packet that arrives as late as the last one plays ``plan[0]`` for the
decision's periods, and one that arrives ``b`` periods later (a burst of
losses, a busy bus) the entry ``b`` periods on: a short plan bridges the
losses, whatever the actuator's latency, without entries that no packet
delivers in time.

:class:`HorizonPlan` is that mapping; the single-env wrappers
(:class:`sbw_gym.wrappers.DecisionPeriod`), the batched policy adapter
(:class:`sbw_gym.wrapped_policy.WrappedPolicy`) and the agents' training env
call :meth:`HorizonPlan.packets`, so a plan means the same everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["HorizonPlan"]


def _whole(name: str, value: object) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class HorizonPlan:
    """How a decision's plan of ``length`` entries becomes the packets of ``horizon`` commands it sends.

    Parameters
    ----------
    horizon
        Commands per packet (the env's ``horizon``), >= 1.
    length
        Entries of the plan (the policy's action size), >= 1.
    step
        Control periods each entry of the plan covers, >= 1.
    align
        Start the plan at the reported command delay (see the module docstring).

    Examples
    --------
    >>> plan = HorizonPlan(horizon=3, length=4)
    >>> plan.packets(np.array([[0.1, 0.2, 0.3, 0.4]]), np.array([2]))
    array([[0.3, 0.4, 0.4]])
    >>> HorizonPlan.covering(decision_period=10, horizon=120, step=10).length
    13
    """

    horizon: int
    length: int
    step: int = 1
    align: bool = False

    def __post_init__(self) -> None:
        _whole("horizon", self.horizon)
        _whole("length", self.length)
        _whole("step", self.step)
        if not isinstance(self.align, bool):
            raise ValueError(f"align must be True or False, got {self.align!r}")

    @classmethod
    def covering(cls, decision_period: int, horizon: int, step: int = 1) -> HorizonPlan:
        """The shortest plan whose every packet of a decision holds no padding: ``ceil((D + K - 1) / step)`` entries."""
        period = _whole("decision_period", decision_period)
        k = _whole("horizon", horizon)
        r = _whole("step", step)
        return cls(k, -(-(period + k - 1) // r), r)

    def as_dict(self) -> dict[str, int | bool]:
        """The plan's settings, as a model's metadata records them (``align`` only where set)."""
        out: dict[str, int | bool] = {"horizon": self.horizon, "length": self.length, "step": self.step}
        if self.align:
            out["align"] = True
        return out

    def shifts(self, observation: np.ndarray, control_period: float) -> np.ndarray:
        """Each row's shift (int64, shape (N,)): 0, or for an aligned plan the reported command delay in periods.

        ``observation`` (N, obs_dim) is the env's at the decision; an aligned plan reads its last entry, the
        ``command_delay`` of an env made with ``observe_network=True``.
        """
        observation = np.asarray(observation)
        if not self.align:
            return np.zeros(len(observation), dtype=np.int64)
        return np.rint(observation[:, -1].astype(np.float64) / control_period).astype(np.int64)

    def packets(self, plans: np.ndarray, offsets: np.ndarray, shifts: np.ndarray | None = None) -> np.ndarray:
        """The packets, shape (N, horizon), float64, of ``plans`` (N, length) at control steps ``offsets`` (N,).

        ``offsets[n]`` is how many control periods have passed since row n's decision; ``shifts`` (N,) the
        periods an aligned plan starts after its decision (:meth:`shifts`; None: 0).
        """
        plans = np.asarray(plans, dtype=np.float64)
        if plans.ndim != 2 or plans.shape[1] != self.length:
            raise ValueError(f"plans must have shape (N, {self.length}), got {plans.shape}")
        offsets = np.asarray(offsets, dtype=np.int64).reshape(-1)
        if offsets.shape[0] != plans.shape[0] or (offsets < 0).any():  # (a shifted offset may be < 0)
            raise ValueError(f"offsets must be {plans.shape[0]} integers >= 0, got {offsets.tolist()}")
        if shifts is not None:
            offsets = offsets - np.asarray(shifts, dtype=np.int64).reshape(-1)
        first = offsets[0]
        if (offsets == first).all():  # the usual case, every row at the same step of its decision
            return plans[:, self._index(first)]
        index = np.clip((offsets[:, None] + np.arange(self.horizon)) // self.step, 0, self.length - 1)
        return np.take_along_axis(plans, index, axis=1)

    def _index(self, offset: int) -> np.ndarray:
        """The plan's entries the packet at step ``offset`` of a decision holds (cached per offset)."""
        cache = self.__dict__.setdefault("_indices", {})
        index = cache.get(int(offset))
        if index is None:
            index = np.clip((int(offset) + np.arange(self.horizon)) // self.step, 0, self.length - 1)
            cache[int(offset)] = index
        return index
