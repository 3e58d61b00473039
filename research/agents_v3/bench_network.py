r"""Give an every-condition agent a network and settings for the bench's plant, picked on validation episodes alone.

::

    python -m research.agents_v3.bench_network --parent runs/ppo-every-s0/supervised \\
        --stages runs/bench-own-s0+runs/bench-own-more-s0,runs/bench-filtered-s0 --every 1000000 \\
        --out runs/ppo-every-s0/bench-plant > research/agents_v3/bench-network-s0.md

``--stages`` are ``sbw-train`` log folders of the parent's network trained on
for the bench's plant (``bench_specialist.yml`` or ``bench_filtered.yml`` on
``SteerByWireBenchRandom-v1``: the bench's plant and sensor under random
references, its own references held out): a run's stages joined by ``+`` (a
later stage's checkpoints count the decisions before it), runs by ``,``. The parent's own network (0
decisions) and every ``--every``-th checkpoint act, with and without the
parent's hold supervisor and with each correction filter of ``--filters``
(:mod:`agents.smoothing`; 0: none), on the first ``--episodes`` validation
episodes of ``SteerByWireBenchRandom-v1``
(``agents.training.selection.SELECTION_SEEDS``: no training seed, no
leaderboard seed, no bench reference), beside ``lqr-delay-estimate`` (the
bench group's best classical controller) on the same episodes. The least mean
error is picked. ``--out`` becomes the parent's model folder with the pick in
``bench/`` and ``agent.plants = {"bench": "bench"}`` (:mod:`agents.plants`):
the parent acts unchanged on every other plant. Prints the table (markdown)
and the pick.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from collections.abc import Iterator
from pathlib import Path

import gymnasium as gym
import numpy as np

from agents.plants import check_plants
from agents.registry import agent_policy
from agents.smoothing import CorrectionFilter
from agents.training.selection import SELECTION_SEEDS, Candidate, candidates, episode_errors, model_folder
from sbw_gym.files import atomic_folder

ENV = dict(gym.spec("sbw_gym/SteerByWireBenchRandom-v1").kwargs)
#: The bench group's best classical controller that reads nothing privileged (``groups.md``).
BEST = "lqr-delay-estimate"


def staged_candidates(parent: Path, runs: str, every: int) -> list[tuple[str, int, object, dict]]:
    """(run, decisions in all, checkpoint, its metadata) of the parent's network and every ``every``-th checkpoint.

    ``runs`` are runs separated by ``,``, each the stages of one run joined by ``+``.
    """
    meta = json.loads((parent / "metadata.json").read_text())
    normalize = parent / "vecnormalize.pkl"
    out = [
        (
            "the parent's network",
            0,
            Candidate(0, parent / "model.zip", normalize if normalize.is_file() else None),
            meta,
        )
    ]
    for run in runs.split(","):
        before = 0
        for stage in (Path(s) for s in run.split("+")):
            meta = json.loads((stage / "model" / "metadata.json").read_text())
            out += [(run.replace("+", " + "), before + c.timesteps, c, meta) for c in candidates(stage, every)]
            before += int(meta["timesteps"])
    return out


def acting_variants(meta: dict, supervisor: dict | None, filters: list[float]) -> Iterator[tuple[bool, float, dict]]:
    """(supervised, filter, metadata) of each bench acting setting tried for a network acting as ``meta`` says.

    Without ``supervisor`` and, if given one, with it; each with every correction filter of ``filters`` (0: none).
    """
    for supervised in (False, True) if supervisor else (False,):
        for lag in filters:
            smoothing = CorrectionFilter(lag).to_dict() if lag > 0 else None
            settings = {"supervisor": supervisor if supervised else None, "correction_filter": smoothing}
            yield supervised, lag, {**meta, "agent": {**meta["agent"], **settings}}


def errors(meta: dict, candidate: object, seeds: list[int]) -> np.ndarray:
    """Mean errors (mrad) per episode of the network ``candidate`` acting as ``meta`` says."""

    def build(env: object) -> object:
        return agent_policy(meta, candidate.network, candidate.normalize, env, "bench")

    return 1e3 * episode_errors(build, ENV, seeds)[0]


def write_model(parent: Path, pick: object, meta: dict, because: str, out: Path) -> None:
    """``out``: the parent's model folder, ``pick`` as its bench network; replaced whole, never half written."""
    with atomic_folder(out) as build:
        shutil.copytree(parent, build, dirs_exist_ok=True)
        model_folder(pick, meta, build / "bench")
        parent_meta = json.loads((parent / "metadata.json").read_text())
        parent_meta["agent"]["plants"] = check_plants({"bench": "bench"}, str(out / "metadata.json"))
        parent_meta["plants_because"] = because
        (build / "metadata.json").write_text(json.dumps(parent_meta, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Print the table, write ``--out``."""
    import torch

    from baselines import make_policy

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--parent", required=True, help="the every-condition agent's model folder")
    parser.add_argument(
        "--stages",
        required=True,
        help="sbw-train log folders of its bench training: a run's stages joined by +, runs by ,",
    )
    parser.add_argument("--out", required=True, help="the model folder to write")
    parser.add_argument("--every", type=int, default=500_000)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--filters", default="0,0.02,0.05,0.1,0.2", help="correction filter time constants (s)")
    args = parser.parse_args(argv)
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be 1-{len(SELECTION_SEEDS)}, got {args.episodes}")
    parent = Path(args.parent)
    supervisor = json.loads((parent / "metadata.json").read_text())["agent"].get("supervisor")
    seeds = list(SELECTION_SEEDS[: args.episodes])
    best = 1e3 * episode_errors(lambda env: make_policy(BEST, env), ENV, seeds)[0].mean()
    rows = []
    filters = [float(f) for f in args.filters.split(",")]
    for run, decisions, candidate, meta in staged_candidates(parent, args.stages, args.every):
        for supervised, lag, acting in acting_variants(meta, supervisor, filters):
            error = float(errors(acting, candidate, seeds).mean())
            rows.append((error, run, decisions, supervised, lag, candidate, acting))
    pick = min(rows, key=lambda r: r[0])
    print(f"`python -m research.agents_v3.bench_network {' '.join(argv if argv is not None else sys.argv[1:])}`")
    print()
    print(f"Mean error (mrad) on {len(seeds)} validation episodes of `SteerByWireBenchRandom-v1` (seeds")
    print(f"{seeds[0]}-{seeds[-1]}), and its ratio to `{BEST}`'s ({best:.3f} mrad) on the same episodes.")
    print()
    print("| network | decisions | supervisor | correction filter (s) | mean error (mrad) | ratio | picked |")
    print("|---|---:|---|---:|---:|---:|---|")
    for row in rows:
        error, run, decisions, supervised, lag = row[:5]
        mark = "yes" if row is pick else ""
        on = "on" if supervised else "off"
        print(f"| {run} | {decisions:,} | {on} | {lag:g} | {error:.3f} | {error / best:.3f} | {mark} |")
    error, run, decisions, supervised, lag, candidate, acting = pick
    network = run if decisions == 0 else f"{decisions:,} decisions of {run}"
    because = (
        f"bench: {network} (supervisor {'on' if supervised else 'off'}, correction filter {lag:g} s), the least mean "
        f"error on {len(seeds)} validation episodes of SteerByWireBenchRandom-v1 ({error:.3f} mrad, "
        f"{error / best:.3f} times {BEST})"
    )
    write_model(parent, candidate, {**acting, "bench_because": because}, because, Path(args.out))
    print()
    print(f"Picked: {because}. Written: `{args.out}`.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
