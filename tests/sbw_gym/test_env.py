from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import sbw_gym
from sbw_gym.config import DEFAULT_HISTORY_LENGTH
from sbw_gym.env import SteerByWireEnv
from sbw_gym.metrics import tracking_metrics
from sbw_gym.nominal import nominal_model
from sbw_gym.registration import ENV_IDS, ENV_KWARGS
from tests.sbw_gym.conftest import rollout

ALL_IDS = [*sbw_gym.ENV_IDS, *ENV_KWARGS]


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_checkers_pass_for_every_registered_id(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)
    assert env.spec.max_episode_steps == 5000


@pytest.mark.parametrize("env_id", sbw_gym.ENV_IDS)
def test_seeded_rollouts_are_bit_identical(env_id):
    actions = np.random.default_rng(0).uniform(-1, 1, 400)
    runs = [rollout(gym.make(env_id), actions, seed=7) for _ in range(2)]
    assert np.array_equal(runs[0][0], runs[1][0])
    assert np.array_equal(runs[0][1], runs[1][1])
    other = rollout(gym.make(env_id), actions, seed=8)
    if env_id not in ("sbw_gym/SteerByWire-v1", "sbw_gym/SteerByWire-v2"):  # the paper's envs have nothing random
        assert not np.array_equal(runs[0][0], other[0])


def test_make_with_module_prefix_imports_the_package():
    code = "import gymnasium as gym; env = gym.make('sbw_gym:SteerByWire-v1'); print(env.reset(seed=0)[0].shape)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(204,)"


def test_timing_contract_and_observation_fields():
    env = SteerByWireEnv(delay=0.09, reference="paper-ramp")
    layout = nominal_model(env).layout
    obs, _ = env.reset(seed=0)
    assert layout.size == obs.shape[0] == 4 + DEFAULT_HISTORY_LENGTH
    actions = np.linspace(-0.2, 0.2, 50)
    observations, _, infos = rollout(env, actions)
    for k in (0, 10, 49):
        o = observations[k]
        assert o[layout.index("reference")] == pytest.approx(0.25 * k * 1e-3, abs=1e-7)  # r(t_k)
        assert o[layout.index("angle")] == np.float32(infos[k]["angle"])  # exact sensor in "sim"
        assert o[layout.index("error")] == pytest.approx(o[0] - o[1], abs=1e-7)
    # commands: newest first
    history = observations[20][layout["commands"]]
    assert history[:3] == pytest.approx(actions[19::-1][:3].astype(np.float32))
    assert np.all(history[20:] == 0.0)
    rate = observations[30][layout.index("angle_rate")]
    assert rate == pytest.approx((infos[30]["angle"] - infos[29]["angle"]) / 1e-3, rel=1e-4, abs=1e-6)


def test_preview_and_observed_delay_fields():
    env = SteerByWireEnv(delay=(0.02, 0.15), reference="paper-ramp", preview_steps=5, observe_delay=True)
    layout = nominal_model(env).layout
    obs, info = env.reset(seed=3)
    assert layout.names[-2:] == ("preview", "delay")
    assert obs[layout["preview"]] == pytest.approx([0.25e-3 * j for j in range(1, 6)], abs=1e-7)
    assert obs[layout.index("delay")] == pytest.approx(info["delay"])
    assert 0.02 <= info["delay"] <= 0.15
    assert layout.size == 4 + DEFAULT_HISTORY_LENGTH + 5 + 1


def test_info_and_episode_metrics_match_an_independent_computation():
    env = gym.make("sbw_gym/SteerByWire-v1")
    actions = np.clip(np.random.default_rng(1).normal(0.3, 0.3, 5000), -1, 1)
    _, rewards, infos = rollout(env, actions)
    assert len(infos) == 5001 and set(infos[1]) >= {"delay", "reference", "angle", "current"}
    reference = np.array([i["reference"] for i in infos])
    angle = np.array([i["angle"] for i in infos])
    metrics = infos[-1]["episode_metrics"]
    expected = tracking_metrics(reference, angle)
    assert (metrics["max_abs_error"], metrics["mean_abs_error"], metrics["rms_error"]) == pytest.approx(expected)
    commanded = np.clip(actions.astype(np.float32).astype(float), -1, 1) * 60.0
    assert metrics["rms_current"] == pytest.approx(np.sqrt(np.mean(commanded**2)))
    assert metrics["saturation_fraction"] == pytest.approx(np.mean(np.abs(actions) >= 1.0))
    assert metrics["steps"] == 5000
    assert rewards == pytest.approx(-10.0 * np.abs(reference[1:] - angle[1:]))
    assert "episode_metrics" not in infos[-2]


def test_effort_weight_penalizes_squared_actions(quiet_env):
    env = quiet_env(effort_weight=0.5, error_weight=0.0)
    _, rewards, _ = rollout(env, [0.5, -1.0, 2.0])
    assert rewards == pytest.approx([-0.125, -0.5, -0.5])  # 2.0 is clipped to 1.0


def test_the_paper_ramp_episode_truncates_after_five_seconds():
    env = gym.make("sbw_gym/SteerByWire-v1")
    env.reset(seed=0)
    for k in range(5000):
        _, _, terminated, truncated, _ = env.step(np.array([0.2], dtype=np.float32))
        assert not terminated
        assert truncated == (k == 4999)


def test_leaving_the_safety_limit_terminates(quiet_env):
    env = quiet_env(delay=0.0, max_angle=0.3, max_current=100.0)
    _, _, infos = rollout(env, np.ones(3000))
    assert abs(infos[-1]["angle"]) > 0.3
    assert len(infos) < 3001
    assert "episode_metrics" in infos[-1]


def test_step_before_reset_or_after_the_end_is_an_error(quiet_env):
    env = quiet_env(episode_duration=0.002)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(1, dtype=np.float32))
    env.reset(seed=0)
    env.step(np.zeros(1, dtype=np.float32))
    env.step(np.zeros(1, dtype=np.float32))
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(1, dtype=np.float32))


def test_reset_options_fix_the_delay_and_the_reference():
    env = SteerByWireEnv(delay=(0.02, 0.15), reference="random")
    _, info = env.reset(seed=0, options={"delay": 0.05, "reference": "paper-ramp"})
    assert info["delay"] == pytest.approx(0.05)
    observations, _, _ = rollout(env, np.zeros(10), seed=0, options={"delay": 0.05, "reference": "paper-ramp"})
    assert observations[8][0] == pytest.approx(0.002)
    with pytest.raises(ValueError, match=r"options\['delay'\] must be at most 0.15"):
        env.reset(options={"delay": 0.2})
    with pytest.raises(ValueError, match="reset options may be"):
        env.reset(options={"friction": False})


def test_rgb_array_render_draws_the_episode():
    env = SteerByWireEnv(render_mode="rgb_array", episode_duration=0.5)
    rollout(env, np.full(500, 0.3))
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 10  # something was drawn
    env.close()


def test_nominal_model_reports_the_design_knowledge():
    model = nominal_model(gym.make("sbw_gym/SteerByWireBench-v1"))
    assert model.delay == pytest.approx(0.08)  # 45 ms transport + 35 ms filter, eq. (33)
    assert (model.transport_delay, model.sensor_lag) == (0.045, 0.035)
    assert model.delay == model.transport_delay + model.sensor_lag
    plain = nominal_model(gym.make("sbw_gym/SteerByWire-v1"))
    assert (plain.transport_delay, plain.sensor_lag, plain.delay) == (0.09, 0.0, 0.09)
    assert model.control_period == 1e-3 and model.max_current == 60.0
    mismatched = SteerByWireEnv(params=sbw_gym.SteerByWireParams().scaled(mass=1.2), nominal_params="sim")
    assert nominal_model(mismatched).params == sbw_gym.PRESETS["sim"]
    with pytest.raises(TypeError, match="sbw_gym environment"):
        nominal_model(gym.make("Pendulum-v1"))


def test_returned_observations_are_not_overwritten_by_later_steps():
    env = SteerByWireEnv(reference="paper-ramp")
    first, _ = env.reset(seed=0)
    kept = first.copy()
    for _ in range(5):
        env.step(np.array([0.5], dtype=np.float32))
    np.testing.assert_array_equal(first, kept)


def test_every_registered_id_shares_one_observation_space():
    spaces = {env_id: gym.make(env_id).observation_space for env_id in ENV_IDS}
    first = spaces[ENV_IDS[0]]
    assert first.shape == (4 + DEFAULT_HISTORY_LENGTH,)
    assert all(space == first for space in spaces.values()), spaces


def test_a_delay_longer_than_the_history_is_refused_at_construction():
    with pytest.raises(
        ValueError,
        match=r"delay: the longest delay \(0.21 s, base plus jitter\) must fit .*"
        r"history_length=200 .* pass history_length >= 210",
    ):
        SteerByWireEnv(delay=0.18, delay_jitter=0.03)
    assert SteerByWireEnv(delay=0.18, delay_jitter=0.03, history_length=210).observation_space.shape == (214,)
