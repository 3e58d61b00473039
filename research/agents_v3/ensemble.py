r"""Average agents trained apart into one (:mod:`agents.ensemble`), its bench filter picked on validation alone.

::

    python -m research.agents_v3.ensemble runs/ppo-past-every-s0/bench-plant runs/ppo-past-every-s1/bench-plant \
        --out runs/ensemble-s0-s1 > research/agents_v3/ensemble/bench-s0-s1.md

Each argument is an agent's model folder: its own network (the every-condition
one) and, in ``bench/`` (``agent.plants``), its network for the bench's plant,
as ``research.agents_v3.bench_network`` writes it. ``--out`` becomes an
ensemble model folder: the members' own networks in ``member-1/``, ... (their
files as they are, their metadata without ``plants``) acting with the first
agent's settings (base, bound, supervisor), and in ``bench/`` an ensemble of
their bench networks. The agents must share their acting settings but for the
bench networks' supervisor and correction filter: the bench ensemble's own are
the pair (the first agent's supervisor on or off, a filter of ``--filters``,
time constants, 0: none) with the least mean error on the first
``--episodes`` validation episodes of ``SteerByWireBenchRandom-v1``
(``agents.training.selection.SELECTION_SEEDS``: no training seed, no
leaderboard seed, no bench reference), as ``bench_network`` picks one agent's.
Prints that table (markdown). The folder is replaced whole, never half
written; an agent without a bench network, or whose settings differ, is one
line and exit 2.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import gymnasium as gym

from agents.registry import acting_settings, agent_policy
from agents.training.selection import SELECTION_SEEDS, episode_errors
from agents.training.train import record_shipped
from research.agents_v3.bench_network import BEST, ENV, acting_variants
from sbw_gym.files import atomic_folder

#: The bench ensemble's acting settings picked on validation, as for one agent's bench network (the members'
#: own picks differ: supervisor on or off, filters of 0.04-0.07 s).
PICKED = ("supervisor", "correction_filter")

#: The files of a model folder a member keeps (its network, statistics and metadata).
FILES = ("model.zip", "vecnormalize.pkl")


def _meta(folder: Path) -> dict:
    path = folder / "metadata.json"
    if not path.is_file():
        raise ValueError(f"agents must be model folders with a metadata.json, got {str(folder)!r}")
    return json.loads(path.read_text())


def _bench(folder: Path, meta: dict) -> Path:
    """The agent's bench network folder (``agent.plants["bench"]``)."""
    sub = (meta["agent"].get("plants") or {}).get("bench")
    if not sub:
        raise ValueError(f"agents must have a bench network (agent.plants.bench), {folder} has none")
    return folder / sub


def ensemble_meta(metas: list[dict], names: list[str], sources: list[str], picked: tuple[str, ...] = ()) -> dict:
    """The ensemble's metadata: the first member's, acting on the members' mean.

    The members must share their acting settings (:func:`agents.registry.acting_settings`) but for ``picked``.
    """
    first = {key: value for key, value in acting_settings(metas[0]).items() if key not in picked}
    for meta, source in zip(metas[1:], sources[1:], strict=True):
        theirs = {key: value for key, value in acting_settings(meta).items() if key not in picked}
        if theirs != first:
            different = sorted(key for key in first if first[key] != theirs[key])
            raise ValueError(
                f"agents must share their acting settings: {source} differs from {sources[0]} in {different}"
            )
    agent = {key: value for key, value in metas[0]["agent"].items() if key != "plants"}
    agent.update(members=names, normalize_obs=False)
    return {
        **{key: metas[0][key] for key in ("algo", "env_id", "env_kwargs", "versions") if key in metas[0]},
        "kept": "ensemble",
        "members_from": sources,
        # The members' own training, summed: each member's metadata (and its initialized_from) holds its stages.
        "seed": [meta.get("seed") for meta in metas],
        "timesteps": sum(int(meta.get("timesteps", 0)) for meta in metas),
        "wall_time_s": round(sum(float(meta.get("wall_time_s", 0.0)) for meta in metas), 1),
        "cpu_time_s": round(sum(float(meta.get("cpu_time_s", 0.0)) for meta in metas), 1),
        "agent": agent,
    }


def write_members(build: Path, folders: list[Path], metas: list[dict], names: list[str]) -> None:
    """Copy each member's network, statistics and metadata (without ``plants``) into ``build/<name>``."""
    for folder, meta, name in zip(folders, metas, names, strict=True):
        (build / name).mkdir(parents=True)
        for file in FILES:
            if (folder / file).is_file():
                shutil.copy(folder / file, build / name / file)
        own = {**meta, "agent": {key: value for key, value in meta["agent"].items() if key != "plants"}}
        (build / name / "metadata.json").write_text(json.dumps(own, indent=2) + "\n")


def bench_errors(meta: dict, folder: Path, seeds: list[int]) -> float:
    """The mean error (mrad) on the bench episodes ``seeds`` of the ensemble in ``folder``, acting as ``meta`` says."""

    def build(env: object) -> object:
        return agent_policy(meta, folder / "model.zip", None, env, "bench")

    return float(1e3 * episode_errors(build, ENV, seeds)[0].mean())


def main(argv: list[str] | None = None) -> int:
    """Print the bench filter's table, write ``--out``."""
    import torch

    from baselines import make_policy

    torch.set_num_threads(1)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("agents", nargs="+", type=Path, help="agents' model folders, each with bench/ (two or more)")
    parser.add_argument("--out", type=Path, required=True, help="the ensemble's model folder to write")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument(
        "--filters", default="0,0.02,0.03,0.04,0.05,0.06,0.07,0.1", help="bench filter time constants (s)"
    )
    args = parser.parse_args(argv)
    if len(args.agents) < 2:
        parser.error(f"agents: an ensemble needs two or more, got {len(args.agents)}")
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be 1-{len(SELECTION_SEEDS)}, got {args.episodes}")
    names = [f"member-{i + 1}" for i in range(len(args.agents))]
    sources = [str(folder) for folder in args.agents]
    try:
        filters = [float(f) for f in args.filters.split(",")]
        metas = [_meta(folder) for folder in args.agents]
        benches = [_bench(folder, meta) for folder, meta in zip(args.agents, metas, strict=True)]
        bench_metas = [_meta(folder) for folder in benches]
        meta = ensemble_meta(metas, names, sources)
        bench = ensemble_meta(bench_metas, names, [str(folder) for folder in benches], PICKED)
    except ValueError as error:
        parser.error(str(error))
    command = f"python -m research.agents_v3.ensemble {' '.join(argv if argv is not None else sys.argv[1:])}"
    meta.update(name=args.out.name, command=command, validation={"seeds": metas[0]["validation"]["seeds"]})
    meta["agent"]["plants"] = {"bench": "bench"}
    supervisor = meta["agent"].get("supervisor")
    seeds = list(SELECTION_SEEDS[: args.episodes])
    best = 1e3 * episode_errors(lambda env: make_policy(BEST, env), ENV, seeds)[0].mean()
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        write_members(Path(scratch), benches, bench_metas, names)
        for supervised, lag, acting in acting_variants(bench, supervisor, filters):
            rows.append((bench_errors(acting, Path(scratch), seeds), supervised, lag, acting))
    pick = min(rows, key=lambda row: row[0])
    error, supervised, lag, acting = pick
    because = (
        f"bench: the mean of the members' bench networks (supervisor {'on' if supervised else 'off'}, correction "
        f"filter {lag:g} s), the least mean error on {len(seeds)} validation episodes of SteerByWireBenchRandom-v1 "
        f"({error:.3f} mrad, {error / best:.3f} times {BEST})"
    )
    with atomic_folder(args.out) as build:
        write_members(build, args.agents, metas, names)
        write_members(build / "bench", benches, bench_metas, names)
        (build / "bench" / "metadata.json").write_text(
            json.dumps({**acting, "bench_because": because}, indent=2) + "\n"
        )
        (build / "metadata.json").write_text(json.dumps({**meta, "plants_because": because}, indent=2) + "\n")
        # The check episode the tests replay and the validation summary, as for a trained model.
        first, last = meta["validation"]["seeds"]
        env_kwargs = {**gym.spec(meta["env_id"]).kwargs, **meta.get("env_kwargs", {})}
        record_shipped(build, {**meta, "plants_because": because}, env_kwargs, tuple(range(first, last + 1)))
    print(f"`{command}`")
    print()
    print(f"The mean of the bench networks of {', '.join(f'`{s}`' for s in sources)}: mean error (mrad) on")
    print(f"{len(seeds)} validation episodes of `SteerByWireBenchRandom-v1` (seeds {seeds[0]}-{seeds[-1]}), and its")
    print(f"ratio to `{BEST}`'s ({best:.3f} mrad) on the same episodes.")
    print()
    print("| supervisor | correction filter (s) | mean error (mrad) | ratio | picked |")
    print("|---|---:|---:|---:|---|")
    for row in rows:
        on, mark = "on" if row[1] else "off", "yes" if row is pick else ""
        print(f"| {on} | {row[2]:g} | {row[0]:.3f} | {row[0] / best:.3f} | {mark} |")
    print()
    print(f"Picked: {because}. Written: `{args.out}`.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
