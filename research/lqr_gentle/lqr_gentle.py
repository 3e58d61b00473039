"""Why lqr-gentle: the LQR's angle weight against the error under per-command jitter.

::

    python -m research.lqr_gentle.lqr_gentle [--out research/lqr_gentle/lqr-gentle.md]

1. The choice: the predictor LQR's angle weight q_angle at the simulation
   tuning's value and four below it, the other settings held, on training
   episodes (seeds 0-63) of every randomized id; the weight with the least
   mean error on ``SteerByWireRandomAll-v1`` is ``lqr-gentle``'s.
2. The cause, switched on and off: on held-out jitter episodes (seeds
   300000-300049), the two LQRs' mean and max errors, the max over the
   episode after its first 0.5 s, the share of the error in that first 0.5 s,
   and the fraction of the first 20 ms at the current limit (the bang at a
   ramp's start); then the same LQRs without jitter.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

from baselines.lqr import PredictorLQR
from baselines.presets import SIM
from sbw_gym.evaluation import evaluate
from sbw_gym.files import write_text_atomic
from sbw_gym.vector_env import SteerByWireVectorEnv

IDS = ("SteerByWireRandomAll-v1", "SteerByWireRandom-v1", "SteerByWireRandomPlant-v1", "SteerByWireJitter-v1")
WEIGHTS = (2.616e8, 1e8, 5e7, 2.6e7, 1e7)


def _env(env_id: str, n: int, **overrides: object) -> SteerByWireVectorEnv:
    return SteerByWireVectorEnv(num_envs=n, **{**gym.spec(f"sbw_gym/{env_id}").kwargs, **overrides})


def _lqr(env: SteerByWireVectorEnv, q_angle: float) -> PredictorLQR:
    return PredictorLQR.from_env(env, **{**SIM["lqr"].kwargs, "q_angle": q_angle})


def main(argv: list[str] | None = None) -> int:
    """Print (and optionally write) the two tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="also write the tables here")
    args = parser.parse_args(argv)
    lines = ["`python -m research.lqr_gentle.lqr_gentle`: mean / max error in mrad, mean over the episodes.", ""]
    lines += ["## 1. The angle weight on training episodes (seeds 0-63)", ""]
    lines += ["| q_angle | " + " | ".join(IDS) + " |", "|---:|" + "---:|" * len(IDS)]
    seeds = list(range(64))
    for q in WEIGHTS:
        row = []
        for env_id in IDS:
            env = _env(env_id, len(seeds))
            results = evaluate(_lqr(env, q), env=env, seeds=seeds)
            mean = 1e3 * np.mean([r.metrics.mean_abs_error for r in results])
            peak = 1e3 * np.mean([r.metrics.max_abs_error for r in results])
            row.append(f"{mean:.2f} / {peak:.1f}")
        lines.append(f"| {q:.3g} | " + " | ".join(row) + " |")
        print(lines[-1], flush=True)
    lines += ["", "## 2. The start of an episode, with and without jitter (held-out seeds 300000-300049)", ""]
    lines += [
        "| LQR | jitter | mean | max | max after 0.5 s | error share in 0-0.5 s | at the limit in 0-20 ms |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    seeds = list(range(300_000, 300_050))
    for jitter in (0.03, 0.0):
        for label, q in (("lqr", SIM["lqr"].kwargs["q_angle"]), ("lqr-gentle", SIM["lqr-gentle"].kwargs["q_angle"])):
            env = _env("SteerByWireJitter-v1", len(seeds), delay_jitter=jitter)
            results = evaluate(_lqr(env, q), env=env, seeds=seeds, record=True)
            error = np.array([np.abs(r.trajectory.reference - r.trajectory.angle) for r in results])
            command = np.array([np.abs(r.trajectory.command) for r in results])
            start = results[0].trajectory.time < 0.5
            limit = env.config.max_current
            lines.append(
                f"| `{label}` | +-{1e3 * jitter:.0f} ms | {1e3 * error.mean():.2f} | "
                f"{1e3 * error.max(axis=1).mean():.1f} | "
                f"{1e3 * error[:, ~start].max(axis=1).mean():.1f} | {error[:, start].sum() / error.sum():.2f} | "
                f"{(command[:, :20] >= limit).mean():.2f} |"
            )
            print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
