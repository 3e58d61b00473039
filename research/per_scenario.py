"""Agents against the LQR and the IMC on each randomized scenario, and where the delay oracle sits.

::

    python -m research.per_scenario MODEL_DIR_OR_NAME ... [--seeds NAME=MODEL,MODEL,...] [--episodes 50] [--out FILE]

For each of the randomized-delay, randomized-plant and jitter ids, on held-out
seeds (from 300000 on: apart from training, validation, the leaderboard and
``research.compare``), every policy's mean over the episodes of the paper's
average and maximum tracking errors, and each agent's ratios against the
targets: mean error at most 0.8x the (non-oracle) LQR's and 0.5x the IMC's,
mean maximum error at most 0.9x the IMC's. "Gap closed" is the share of the
distance from the LQR to the delay oracle that an agent covers (above 100%: it
beats the oracle). ``--seeds`` adds, per id, a line for the mean over
the training seeds of one command (each seed's mean and max errors averaged),
with the targets checked on that mean and the count of seeds that meet them
alone.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.training.selection import SCENARIOS, target_ratio
from agents.training.selection import scenario_score as _score
from sbw_gym.entry_points import load
from sbw_gym.files import write_text_atomic

__all__ = ["IDS", "main"]

IDS = SCENARIOS
HELD_OUT_SEED = 300_000
BASELINES = ("imc-allpole", "lqr", "lqr-gentle", "lqr-delay-estimate", "lqr-delay-oracle")
# Not on the leaderboard: the residual bases of the agents trained on the delay estimate.
FACTORIES = {
    "lqr-gentle-delay-estimate": "baselines.factories:lqr_gentle_delay_estimate",
    "lqr-gentle-delay-estimate-ahead": "baselines.factories:lqr_gentle_delay_estimate_ahead",
}


def _label(model: str) -> str:
    """A model's name in the table: its run's folder for ``runs/<run>/model``, else its last two parts or its name."""
    path = Path(model)
    if len(path.parts) < 2:
        return model
    return path.parent.name if path.name == "model" else f"{path.parent.name}/{path.name}"


def _meets(mean: float, peak: float, imc: tuple[float, float], lqr: tuple[float, float]) -> bool:
    """Issue 17's targets (:func:`agents.training.selection.target_ratio` at most 1)."""
    return target_ratio((mean, peak), imc, lqr) <= 1.0


def _row(env_name: str, label: str, score, imc, lqr, oracle, verdict: str | None) -> str:
    """One table line: the errors (mrad), the ratios, and for an agent the verdict and the gap it closes."""
    mean, peak = score
    cells = [env_name, label, f"{1e3 * mean:.2f}", f"{1e3 * peak:.1f}"]
    cells += [f"{mean / lqr[0]:.3f}", f"{mean / imc[0]:.3f}", f"{peak / imc[1]:.3f}"]
    if verdict is None:
        cells += ["", ""]
    else:
        headroom = lqr[0] - oracle[0]
        # Where the oracle is no better than the LQR (a fixed base delay) there is no gap to close.
        closed = f"{100 * (lqr[0] - mean) / headroom:.0f}%" if headroom > 0.01 * lqr[0] else "–"
        cells += [verdict, closed]
    line = "| " + " | ".join(cells) + " |"
    print(line, file=sys.stderr)
    return line


def main(argv: list[str] | None = None) -> int:
    """Print (and optionally write) the table."""
    import torch

    torch.set_num_threads(1)
    import agents
    from baselines import PRIVILEGED, make_policy

    parser = argparse.ArgumentParser(prog="python -m research.per_scenario", description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="*", help="model folders or shipped model names")
    parser.add_argument(
        "--seeds",
        action="append",
        default=[],
        metavar="NAME=MODEL,MODEL,...",
        help="the training seeds of one command, scored as their mean (repeatable)",
    )
    parser.add_argument("--episodes", type=int, default=50, help="held-out episodes per id")
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    groups = {}
    for entry in args.seeds:
        name, _, members = entry.partition("=")
        if not name or not members:
            parser.error(f"--seeds must be NAME=MODEL,MODEL,..., got {entry!r}")
        groups[name] = members.split(",")
    models = list(dict.fromkeys(args.models + [m for members in groups.values() for m in members]))
    if not models:
        parser.error("name at least one model (or --seeds)")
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
        for name, path in FACTORIES.items():
            scores[name] = _score(load(path), kwargs, seeds)
        for model in models:
            scores[model] = _score(lambda env, model=model: agents.load(model, env=env), kwargs, seeds)
        imc, lqr, oracle = scores["imc-allpole"], scores["lqr"], scores["lqr-delay-oracle"]

        name_of_id = env_id.split("/")[1]
        for name, (mean, peak) in scores.items():
            agent = name not in BASELINES and name not in FACTORIES
            verdict = ("met" if _meets(mean, peak, imc, lqr) else "missed") if agent else None
            label = f"`{_label(name)}`"
            lines.append(_row(name_of_id, label, (mean, peak), imc, lqr, oracle, verdict))
        for name, members in groups.items():
            mean, peak = (float(np.mean([scores[m][j] for m in members])) for j in (0, 1))
            alone = sum(_meets(*scores[m], imc, lqr) for m in members)
            verdict = f"{'met' if _meets(mean, peak, imc, lqr) else 'missed'}; {alone} of {len(members)} seeds alone"
            lines.append(
                _row(name_of_id, f"`{name}` (mean of {len(members)} seeds)", (mean, peak), imc, lqr, oracle, verdict)
            )
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
