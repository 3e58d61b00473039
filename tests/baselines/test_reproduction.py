"""The reproduction: --quick writes the report and figures; verdicts follow the numbers."""

from __future__ import annotations

import re
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

from baselines.reproduction.claims import evaluate_claims, verdict
from baselines.reproduction.cli import main
from baselines.reproduction.experiments import (
    DEFAULT_LAW,
    FIXED,
    MATCHED,
    PAPER_LAW,
    SIM_ID,
    Run,
    run_delay_sweep,
    run_settings,
)
from baselines.reproduction.paper import SIM_RESULTS
from baselines.reproduction.readings import best_candidate, candidate
from baselines.reproduction.report import PAPER_ID
from baselines.reproduction.sensitivity import Factor, Fit, Reading, run_sensitivity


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
        "sensitivity_90ms",
        "fig3_best_reading",
        "fig4_best_reading",
        "fig6_best_reading",
    ):
        assert (tmp_path / f"{png}.png").stat().st_size > 10_000
        assert f"({png}.png)" in report
    assert not list(tmp_path.glob("*.tmp"))
    # The account of the differences: the best-supported reading, and each of the paper's ten numbers.
    assert re.search(
        r"Best-supported reading of the whole paper \(.*\): \*\*.+\*\*\. It reproduces \d+ of the 17", report
    )
    # The sweep's design is a factor: the default reading's claims under both designs, the paper's words quoted.
    assert "| claim | stick-slip, all designed for 90 ms | stick-slip, model delay = plant's, 90 ms tunings |" in report
    assert "控制参数均是在延迟时间为 90 ms 下调校的" in report and "控制器参数均是在时间延迟为 90 ms时调校" in report
    for number in ("IMC_d max", "IMC_d mean", "IMC_nd mean", "PID max", "IMC Taylor mean"):
        assert f"| {number} | " in report
    assert "the paper reports about -0.0070 for IMC_nd" in report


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


def _fit(scale_of, reading=None):
    """A Fit whose errors are the paper's, each scaled by ``scale_of(name, metric)``."""
    reading = reading or Reading.default(DEFAULT_LAW)
    runs = {
        name: Run(paper[0] * scale_of(name, "max"), paper[1] * scale_of(name, "mean"), 0.0, 0.0)
        for name, paper in SIM_RESULTS.items()
    }
    return Fit(reading, None, runs)


def test_fit_scores_against_the_papers_numbers():
    """Ten numbers within 15 % (10 % off each): all within; one 20 % off: nine, worst 20 %."""
    assert _fit(lambda name, metric: 1.1).all_within
    off = _fit(lambda name, metric: 1.2 if (name, metric) == ("pid", "mean") else 0.9)
    assert off.within == 9 and not off.all_within
    assert off.worst == pytest.approx(0.2)
    assert off.deviations[("pid", "mean")] == pytest.approx(0.2)
    assert off.deviations[("imc-allpole", "max")] == pytest.approx(-0.1)


def test_sensitivity_moves_one_factor_at_a_time_then_around_the_best(monkeypatch):
    """With a stand-in simulator whose errors match the paper at slope 0.2 and friction x0.5 only.

    Each factor's levels are tried alone under each law; friction x0.5 comes
    closest (10 % off), so the second round moves the slope from there and
    finds the reading that matches exactly. Both put every number within
    15 %, so the best-supported reading is the one with fewer changes.
    """
    import baselines.reproduction.sensitivity as sensitivity

    calls = []

    def fake_runs(names, env_kwargs, record):
        calls.append(env_kwargs)
        slope = env_kwargs["reference"].slope
        scale = env_kwargs["params"].friction_torque / 3.04
        factor = 1 + 2 * abs(slope - 0.2) + abs(scale - 0.5)
        return {n: Run(SIM_RESULTS[n][0] * factor, SIM_RESULTS[n][1] * factor, 0.0, 0.0) for n in names}

    monkeypatch.setattr(sensitivity, "run_settings", fake_runs)
    factors = (
        Factor("ramp slope", "slope", (0.2, 0.3), "rad/s", ""),
        Factor("friction magnitude", "friction_scale", (0.5,), "x", ""),
    )
    study = run_sensitivity(tuple(SIM_RESULTS), (DEFAULT_LAW,), factors, log=lambda message: None)
    second = "ramp slope" + sensitivity.AROUND
    assert [f.factor for f in study.fits] == [None, "ramp slope", "ramp slope", "friction magnitude", second, second]
    assert len(calls) == 6 and study.around() == study.fits[4:]
    assert study.fits[3].worst == pytest.approx(0.1) and study.fits[3].all_within
    exact = study.fits[4]
    assert exact.worst == pytest.approx(0.0)
    assert exact.reading.changes(Reading.default(DEFAULT_LAW)) == {"slope": 0.2, "friction_scale": 0.5}
    assert study.best is study.fits[3]
    assert study.default(DEFAULT_LAW).worst == pytest.approx(2 * 0.05 + 0.5)


def test_reading_drives_the_env():
    """The default reading is the registered env, bit for bit; friction x0 is the frictionless plant."""
    names = ("imc-allpole", "pid")
    spec = dict(gym.spec(SIM_ID).kwargs, episode_duration=0.6)
    default = Reading.default(DEFAULT_LAW)

    def errors(kwargs):
        return {name: (run.max_error, run.mean_error) for name, run in run_settings(names, kwargs).items()}

    registered = errors(spec)
    assert errors(default.env_kwargs(0.6)) == registered
    assert errors(replace(default, friction_scale=0.0).env_kwargs(0.6)) == errors({**spec, "friction": "none"})
    assert errors(replace(default, slope=0.2).env_kwargs(0.6)) != registered
    with pytest.raises(ValueError, match="law must be one of"):
        replace(default, law="viscous")
    with pytest.raises(ValueError, match="friction_scale must be a finite number >= 0"):
        replace(default, friction_scale=-1.0)


def _scores(run: Run) -> tuple[float, float, float]:
    """A run's metrics that every run has (the recorded-only ones are NaN, which equals nothing)."""
    return run.max_error, run.mean_error, run.saturation_fraction


def test_sweep_designs_differ_only_where_the_design_has_a_delay():
    """PID and IMC_nd have no delay in their design: both designs give them the same runs, bit for bit.

    IMC_d's internal model has one: the designs agree at its 90 ms design delay and differ elsewhere.
    """
    names = ("imc-allpole", "imc-nodelay", "pid")
    kwargs = dict(gym.spec(SIM_ID).kwargs, episode_duration=0.6)
    delays = (0.03, 0.09, 0.15)
    fixed, matched = (
        {name: [_scores(run) for run in runs] for name, runs in run_delay_sweep(names, kwargs, delays, design).items()}
        for design in (FIXED, MATCHED)
    )
    for name in ("imc-nodelay", "pid"):
        assert fixed[name] == matched[name]
    assert fixed["imc-allpole"][1] == matched["imc-allpole"][1]
    assert fixed["imc-allpole"][0] != matched["imc-allpole"][0] and fixed["imc-allpole"][2] != matched["imc-allpole"][2]
    with pytest.raises(ValueError, match="design must be one of 'fixed', 'matched', got 'adaptive'"):
        run_delay_sweep(names, kwargs, delays, "adaptive")
    with pytest.raises(ValueError, match=r"delays must be centred on the nominal delay 0\.09 s"):
        run_delay_sweep(names, kwargs, (0.03, 0.09), FIXED)


def test_the_paper_id_is_a_reading_of_the_sensitivity_study():
    """SteerByWire-v2 is the Coulomb reading at 0.175 rad/s: its env and the reading's give the same runs."""
    reading = Reading.registered(PAPER_ID)
    assert reading == replace(Reading.default(PAPER_LAW), slope=0.175)
    assert Reading.registered(SIM_ID) == Reading.default(DEFAULT_LAW)
    names = ("imc-allpole", "pid")

    def scores(kwargs):
        return {name: _scores(run) for name, run in run_settings(names, kwargs).items()}

    registered = scores(dict(gym.spec(PAPER_ID).kwargs, episode_duration=0.6))
    assert scores(reading.env_kwargs(0.6)) == registered
    assert scores(Reading.default(PAPER_LAW).env_kwargs(0.6)) != registered


def test_the_whole_paper_reading_is_the_one_with_most_findings_reproduced():
    """Claims count beside the ten numbers; between equals, fewer changes from the default reading win."""
    _, delays, sweep, bench = _numbers()

    def runs(means):
        return {name: [Run(0.0, m, 0.0, 0.0) for m in values] for name, values in means.items()}

    flat = dict(sweep, **{"imc-allpole": [0.004, 0.009, 0.0044, 0.02]})  # IMC_d varies most: C2 and C5 fail
    exact = _fit(lambda name, metric: 1.0)
    good = candidate(exact, MATCHED, delays, runs(sweep), bench)
    bad = candidate(exact, FIXED, delays, runs(flat), bench)
    assert good.reproduced == 6 and bad.verdicts["C2"] == "partly" and bad.reproduced < 6
    assert good.agreements == 10 + 6 and good.findings == 17  # the settled error is unknown here (NaN)
    assert best_candidate([bad, good]) is good
    # Ten numbers 10% off and every claim beat ten exact numbers and fewer claims.
    off = candidate(_fit(lambda name, metric: 1.1), FIXED, delays, runs(sweep), bench)
    assert best_candidate([bad, off]) is off
    moved = _fit(lambda name, metric: 1.0, replace(Reading.default(DEFAULT_LAW), slope=0.2))
    assert best_candidate([candidate(moved, MATCHED, delays, runs(sweep), bench), good]) is good
    with pytest.raises(ValueError, match="design must be one of"):
        candidate(exact, "adaptive", delays, runs(sweep), bench)
