"""The out-of-range study's pure parts: range multiples to values, unphysical values dropped, the verdict."""

from __future__ import annotations

import math

import pytest

from research.out_of_range.out_of_range import (
    MULTIPLES,
    NEAR_HISTORY,
    Condition,
    Row,
    conditions,
    losses,
    main,
    range_value,
)


@pytest.mark.parametrize(
    ("low", "high", "multiple", "side", "expected"),
    [
        (0.75, 1.25, 1.0, "above", 1.25),  # the training range's edges
        (0.75, 1.25, 1.0, "below", 0.75),
        (0.75, 1.25, 0.0, "above", 1.0),  # the centre
        (0.7, 1.3, 1.5, "above", 1.45),  # 1 + 1.5 * 0.3
        (0.7, 1.3, 3.0, "below", 0.1),  # 1 - 3 * 0.3
        (0.9, 1.1, 2.0, "below", 0.8),
        (0.02, 0.15, 1.0, "above", 0.15),  # the delay: centre 85 ms, half-width 65 ms
        (0.02, 0.15, 0.5, "above", 0.1175),
        (0.02, 0.15, 1.25, "below", 0.00375),
    ],
)
def test_range_value_steps_out_from_the_centre_in_range_widths(low, high, multiple, side, expected):
    assert range_value(low, high, multiple, side) == pytest.approx(expected, abs=1e-12)


def test_an_asymmetric_range_of_scales_is_measured_from_1_on_each_side():
    assert range_value(0.5, 1.1, 2.0, "above") == pytest.approx(1.2)
    assert range_value(0.5, 1.1, 2.0, "below") == pytest.approx(0.0)


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"low": 1.2, "high": 0.8, "multiple": 1.0, "side": "above"}, "low, high"),
        ({"low": 0.8, "high": 1.2, "multiple": -1.0, "side": "above"}, "multiple"),
        ({"low": 0.8, "high": 1.2, "multiple": 1.0, "side": "up"}, "side"),
    ],
)
def test_range_value_names_a_bad_argument(kwargs, argument):
    with pytest.raises(ValueError, match=argument):
        range_value(**kwargs)


def test_delays_at_or_below_zero_are_dropped_and_listed():
    kept, dropped = conditions(["delay"])
    # 85 - m * 65 ms: m = 1.5, 2, 3 fall below 0
    assert [(f, m) for f, m, _ in dropped] == [("delay", -3.0), ("delay", -2.0), ("delay", -1.5)]
    assert all(v <= 0 for _, _, v in dropped)
    values = [c.value for c in kept]
    assert min(values) == pytest.approx(0.00375) and all(v > 0 for v in values)
    assert values == sorted(values)  # ordered by signed multiple, so by delay
    for delay in NEAR_HISTORY:  # placed at their multiple, (d - 85 ms) / 65 ms
        (near,) = [c for c in kept if math.isclose(c.value, delay)]
        assert near.multiple == pytest.approx((delay - 0.085) / 0.065)


def test_every_plant_scale_of_the_multiples_is_physical_and_the_centre_is_once():
    kept, dropped = conditions(["friction_torque"])  # the widest range: 1 - 3 * 0.3 = 0.1 > 0
    assert dropped == []
    assert len(kept) == 2 * len(MULTIPLES) - 1
    assert [c.value for c in kept if c.multiple == 0] == [1.0]
    assert min(c.value for c in kept) == pytest.approx(0.1) and max(c.value for c in kept) == pytest.approx(1.9)


def test_an_unknown_factor_is_refused_by_name():
    with pytest.raises(ValueError, match="factor must be one of"):
        conditions(["stiffness"])


def test_a_plant_condition_is_the_leaderboards_mismatch_mechanism():
    from sbw_gym.params import PRESETS

    kwargs = Condition("mass", 1.5, 1.375).scenario([5, 6]).env_kwargs()
    assert kwargs["params"].mass == pytest.approx(PRESETS["sim"].mass * 1.375)
    assert kwargs["params"].damping == PRESETS["sim"].damping
    assert kwargs["nominal_params"] == PRESETS["sim"]
    assert kwargs["delay"] == 0.09 and kwargs["reference"] == "random"
    delay = Condition("delay", -1.0, 0.02).scenario([5]).env_kwargs()
    assert delay["params"] == PRESETS["sim"] and delay["delay"] == 0.02


def _row(factor, multiple, ratio, agent="a", refused=None):
    return Row(Condition(factor, multiple, 1.0), agent, {}, "lqr", 0.01, ratio, ratio - 0.1, ratio + 0.1, refused)


def test_the_verdict_is_the_losses_within_one_and_a_half_ranges():
    rows = [
        _row("mass", 0.0, 0.9),  # wins at the centre
        _row("mass", -1.5, 1.01),  # loses at 1.5x below: counted
        _row("mass", 2.0, 1.5),  # loses beyond 1.5x: not counted
        _row("delay", 1.0, 1.0),  # level: not a loss
        _row("delay", 1.25, 1.2, agent="b"),  # another agent's loss
        _row("delay", 1.5, math.nan, refused="too long"),  # refused: not a loss
    ]
    assert [(r.condition.factor, r.condition.multiple) for r in losses(rows, "a")] == [("mass", -1.5)]
    assert [r.condition.multiple for r in losses(rows, "b")] == [1.25]
    assert losses(rows, "a", inside=3.0)[-1].condition.multiple == 2.0
    assert losses([_row("mass", 1.0, 0.99)], "a") == []


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--factors", "mass,stiffness"], "--factors"),
        (["--seeds", "0"], "--seeds"),
        (["--agents", "no-such-model"], "--agents"),
    ],
)
def test_bad_options_stop_before_scoring_with_the_option_named(argv, named, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert named in capsys.readouterr().err
