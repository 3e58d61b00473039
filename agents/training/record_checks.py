"""Record the check episode of every shipped model again: ``python -m agents.training.record_checks``.

Each model's ``metadata.json`` keeps the metrics of one episode (seed
:data:`agents.training.train.CHECK_SEED` of the env it was trained on), which
``tests/agents/test_shipped_models.py`` replays to the sixth digit: a change
anywhere in the stack that alters what a model does shows there. After a
deliberate change of the simulation (an integration scheme, say), run this to
record the new episodes; it prints each model's old and new metrics, so the
size of the change is on record in the commit that makes it.
"""

from __future__ import annotations

import argparse
import json

import gymnasium as gym

import agents
from agents.residual import design_env
from sbw_gym.cli import HelpFormatter
from sbw_gym.evaluation import evaluate
from sbw_gym.files import write_text_atomic

__all__ = ["main", "record"]


def record(name: str) -> tuple[dict, dict]:
    """(old, new) check metrics of model ``name``; writes the new ones into its metadata."""
    meta = agents.read_metadata(name)
    check = meta["check"]
    env_kwargs = {**gym.spec(check["env_id"]).kwargs, **meta.get("env_kwargs", {})}
    env = design_env(check["env_id"], meta.get("env_kwargs"))  # a residual agent's base is designed for it
    result = evaluate(agents.load(name, env), seeds=(check["seed"],), env_kwargs=env_kwargs)[0]
    old, new = dict(check["metrics"]), result.metrics._asdict()
    meta["check"] = {**check, "metrics": new}
    write_text_atomic(agents.MODELS_DIR / name / "metadata.json", json.dumps(meta, indent=2) + "\n")
    return old, new


def main(argv: list[str] | None = None) -> int:
    """Console entry point."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.training.record_checks",
        description=__doc__.split("\n\n")[0],
        formatter_class=HelpFormatter,
    )
    parser.add_argument("names", nargs="*", help="models to record (default: every shipped model)")
    args = parser.parse_args(argv)
    for name in args.names or agents.available():
        old, new = record(name)
        print(
            f"{name}: mean |e| {old['mean_abs_error']:.9f} -> {new['mean_abs_error']:.9f} rad, "
            f"max |e| {old['max_abs_error']:.9f} -> {new['max_abs_error']:.9f} rad"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
