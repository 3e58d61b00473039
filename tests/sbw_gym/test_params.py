from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from sbw_gym.params import PRESETS, SteerByWireParams, get_params, parameter_table


def test_sim_preset_is_the_papers_table_2():
    p = PRESETS["sim"]
    assert (p.mass, p.damping, p.current_gain, p.wheel_ratio, p.lever_arm) == (10.0, 297.4, 6.192, 10.12, 0.3)
    assert (p.friction_torque, p.aligning_coefficient) == (3.04, 150.0)
    num, den = p.transfer_function_coefficients()
    # eq. (33): G_i(s) = 62.66 / (10 s^2 + 297.4 s + 5060)
    assert num[0] == pytest.approx(62.66, abs=5e-3)
    assert den == pytest.approx([10.0, 297.4, 5060.0])
    assert p.friction_current == pytest.approx(1.64, abs=0.01)


def test_bench_preset_has_the_same_plant_and_a_filtered_noisy_sensor():
    sim, bench = PRESETS["sim"], PRESETS["bench"]
    assert bench.transfer_function_coefficients() == sim.transfer_function_coefficients()
    assert bench.sensor_filter_time_constant == 0.035
    assert bench.sensor_noise_std > 0


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PRESETS["sim"].mass = 1.0


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("mass", 0.0, "mass must be > 0"),
        ("damping", -1.0, "damping must be > 0"),
        ("friction_torque", -0.1, "friction_torque must be >= 0"),
        ("sensor_noise_std", float("nan"), "sensor_noise_std must be a finite number"),
    ],
)
def test_invalid_parameters_are_named(field, value, message):
    with pytest.raises(ValueError, match=message):
        SteerByWireParams(**{field: value})


def test_unknown_preset_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"params must be one of \['bench', 'sim'\], got 'road'"):
        get_params("road")
    with pytest.raises(TypeError, match="params must be a preset name"):
        get_params(3)


def test_scaled_multiplies_named_fields_only():
    p = SteerByWireParams().scaled(mass=1.2, damping=0.8)
    assert p.mass == pytest.approx(12.0) and p.damping == pytest.approx(237.92)
    assert p.wheel_ratio == SteerByWireParams().wheel_ratio
    with pytest.raises(ValueError, match="unknown parameter"):
        SteerByWireParams().scaled(weight=2.0)


def test_parameter_table_lists_every_field_of_every_preset():
    table = parameter_table()
    for f in dataclasses.fields(SteerByWireParams):
        sim, bench = getattr(PRESETS["sim"], f.name), getattr(PRESETS["bench"], f.name)
        assert f"| `{f.name}` | {sim:g} | {bench:g} | {f.metadata['unit']} |" in table


def test_readme_parameter_table_is_the_generated_one():
    readme = (Path(__file__).parents[2] / "README.md").read_text()
    block = readme.split("<!-- params:start -->")[1].split("<!-- params:end -->")[0].strip()
    regenerate = "python -c 'from sbw_gym.params import parameter_table as t; print(t())'"
    assert block == parameter_table(), f"regenerate the README table: {regenerate}"
