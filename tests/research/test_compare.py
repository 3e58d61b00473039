"""The target table of ``research.compare``: verdicts computed from the measured numbers."""

from __future__ import annotations

from research.compare import _against_target, _table


def _cell(mean: float, worst: float) -> dict[str, float]:
    return {"mean_abs_error": mean, "max_abs_error": worst}


SCENARIOS = ["a", "b"]
ROWS = {
    "imc-allpole": {"a": _cell(10.0, 100.0), "b": _cell(20.0, 100.0)},
    "lqr": {"a": _cell(6.0, 90.0), "b": _cell(12.0, 90.0)},  # 0.6x the IMC: the best classical
    "pid": {"a": _cell(20.0, 150.0), "b": _cell(40.0, 150.0)},
    "seed-0": {"a": _cell(4.0, 80.0), "b": _cell(8.0, 80.0)},  # 0.4x IMC, 0.667x LQR, max 0.8x
    "seed-1": {"a": _cell(5.0, 95.0), "b": _cell(12.0, 95.0)},  # 0.55x IMC, 0.917x LQR, max 0.95x
}


def test_verdicts_follow_the_numbers():
    text = _against_target(ROWS, SCENARIOS, ["seed-0", "seed-1"])
    lines = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    assert "`lqr`" in text
    mean = lines["| mean-error ratio to the IMC, mean over the scenarios"]
    assert "| 0.400 | 0.550 | 0.475 | <= 0.5 | met (1 of 2 seeds) |" in mean
    worst = lines["| max-error ratio to the IMC, mean over the scenarios"]
    assert "| 0.800 | 0.950 | 0.875 | <= 0.9 | met (1 of 2 seeds) |" in worst
    best = lines["| mean-error ratio to the best classical baseline (lqr)"]
    assert "| 0.667 | 0.917 | 0.792 | <= 0.8 | met (1 of 2 seeds) |" in best
    assert "| ... b | 0.400 | 0.600 | 0.500 | | |" in lines["| ... b"]


def test_a_missed_target_reads_not_met():
    text = _against_target(ROWS, SCENARIOS, ["seed-1"])
    assert "| 0.550 | 0.550 | <= 0.5 | not met (0 of 1 seeds) |" in text


def test_table_gives_ratios_to_the_imc():
    text = _table(ROWS, SCENARIOS)
    assert "| seed-0 | 4000.00 / 80000.00 (0.40, 0.80) | 8000.00 / 80000.00 (0.40, 0.80) | 0.40, 0.80 |" in text
