"""Which lag the delay estimate follows under per-command jitter, and which lag serves the gentle LQR there.

::

    python research/delay_estimate/jitter_lag.py [--episodes 30] > research/delay_estimate/jitter-lag.txt

Under jitter each command's delay is drawn in 90 +- 30 ms and a command that
is overtaken is dropped (``sbw_gym.delay``), so the command acting at any
time is the newest that has arrived. This prints, on the jitter id and on the
same scenario without jitter (90 ms, random references): the quantiles of the
lag ``lqr-gentle`` on the delay estimate chooses, with a candidate at every
lag (1 ms apart; rows and steps after the first second); the age of the
acting command from the delay model alone (a command k ms old has arrived
with probability (k - 60) / 60 for k in 60-120 ms); and the mean and max
errors of ``lqr-gentle`` scheduled on a fixed lag (its estimate's candidates
narrowed to one), for lags around 90 ms. Episodes from seed 400000 on, apart
from training, validation and the held-out seeds.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gentle_estimate import SEED, episodes, gentle_estimate, print_score  # (this folder's: the scripts run as files)

import sbw_gym  # noqa: F401  (registers the ids)
from sbw_gym.vector_env import SteerByWireVectorEnv

SCENARIOS = {
    "jitter (SteerByWireJitter-v1)": dict(gym.spec("sbw_gym/SteerByWireJitter-v1").kwargs),
    "no jitter (90 ms, random references)": {"params": "sim", "delay": 0.09, "reference": "random"},
}
LAGS_MS = (60, 70, 80, 90, 100, 110)


def chosen_lags(env_kwargs: dict, rows: int, steps: int = 5000) -> np.ndarray:
    """The lags (ms) the estimate holds at each step after the first second, over ``rows`` episodes."""
    env = SteerByWireVectorEnv(num_envs=rows, **env_kwargs)
    controller = gentle_estimate()(env)
    obs, _ = env.reset(seed=SEED)
    lags = []
    for t in range(steps):
        action, _ = controller.predict(obs, episode_start=np.full(rows, t == 0))
        obs, *_ = env.step(action)
        if t >= 1000:
            lags.append(controller._state["lag"][:, 0] * controller.control_period * 1e3)
    return np.concatenate(lags)


def acting_age_quantiles(base_ms: float = 90, jitter_ms: float = 30, q=(5, 25, 50, 75, 95)) -> np.ndarray:
    """Quantiles (ms) of the acting command's age from the delay model alone, at 1 ms commands."""
    ages = np.arange(0, int(base_ms + jitter_ms) + 1)
    arrived = np.clip((ages - (base_ms - jitter_ms)) / (2 * jitter_ms), 0.0, 1.0)
    survival = np.cumprod(1.0 - arrived)  # P(no command of age <= a has arrived)
    cdf = 1.0 - survival
    return np.array([ages[np.searchsorted(cdf, p / 100)] for p in q])


def main() -> None:
    """Print the lags and the errors (the module docstring)."""
    seeds = episodes("jitter_lag.py", __doc__)
    ages = acting_age_quantiles()
    print(f"acting command's age from the delay model, 90 +- 30 ms (quantiles 5/25/50/75/95): {ages} ms")
    for name, kwargs in SCENARIOS.items():
        lags = chosen_lags(kwargs, rows=min(len(seeds), 16))
        print(f"\n{name}")
        print(f"  lag chosen by the estimate (quantiles 5/25/50/75/95): {np.percentile(lags, [5, 25, 50, 75, 95])} ms")
        print_score("lqr-gentle on the estimate", gentle_estimate(), kwargs, seeds)
        for ms in LAGS_MS:
            fixed = gentle_estimate(delay_range=(ms / 1e3, ms / 1e3))  # one candidate: that lag
            print_score(f"lqr-gentle on a fixed {ms} ms", fixed, kwargs, seeds)


if __name__ == "__main__":
    main()
