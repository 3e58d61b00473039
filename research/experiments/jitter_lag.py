"""Which lag the delay estimate follows under per-command jitter, and which lag serves the gentle LQR there.

::

    python research/experiments/jitter_lag.py [--episodes 30] > research/experiments/jitter-lag.txt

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

import argparse

import gymnasium as gym
import numpy as np

import sbw_gym  # noqa: F401  (registers the ids)
from agents.training.selection import scenario_score
from baselines.presets import preset_for
from baselines.scheduled_lqr import DelayScheduledLQR
from sbw_gym.vector_env import SteerByWireVectorEnv

SEED = 400_000
SCENARIOS = {
    "jitter (SteerByWireJitter-v1)": dict(gym.spec("sbw_gym/SteerByWireJitter-v1").kwargs),
    "no jitter (90 ms, random references)": {"params": "sim", "delay": 0.09, "reference": "random"},
}
LAGS_MS = (60, 70, 80, 90, 100, 110)


def every_lag(env):
    """``lqr-gentle`` on the delay estimate with a candidate at every lag (1 ms apart, as this was first measured)."""
    return DelayScheduledLQR.from_env(env, lag_spacing=0.001, **preset_for("lqr-gentle", False).kwargs)


def chosen_lags(env_kwargs: dict, rows: int, steps: int = 5000) -> np.ndarray:
    """The lags (ms) the estimate holds at each step after the first second, over ``rows`` episodes."""
    env = SteerByWireVectorEnv(num_envs=rows, **env_kwargs)
    controller = every_lag(env)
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
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=30)
    args = parser.parse_args()
    seeds = list(range(SEED, SEED + args.episodes))
    gentle = preset_for("lqr-gentle", False).kwargs
    print(f"python research/experiments/jitter_lag.py --episodes {args.episodes}")
    ages = acting_age_quantiles()
    print(f"acting command's age from the delay model, 90 +- 30 ms (quantiles 5/25/50/75/95): {ages} ms")
    for name, kwargs in SCENARIOS.items():
        lags = chosen_lags(kwargs, rows=min(args.episodes, 16))
        print(f"\n{name}")
        print(f"  lag chosen by the estimate (quantiles 5/25/50/75/95): {np.percentile(lags, [5, 25, 50, 75, 95])} ms")
        score = scenario_score(every_lag, kwargs, seeds)
        print(f"  lqr-gentle on the estimate: mean {1e3 * score[0]:.2f} mrad, max {1e3 * score[1]:.1f} mrad")
        for ms in LAGS_MS:

            def fixed(env, d=ms / 1e3):
                return DelayScheduledLQR.from_env(env, schedule="estimate", delay_range=(d, d), **gentle)

            score = scenario_score(fixed, kwargs, seeds)
            print(f"  lqr-gentle on a fixed {ms} ms: mean {1e3 * score[0]:.2f} mrad, max {1e3 * score[1]:.1f} mrad")


if __name__ == "__main__":
    main()
