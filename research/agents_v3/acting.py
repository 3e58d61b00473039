r"""Give a selected network the shipped agent's acting settings: its widened base and its hold supervisor.

::

    python -m research.agents_v3.acting runs/ppo-every-s0/selected-model --out runs/ppo-every-s0/supervised

``--out`` becomes a copy of the model folder with the ``base`` and ``supervisor``
of ``--like``'s ``agent`` block (default ``agents/models/ppo-residual-every``):
the base ``lqr_gentle_delay_estimate_wide``, whose delay estimate reaches past the
training ids' 150 ms (``research/out_of_range/out-of-range.md``), and the
supervisor chosen on validation episodes (``supervisor.md``). The network, its
statistics and every other setting stay as trained. The folder is replaced
whole, never half written.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from sbw_gym.files import atomic_folder

#: The acting settings copied from ``--like``: what the shipped agent acts with beyond its training.
ACTING = ("base", "supervisor")


def acting_copy(model: Path, like: Path, out: Path) -> dict:
    """Write ``out``: ``model`` with ``like``'s acting settings; returns the new ``agent`` block."""
    meta = json.loads((model / "metadata.json").read_text())
    shipped = json.loads((like / "metadata.json").read_text())["agent"]
    missing = [key for key in ACTING if key not in shipped]
    if missing:
        raise ValueError(f"--like {like} has no agent {missing} in its metadata.json")
    meta["agent"].update({key: shipped[key] for key in ACTING})
    meta["acting_from"] = str(like)
    with atomic_folder(out) as build:
        shutil.copytree(model, build, dirs_exist_ok=True)
        (build / "metadata.json").write_text(json.dumps(meta, indent=2) + "\n")
    return meta["agent"]


def main(argv: list[str] | None = None) -> int:
    """Write ``--out``; print its agent block."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", type=Path, help="a model folder (metadata.json, model.zip)")
    parser.add_argument("--like", type=Path, default=Path("agents/models/ppo-residual-every"))
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    for name, folder in (("model", args.model), ("--like", args.like)):
        if not (folder / "metadata.json").is_file():
            parser.error(f"{name} must be a model folder with a metadata.json, got {str(folder)!r}")
    print(json.dumps(acting_copy(args.model, args.like, args.out), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
