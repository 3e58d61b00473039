r"""Learning curves: decisions against the validation ratio to the LQR, over the seeds of each recipe.

::

    python -m research.agents_v3.learning_curves --recipe NAME=RUN[,RUN ...] [--recipe ...] \\
        [--reference MODEL_DIR] [--every 250000] [--episodes 20] [--ids ID,...] [--out DIR]

Each recipe is the ``sbw-train`` log folders of its seeds. A seed trained in
stages (``sbw-train --init`` from the stage before) is its stages' folders
joined by ``+``, ``STAGE1+STAGE2``: a later stage's checkpoints count the
decisions of the stages before it (their saved models' ``timesteps``). Every checkpoint
at a multiple of ``every`` decisions of every seed acts on the first
``episodes`` validation episodes of each id (the selection's seeds,
:data:`agents.training.selection.SELECTION_SEEDS`: apart from training, the
leaderboard and the held-out comparison seeds), and so does the LQR. A
recipe's point at a checkpoint is the ratio of its seeds' mean error (each
episode's error averaged over the seeds) to the LQR's on the same episodes,
with its 95% paired bootstrap interval over the episodes
(:func:`leaderboard.intervals.ratio_interval`), and the seeds' spread (the
least and greatest single seed's ratio). ``--reference`` adds a shipped
model's ratios at its decisions, the mark to reach. Writes
``learning-curves.json`` (every number), ``learning-curves.md`` (the command
on its first line) and ``learning-curves.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.training.selection import (
    INTERFACE,
    SCENARIOS,
    SELECTION_SEEDS,
    candidates,
    episode_errors,
    model_folder,
)
from leaderboard.intervals import ratio_interval
from sbw_gym.files import atomic_path, write_text_atomic


def _errors(folder: str, scenarios: dict, seeds: tuple[int, ...], interface: dict) -> dict[str, list[float]]:
    import agents

    def build(env: object) -> object:
        return agents.load(folder, env=env)

    return {env_id: episode_errors(build, {**kw, **interface}, seeds)[0].tolist() for env_id, kw in scenarios.items()}


def run_curve(run: Path, every: int, scenarios: dict, seeds: tuple[int, ...]) -> dict[int, dict[str, list[float]]]:
    """Decisions -> id -> the per-episode mean errors of ``run``'s checkpoint there."""
    metadata = json.loads((run / "model" / "metadata.json").read_text())
    interface = {k: v for k, v in (metadata.get("env_kwargs") or {}).items() if k in INTERFACE}
    curve = {}
    with tempfile.TemporaryDirectory() as scratch:
        for candidate in candidates(run, every):
            folder = Path(scratch) / f"{run.name}-{candidate.timesteps}"
            model_folder(candidate, {**metadata, "name": run.name, "timesteps": candidate.timesteps}, folder)
            curve[candidate.timesteps] = _errors(str(folder), scenarios, seeds, interface)
            print(f"{run.name} {candidate.timesteps}", file=sys.stderr, flush=True)
    return curve


def staged_curve(stages: list[Path], every: int, scenarios: dict, seeds: tuple[int, ...]) -> dict:
    """:func:`run_curve` of a seed trained in ``stages``, each stage's decisions after those of the stages before."""
    curve: dict[int, dict[str, list[float]]] = {}
    before = 0
    for stage in stages:
        curve.update({before + k: v for k, v in run_curve(stage, every, scenarios, seeds).items()})
        before += int(json.loads((stage / "model" / "metadata.json").read_text())["timesteps"])
    return curve


def points(curves: list[dict], lqr: dict[str, list[float]]) -> list[dict]:
    """The recipe's points: at each decisions every seed has, per id the ratio interval and the seeds' spread."""
    shared = sorted(set.intersection(*(set(c) for c in curves)))
    out = []
    for decisions in shared:
        row: dict = {"decisions": decisions, "ids": {}}
        for env_id, base in lqr.items():
            per_seed = np.array([c[decisions][env_id] for c in curves])
            interval = ratio_interval(per_seed.mean(axis=0), base)
            single = [float(np.mean(s) / np.mean(base)) for s in per_seed]
            spread = [min(single), max(single)]
            row["ids"][env_id] = {"ratio": interval.mean, "low": interval.low, "high": interval.high, "spread": spread}
        row["worst"] = max(v["ratio"] for v in row["ids"].values())
        out.append(row)
    return out


def _figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ids = result["ids"]
    fig, axes = plt.subplots(1, len(ids), figsize=(4.2 * len(ids), 3.6), sharey=True, squeeze=False)
    for ax, env_id in zip(axes[0], ids, strict=True):
        for k, (name, recipe) in enumerate(result["recipes"].items()):
            x = np.array([p["decisions"] for p in recipe["points"]]) / 1e6
            r = np.array([p["ids"][env_id]["ratio"] for p in recipe["points"]])
            lo = np.array([p["ids"][env_id]["low"] for p in recipe["points"]])
            hi = np.array([p["ids"][env_id]["high"] for p in recipe["points"]])
            color = f"C{k}"
            ax.plot(x, r, "o-", color=color, label=f"{name} ({len(recipe['runs'])} seeds)", markersize=3)
            ax.fill_between(x, lo, hi, color=color, alpha=0.2, linewidth=0)
        reference = result.get("reference")
        if reference:
            ax.plot(
                reference["decisions"] / 1e6, reference["ids"][env_id], "k*", markersize=10, label=reference["name"]
            )
            ax.axhline(reference["ids"][env_id], color="k", linewidth=0.8, linestyle=":")
        ax.axhline(1.0, color="0.5", linewidth=0.8)
        ax.set_title(env_id.split("/")[-1], fontsize=10)
        ax.set_xlabel("decisions (millions)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("mean error / the LQR's (validation)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def _report(result: dict, command: str) -> str:
    ids = result["ids"]
    head = " | ".join(env_id.split("/")[-1] for env_id in ids)
    lines = [
        f"`{command}`",
        "",
        f"Mean error over the LQR's on the first {result['episodes']} validation episodes of each id (95% paired "
        "bootstrap interval over the episodes; the seeds' spread: the least and greatest single seed). Worst: the "
        "greatest of the ids' ratios.",
        "",
    ]
    reference = result.get("reference")
    if reference:
        cells = " | ".join(f"{reference['ids'][i]:.3f}" for i in ids)
        lines += [f"The mark, `{reference['name']}` at {reference['decisions']:,} decisions: {cells}.", ""]
    lines += [f"| recipe | decisions | {head} | worst |", "|---|---:|" + "---|" * len(ids) + "---:|"]
    for name, recipe in result["recipes"].items():
        for p in recipe["points"]:
            cells = " | ".join(
                f"{p['ids'][i]['ratio']:.3f} [{p['ids'][i]['low']:.3f}, {p['ids'][i]['high']:.3f}] "
                f"({p['ids'][i]['spread'][0]:.3f}-{p['ids'][i]['spread'][1]:.3f})"
                for i in ids
            )
            lines.append(f"| {name} | {p['decisions']:,} | {cells} | {p['worst']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Score the recipes' checkpoints and write the curves."""
    import torch

    torch.set_num_threads(1)
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(
        prog="python -m research.agents_v3.learning_curves", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--recipe", action="append", required=True, metavar="NAME=RUN[,RUN...]", help="a recipe's seeds"
    )
    parser.add_argument("--reference", type=Path, help="a model folder whose ratios are the mark")
    parser.add_argument("--every", type=int, default=250_000, help="decisions between the checkpoints scored")
    parser.add_argument(
        "--episodes", type=int, default=20, help=f"validation episodes per id (1-{len(SELECTION_SEEDS)})"
    )
    parser.add_argument("--ids", default=",".join(SCENARIOS), help="registered env ids, comma-separated")
    parser.add_argument("--out", type=Path, default=Path("research/agents_v3"), help="folder of the outputs")
    args = parser.parse_args(argv)
    ids = [i.strip() for i in args.ids.split(",") if i.strip()]
    unknown = [i for i in ids if i not in gym.registry]
    if not ids or unknown:
        parser.error(f"--ids must name registered env ids; not registered: {unknown or args.ids!r}")
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be from 1 to {len(SELECTION_SEEDS)}, got {args.episodes}")
    recipes = {}
    for text in args.recipe:
        name, _, runs = text.partition("=")
        if not name or not runs:
            parser.error(f"--recipe must be NAME=RUN[,RUN...], got {text!r}")
        recipes[name] = [[Path(stage) for stage in r.split("+")] for r in runs.split(",")]
        for stages in recipes[name]:
            for run in stages:
                try:
                    candidates(run, args.every)
                except ValueError as error:
                    parser.error(f"--recipe {name}: {error}")
    seeds = SELECTION_SEEDS[: args.episodes]
    scenarios = {env_id: dict(gym.spec(env_id).kwargs) for env_id in ids}
    from baselines import make_policy

    lqr = {
        env_id: episode_errors(lambda env: make_policy("lqr", env), kw, seeds)[0].tolist()
        for env_id, kw in scenarios.items()
    }
    result: dict = {"ids": ids, "episodes": args.episodes, "every": args.every, "lqr": lqr, "recipes": {}}
    if args.reference:
        meta = json.loads((args.reference / "metadata.json").read_text())
        errors = _errors(str(args.reference), scenarios, seeds, {})
        result["reference"] = {
            "name": meta.get("name", args.reference.name),
            "decisions": int(meta["timesteps"]),
            "ids": {i: float(np.mean(errors[i]) / np.mean(lqr[i])) for i in ids},
        }
    for name, runs in recipes.items():
        curves = [staged_curve(stages, args.every, scenarios, seeds) for stages in runs]
        labels = ["+".join(str(stage) for stage in stages) for stages in runs]
        result["recipes"][name] = {"runs": labels, "curves": curves, "points": points(curves, lqr)}
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "learning-curves.json", json.dumps(result, indent=1) + "\n")
    text = _report(result, " ".join(["python -m research.agents_v3.learning_curves", *argv]))
    write_text_atomic(args.out / "learning-curves.md", text)
    _figure(result, args.out / "learning-curves.png")
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
