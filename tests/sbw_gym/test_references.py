from __future__ import annotations

import numpy as np
import pytest

from sbw_gym.references import (
    PRESET_REFERENCES,
    Chirp,
    Ramp,
    RandomReference,
    Sine,
    Step,
    make_reference,
    sample_reference,
)

T = np.arange(0, 5.0005, 0.001)


def test_paper_ramp_rises_at_quarter_rad_per_second_then_holds():
    r = PRESET_REFERENCES["paper-ramp"].sample(T)
    assert r[0] == 0.0
    assert r[500] == pytest.approx(0.125)
    assert r[1000] == pytest.approx(0.25)
    assert np.all(r[1000:] == pytest.approx(0.25))


def test_sine_and_step_values():
    assert Sine(0.2, 0.5).sample(np.array([0.5, 1.0])) == pytest.approx([0.2, 0.0], abs=1e-12)
    assert Step(0.1, time=0.3).sample(np.array([0.299, 0.3, 4.0])).tolist() == [0.0, 0.1, 0.1]


def test_chirp_instantaneous_frequency_sweeps_linearly():
    chirp = Chirp(amplitude=1.0, f0=0.1, f1=0.6, duration=5.0)
    t = np.arange(0, 5.0, 1e-4)
    x = chirp.sample(t)
    # zero crossings of sin(2 pi phi(t)) occur where phi = j/2; phi(t) = f0 t + (f1 - f0) t^2 / (2 D)
    crossings = t[1:][np.diff(np.signbit(x)) != 0]
    phi = 0.1 * crossings + 0.05 * crossings**2
    assert np.allclose(phi * 2, np.round(phi * 2), atol=1e-3)
    # past the sweep the frequency stays at f1 with a continuous phase
    later = chirp.sample(np.array([5.0, 5.0 + 1 / 0.6]))
    assert later[0] == pytest.approx(later[1], abs=1e-9)


def test_random_reference_is_seeded_and_within_its_ranges():
    gen = RandomReference()
    draws = [gen.draw(np.random.default_rng(s)) for s in range(200)]
    again = [gen.draw(np.random.default_rng(s)) for s in range(200)]
    assert draws == again
    kinds = {type(d).__name__ for d in draws}
    assert kinds == {"Ramp", "Sine", "Chirp", "Step"}
    for d in draws:
        peak = np.max(np.abs(d.sample(T)))
        assert 0.05 - 1e-9 <= peak <= 0.3 + 1e-9 or isinstance(d, (Sine, Chirp))
        assert peak <= 0.3 + 1e-9
    for d in draws:
        if isinstance(d, Sine):
            assert 0.1 <= d.frequency <= 1.5


def test_callables_and_arrays_are_references():
    vectorized = make_reference(lambda t: 0.1 * np.sin(t), 1e-3)
    scalar_only = make_reference(lambda t: 0.1 if t > 1.0 else 0.0, 1e-3)
    assert vectorized.sample(np.array([0.0, np.pi / 2])) == pytest.approx([0.0, 0.1])
    assert scalar_only.sample(np.array([0.5, 1.5])).tolist() == [0.0, 0.1]
    samples = make_reference([0.0, 0.1, 0.2], 1e-3)
    assert samples.sample(np.array([0.0, 0.001, 0.002, 0.01])).tolist() == [0.0, 0.1, 0.2, 0.2]


def test_bad_references_raise_clear_errors():
    with pytest.raises(ValueError, match=r"reference must be one of .*got 'zigzag'"):
        make_reference("zigzag", 1e-3)
    with pytest.raises(TypeError, match="reference must be a preset name"):
        make_reference(3.0, 1e-3)
    with pytest.raises(ValueError, match="non-finite value nan at t = 1 s"):
        sample_reference(make_reference(lambda t: np.where(t >= 1.0, np.nan, 0.0), 1e-3), T)
    with pytest.raises(ValueError, match=r"must stay within \+-pi rad"):
        sample_reference(Step(4.0), T)
    with pytest.raises(ValueError, match="ramp_time must be > 0"):
        Ramp(0.25, 0.0)
    with pytest.raises(ValueError, match="frequency must be > 0"):
        Sine(0.1, -1.0)
    with pytest.raises(ValueError, match="amplitude must be a range"):
        RandomReference(amplitude=(0.3, 0.1))
    with pytest.raises(ValueError, match="kinds must be drawn from"):
        RandomReference(kinds=("square",))
