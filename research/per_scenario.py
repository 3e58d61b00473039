"""Agents against the LQR and the IMC on each randomized scenario, and where the delay oracle sits.

::

    python -m research.per_scenario MODEL_DIR_OR_NAME ... [--episodes 50] [--out FILE]

For each of the randomized-delay, randomized-plant and jitter ids, on held-out
seeds (from 300000 on: apart from training, validation, the leaderboard and
``research.compare``), every policy's mean over the episodes of the paper's
average and maximum tracking errors, and each agent's ratios against the
targets: mean error at most 0.8x the (non-oracle) LQR's and 0.5x the IMC's,
mean maximum error at most 0.9x the IMC's. "Gap closed" is the share of the
distance from the LQR to the delay oracle that an agent covers (above 100%: it
beats the oracle).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from sbw_gym.files import write_text_atomic

__all__ = ["IDS", "main"]

IDS = ("sbw_gym/SteerByWireRandom-v1", "sbw_gym/SteerByWireRandomPlant-v1", "sbw_gym/SteerByWireJitter-v1")
HELD_OUT_SEED = 300_000
BASELINES = ("imc-allpole", "lqr", "lqr-gentle", "lqr-delay-estimate", "lqr-delay-oracle")


def _score(build, env_kwargs: dict, seeds: list[int]) -> tuple[float, float]:
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    env = SteerByWireVectorEnv(num_envs=len(seeds), **env_kwargs)
    results = evaluate(build(env), env=env, seeds=seeds)
    return float(np.mean([r.metrics.mean_abs_error for r in results])), float(
        np.mean([r.metrics.max_abs_error for r in results])
    )


def main(argv: list[str] | None = None) -> int:
    """Print (and optionally write) the table."""
    import torch

    torch.set_num_threads(1)
    import agents
    from baselines import PRIVILEGED, make_policy

    parser = argparse.ArgumentParser(prog="python -m research.per_scenario", description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="+", help="model folders or shipped model names")
    parser.add_argument("--episodes", type=int, default=50, help="held-out episodes per id")
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    seeds = list(range(HELD_OUT_SEED, HELD_OUT_SEED + args.episodes))
    lines = [
        f"`python -m research.per_scenario {' '.join(sys.argv[1:] if argv is None else argv)}`: "
        f"{args.episodes} held-out episodes per id (seeds {seeds[0]}-{seeds[-1]}); mean and max error in mrad.",
        "",
        "| id | policy | mean | max | mean / LQR | mean / IMC | max / IMC | targets | gap closed |",
        "|---|---|---:|---:|---:|---:|---:|---|---:|",
    ]
    for env_id in IDS:
        kwargs = dict(gym.spec(env_id).kwargs)
        scores = {}
        for name in BASELINES:
            extra = {"observe_delay": True} if name in PRIVILEGED else {}
            scores[name] = _score(lambda env, name=name: make_policy(name, env), {**kwargs, **extra}, seeds)
        for model in args.models:
            scores[model] = _score(lambda env, model=model: agents.load(model, env=env), kwargs, seeds)
        imc, lqr, oracle = scores["imc-allpole"], scores["lqr"], scores["lqr-delay-oracle"]
        for name, (mean, peak) in scores.items():
            row = [env_id.split("/")[1], f"`{Path(name).parent.name if '/' in name else name}`"]
            row += [f"{1e3 * mean:.2f}", f"{1e3 * peak:.1f}"]
            if name in BASELINES:
                row += [f"{mean / lqr[0]:.3f}", f"{mean / imc[0]:.3f}", f"{peak / imc[1]:.3f}", "", ""]
            else:
                met = mean <= 0.8 * lqr[0] and mean <= 0.5 * imc[0] and peak <= 0.9 * imc[1]
                headroom = lqr[0] - oracle[0]
                # Where the oracle is no better than the LQR (a fixed base delay) there is no gap to close.
                closed = f"{100 * (lqr[0] - mean) / headroom:.0f}%" if headroom > 0.01 * lqr[0] else "–"
                row += [f"{mean / lqr[0]:.3f}", f"{mean / imc[0]:.3f}", f"{peak / imc[1]:.3f}"]
                row += ["met" if met else "missed", closed]
            lines.append("| " + " | ".join(row) + " |")
            print(lines[-1], file=sys.stderr)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
