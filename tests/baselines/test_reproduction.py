"""The reproduction: --quick writes the report and figures; verdicts follow the numbers."""

from __future__ import annotations

import re

import numpy as np
import pytest

from baselines.reproduction.claims import evaluate_claims, verdict
from baselines.reproduction.cli import main


def test_quick_run_writes_report_with_computed_verdicts(tmp_path):
    assert main(["--out", str(tmp_path), "--quick"]) == 0
    report = (tmp_path / "REPORT.md").read_text()
    for claim in ("C1", "C2", "C3", "C4", "C5", "C6"):
        assert re.search(rf"\| {claim} \| \*\*(reproduces|partly|does not reproduce)\*\* \|", report), claim
    for png in (
        "fig3_tracking_90ms",
        "fig4_mean_error_vs_delay",
        "fig5_approximations_90ms",
        "fig6_approximations_vs_delay",
        "tables5_6_bench",
    ):
        assert (tmp_path / f"{png}.png").stat().st_size > 10_000
        assert f"({png}.png)" in report
    assert not list(tmp_path.glob("*.tmp"))


def _numbers(allpole_mean=0.004):
    sim = {
        "imc-allpole": (0.024, allpole_mean),
        "imc-nodelay": (0.037, 0.0106),
        "pid": (0.046, 0.0074),
        "imc-pade": (0.031, 0.0056),
        "imc-taylor": (0.037, 0.0061),
    }
    delays = np.array([0.03, 0.04, 0.09, 0.15])
    sweep = {
        "imc-allpole": [0.0046, 0.0048, 0.0044, 0.0047],
        "imc-nodelay": [0.005, 0.006, 0.0106, 0.02],
        "pid": [0.005, 0.0055, 0.0074, 0.009],
        "imc-pade": [0.0045, 0.0047, 0.0056, 0.007],
        "imc-taylor": [0.0044, 0.0046, 0.0061, 0.008],
    }
    bench = {"bench-ramp": {"imc-allpole": (0.018, 0.0034), "imc-nodelay": (0.0493, 0.0132), "pid": (0.0734, 0.0121)}}
    return sim, delays, sweep, bench


def test_paper_numbers_reproduce_every_claim():
    """Numbers shaped like the paper's give 'reproduces' for every claim (an independent sanity check)."""
    verdicts = {v.claim: v.verdict for v in evaluate_claims(*_numbers())}
    assert verdicts == {c: "reproduces" for c in ("C1", "C2", "C3", "C4", "C5", "C6")}


def test_verdict_follows_the_numbers():
    sim, delays, sweep, bench = _numbers(allpole_mean=0.008)  # IMC_d's mean now above PID's and Pade's
    verdicts = {v.claim: v for v in evaluate_claims(sim, delays, sweep, bench)}
    assert verdicts["C1"].verdict == "partly"
    assert [c.passed for c in verdicts["C1"].checks] == [True, False]
    assert verdicts["C4"].verdict == "partly"
    assert verdict([False, False]) == "does not reproduce"
    with pytest.raises(ValueError, match="at least one check"):
        verdict([])
