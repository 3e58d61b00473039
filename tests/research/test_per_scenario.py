"""The per-scenario table of ``research.per_scenario``: verdicts computed from the measured numbers."""

from __future__ import annotations

import numpy as np
import pytest

from leaderboard.intervals import ratio_interval
from research.per_scenario import _label, _meets, _row, _spread_line, main

IMC, LQR, ORACLE = (0.020, 0.100), (0.015, 0.090), (0.012, 0.085)


@pytest.mark.parametrize(
    ("mean", "peak", "met"),
    [
        (0.0099, 0.089, True),  # 0.66x the LQR, 0.495x the IMC, max 0.89x the IMC
        (0.0101, 0.089, False),  # 0.505x the IMC: the IMC ratio misses
        (0.0099, 0.091, False),  # max 0.91x the IMC
    ],
)
def test_targets_need_all_three_ratios(mean, peak, met):
    assert _meets(mean, peak, IMC, LQR) is met


def test_the_lqr_ratio_binds_where_the_lqr_is_far_below_the_imc():
    strong_lqr = (0.010, 0.090)  # half the IMC: 0.8x it is 0.4x the IMC
    assert not _meets(0.0085, 0.05, IMC, strong_lqr)
    assert _meets(0.0079, 0.05, IMC, strong_lqr)


def test_row_reports_ratios_and_the_gap_closed():
    line = _row("Id-v1", "`agent`", (0.012, 0.085), IMC, LQR, ORACLE, "met")
    # 12 mrad: 0.8x the LQR, 0.6x the IMC; the LQR-to-oracle gap is 3 mrad, all of it closed
    assert line == "| Id-v1 | `agent` | 12.00 | 85.0 | 0.800 | 0.600 | 0.850 | met | 100% |"
    no_gap = _row("Id-v1", "`agent`", (0.012, 0.085), IMC, LQR, LQR, "missed")
    assert no_gap.endswith("| missed | – |")
    baseline = _row("Id-v1", "`lqr`", LQR, IMC, LQR, ORACLE, None)
    assert baseline.endswith("| 1.000 | 0.750 | 0.900 |  |  |")


def test_labels_tell_a_run_its_final_and_its_kept_networks_apart():
    assert _label("ppo-residual-all") == "ppo-residual-all"
    assert _label("runs/ppo-a-s0/model") == "ppo-a-s0"
    assert _label("runs/ppo-a-s0/best-model") == "ppo-a-s0/best-model"


@pytest.mark.parametrize("episodes", ["0", "100001"])
def test_episodes_out_of_range_name_the_argument_and_the_range(episodes, capsys):
    with pytest.raises(SystemExit):
        main(["ppo-residual-all", "--episodes", episodes])
    assert f"--episodes must be from 1 to 100000, got {episodes}" in capsys.readouterr().err


def test_the_ratio_interval_is_a_point_when_the_agent_is_a_fixed_fraction_of_the_reference():
    reference = np.linspace(0.01, 0.03, 40)
    interval = ratio_interval(0.7 * reference, reference)
    assert interval.low == pytest.approx(0.7, abs=1e-12) and interval.high == pytest.approx(0.7, abs=1e-12)


def test_the_ratio_interval_matches_the_delta_method_for_independent_errors():
    rng = np.random.default_rng(1)
    agent, reference = rng.normal(6.0, 1.5, 400), rng.normal(8.0, 2.0, 400)
    ratio = agent.mean() / reference.mean()
    # sd(a / l) ~ ratio sqrt(var a / (n a^2) + var l / (n l^2)) for independent episodes; 95%: +-1.96 sd
    sd = ratio * np.sqrt((agent.var() / agent.mean() ** 2 + reference.var() / reference.mean() ** 2) / 400)
    assert ratio_interval(agent, reference).half_width == pytest.approx(1.96 * sd, rel=0.15)


def test_the_ratio_interval_refuses_errors_of_other_episodes():
    with pytest.raises(ValueError, match="numerator and denominator must be paired 1-D values of one shape"):
        ratio_interval(np.ones(3), np.ones(4))


def test_a_seed_group_reports_its_ratio_and_the_spread_of_its_seeds():
    lqr = np.array([0.010, 0.020])
    errors = {"s0": np.array([[0.007, 0.014], [0.05, 0.06]]), "s1": np.array([[0.009, 0.018], [0.05, 0.06]])}
    line = _spread_line("Id-v1", "g", ["s0", "s1"], errors, lqr)
    # the seeds are 0.7 and 0.9 times the LQR on every episode: no spread over the episodes, 0.1 over the seeds
    assert line.startswith("- Id-v1, `g`: mean / LQR 0.800, no interval over 2 episodes, probability of improvement")
    assert line.endswith("+-0.100 over the seeds (standard error of the mean of 2; the seeds 0.700-0.900)")


def test_jobs_below_one_are_refused(capsys):
    with pytest.raises(SystemExit):
        main(["ppo-residual-all", "--jobs", "0"])
    assert "--jobs must be a whole number of processes >= 1, got 0" in capsys.readouterr().err
