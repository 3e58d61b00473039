"""Agents against the LQR and the IMC on each randomized scenario, and where the delay oracle sits.

::

    python -m research.per_scenario MODEL_DIR_OR_NAME ... [--seeds NAME=MODEL,MODEL,...] [--episodes 50]
        [--jobs 1] [--ids ID,ID,...] [--out FILE]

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
alone, and below the table how precise that mean's ratio to the LQR is: its
95% interval over the episodes (the bootstrap of :mod:`leaderboard.intervals`,
shared with the leaderboard), rliable's probability that an episode of the
agent beats the LQR's, and the spread over the seeds (the standard error of
their mean). Records printed before this version show a bootstrap standard
deviation instead of the interval. A model may be a glob pattern of model
folders, so the runs of ``sbw-train --seeds`` go in as one group:
``--seeds 'ppo=runs/ppo-plain-s*/model'``.

``--ids`` scores other registered ids instead (``sbw_gym/SteerByWireNetwork-v1``).
An agent acts on the id made with the interface arguments its metadata's
``env_kwargs`` name (``horizon``, ``observe_network``: what it sends and
sees, drawing nothing, so that its episodes are the classical controllers'
episodes); and below the table every agent's mean error is set against the
best classical controller's on that id (the least mean error of the
non-privileged baselines and residual bases scored): the ratio, its 95%
interval over the episodes and rliable's probability of improvement per episode.
"""

from __future__ import annotations

import argparse
import glob
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.training.selection import INTERFACE, SCENARIOS, episode_errors, target_ratio
from leaderboard.intervals import probability_of_improvement, ratio_interval
from sbw_gym.entry_points import load
from sbw_gym.files import write_text_atomic

__all__ = ["IDS", "main"]

IDS = SCENARIOS
HELD_OUT_SEED = 300_000
MAX_EPISODES = 100_000  # the held-out seeds stop short of the research experiments' (400000 on)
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


def _spread_line(env_name: str, name: str, members: list[str], errors: dict, lqr: np.ndarray) -> str:
    """How precise a seed group's mean error over the LQR's is: over the episodes and over the seeds."""
    ratios = [errors[m][0].mean() / lqr.mean() for m in members]
    group = np.mean([errors[m][0] for m in members], axis=0)
    interval = ratio_interval(group, lqr)
    where = (
        f"[{interval.low:.3f}, {interval.high:.3f}] over the {interval.n} episodes (95% bootstrap interval, "
        "leaderboard.intervals)"
        if not np.isnan(interval.low)
        else f"no interval over {interval.n} episodes"
    )
    line = (
        f"- {env_name}, `{name}`: mean / LQR {np.mean(ratios):.3f}, {where}, probability of improvement over the "
        f"LQR per episode {probability_of_improvement(-group, -lqr):.2f} (rliable)"
    )
    if len(members) > 1:
        spread = np.std(ratios, ddof=1) / np.sqrt(len(members))
        line += (
            f", +-{spread:.3f} over the seeds (standard error of the mean of {len(members)}; "
            f"the seeds {min(ratios):.3f}-{max(ratios):.3f})"
        )
    return line


def interface_kwargs(name: str) -> dict:
    """The interface arguments (:data:`INTERFACE`) of the agent ``name``'s env, from its metadata's ``env_kwargs``."""
    from agents.registry import read_metadata

    kwargs = read_metadata(name).get("env_kwargs") or {}
    return {key: kwargs[key] for key in INTERFACE if key in kwargs}


def _errors(env_id: str, name: str, seeds: list[int]) -> np.ndarray:
    """Per-episode errors (:func:`episode_errors`) of the baseline, residual base or model ``name`` on ``env_id``."""
    import torch

    torch.set_num_threads(1)
    import agents
    from baselines import env_arguments, make_policy

    kwargs = dict(gym.spec(env_id).kwargs)
    if name in BASELINES:
        return episode_errors(lambda env: make_policy(name, env), {**kwargs, **env_arguments(name)}, seeds)
    if name in FACTORIES:
        return episode_errors(load(FACTORIES[name]), kwargs, seeds)
    return episode_errors(lambda env: agents.load(name, env=env), {**kwargs, **interface_kwargs(name)}, seeds)


def _all_errors(tasks: list[tuple[str, str]], seeds: list[int], jobs: int) -> dict[tuple[str, str], np.ndarray]:
    """Each (id, policy) task's per-episode errors, scored in ``jobs`` processes.

    Each evaluation runs on its own, so the numbers are the same for any ``jobs``.
    """
    if jobs == 1:
        return {task: _errors(*task, seeds) for task in tasks}
    ids, names = zip(*tasks, strict=True)
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        return dict(zip(tasks, pool.map(_errors, ids, names, [seeds] * len(tasks)), strict=True))


def _best_line(env_name: str, label: str, agent: np.ndarray, errors: dict, classical: list[str]) -> str:
    """An agent's (or seed group's) per-episode mean errors against the best classical controller's on one id."""
    best = min(classical, key=lambda name: errors[name][0].mean())
    reference = errors[best][0]
    interval = ratio_interval(agent, reference)
    where = (
        f"[{interval.low:.3f}, {interval.high:.3f}]" if not np.isnan(interval.low) else f"no interval ({interval.n})"
    )
    return (
        f"- {env_name}, {label}: mean / `{best}`'s {agent.mean() / reference.mean():.3f}, {where} over the "
        f"{interval.n} episodes (95% bootstrap interval), probability of improvement per episode "
        f"{probability_of_improvement(-agent, -reference):.2f} (rliable)"
    )


def _expanded(models: list[str]) -> list[str]:
    """``models`` with each glob pattern (``runs/ppo-plain-s*/model``) replaced by the folders it matches, sorted.

    A pattern that matches nothing raises ``ValueError`` naming it.
    """
    out = []
    for model in models:
        if not glob.has_magic(model):
            out.append(model)
            continue
        found = sorted(glob.glob(model))
        if not found:
            raise ValueError(f"{model!r} matches no model folder")
        out.extend(found)
    return out


def main(argv: list[str] | None = None) -> int:
    """Print (and optionally write) the table."""
    parser = argparse.ArgumentParser(prog="python -m research.per_scenario", description=__doc__.split("\n\n")[0])
    parser.add_argument("models", nargs="*", help="model folders (or glob patterns of them) or shipped model names")
    parser.add_argument(
        "--seeds",
        action="append",
        default=[],
        metavar="NAME=MODEL,MODEL,...",
        help="the training seeds of one command, scored as their mean (repeatable); a MODEL may be a glob pattern "
        "such as 'runs/ppo-plain-s*/model'",
    )
    parser.add_argument("--episodes", type=int, default=50, help=f"held-out episodes per id (1-{MAX_EPISODES})")
    parser.add_argument("--jobs", type=int, default=1, help="processes that score the policies (default 1)")
    parser.add_argument(
        "--ids", help=f"registered env ids to score, comma-separated (default: {','.join(IDS)})", default=",".join(IDS)
    )
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    ids = tuple(part.strip() for part in args.ids.split(",") if part.strip())
    unknown = [env_id for env_id in ids if env_id not in gym.registry]
    if not ids or unknown:
        parser.error(f"--ids must name registered env ids, comma-separated; not registered: {unknown or args.ids!r}")
    if not 1 <= args.episodes <= MAX_EPISODES:
        parser.error(f"--episodes must be from 1 to {MAX_EPISODES}, got {args.episodes}")
    if args.jobs < 1:
        parser.error(f"--jobs must be a whole number of processes >= 1, got {args.jobs}")
    groups = {}
    try:
        for entry in args.seeds:
            name, _, members = entry.partition("=")
            if not name or not members:
                parser.error(f"--seeds must be NAME=MODEL,MODEL,..., got {entry!r}")
            groups[name] = _expanded(members.split(","))
        models = list(dict.fromkeys(_expanded(args.models) + [m for members in groups.values() for m in members]))
    except ValueError as error:
        parser.error(str(error))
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
    names = [*BASELINES, *FACTORIES, *models]
    measured = _all_errors([(env_id, name) for env_id in ids for name in names], seeds, args.jobs)
    from baselines import PRIVILEGED

    classical = [name for name in (*BASELINES, *FACTORIES) if name not in PRIVILEGED]
    spreads, bests = [], []
    for env_id in ids:
        errors = {name: measured[env_id, name] for name in names}  # name -> per-episode (mean, max) errors
        scores = {name: tuple(float(x) for x in e.mean(axis=1)) for name, e in errors.items()}
        imc, lqr, oracle = scores["imc-allpole"], scores["lqr"], scores["lqr-delay-oracle"]

        name_of_id = env_id.split("/")[1]
        for name, (mean, peak) in scores.items():
            agent = name not in BASELINES and name not in FACTORIES
            verdict = ("met" if _meets(mean, peak, imc, lqr) else "missed") if agent else None
            label = f"`{_label(name)}`"
            lines.append(_row(name_of_id, label, (mean, peak), imc, lqr, oracle, verdict))
            if agent:
                bests.append(_best_line(name_of_id, label, errors[name][0], errors, classical))
        for name, members in groups.items():
            mean, peak = (float(np.mean([scores[m][j] for m in members])) for j in (0, 1))
            alone = sum(_meets(*scores[m], imc, lqr) for m in members)
            verdict = f"{'met' if _meets(mean, peak, imc, lqr) else 'missed'}; {alone} of {len(members)} seeds alone"
            lines.append(
                _row(name_of_id, f"`{name}` (mean of {len(members)} seeds)", (mean, peak), imc, lqr, oracle, verdict)
            )
            spreads.append(_spread_line(name_of_id, name, members, errors, errors["lqr"][0]))
            group = np.mean([errors[m][0] for m in members], axis=0)
            bests.append(_best_line(name_of_id, f"`{name}` (mean of {len(members)} seeds)", group, errors, classical))
    lines += ["", "Each agent's mean error against the best classical controller's on the same episodes:", "", *bests]
    if spreads:
        lines += ["", "How precise each seed group's mean error over the LQR's is:", "", *spreads]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
