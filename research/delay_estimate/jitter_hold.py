"""Whether holding a command for several control periods raises what per-command jitter costs.

::

    python research/delay_estimate/jitter_hold.py [--episodes 30] > research/delay_estimate/jitter-hold.txt

A shipped residual agent changes its correction in steps every 10 ms. Under
jitter the commands issued around a step arrive out of order, so the acting
current could flip between the values before and after it; if so, commands
held for 10 ms would lose more to jitter than commands that change every
1 ms. This holds three classical controllers' commands for 1, 5 and 10 ms
(the controller still steps every 1 ms, so its state is as without the hold)
and prints each one's mean error on the jitter id and on the same scenario
with a fixed 69 ms delay (the acting command's median age under the jitter,
``jitter-lag.txt``), and the cost of the jitter, their ratio, as
``jitter_cost.py`` does. Episodes from seed 400000 on.
"""

from __future__ import annotations

import numpy as np
from gentle_estimate import episodes  # (this folder's: the scripts run as files)
from jitter_cost import POLICIES as SCORED
from jitter_cost import SCENARIOS

from agents.training.selection import scenario_score

JITTER, FIXED = SCENARIOS["jitter, 90 +- 30 ms"], SCENARIOS["fixed 69 ms"]  # jitter_cost.py's scenarios
POLICIES = {name: SCORED[name] for name in ("lqr", "lqr-gentle", "lqr-gentle on the delay estimate")}
HOLDS = (1, 5, 10)  # control periods (ms) each command is held


class HeldCommands:
    """``policy`` stepped every control period, its command sent only every ``period``-th step and held between."""

    def __init__(self, policy: object, period: int) -> None:
        self.policy = policy
        self.period = period
        self.step = 0
        self.command: np.ndarray | None = None

    def reset(self) -> None:
        """Restart the hold and the policy's state."""
        self.step = 0
        self.command = None
        self.policy.reset()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """The policy's command on a hold's first step, the held one after (every row starts together)."""
        if episode_start is not None and np.all(episode_start):
            self.step = 0
        command, _ = self.policy.predict(observation, episode_start=episode_start, deterministic=True)
        if self.step % self.period == 0 or self.command is None:
            self.command = np.array(command, copy=True)
        self.step += 1
        return self.command, None


def main() -> None:
    """Print each controller's errors and jitter cost per hold (the module docstring)."""
    seeds = episodes("jitter_hold.py", __doc__)
    print(f"\nmean error (mrad) on {len(seeds)} episodes; max error in brackets; cost = jitter / fixed 69 ms")
    print(f"{'policy':34s}{'hold':>6s}{'jitter, 90 +- 30 ms':>22s}{'fixed 69 ms':>22s}{'cost':>8s}")
    for label, factory in POLICIES.items():
        for period in HOLDS:
            held = lambda env, factory=factory, period=period: HeldCommands(factory(env), period)  # noqa: E731
            scores = [scenario_score(held, kwargs, seeds) for kwargs in (JITTER, FIXED)]
            cells = "".join(f"{1e3 * mean:>15.2f} ({1e3 * peak:5.1f})" for mean, peak in scores)
            print(f"{label:34s}{period:>4d}ms{cells}{scores[0][0] / scores[1][0]:>8.3f}", flush=True)


if __name__ == "__main__":
    main()
