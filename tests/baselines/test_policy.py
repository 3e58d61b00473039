"""The policy interface: SB3's evaluate_policy, batch vs single, per-env reset, fields by name."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import sbw_gym
from baselines import POLICIES, env_arguments, factories, make_policy
from baselines.imc import IMC2DOF
from baselines.policy import design_inputs
from baselines.presets import BENCH, SIM, preset_for
from sbw_gym.entry_points import load
from sbw_gym.evaluation import evaluate

SHORT = {"episode_duration": 0.5}  # 500 steps: the paper ramp's first half second


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_evaluate_policy_single_and_batched_identical(name):
    # Monitor (as make_vec_env wraps each env) so both report the same, Monitor-rounded, episode rewards.
    short = {**SHORT, **env_arguments(name)}
    env = Monitor(gym.make("sbw_gym/SteerByWire-v1", max_episode_steps=500, **short))
    single, _ = evaluate_policy(make_policy(name, env), env, n_eval_episodes=2, return_episode_rewards=True)
    vec = make_vec_env("sbw_gym/SteerByWire-v1", n_envs=3, env_kwargs={"max_episode_steps": 500, **short})
    batched, _ = evaluate_policy(make_policy(name, vec.envs[0]), vec, n_eval_episodes=3, return_episode_rewards=True)
    assert len(single) == 2 and len(batched) == 3
    np.testing.assert_array_equal(np.r_[single, batched], single[0])
    # Same episode through the project's own batched evaluation: reward = -10 * sum |error| over t_1..t_end.
    result = evaluate(make_policy(name, env), seeds=[0], env_kwargs=short, record=True)[0].trajectory
    assert single[0] == pytest.approx(
        -10 * np.sum(np.abs(result.reference[1:] - result.angle[1:])), rel=1e-6
    )  # Monitor rounds to 1e-6


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_batch_equals_single(name):
    """Three envs with different delays in one batch act exactly as three single envs."""
    kwargs = {"delay": (0.03, 0.15), "reference": "random", "params": "bench", **SHORT}
    kwargs.update(env_arguments(name))
    venv = sbw_gym.SteerByWireVectorEnv(num_envs=3, **kwargs)
    batched = evaluate(make_policy(name, venv), env=venv, seeds=[5, 6, 7], record=True)
    for seed, result in zip([5, 6, 7], batched, strict=True):
        alone = evaluate(make_policy(name, venv), seeds=[seed], env_kwargs=kwargs, record=True)[0]
        np.testing.assert_array_equal(result.trajectory.command, alone.trajectory.command)


def test_episode_start_resets_only_that_row():
    imc = IMC2DOF()
    layout = imc.design.layout
    obs = np.zeros((2, layout.size))
    obs[:, layout.index("reference")] = 0.1
    first, _ = imc.predict(obs)
    for _ in range(20):
        later, _ = imc.predict(obs, episode_start=np.array([False, False]))
    assert not np.allclose(later, first)
    restarted, _ = imc.predict(obs, episode_start=np.array([True, False]))
    assert restarted[0, 0] == first[0, 0]
    assert restarted[1, 0] != first[1, 0]
    imc.reset()
    assert imc.predict(obs[0])[0][0] == first[0, 0]


def test_fields_read_by_name_not_position():
    """Optional fields (preview, delay) shift nothing: the same episode gives the same commands."""
    plain = evaluate(make_policy("imc-allpole", gym.make("sbw_gym/SteerByWire-v1")), seeds=[0], record=True)[0]
    kwargs = {"preview_steps": 7, "observe_delay": True, "history_length": 120}
    env = sbw_gym.SteerByWireVectorEnv(num_envs=1, **kwargs)
    assert (
        sbw_gym.nominal_model(env).layout.size != sbw_gym.nominal_model(gym.make("sbw_gym/SteerByWire-v1")).layout.size
    )
    other = evaluate(make_policy("imc-allpole", env), env=env, seeds=[0], record=True)[0]
    np.testing.assert_array_equal(plain.trajectory.command, other.trajectory.command)


def test_from_env_reads_nominal_model_and_takes_overrides():
    env = gym.make("sbw_gym/SteerByWireBench-v1")
    model = sbw_gym.nominal_model(env)
    imc = IMC2DOF.from_env(env, lambda_r=0.008, lambda_d=0.22, delay=0.05)
    assert imc.design.delay == 0.05
    assert imc.design.params == model.params and imc.design.layout == model.layout
    assert make_policy("imc-allpole", env).lambda_d == 0.22  # bench tuning chosen from the sensor filter
    assert make_policy("imc-allpole", gym.make("sbw_gym/SteerByWire-v1")).lambda_d == 0.4
    # The extra baselines have bench tunings of their own, and the LQR's Kalman filter hears the bench's noise.
    sim = gym.make("sbw_gym/SteerByWire-v1")
    assert make_policy("smith-pid", env).P == BENCH["smith-pid"].kwargs["P"] != make_policy("smith-pid", sim).P
    assert make_policy("lqr", env).q_angle == BENCH["lqr"].kwargs["q_angle"] != make_policy("lqr", sim).q_angle
    assert make_policy("lqr", env).measurement_noise == model.params.sensor_noise_std == 1e-3


def test_a_delay_override_is_the_total_delay():
    """``delay=`` is the identified total (the transport delay what the sensor lag leaves); or ``transport_delay=``."""
    env = gym.make("sbw_gym/SteerByWireBench-v1")
    nominal = design_inputs(env)
    assert (nominal.transport_delay, nominal.sensor_lag, nominal.delay) == (0.045, 0.035, 0.045 + 0.035)
    longer = design_inputs(env, delay=0.1)
    assert longer.transport_delay == pytest.approx(0.065) and longer.sensor_lag == 0.035
    assert design_inputs(env, transport_delay=0.065).delay == pytest.approx(0.1)
    assert design_inputs(env, delay=0.02).transport_delay == 0.0  # shorter than the lag: no transport delay left
    with pytest.raises(ValueError, match=r"pass delay \(the total\) or transport_delay, not both"):
        design_inputs(env, delay=0.08, transport_delay=0.045)
    with pytest.raises(ValueError, match="transport_delay must be a finite number >= 0"):
        design_inputs(env, transport_delay=-0.01)
    # A controller built from the design inputs takes them as they are.
    assert IMC2DOF.from_env(env).design == nominal
    assert IMC2DOF(params="bench", transport_delay=0.045).design.delay == nominal.delay


def test_a_preset_factory_is_the_preset_built_for_the_env():
    assert load(POLICIES["imc-pade"]) is factories.imc_pade and factories.imc_pade.__name__ == "imc_pade"
    for env_id, bench in (("sbw_gym/SteerByWire-v1", False), ("sbw_gym/SteerByWireBench-v1", True)):
        env = gym.make(env_id)
        built, preset = factories.smith_pid(env), preset_for("smith-pid", bench).build(env)
        assert built.name == "smith-pid" and (built.P, built.design) == (preset.P, preset.design)
    assert factories.imc_pade(gym.make("sbw_gym/SteerByWireBench-v1")).lambda_r == SIM["imc-pade"].kwargs["lambda_r"]


def test_shapes_and_bad_input():
    imc = IMC2DOF()
    size = imc.design.layout.size
    assert imc.predict(np.zeros(size))[0].shape == (1,)
    assert imc.predict(np.zeros((4, size)))[0].shape == (4, 1)
    with pytest.raises(ValueError, match=r"observation must have shape \(204,\) or \(N, 204\)"):
        imc.predict(np.zeros(size + 1))
    with pytest.raises(ValueError, match=r"episode_start must have shape \(4,\)"):
        imc.predict(np.zeros((4, size)), episode_start=np.zeros(3, bool))
    with pytest.raises(ValueError, match="without an env, pass params, delay"):
        design_inputs(None)
    with pytest.raises(ValueError, match="name must be one of"):
        make_policy("mpc", gym.make("sbw_gym/SteerByWire-v1"))


def test_actions_clipped_to_the_current_limit():
    imc = IMC2DOF(max_current=1.0)
    obs = np.zeros(imc.design.layout.size)
    obs[imc.design.layout.index("reference")] = 0.5
    action, _ = imc.predict(obs)
    assert action[0] == 1.0
