"""The env refuses, at construction, what its numerics cannot carry; just inside each bound it simulates.

Each bound of :mod:`sbw_gym.config` is tested at its edge: a relative step of
1e-9 (1e-6 where the edge is solved for) inside, the configuration builds,
resets and steps with finite results inside the observation space; as far
outside, it is refused with an error naming the argument and the accepted
range. The edges are recomputed here from the formulas, not read from the
code under test.
"""

from __future__ import annotations

import math
import sys
import time

import gymnasium as gym
import numpy as np
import pytest

import sbw_gym  # noqa: F401  (registers the ids)
from sbw_gym.config import MIN_CONTROL_PERIOD, EnvConfig, UnknownArgumentError
from sbw_gym.env import SteerByWireEnv
from sbw_gym.params import PRESETS, SteerByWireParams
from sbw_gym.plant import MAX_REACH, PlantCoefficients, max_rate
from sbw_gym.vector_env import SteerByWireVectorEnv

SIM = PRESETS["sim"]
K = SIM.stiffness / SIM.mass  # 506 1/s^2
A = SIM.damping / SIM.mass  # 29.74 1/s
INSIDE, OUTSIDE = 1 - 1e-9, 1 + 1e-9
HALF_MAX = sys.float_info.max / 2


def _runs(env: gym.Env, action: float = 1.0, steps: int = 50, seed: int = 0) -> list[np.ndarray]:
    """Reset and step ``env`` under a constant action; every observation and reward finite, in the space.

    Returns the observations; ``env.terminated`` tells whether the last step terminated.
    """
    obs, _ = env.reset(seed=seed)
    observations = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(np.array([action], dtype=np.float32))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        assert env.observation_space.contains(obs), obs[:4]
        observations.append(obs)
        env.terminated = terminated
        if terminated or truncated:
            assert all(math.isfinite(v) for v in info["episode_metrics"].values())
            break
    return observations


# --- the plant's reach per span, rho * physics_step * m <= MAX_REACH -------------------------------------------


def _damping_at_reach(reach: float, h: float) -> float:
    """The damping (N*s/m) of the paper's plant whose rho * h equals ``reach``: rho = sqrt(k) + damping / mass."""
    return (reach / h - math.sqrt(K)) * SIM.mass


def test_the_plants_reach_is_accepted_up_to_its_bound():
    h = 1e-4
    edge = _damping_at_reach(MAX_REACH, h)  # about 7.0e7 N*s/m: one span (m = 1) reaches 700
    inside = SteerByWireParams(damping=edge * INSIDE)
    PlantCoefficients.discretize(SIM, h, "stick-slip", "tanh")  # compiled (or loaded from numba's cache) first
    start = time.perf_counter()
    PlantCoefficients.discretize(inside, h, "stick-slip", "tanh")
    assert time.perf_counter() - start < 1.0  # the series loop ends (about 1900 terms)
    _runs(SteerByWireEnv(params=inside, physics_step=h, episode_duration=0.05))
    outside = SteerByWireParams(damping=edge * OUTSIDE)
    message = (
        r"params, physics_step: the plant's reach per span, rho\*physics_step\*m = 700\.00000\d .* must be at most 700"
    )
    with pytest.raises(ValueError, match=message):
        SteerByWireEnv(params=outside, physics_step=h)
    with pytest.raises(ValueError, match="must be at most 700"):
        PlantCoefficients.discretize(outside, h, "stick-slip", "tanh")


def test_the_reported_extremes_are_refused_with_the_accepted_step():
    """The issue's cases: mass 1e-5 kg and damping 1e8 hung in the discretization; mass 1e-4 kg is simulable."""
    with pytest.raises(ValueError, match=r"this plant takes physics_step <= 2\.35195e-05 s"):
        gym.make("sbw_gym/SteerByWire-v1", params=SteerByWireParams(mass=1e-5))
    with pytest.raises(ValueError, match=r"reach per span, rho\*physics_step\*m = 1000"):
        gym.make("sbw_gym/SteerByWire-v1", params=SteerByWireParams(damping=1e8))
    _runs(SteerByWireEnv(params=SteerByWireParams(mass=1e-4), episode_duration=0.05))


def test_a_randomization_range_is_checked_at_its_extreme_factor():
    """reset can never hang: the range's corners are checked at construction against the same bound."""
    h, span = 1e-4, 10  # the paper's plant tabulates spans of up to 10 physics steps at h = 0.1 ms
    rho = MAX_REACH / (h * span)
    # rho(f) = sqrt(k / f) + a / f for the mass scaled by f: solve a s^2 + sqrt(k) s - rho = 0 for s = 1 / sqrt(f)
    s = (-math.sqrt(K) + math.sqrt(K + 4 * A * rho)) / (2 * A)
    edge = 1 / s**2
    env = SteerByWireEnv(randomize_params={"mass": (edge * (1 + 1e-6), 1.0)}, episode_duration=0.05)
    for seed in range(3):
        _runs(env, seed=seed)
    with pytest.raises(ValueError, match=r"randomize_params: the plant's reach per span.*corner \{'mass': "):
        SteerByWireEnv(randomize_params={"mass": (edge * (1 - 1e-6), 1.0)})
    with pytest.raises(ValueError, match=r"randomize_params.*must be at most 700"):
        gym.make("sbw_gym/SteerByWire-v1", randomize_params={"mass": (1e-6, 1e-6)})


def test_a_randomization_corner_must_be_a_valid_plant():
    with pytest.raises(ValueError, match=r"randomize_params: the factors \{'aligning_coefficient': 1e\+307\}"):
        SteerByWireEnv(randomize_params={"aligning_coefficient": (1.0, 1e307)})


# --- the angle a control period can reach from max_angle stays within pi ---------------------------------------


def _current_edge(params: SteerByWireParams, max_angle: float, period: float = 1e-3) -> float:
    """The current at which max_angle + period * max_rate reaches pi (max_rate = min(F / a, sqrt(4 pi F)))."""
    rate = (math.pi - max_angle - 10 * params.sensor_noise_std) / period
    a = params.damping / params.mass
    force = max(a * rate, rate**2 / (4 * math.pi))
    return (force * params.mass - params.stiffness * math.pi - params.friction_force) / params.input_gain


@pytest.mark.parametrize("preset", ["sim", "bench"])
def test_max_current_is_accepted_up_to_the_angle_bound(preset):
    edge = _current_edge(PRESETS[preset], 1.0)  # about 58,000 A for the paper's plant
    assert 5e4 < edge < 6e4
    env = SteerByWireEnv(params=preset, max_current=edge * INSIDE, episode_duration=0.5)
    _runs(env, steps=500)
    assert env.terminated  # it ran to the limit and stayed inside the space on the terminating step
    with pytest.raises(ValueError, match=r"max_current, max_angle: .* must stay within the observation's pi rad; "
                       r"accepted: max_current <= 5\d{4}\.\d A at this max_angle"):  # fmt: skip
        SteerByWireEnv(params=preset, max_current=edge * OUTSIDE)


def test_max_angle_is_accepted_up_to_the_angle_bound():
    """The issue's case: max_current 1e4 A and max_angle 3.1 rad reported 3.40 rad on the terminating step."""
    rate = max_rate(SIM, 1e4)
    edge = math.pi - 1e-3 * rate  # about 2.24 rad
    with pytest.raises(ValueError, match=r"accepted: max_angle <= 2\.24\d* rad at this max_current"):
        gym.make("sbw_gym/SteerByWire-v1", max_current=1e4, max_angle=3.1)
    with pytest.raises(ValueError, match=r"must stay within the observation's pi rad"):
        SteerByWireEnv(max_current=1e4, max_angle=edge * OUTSIDE)
    for friction in ("stick-slip", "coulomb"):
        env = SteerByWireEnv(max_current=1e4, max_angle=edge * INSIDE, friction=friction, delay=0.0)
        _runs(env, steps=500)
        assert env.terminated  # and inside the space on that step


@pytest.mark.parametrize("aligning", ["tanh", "linear"])
@pytest.mark.parametrize("friction", ["stick-slip", "coulomb", "none"])
def test_max_rate_bounds_the_wheels_speed(friction, aligning):
    """Random bang-bang currents at a high limit: no step moves the true angle more than period * max_rate."""
    max_current = 2e4
    bound = 1e-3 * max_rate(SIM, max_current)
    env = SteerByWireEnv(max_current=max_current, max_angle=math.pi - bound, friction=friction, aligning=aligning,
                         delay=0.003, reference=lambda t: 0.0 * t)  # fmt: skip
    rng = np.random.default_rng(0)
    largest = 0.0
    for seed in range(5):
        env.reset(seed=seed)
        angle, action = 0.0, 1.0
        for _ in range(400):
            # Switch rarely, so that the wheel gathers speed before each reversal.
            if rng.uniform() < 0.05:
                action = -action
            _, _, terminated, _, info = env.step(np.array([action], dtype=np.float32))
            largest = max(largest, abs(info["angle"] - angle))
            assert abs(info["angle"] - angle) <= bound
            angle = info["angle"]
            if terminated:
                break
    assert largest > 0.2 * bound  # the bound is not vacuous: the wheel came within a factor 5 of it


# --- sums that must stay float64 -------------------------------------------------------------------------------


def test_max_current_is_accepted_up_to_the_effort_sums_overflow():
    """max_current 1e300 returned inf rewards; the effort metric's sum of squares is what overflows first."""
    steps = 10
    edge = math.sqrt(HALF_MAX / steps)  # 3.0e153 A
    # A motor that needs such currents (a gain of 1e-150 N/A), so that the angle bound allows them.
    weak = SteerByWireParams(current_gain=1e-150)
    env = SteerByWireEnv(params=weak, max_current=edge * INSIDE, episode_duration=steps * 1e-3)
    _runs(env)
    with pytest.raises(
        ValueError, match=r"max_current must be <= sqrt\(1\.8e308 / 2 / episode_steps\) = 2\.99808e\+153 A"
    ):
        SteerByWireEnv(params=weak, max_current=edge * OUTSIDE, episode_duration=steps * 1e-3)
    with pytest.raises(ValueError, match=r"max_current, max_angle: .* accepted: max_current <= 5\d{4}\.\d A"):
        gym.make("sbw_gym/SteerByWire-v1", max_current=1e300)
    with pytest.raises(ValueError, match=r"max_current must be <= .* got 1e\+300"):  # its square overflows
        SteerByWireEnv(params=SteerByWireParams(current_gain=1e-300), max_current=1e300)


def test_error_weight_is_accepted_up_to_the_returns_overflow():
    steps = 10
    edge = HALF_MAX / steps / (2 * math.pi)
    env = SteerByWireEnv(error_weight=edge * INSIDE, episode_duration=steps * 1e-3)
    env.reset(seed=0)
    total = 0.0
    for _ in range(steps):
        _, reward, *_ = env.step(np.ones(1, dtype=np.float32))
        total += reward
    assert math.isfinite(total) and total < 0
    with pytest.raises(
        ValueError, match=r"error_weight, effort_weight: an episode's return.*accepted: error_weight <="
    ):
        SteerByWireEnv(error_weight=edge * OUTSIDE, episode_duration=steps * 1e-3)


# --- periods ---------------------------------------------------------------------------------------------------


def test_the_control_period_is_accepted_down_to_the_float32_rate_bound():
    """control_period = physics_step = 1e-320 raised OverflowError; the rate bound 2 pi / T must be a float32."""
    assert MIN_CONTROL_PERIOD == pytest.approx(2 * math.pi / 3.4028235e38)
    period = MIN_CONTROL_PERIOD * OUTSIDE
    env = SteerByWireEnv(control_period=period, physics_step=period, episode_duration=4 * period, delay=0.0)
    assert np.isfinite(env.observation_space.high).all()
    _runs(env)
    period = MIN_CONTROL_PERIOD * INSIDE
    with pytest.raises(ValueError, match=r"control_period must be >= 1\.84646e-38 s .* got 1\.846"):
        SteerByWireEnv(control_period=period, physics_step=period, episode_duration=4 * period, delay=0.0)
    with pytest.raises(ValueError, match=r"control_period must be >= 1\.84646e-38 s"):
        gym.make("sbw_gym/SteerByWire-v1", control_period=1e-320, physics_step=1e-320)


def test_physics_steps_per_period_are_bounded():
    edge = 1e-3 / 2**16
    env = SteerByWireEnv(physics_step=edge, episode_duration=0.003, friction="coulomb")
    start = time.perf_counter()
    _runs(env)
    assert time.perf_counter() - start < 10.0  # three periods of 65,536 fixed steps each
    with pytest.raises(ValueError, match=r"physics_step must be >= control_period / 65536 = 1\.52588e-08 s"):
        SteerByWireEnv(physics_step=1e-3 / 2**17)


def test_physics_steps_per_episode_are_bounded():
    """2**53 physics steps: checked before any array is allocated, so the edge is tested on the configuration."""
    substeps, history = 2**16, 200
    episode_steps = 2**53 // substeps - history - 2
    config = EnvConfig.from_kwargs(physics_step=1e-3 / substeps, episode_duration=episode_steps * 1e-3)
    assert config.episode_steps == episode_steps
    with pytest.raises(ValueError, match=r"an episode must span at most 2\*\*53 physics steps"):
        EnvConfig.from_kwargs(physics_step=1e-3 / substeps, episode_duration=(episode_steps + 1) * 1e-3)
    with pytest.raises(ValueError, match=r"episode_duration must be at most 2\*\*53 physics steps"):
        EnvConfig.from_kwargs(episode_duration=1e300)


@pytest.mark.parametrize("kwargs", [{"delay": 1e308}, {"delay_jitter": 1e308}, {"delay": (0.0, 1e308)}])
def test_an_enormous_delay_is_refused_with_the_historys_span(kwargs):
    """delay=1e308 and delay_jitter=1e308 raised OverflowError."""
    with pytest.raises(ValueError, match=r"delay: the longest delay \(1e\+308 s.*\(at most 0\.2 s\)"):
        SteerByWireEnv(**kwargs)


def test_a_delay_and_jitter_whose_sum_overflows_are_refused():
    with pytest.raises(ValueError, match=r"delay, delay_jitter: the longest delay, high \+ jitter .* must be finite"):
        SteerByWireEnv(delay=1.7e308, delay_jitter=1.7e308)


def test_sensor_noise_counts_against_the_angle_bound():
    """Ten standard deviations of the sensor's noise are kept between the reachable angle and pi."""
    noisy = SteerByWireParams(sensor_noise_std=0.2)
    edge = math.pi - 2.0 - 1e-3 * max_rate(noisy, 60.0)  # about 1.08 rad
    _runs(SteerByWireEnv(params=noisy, max_angle=edge * INSIDE))
    with pytest.raises(ValueError, match=r"10 sensor_noise_std = 1\.07\d* \+ 0\.001 \* 66\.\d+ \+ 2 ="):
        SteerByWireEnv(params=noisy, max_angle=edge * OUTSIDE)


def test_the_parameters_derived_coefficients_must_be_finite():
    with pytest.raises(ValueError, match=r"SteerByWireParams: stiffness/mass overflows"):
        SteerByWireParams(wheel_ratio=1e200, aligning_coefficient=1e200)
    with pytest.raises(ValueError, match=r"damping/mass overflows"):
        SteerByWireParams(mass=1e-200, damping=1e200)


# --- numpy scalars are numbers, and bad types name their argument ----------------------------------------------


def test_numpy_scalars_are_accepted_wherever_python_numbers_are():
    plain = dict(delay=0.0625, delay_jitter=0.0078125, history_length=300, preview_steps=2, observe_delay=True,
                 max_current=60.0, episode_duration=0.1, randomize_params={"mass": (0.75, 1.25)})  # fmt: skip
    typed = dict(delay=np.float32(0.0625), delay_jitter=np.float32(0.0078125), history_length=np.int64(300),
                 preview_steps=np.int32(2), observe_delay=np.True_, max_current=np.float32(60.0),
                 episode_duration=np.float64(0.1), randomize_params={"mass": (np.float32(0.75), np.float16(1.25))},
                 params=SteerByWireParams(mass=np.float32(10.0), damping=np.float64(297.4)))  # fmt: skip
    a = np.array(_runs(SteerByWireEnv(**plain), action=0.5))
    b = np.array(_runs(SteerByWireEnv(**typed), action=0.5))
    np.testing.assert_array_equal(a, b)
    assert type(SteerByWireParams(mass=np.float32(10.0)).mass) is float
    assert SteerByWireEnv(delay=(np.float32(0.0625), np.float64(0.125))).config.delay.high == 0.125


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"delay": ("a", "b")}, TypeError, r"delay must be a number of seconds or a \(low, high\) range of numbers"),
        ({"delay": (0.02, True)}, TypeError, r"delay must be a number of seconds or a \(low, high\) range of numbers"),
        ({"delay_jitter": np.True_}, ValueError, r"delay_jitter must be a finite number >= 0"),
        ({"history_length": 200.0}, ValueError, r"history_length must be an integer >= 1, got 200\.0"),
        ({"history_length": np.True_}, ValueError, r"history_length must be an integer >= 1"),
        ({"observe_delay": np.int64(1)}, TypeError, r"observe_delay must be True or False"),
        ({"params": SteerByWireParams}, TypeError, r"params must be a preset name"),
    ],
)
def test_bad_types_name_their_argument(kwargs, error, message):
    with pytest.raises(error, match=message):
        SteerByWireEnv(**kwargs)


def test_bools_are_not_parameters():
    with pytest.raises(ValueError, match="mass must be a finite number, got True"):
        SteerByWireParams(mass=True)


# --- a misspelt argument gets the closest accepted name --------------------------------------------------------


def test_a_misspelt_argument_names_the_closest_accepted_one():
    with pytest.raises(UnknownArgumentError, match=r"unknown env argument 'dealy'; did you mean 'delay'\?"):
        gym.make("sbw_gym/SteerByWire-v1", dealy=0.05)
    with pytest.raises(UnknownArgumentError, match=r"'render_mod'; did you mean 'render_mode'\?"):
        SteerByWireEnv(render_mod="human")
    with pytest.raises(UnknownArgumentError, match=r"unknown env argument 'xyz'; accepted: aligning, "):
        SteerByWireEnv(xyz=1)
    # Callers that catch Python's TypeError for an unexpected keyword argument keep working.
    with pytest.raises(TypeError, match="dealy"):
        SteerByWireEnv(dealy=0.05)


def test_the_vector_env_names_the_closest_accepted_argument():
    with pytest.raises(UnknownArgumentError, match=r"'dealy'; did you mean 'delay'\?"):
        SteerByWireVectorEnv(num_envs=2, dealy=0.05)
    with pytest.raises(UnknownArgumentError, match=r"'num_env'; did you mean 'num_envs'\?"):
        SteerByWireVectorEnv(num_env=2)
    with pytest.raises(UnknownArgumentError, match=r"'max_episode_step'; did you mean 'max_episode_steps'\?"):
        SteerByWireVectorEnv(max_episode_step=10)
    with pytest.raises(UnknownArgumentError, match=r"'delay_jiter'; did you mean 'delay_jitter'\?"):
        gym.make_vec("sbw_gym/SteerByWire-v1", num_envs=2, vectorization_mode="vector_entry_point", delay_jiter=0.01)


def test_the_vector_env_takes_numpy_integers():
    venv = SteerByWireVectorEnv(num_envs=np.int64(2), max_episode_steps=np.int32(3), history_length=np.int64(300))
    assert venv.num_envs == 2 and type(venv.num_envs) is int and venv.episode_steps == 3
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, 304)
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1, got True"):
        SteerByWireVectorEnv(num_envs=True)
