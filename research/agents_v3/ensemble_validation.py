r"""Agents and their ensembles on validation episodes alone: each one's target ratios, as the selection scores them.

::

    python -m research.agents_v3.ensemble_validation runs/ppo-past-every-s0/bench-plant runs/ensemble-s0-s1 ... \
        --out research/agents_v3/ensemble/validation.md

Each model folder (an agent, or an ensemble of :mod:`research.agents_v3.ensemble`)
acts, as ``agents.load`` builds it, on the first ``--episodes`` validation
episodes (``agents.training.selection.SELECTION_SEEDS``: no training seed, no
leaderboard seed) of the four ids the shipped agent was selected on, scored by
:func:`agents.training.selection.target_ratio` against the IMC and the LQR on
the same episodes (at most 1: every target met), and on those of
``SteerByWireBenchRandom-v1`` (its mean error over ``lqr-delay-estimate``'s, the
bench pick's measure). The worst target ratio is the selection's rule.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import agents
from agents.training.selection import (
    SELECTION_SEEDS,
    _baselines,
    _registered,
    episode_errors,
    scenario_score,
    target_ratio,
)
from research.agents_v3.bench_network import BEST, ENV
from sbw_gym.files import write_text_atomic

#: The ids the shipped agent's network was selected on (``past/selection-ppo-past-every-s*.md``).
IDS = (
    "sbw_gym/SteerByWireRandom-v1",
    "sbw_gym/SteerByWireRandomPlant-v1",
    "sbw_gym/SteerByWireJitter-v1",
    "sbw_gym/SteerByWireNetwork-v1",
)


def table(folders: list[Path], episodes: int) -> str:
    """The markdown table: one row per folder, its target ratio per id, its bench ratio and its worst target ratio."""
    from baselines import make_policy

    seeds = SELECTION_SEEDS[:episodes]
    scenarios = _registered(IDS)
    reference = _baselines(scenarios, seeds)
    bench_best = episode_errors(lambda env: make_policy(BEST, env), ENV, seeds)[0].mean()
    head = " | ".join(f"{env_id.split('/')[-1]} worst ratio" for env_id in IDS)
    lines = [
        f"| model | {head} | worst | SteerByWireBenchRandom-v1 over `{BEST}` |",
        "|---|" + "---:|" * (len(IDS) + 2),
    ]
    for folder in folders:

        def build(env: object, path: str = str(folder)) -> object:
            return agents.load(path, env=env)

        ratios = [target_ratio(scenario_score(build, scenarios[i], seeds), *reference[i]) for i in IDS]
        bench = episode_errors(build, ENV, seeds)[0].mean() / bench_best
        cells = " | ".join(f"{ratio:.3f}" for ratio in ratios)
        lines.append(f"| `{folder}` | {cells} | {max(ratios):.3f} | {bench:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print the table (and write it to ``--out``)."""
    import torch

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folders", nargs="+", type=Path, help="model folders: agents or ensembles")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--out", type=Path, help="a markdown file to write the table to")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be 1-{len(SELECTION_SEEDS)}, got {args.episodes}")
    for folder in args.folders:
        if not (folder / "metadata.json").is_file():
            parser.error(f"folders must be model folders with a metadata.json, got {str(folder)!r}")
    command = f"`python -m research.agents_v3.ensemble_validation {' '.join(sys.argv[1:] if argv is None else argv)}`"
    seeds = SELECTION_SEEDS[: args.episodes]
    text = (
        f"{command}\n\nEach model's worst target ratio per id on {args.episodes} validation episodes (seeds "
        f"{seeds[0]}-{seeds[-1]}; at most 1: every target met), and its mean error over `{BEST}`'s on the same "
        f"episodes of `SteerByWireBenchRandom-v1`.\n\n{table(args.folders, args.episodes)}"
    )
    print(text, end="")
    if args.out is not None:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
