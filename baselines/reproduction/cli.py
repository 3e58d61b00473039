"""``sbw-reproduce``: regenerate the reproduction of the paper from scratch."""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import gymnasium as gym

from baselines.reproduction.experiments import (
    DESIGNS,
    FRICTION_LAWS,
    PAPER_CONTROLLERS,
    SIM_ID,
    run_delay_sweep,
    run_settings,
    run_study,
)
from baselines.reproduction.figures import make_figures
from baselines.reproduction.html import INDEX_NAME, render_html
from baselines.reproduction.readings import Candidate, best_candidate, candidate
from baselines.reproduction.report import bench_metrics, describe_reading, render_report
from baselines.reproduction.sensitivity import FACTORS, Factor, Fit, Reading, run_sensitivity
from sbw_gym.cli import HelpFormatter
from sbw_gym.config import EnvConfig
from sbw_gym.files import write_text_atomic

__all__ = ["main", "whole_paper_candidates"]

#: The quick run's sensitivity study: one level of two factors (for tests).
QUICK_FACTORS = tuple(
    Factor(f.name, f.field, f.levels[:1], f.unit, f.paper) for f in FACTORS if f.field in ("slope", "friction_scale")
)


def whole_paper_candidates(study, sensitivity, episode_duration, log) -> list[Candidate]:
    """Every reading of the whole paper the run judges, under each sweep design.

    The default reading under each friction law (its sweeps from ``study``),
    and the 90 ms sensitivity study's best-supported reading with its changes
    applied under each law (the delay sweep rerun there under each design).
    C6 comes from the bench under each reading's law.
    """
    candidates = []
    for law in study.laws:
        bench = bench_metrics(study, law)
        for design in DESIGNS:
            candidates.append(
                candidate(sensitivity.default(law), design, study.delays, study.sweep[design][law], bench)
            )
    best = sensitivity.best
    moved = best.reading.changes(Reading.default(best.reading.law))
    moved.pop("law", None)
    if not moved:
        return candidates
    for law in study.laws:
        reading = replace(Reading.default(law), **moved)
        fit = sensitivity.fit_of(reading)
        if fit is None:
            log(f"the best-supported reading under friction {law!r} at 90 ms")
            runs = run_settings(PAPER_CONTROLLERS, reading.env_kwargs(episode_duration), record=True)
            fit = Fit(reading, None, {name: replace(run, trajectory=None) for name, run in runs.items()})
        for design in DESIGNS:
            log(f"delay sweep under the best-supported reading, friction {law!r}, design {design!r}")
            sweep = run_delay_sweep(PAPER_CONTROLLERS, reading.env_kwargs(episode_duration), study.delays, design)
            candidates.append(candidate(fit, design, study.delays, sweep, bench_metrics(study, law)))
    return candidates


def main(argv: list[str] | None = None) -> int:
    """Run the study and write the figures, ``REPORT.md`` and its web page ``index.html`` into ``--out``."""
    parser = argparse.ArgumentParser(
        prog="sbw-reproduce",
        description="Regenerate the reproduction of the paper from scratch: the paper's cases under both friction "
        "laws, both designs of the delay sweep, the sensitivity study, the claims C1-C6, the figures, REPORT.md and "
        "its web page index.html (about 20 minutes on a shared 2-core machine; --quick a few minutes).",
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
        + ("the quick run takes a few minutes" if args.quick else "the full run takes about 20 minutes")
        + " on a 2-core machine",
        file=sys.stderr,
    )
    study = run_study(quick=args.quick, laws=FRICTION_LAWS, log=log)
    duration = 1.5 if args.quick else None
    factors = QUICK_FACTORS if args.quick else FACTORS
    sensitivity = run_sensitivity(PAPER_CONTROLLERS, FRICTION_LAWS, factors, episode_duration=duration, log=log)
    candidates = whole_paper_candidates(study, sensitivity, duration, log)
    chosen = best_candidate(candidates)
    log("the whole paper's best-supported reading, recorded for its Fig. 3 analogue")
    runs = run_settings(PAPER_CONTROLLERS, chosen.reading.env_kwargs(duration), record=True)
    best_runs = (describe_reading(chosen.fit), chosen.reading.law, runs)
    figures = make_figures(study, args.out, sensitivity, best_runs, candidates, chosen)
    command = "sbw-reproduce" + (" --quick" if args.quick else "")
    max_current = EnvConfig.from_kwargs(**gym.spec(SIM_ID).kwargs).max_current
    seconds = time.perf_counter() - start
    report = render_report(study, figures, command, max_current, sensitivity, candidates, chosen)
    write_text_atomic(args.out / "REPORT.md", report)
    label = f"{describe_reading(chosen.fit)}, delay sweep design {chosen.design!r}"
    page = render_html(study, figures, command, sensitivity, list(chosen.claims), label)
    write_text_atomic(args.out / INDEX_NAME, page)
    print(f"sbw-reproduce: wrote {args.out / 'REPORT.md'}, {INDEX_NAME} and {len(figures)} figures in {seconds:.0f} s",
          file=sys.stderr)  # fmt: skip
    print(args.out / "REPORT.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
