r"""``sbw-ensemble``: ship several trained models of one configuration as one agent, their decisions averaged.

::

    sbw-ensemble --out agents/models/ppo-residual-robust-ensemble \
        runs/ppo-residual-robust-s0/model runs/ppo-residual-robust-s1/model runs/ppo-residual-robust-s2/model

The members are folders ``sbw-train`` wrote, alike in everything the agent
does with its network (algorithm, env, observation design, base controller,
correction bound, normalization), typically the same command with other
``--seed``\ s. The output folder holds a copy of each (``member-0/``, ...) and
a ``metadata.json`` like a trained model's: the command, the members (where
they came from, their seeds, commands and validation scores), the training
they took in all, package versions, the ensemble's own validation metrics on
the training env's validation set and its check episode, which the tests
replay. The folder is built beside its target and moved into place whole.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.registry import ModelFileError, acting_settings, read_metadata
from sbw_gym.files import write_text_atomic

__all__ = ["build", "main"]


def _acting(meta: dict[str, Any]) -> dict[str, Any]:
    """What a member must share with the others for one feature record and base to serve them all."""
    return {"env_id": meta.get("env_id"), "env_kwargs": meta.get("env_kwargs"), **acting_settings(meta)}


def _members(folders: Sequence[str | os.PathLike]) -> list[dict[str, Any]]:
    """The members' metadata, after checking each is a single feed-forward model like the first."""
    if len(folders) < 2:
        raise ValueError(f"members must name at least two model folders, got {len(folders)}")
    metas = []
    for folder in folders:
        path = Path(folder)
        if not (path / "metadata.json").is_file():
            raise ValueError(f"members must be model folders with a metadata.json, got {str(folder)!r}")
        meta = read_metadata(str(path))
        if "members" in meta:
            raise ValueError(f"members must be single models, but {str(folder)!r} is an ensemble")
        if meta.get("algo") == "recurrentppo":
            raise ValueError(f"members must be feed-forward models, but {str(folder)!r} is recurrent (recurrentppo)")
        for name in ("model.zip", *(("vecnormalize.pkl",) if meta["agent"].get("normalize_obs") else ())):
            if not (path / name).is_file():
                raise ModelFileError(f"model file {path / name} is missing")
        metas.append(meta)
    first = _acting(metas[0])
    for folder, meta in zip(folders[1:], metas[1:], strict=True):
        for key, value in _acting(meta).items():
            if value != first[key]:
                raise ValueError(
                    f"members must share {key}: {str(folders[0])!r} has {first[key]!r}, {str(folder)!r} has {value!r}"
                )
    return metas


def build(
    out: str | os.PathLike,
    members: Sequence[str | os.PathLike],
    command: str,
    eval_episodes: int = 50,
) -> dict[str, Any]:
    """Write the ensemble of the model folders ``members`` to ``out``; its metadata.

    Raises
    ------
    ValueError
        When fewer than two members are named, one is not a single feed-forward
        model folder, or they differ in algorithm, env or agent settings.
    ModelFileError
        When a member's file is missing or corrupt.
    """
    import gymnasium as gym

    from agents.registry import load
    from agents.residual import DEFAULT_BASE, base_controller, design_env
    from agents.train import CHECK_SEED, package_versions
    from agents.validation import VALIDATION_SEEDS, summarize
    from sbw_gym.evaluation import evaluate

    if not 1 <= eval_episodes <= len(VALIDATION_SEEDS):
        raise ValueError(f"eval_episodes must be in [1, {len(VALIDATION_SEEDS)}], got {eval_episodes!r}")
    metas = _members(members)
    first = metas[0]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}."))
    try:
        listed = []
        for index, (folder, meta) in enumerate(zip(members, metas, strict=True)):
            name = f"member-{index}"
            (staging / name).mkdir()
            for file in ("model.zip", "vecnormalize.pkl", "metadata.json"):
                if (Path(folder) / file).is_file():
                    shutil.copy(Path(folder) / file, staging / name / file)
            listed.append(
                {
                    "folder": name,
                    "from": str(folder),
                    "seed": meta.get("seed"),
                    "command": meta.get("command"),
                    "timesteps": meta.get("timesteps"),
                    "validation": meta.get("validation", {}).get("shipped"),
                }
            )
        env_kwargs = {**gym.spec(first["env_id"]).kwargs, **first.get("env_kwargs", {})}
        seeds = VALIDATION_SEEDS[:eval_episodes]
        imc_policy = base_controller(design_env(first["env_id"], first.get("env_kwargs")), DEFAULT_BASE)
        imc = summarize(evaluate(imc_policy, seeds=seeds, env_kwargs=env_kwargs))
        meta = {
            "name": out.name,
            "algo": first["algo"],
            "env_id": first["env_id"],
            "env_kwargs": first.get("env_kwargs", {}),
            "agent": first["agent"],
            "members": listed,
            "command": command,
            "seed": [m["seed"] for m in listed],
            "timesteps": sum(int(m.get("timesteps") or 0) for m in metas),
            "wall_time_s": round(sum(float(m.get("wall_time_s") or 0.0) for m in metas), 1),
            "versions": package_versions(),
        }
        write_text_atomic(staging / "metadata.json", json.dumps(meta, indent=2) + "\n")
        policy = load(str(staging))
        ensemble = summarize(evaluate(policy, seeds=seeds, env_kwargs=env_kwargs))
        meta["validation"] = {
            "seeds": [seeds[0], seeds[-1]],
            "imc_mean_abs_error": imc["mean_abs_error"],
            "shipped": ensemble,
        }
        check = evaluate(policy, seeds=(CHECK_SEED,), env_kwargs=env_kwargs)[0]
        meta["check"] = {"seed": CHECK_SEED, "env_id": first["env_id"], "metrics": check.metrics._asdict()}
        write_text_atomic(staging / "metadata.json", json.dumps(meta, indent=2) + "\n")
        _replace_folder(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging)
    return meta


def _replace_folder(staging: Path, out: Path) -> None:
    """Move the finished ``staging`` folder to ``out``, an older ``out`` aside first and then removed."""
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old."))
        os.replace(out, old / out.name)
    os.replace(staging, out)
    if old is not None:
        shutil.rmtree(old)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sbw-ensemble", description=__doc__.split("\n\n")[0].strip("`: r"))
    parser.add_argument("members", nargs="+", help="model folders written by sbw-train (at least two, alike)")
    parser.add_argument("--out", required=True, help="the ensemble's model folder (e.g. agents/models/NAME)")
    parser.add_argument("--eval-episodes", type=int, default=50, help="validation episodes to score it on (<= 50)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``sbw-ensemble``."""
    import torch

    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    torch.set_num_threads(1)
    command = " ".join(["sbw-ensemble", *(shlex.quote(a) for a in argv)])
    meta = build(args.out, args.members, command, args.eval_episodes)
    shipped, imc = meta["validation"]["shipped"], meta["validation"]["imc_mean_abs_error"]
    print(
        f"saved {meta['name']} ({len(meta['members'])} members): validation mean |e| "
        f"{shipped['mean_abs_error']:.5f} rad ({shipped['mean_abs_error'] / imc:.3f}x the IMC), "
        f"max |e| {shipped['max_abs_error']:.5f} rad"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
