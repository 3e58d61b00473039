"""Pick a training run's network by the per-scenario targets on validation episodes: :func:`select`.

::

    python -m agents.training.selection RUN_DIR [RUN_DIR ...] [--every 250000] [--episodes 50] [--ids ID,...]
        [--out FILE]
    python -m agents.training.selection runs/ppo-plain-s*    # the runs of sbw-train --seeds, each on its own

A PPO run's error swings from one checkpoint to the next, and its final
network is one draw of that swing: on the random-all runs the worst
scenario's validation ratio moved between checkpoints 250k decisions apart
by 0.03 in the median and up to a quarter.
This scores every ``every``-th checkpoint of a run (``RUN_DIR/checkpoints``,
the last of which is the final network) on each scenario of
:data:`SCENARIOS`, on the validation episodes
(:data:`SELECTION_SEEDS`: the training's validation seeds
:data:`~agents.training.validation.VALIDATION_SEEDS` first, all apart from the
training seeds, the leaderboard's and the held-out ones of ``research.per_scenario``),
against the paper's IMC and the LQR on the same episodes. It keeps the
checkpoint whose worst :func:`target_ratio` over the scenarios is least, as
``RUN_DIR/selected-model``: a model folder like the final one, whose metadata
records the selection and the check episode of the selected network.
``--ids`` scores other registered ids instead (the network's,
``sbw_gym/SteerByWireNetwork-v1``); a run's checkpoints act on each id made
with the interface arguments of the run's ``env_kwargs`` (``horizon``,
``observe_network``), the IMC and the LQR on the id as registered: the same episodes.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.training.validation import VALIDATION_SEEDS
from sbw_gym.files import atomic_path, write_text_atomic

__all__ = [
    "IMC_MAX",
    "IMC_MEAN",
    "INTERFACE",
    "LQR_MEAN",
    "SCENARIOS",
    "SELECTION_SEEDS",
    "Candidate",
    "candidates",
    "episode_errors",
    "main",
    "model_folder",
    "scenario_score",
    "select",
    "target_ratio",
]

SCENARIOS = ("sbw_gym/SteerByWireRandom-v1", "sbw_gym/SteerByWireRandomPlant-v1", "sbw_gym/SteerByWireJitter-v1")
"""The randomized scenarios an agent for every condition must hold up on: random delay, random plant, jitter."""

LQR_MEAN, IMC_MEAN, IMC_MAX = 0.8, 0.5, 0.9
"""The agents' targets per scenario: mean error at most 0.8x the (non-oracle) LQR's and 0.5x the IMC's,
mean max error at most 0.9x the IMC's."""

INTERFACE = ("horizon", "observe_network")
"""The env arguments of a run's ``env_kwargs`` that change only what the agent sends and sees (no draw)."""

SELECTION_SEEDS = tuple(range(VALIDATION_SEEDS[0], VALIDATION_SEEDS[0] + 200))
"""The episodes a selection may score, 200 per scenario: the training's 50 validation seeds, then the next 150."""

_CHECKPOINT = re.compile(r"model_(\d+)_steps\.zip")


def target_ratio(score: tuple[float, float], imc: tuple[float, float], lqr: tuple[float, float]) -> float:
    """The worst of an agent's three target ratios on one scenario: at most 1 where it meets them all.

    ``score``, ``imc`` and ``lqr`` are (mean error, mean max error) on the same episodes.
    """
    mean, peak = score
    return max(mean / (LQR_MEAN * lqr[0]), mean / (IMC_MEAN * imc[0]), peak / (IMC_MAX * imc[1]))


def episode_errors(build: Callable[[object], object], env_kwargs: dict, seeds: Sequence[int]) -> np.ndarray:
    """The mean errors (row 0) and max errors (row 1) of the controller ``build(env)``, per episode of ``seeds`` (rad).

    The episodes run as one batch; the array's shape is ``(2, len(seeds))``.
    """
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    env = SteerByWireVectorEnv(num_envs=len(seeds), **env_kwargs)
    results = evaluate(build(env), env=env, seeds=list(seeds))
    return np.array([[r.metrics.mean_abs_error for r in results], [r.metrics.max_abs_error for r in results]])


def scenario_score(build: Callable[[object], object], env_kwargs: dict, seeds: Sequence[int]) -> tuple[float, float]:
    """(mean error, mean max error) over the episodes ``seeds`` of the controller ``build(env)``, run as one batch."""
    mean, peak = episode_errors(build, env_kwargs, seeds).mean(axis=1)
    return float(mean), float(peak)


@dataclass(frozen=True)
class Candidate:
    """One checkpoint of a run: its decisions, its network and its normalization statistics (or None)."""

    timesteps: int
    network: Path
    normalize: Path | None


def candidates(run: str | Path, every: int) -> list[Candidate]:
    """The checkpoints of ``run`` (an ``sbw-train`` log folder) at multiples of ``every`` decisions, oldest first."""
    run = Path(run)
    if isinstance(every, bool) or not isinstance(every, int) or every <= 0:
        raise ValueError(f"every must be a positive whole number of decisions, got {every!r}")
    if not (run / "model" / "metadata.json").is_file():
        raise ValueError(f"run must be an sbw-train log folder with model/metadata.json, got {str(run)!r}")
    saved = {}
    for path in (run / "checkpoints").glob("model_*_steps.zip"):
        match = _CHECKPOINT.fullmatch(path.name)
        if match:
            saved[int(match[1])] = path
    found = []
    for timesteps, path in saved.items():
        if timesteps % every == 0:
            statistics = path.with_name(f"model_vecnormalize_{timesteps}_steps.pkl")
            found.append(Candidate(timesteps, path, statistics if statistics.is_file() else None))
    if not found:
        # sbw-train saves every (TrainConfig.checkpoint_freq // n_envs) * n_envs decisions: 49984 apart at 64 envs.
        grid = f"; its checkpoints are {math.gcd(*saved)} decisions apart: pass a multiple of that" if saved else ""
        raise ValueError(f"run {str(run)!r} has no checkpoint at a multiple of {every} decisions in checkpoints/{grid}")
    return sorted(found, key=lambda c: c.timesteps)


def model_folder(candidate: Candidate, metadata: dict, out: Path) -> None:
    """Write ``candidate`` as a model folder ``out`` with ``metadata`` (each file atomically)."""
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "model.zip") as tmp:
        shutil.copy(candidate.network, tmp)
    if candidate.normalize is not None:
        with atomic_path(out / "vecnormalize.pkl") as tmp:
            shutil.copy(candidate.normalize, tmp)
    elif (out / "vecnormalize.pkl").exists():
        (out / "vecnormalize.pkl").unlink()
    write_text_atomic(out / "metadata.json", json.dumps(metadata, indent=2) + "\n")


def _registered(env_ids: Sequence[str]) -> dict[str, dict]:
    """Each id's env keyword arguments as registered."""
    return {env_id: dict(gym.spec(env_id).kwargs) for env_id in env_ids}


def _baselines(scenarios: Mapping[str, dict], seeds: Sequence[int]) -> dict[str, tuple]:
    """Each scenario's (IMC score, LQR score) on ``seeds``."""
    from baselines import make_policy

    def builder(name: str) -> Callable[[object], object]:
        return lambda env: make_policy(name, env)

    return {
        env_id: (scenario_score(builder("imc-allpole"), kwargs, seeds), scenario_score(builder("lqr"), kwargs, seeds))
        for env_id, kwargs in scenarios.items()
    }


def select(
    run: str | Path,
    every: int = 250_000,
    episodes: int = 50,
    scenarios: Mapping[str, dict] | None = None,
    reference: Mapping[str, tuple] | None = None,
    report: Callable[[str], None] = print,
) -> dict:
    """Score ``run``'s checkpoints on the scenarios, write the best as ``run/selected-model``; return the selection.

    Parameters
    ----------
    run
        An ``sbw-train`` log folder (``checkpoints/``, ``model/``).
    every
        Decisions between the checkpoints scored.
    episodes
        Validation episodes per scenario (the first of :data:`SELECTION_SEEDS`).
    scenarios
        Env id -> env keyword arguments (default: each of :data:`SCENARIOS` as registered).
    reference
        Env id -> (IMC score, LQR score) on the same episodes (default: measured here).
    report
        Called with each checkpoint's line as it is scored.
    """
    import agents
    from agents.training.train import record_shipped

    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= len(SELECTION_SEEDS):
        raise ValueError(f"episodes must be a whole number from 1 to {len(SELECTION_SEEDS)}, got {episodes!r}")
    run = Path(run)
    found = candidates(run, every)
    scenarios = dict(scenarios) if scenarios is not None else _registered(SCENARIOS)
    seeds = SELECTION_SEEDS[:episodes]
    reference = reference if reference is not None else _baselines(scenarios, seeds)
    metadata = json.loads((run / "model" / "metadata.json").read_text())
    trained = metadata.get("env_kwargs") or {}
    interface = {key: trained[key] for key in INTERFACE if key in trained}
    scored = []
    with tempfile.TemporaryDirectory() as scratch:
        for candidate in found:
            folder = Path(scratch) / f"{run.name}-{candidate.timesteps}"  # (networks load cached by path)
            model_folder(candidate, {**metadata, "name": run.name, "timesteps": candidate.timesteps}, folder)
            ratios = {}
            for env_id, kwargs in scenarios.items():
                build = lambda env, path=str(folder): agents.load(path, env=env)  # noqa: E731
                score = scenario_score(build, {**kwargs, **interface}, seeds)
                ratios[env_id] = target_ratio(score, *reference[env_id])
            scored.append((max(ratios.values()), candidate, ratios))
            cells = " | ".join(f"{r:.3f}" for r in ratios.values())
            report(f"| {run.name} | {candidate.timesteps} | {cells} | {max(ratios.values()):.3f} |")
    worst, best, ratios = min(scored, key=lambda entry: entry[0])
    selection = {
        "every": every,
        "validation_seeds": [seeds[0], seeds[-1]],
        "timesteps": best.timesteps,
        "worst_target_ratio": worst,
        "target_ratios": ratios,
        "scored": [{"timesteps": c.timesteps, "worst_target_ratio": w} for w, c, _ in scored],
    }
    out = run / "selected-model"
    meta = {**metadata, "name": out.name, "timesteps": best.timesteps, "kept": "selected", "selection": selection}
    model_folder(best, meta, out)
    env_kwargs = {**gym.spec(meta["env_id"]).kwargs, **meta.get("env_kwargs", {})}
    first, last = meta["validation"]["seeds"]
    record_shipped(out, meta, env_kwargs, tuple(range(first, last + 1)))
    return selection


def main(argv: list[str] | None = None) -> int:
    """Select the network of each run named, printing each checkpoint's target ratios."""
    import torch

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser(prog="python -m agents.training.selection", description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="sbw-train log folders (with checkpoints/ and model/)")
    parser.add_argument("--every", type=int, default=250_000, help="decisions between the checkpoints scored")
    parser.add_argument(
        "--episodes", type=int, default=50, help="validation episodes per scenario (1-200; default 50, the training's)"
    )
    parser.add_argument(
        "--ids",
        default=",".join(SCENARIOS),
        help=f"registered env ids, comma-separated (default: {','.join(SCENARIOS)})",
    )
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    ids = tuple(part.strip() for part in args.ids.split(",") if part.strip())
    unknown = [env_id for env_id in ids if env_id not in gym.registry]
    if not ids or unknown:
        parser.error(f"--ids must name registered env ids, comma-separated; not registered: {unknown or args.ids!r}")
    try:
        for run in args.runs:
            candidates(run, args.every)
        if not 1 <= args.episodes <= len(SELECTION_SEEDS):
            raise ValueError(f"--episodes must be from 1 to {len(SELECTION_SEEDS)}, got {args.episodes}")
    except ValueError as error:
        parser.error(str(error))
    names = " | ".join(f"{e.split('/')[1]} worst ratio" for e in ids)
    lines = [
        f"`python -m agents.training.selection {' '.join(sys.argv[1:] if argv is None else argv)}`: each checkpoint's "
        f"worst target ratio per scenario on {args.episodes} validation episodes (at most 1: every target met).",
        "",
        f"| run | decisions | {names} | worst |",
        "|---|---:|" + "---:|" * len(ids) + "---:|",
    ]

    def report(line: str) -> None:
        print(line, flush=True)
        lines.append(line)

    seeds = SELECTION_SEEDS[: args.episodes]
    scenarios = _registered(ids)
    reference = _baselines(scenarios, seeds)
    chosen = []
    for run in args.runs:
        selection = select(run, args.every, args.episodes, scenarios, reference=reference, report=report)
        chosen.append(
            f"- `{run / 'selected-model'}`: {selection['timesteps']} decisions, worst target ratio "
            f"{selection['worst_target_ratio']:.3f}"
        )
    lines += ["", "Selected:", "", *chosen]
    print("\n".join(chosen))
    if args.out:
        write_text_atomic(args.out, "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
