"""``sbw-reproduce``: regenerate the reproduction of the paper from scratch."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym

from baselines.reproduction.claims import evaluate_claims
from baselines.reproduction.experiments import (
    FRICTION_LAWS,
    PAPER_CONTROLLERS,
    SIM_ID,
    run_delay_sweep,
    run_settings,
    run_study,
)
from baselines.reproduction.figures import make_figures
from baselines.reproduction.html import INDEX_NAME, render_html
from baselines.reproduction.report import describe_reading, render_report
from baselines.reproduction.sensitivity import FACTORS, Factor, run_sensitivity
from sbw_gym.cli import HelpFormatter
from sbw_gym.config import EnvConfig
from sbw_gym.files import write_text_atomic

__all__ = ["main"]

#: The quick run's sensitivity study: one level of two factors (for tests).
QUICK_FACTORS = tuple(
    Factor(f.name, f.field, f.levels[:1], f.unit, f.paper) for f in FACTORS if f.field in ("slope", "friction_scale")
)


def main(argv: list[str] | None = None) -> int:
    """Run the study and write the figures, ``REPORT.md`` and its web page ``index.html`` into ``--out``."""
    parser = argparse.ArgumentParser(
        prog="sbw-reproduce",
        description="Regenerate the reproduction of the paper from scratch: the paper's cases under both friction "
        "laws, the sensitivity study, the claims C1-C6, the figures, REPORT.md and its web page index.html (about "
        "5-10 minutes on a 2-core machine; --quick about half a minute).",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--out", type=Path, default=Path("results/reproduction"), help="output folder")
    parser.add_argument(
        "--quick", action="store_true", help="three delays, one bench seed, 1.5 s episodes, two factors (for tests)"
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def log(message: str) -> None:
        print(f"[{time.perf_counter() - start:5.0f} s] {message}", file=sys.stderr)

    print(
        f"sbw-reproduce: writing REPORT.md, index.html and the figures into {args.out}/; "
        + ("the quick run takes about half a minute" if args.quick else "the full run takes about 5-10 minutes")
        + " on a 2-core machine",
        file=sys.stderr,
    )
    study = run_study(quick=args.quick, laws=FRICTION_LAWS, log=log)
    duration = 1.5 if args.quick else None
    factors = QUICK_FACTORS if args.quick else FACTORS
    sensitivity = run_sensitivity(PAPER_CONTROLLERS, FRICTION_LAWS, factors, episode_duration=duration, log=log)
    best = sensitivity.best
    best_sweep = None
    if best.factor is not None:
        log("delay sweep under the best-supported reading")
        sweep = run_delay_sweep(PAPER_CONTROLLERS, best.reading.env_kwargs(duration), study.delays)
        means = {name: [run.mean_error for run in runs] for name, runs in sweep.items()}
        best_sweep = evaluate_claims(best.errors, study.delays, means)
    best_runs = None
    if best.factor is not None:
        log("the best-supported reading, recorded for its Fig. 3 analogue")
        runs = run_settings(PAPER_CONTROLLERS, best.reading.env_kwargs(duration), record=True)
        best_runs = (describe_reading(best), best.reading.law, runs)
    figures = make_figures(study, args.out, sensitivity, best_runs)
    command = "sbw-reproduce" + (" --quick" if args.quick else "")
    max_current = EnvConfig.from_kwargs(**gym.spec(SIM_ID).kwargs).max_current
    seconds = time.perf_counter() - start
    report = render_report(study, figures, command, max_current, sensitivity, best_sweep)
    write_text_atomic(args.out / "REPORT.md", report)
    write_text_atomic(args.out / INDEX_NAME, render_html(study, figures, command, sensitivity, best_sweep))
    print(f"sbw-reproduce: wrote {args.out / 'REPORT.md'}, {INDEX_NAME} and {len(figures)} figures in {seconds:.0f} s",
          file=sys.stderr)  # fmt: skip
    print(args.out / "REPORT.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
