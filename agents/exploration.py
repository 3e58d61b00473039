"""An exploration-noise schedule for on-policy Gaussian policies (``agent_kwargs: log_std_final`` in the YAML).

PPO's Gaussian policy learns one state-independent log standard deviation per
action, which starts at ``policy_kwargs``' ``log_std_init`` and is otherwise
left to the optimizer. With a schedule it is set instead, before each rollout,
on a straight line from ``log_std_init`` at the start of training to
``log_std_final`` at its end: wide noise while the policy finds its way, little
when it settles (on this plant less noise goes with stiller holds at long
delays, but learns the random references more slowly from the start:
``agents/experiments/``). The optimizer's steps on the log std between
rollouts are overwritten, so the noise follows the line exactly.
"""

from __future__ import annotations

import math
import numbers

import torch
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["ExplorationSchedule", "log_std_at"]


def log_std_at(progress: float, start: float, final: float) -> float:
    """The scheduled log std when ``progress`` (0 to 1) of training is done."""
    return start + (final - start) * min(max(progress, 0.0), 1.0)


class ExplorationSchedule(BaseCallback):
    """Sets the policy's log std from ``start`` to ``final`` over ``total_timesteps`` (linear in timesteps)."""

    def __init__(self, start: float, final: float, total_timesteps: int) -> None:
        super().__init__()
        for name, value in (("log_std_init", start), ("log_std_final", final)):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
                raise ValueError(f"{name} of the exploration schedule must be a finite number, got {value!r}")
        if total_timesteps < 1:
            raise ValueError(f"total_timesteps must be >= 1, got {total_timesteps!r}")
        self.start, self.final, self.total_timesteps = float(start), float(final), int(total_timesteps)

    def _on_training_start(self) -> None:
        if not isinstance(getattr(self.model.policy, "log_std", None), torch.nn.Parameter):
            name = type(self.model).__name__
            raise ValueError(f"log_std_final needs a policy with a learned log std (PPO, RecurrentPPO), not {name}")
        self._set()

    def _on_rollout_start(self) -> None:
        self._set()

    def _on_step(self) -> bool:
        return True

    def _set(self) -> None:
        value = log_std_at(self.num_timesteps / self.total_timesteps, self.start, self.final)
        with torch.no_grad():
            self.model.policy.log_std.fill_(value)
