"""The per-scenario table of ``research.per_scenario``: verdicts computed from the measured numbers."""

from __future__ import annotations

import pytest

from research.per_scenario import _label, _meets, _row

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
