"""``sbw-reproduce``: regenerate the reproduction of the paper from scratch."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym

from baselines.reproduction.experiments import SIM_ID, run_study
from baselines.reproduction.figures import make_figures
from baselines.reproduction.report import render_report
from sbw_gym.files import write_text_atomic

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """Run the study and write the figures and ``REPORT.md`` into ``--out``."""
    parser = argparse.ArgumentParser(prog="sbw-reproduce", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("results/reproduction"), help="output folder")
    parser.add_argument("--quick", action="store_true", help="three delays and one bench seed (for tests)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    study = run_study(quick=args.quick, log=lambda message: print(message, file=sys.stderr))
    figures = make_figures(study, args.out)
    command = "sbw-reproduce" + (" --quick" if args.quick else "")
    max_current = float(gym.spec(SIM_ID).kwargs.get("max_current", 60.0))
    report = render_report(study, figures, command, time.perf_counter() - start, max_current)
    write_text_atomic(args.out / "REPORT.md", report)
    print(args.out / "REPORT.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
