"""The wrappers around gym.make, and the batched policy that does what they do on raw observations."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

from sbw_gym.evaluation import evaluate
from sbw_gym.features import HistoryFeatures
from sbw_gym.registration import ENV_IDS
from sbw_gym.vector_env import SteerByWireVectorEnv
from sbw_gym.wrapped_policy import WrappedPolicy
from sbw_gym.wrappers import DecisionPeriod, HistoryObservation, ResidualAction, wrap

SHORT = {"episode_duration": 0.3}


class Linear:
    """A stand-in network: a fixed linear map of the features, squashed to [-1, 1]."""

    def __init__(self, size: int, seed: int = 0) -> None:
        self.w = np.random.default_rng(seed).normal(0.0, 0.3, size)

    def predict(self, features, state=None, episode_start=None, deterministic=True):
        return np.tanh(np.asarray(features, np.float64) @ self.w)[:, None], None


def test_decision_period_sums_the_rewards_of_the_held_steps():
    raw = gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT)
    held = DecisionPeriod(gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT), steps=10)
    raw.reset(seed=2)
    held.reset(seed=2)
    for action in (0.3, -0.2, 0.9):
        a = np.array([action], np.float32)
        expected = sum(raw.step(a)[1] for _ in range(10))
        obs, reward, *_, info = held.step(a)
        assert reward == pytest.approx(expected, rel=1e-12) and info["control_steps"] == 10
    np.testing.assert_array_equal(obs[4:14], np.float32(0.9))


def test_decision_period_stops_where_the_episode_ends():
    env = DecisionPeriod(gym.make("sbw_gym/SteerByWire-v1", episode_duration=0.025, max_episode_steps=25), steps=10)
    env.reset(seed=0)
    steps = [env.step(np.zeros(1, np.float32))[-1]["control_steps"] for _ in range(3)]
    assert steps == [10, 10, 5]


def test_history_features_are_the_documented_summary():
    features = HistoryFeatures(history=20, decision_period=10)
    obs = np.zeros((1, 204), np.float32)
    obs[0, :4] = [0.3, 0.15, 0.15, 3.0]
    obs[0, 4:14], obs[0, 14:24] = 0.5, -1.0
    out = features(obs, np.array([0.2]), np.array([0.05]))[0]
    period = 10 * 1e-3
    expected = [1.0, 0.5, 0.5, 1.0, 0.1 / period / 3.0, 0.1 / period / 3.0, 0.5, -1.0]
    np.testing.assert_allclose(out, expected, rtol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"decision_period": 0}, r"decision_period must be an integer >= 1, got 0"),
        ({"history": 25, "decision_period": 10}, r"history must be a multiple of decision_period"),
        ({"history": 250, "decision_period": 10}, r"history must be at most the env's history_length \(200"),
    ],
)
def test_bad_wrapper_arguments_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        wrap(gym.make("sbw_gym/SteerByWire-v1"), **kwargs)


def test_bad_residual_arguments_are_named():
    env = gym.make("sbw_gym/SteerByWire-v1")
    with pytest.raises(ValueError, match=r"residual: entry 'lqr' is not of the form package.module:attribute"):
        ResidualAction(env, "lqr")
    with pytest.raises(ValueError, match=r"residual: cannot import module 'nowhere'"):
        ResidualAction(env, "nowhere:lqr")
    with pytest.raises(ValueError, match=r"residual_scale must be a number in \(0, 1\], got 1.5"):
        ResidualAction(env, "baselines.factories:lqr", scale=1.5)


def test_the_wrapped_env_passes_the_checkers():
    env = wrap(gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT), residual="baselines.factories:lqr")
    check_env(env)
    assert isinstance(env, HistoryObservation) and env.observation_space.shape == (21,)


@pytest.mark.parametrize(
    ("residual", "past"),
    [(None, 0), ("baselines.factories:lqr", 0), ("baselines.factories:imc_allpole", 0), ("baselines.factories:lqr", 3)],
)
def test_the_wrapped_policy_acts_as_the_wrappers_do_bit_for_bit(residual, past):
    """One episode through wrap(gym.make(id)) and through WrappedPolicy on the raw vector env: the same metrics."""
    env_id = "sbw_gym/SteerByWireRandom-v1"
    env = wrap(gym.make(env_id, **SHORT), residual=residual, past=past)
    model = Linear(env.observation_space.shape[0])
    obs, _ = env.reset(seed=3)
    done = False
    while not done:
        action, _ = model.predict(obs[None, :])
        obs, _, terminated, truncated, info = env.step(action[0])
        done = terminated or truncated
    venv = SteerByWireVectorEnv(num_envs=1, **{**gym.spec(env_id).kwargs, **SHORT})
    scored = evaluate(WrappedPolicy(model, env=venv, residual=residual, past=past), env=venv, seeds=[3])[0]
    assert scored.metrics._asdict() == info["episode_metrics"]
    assert env.observation_space.shape == (21 + 2 * past,)


@pytest.mark.parametrize("residual", [None, "baselines.factories:imc_allpole", "baselines.factories:lqr"])
def test_a_hold_in_one_call_gives_what_predict_gives_at_every_step(residual):
    """Plain and on the IMC's linear law the hold runs in the kernel; on the LQR (no linear law) it declines."""
    kwargs = {**gym.spec("sbw_gym/SteerByWireRandom-v1").kwargs, **SHORT}
    runs = []
    for use_hold in (False, True):
        venv = SteerByWireVectorEnv(num_envs=3, **kwargs)
        policy = WrappedPolicy(Linear(21), env=venv, residual=residual)
        obs, _ = venv.reset(seed=[5, 6, 7])
        starts = np.ones(3, bool)
        angles = []
        for _ in range(30):
            hold = policy.hold(obs, starts) if use_hold else None
            if hold is None:
                sent = []
                for _ in range(10):
                    action, _ = policy.predict(obs, episode_start=starts)
                    obs, _, _, _, info = venv.step(action)
                    starts = np.zeros(3, bool)
                    sent.append(action[:, 0])
            else:
                buffer = np.zeros((hold.steps, 3))
                if hold.feedback is None:
                    obs, _, _, _, info, taken = venv.step_held(hold.actions, hold.steps)
                else:
                    obs, _, _, _, info, taken = venv.step_held(hold.actions, hold.steps, hold.feedback, buffer)
                policy.held(buffer[:taken])
                starts = np.zeros(3, bool)
            angles.append(info["angle"].copy())
        runs.append(np.array(angles))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_reset_starts_every_row_afresh():
    venv = SteerByWireVectorEnv(num_envs=2, **SHORT)
    policy = WrappedPolicy(Linear(21), env=venv)
    obs, _ = venv.reset(seed=0)
    first = [policy.predict(obs)[0] for _ in range(3)]
    policy.reset()
    again = [policy.predict(obs)[0] for _ in range(3)]
    np.testing.assert_array_equal(first, again)


def test_plain_sb3_trained_through_gym_make_acts_on_every_registered_id():
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    torch.set_num_threads(1)
    raw = PPO("MlpPolicy", gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT), n_steps=64, batch_size=64, seed=0)
    raw.learn(128)
    wrapped = PPO("MlpPolicy", wrap(gym.make("sbw_gym/SteerByWireRandom-v1", **SHORT)), n_steps=64, batch_size=64)
    wrapped.learn(128)
    for env_id in ENV_IDS:
        reward, _ = evaluate_policy(raw, Monitor(gym.make(env_id, **SHORT)), n_eval_episodes=1)
        assert np.isfinite(reward)
        reward, _ = evaluate_policy(wrapped, Monitor(wrap(gym.make(env_id, **SHORT))), n_eval_episodes=1)
        assert np.isfinite(reward)


# Horizon packets: the agent decides a plan, each control step sends the plan's packet from that step on.

NETWORK = "sbw_gym/SteerByWireNetwork-v1"


class LinearPlan:
    """A stand-in network deciding plans: a fixed linear map of the features to ``length`` entries, squashed."""

    def __init__(self, size: int, length: int, seed: int = 0) -> None:
        self.w = np.random.default_rng(seed).normal(0.0, 0.3, (size, length))
        self.decided: list[np.ndarray] = []

    def predict(self, features, state=None, episode_start=None, deterministic=True):
        plans = np.tanh(np.asarray(features, np.float64) @ self.w)
        self.decided.append(plans.copy())
        return plans, None


class Recorder(gym.Wrapper):
    """Records every action the env beneath it is stepped with."""

    def __init__(self, env):
        super().__init__(env)
        self.sent = []

    def step(self, action):
        self.sent.append(np.array(action, np.float64))
        return self.env.step(action)


def test_a_plan_gives_each_step_the_packet_from_that_step_on():
    from sbw_gym.plans import HorizonPlan

    rng = np.random.default_rng(0)
    for horizon, length, step in ((3, 12, 1), (5, 4, 3), (1, 2, 1), (7, 1, 2)):
        plan = HorizonPlan(horizon, length, step)
        plans = rng.uniform(-1, 1, (4, length))
        offsets = rng.integers(0, 15, 4)
        expected = [[plans[n, min((offsets[n] + j) // step, length - 1)] for j in range(horizon)] for n in range(4)]
        np.testing.assert_array_equal(plan.packets(plans, offsets), expected)
    # Step 1, D + K - 1 entries: the packet at step i is plan[i : i + K], never padded.
    plan = HorizonPlan.covering(decision_period=4, horizon=3)
    plans = np.arange(6.0)[None, :]
    assert plan.length == 6
    for i in range(4):
        np.testing.assert_array_equal(plan.packets(plans, np.array([i]))[0], plans[0, i : i + 3])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"horizon": 0, "length": 3}, r"horizon must be an integer >= 1, got 0"),
        ({"horizon": 3, "length": 2.5}, r"length must be an integer >= 1, got 2.5"),
        ({"horizon": 3, "length": 2, "step": True}, r"step must be an integer >= 1, got True"),
    ],
)
def test_bad_plan_arguments_are_named(kwargs, message):
    from sbw_gym.plans import HorizonPlan

    with pytest.raises(ValueError, match=message):
        HorizonPlan(**kwargs)


@pytest.mark.parametrize(
    ("residual", "plan_step", "align"), [(None, 1, False), ("baselines.factories:lqr", 3, False), (None, 4, True)]
)
def test_the_wrappers_send_the_plans_packets_as_a_replay_does(residual, plan_step, align):
    """The packets wrap() sends on a horizon env, against a replay that builds each one by hand from the plans.

    An aligned plan starts at the command delay the observation reports at the decision, in whole periods.
    """
    from baselines.factories import lqr

    horizon, period, scale = 120 if align else 6, 10, 0.2
    kwargs = {"horizon": horizon, "observe_network": True, **SHORT}
    recorder = Recorder(gym.make(NETWORK, **kwargs))
    length = 3 if align else -(-(period + horizon - 1) // plan_step)
    env = wrap(recorder, decision_period=period, residual=residual, residual_scale=scale, plan_step=plan_step,
               network=True, plan_length=length if align else None, plan_align=align)  # fmt: skip
    assert env.action_space.shape == (length,)
    model = LinearPlan(env.observation_space.shape[0], length)
    obs, _ = env.reset(seed=4)
    done = False
    while not done:
        action, _ = model.predict(obs[None, :])
        obs, _, terminated, truncated, info = env.step(action[0])
        done = terminated or truncated

    replay = gym.make(NETWORK, **kwargs)
    raw, _ = replay.reset(seed=4)
    base = lqr(replay) if residual else None
    sent, shifts = [], []
    for plans in model.decided:
        plan = np.clip(plans[0], -1, 1)
        shift = round(float(raw[-1]) / 1e-3) if align else 0  # the reported command delay, in periods
        shifts.append(shift)
        for i in range(period):
            entries = np.array([plan[min(max((i + j - shift) // plan_step, 0), length - 1)] for j in range(horizon)])
            if base is not None:
                command, _ = base.predict(raw[None, :], episode_start=np.array([not sent]))
                entries = np.clip(float(np.asarray(command).reshape(-1)[0]) + scale * entries, -1, 1)
            sent.append(entries)
            raw, _, terminated, truncated, last = replay.step(entries)
            if terminated or truncated:
                break
    np.testing.assert_array_equal(np.array(recorder.sent), np.array(sent))
    assert last["episode_metrics"] == info["episode_metrics"]
    assert max(shifts) > 20 if align else not any(shifts)  # the aligned plans did move with the delay


@pytest.mark.parametrize(("residual", "align"), [(None, False), ("baselines.factories:lqr", False), (None, True)])
def test_the_wrapped_policy_sends_the_wrappers_packets_bit_for_bit(residual, align):
    horizon = 110 if align else 8
    kwargs = {**gym.spec(NETWORK).kwargs, "horizon": horizon, "observe_network": True, **SHORT}
    env = wrap(gym.make(NETWORK, **{"horizon": horizon, "observe_network": True, **SHORT}), residual=residual,
               plan_step=5, network=True, plan_length=4 if align else None, plan_align=align)  # fmt: skip
    model = LinearPlan(env.observation_space.shape[0], env.action_space.shape[0], seed=1)
    obs, _ = env.reset(seed=8)
    done = False
    while not done:
        action, _ = model.predict(obs[None, :])
        obs, _, terminated, truncated, info = env.step(action[0])
        done = terminated or truncated
    venv = SteerByWireVectorEnv(num_envs=1, **kwargs)
    from sbw_gym.plans import HorizonPlan

    plan = HorizonPlan(horizon, 4, 5, align=True) if align else HorizonPlan.covering(10, horizon, 5)
    policy = WrappedPolicy(model, env=venv, residual=residual, plan=plan, network=True)
    assert policy.hold(venv.reset(seed=8)[0]) is None  # each step's packet differs: no hold in one call
    policy.reset()
    scored = evaluate(policy, env=venv, seeds=[8])[0]
    assert scored.metrics._asdict() == info["episode_metrics"]


def test_a_plan_on_an_env_without_its_horizon_is_refused():
    from sbw_gym.plans import HorizonPlan

    venv = SteerByWireVectorEnv(num_envs=1, horizon=4, **SHORT)
    with pytest.raises(ValueError, match=r"policy sends packets of 1 command\(s\) but the env takes 4"):
        WrappedPolicy(Linear(21), env=venv)
    with pytest.raises(ValueError, match=r"sends packets of 5 command\(s\) but the env takes 4: .*horizon=5"):
        WrappedPolicy(Linear(21), env=venv, plan=HorizonPlan(5, 14))
    with pytest.raises(ValueError, match=r"the env takes actions of shape \(1,\): make it with horizon=4"):
        DecisionPeriod(gym.make("sbw_gym/SteerByWire-v1"), 10, HorizonPlan(4, 13))


def test_network_features_are_the_packets_timestamps_in_tenths_of_a_second():
    env = gym.make(NETWORK, observe_network=True, **SHORT)
    obs, _ = env.reset(seed=1)
    for _ in range(150):  # past the longest actuator latency (100 ms): a command packet has arrived
        obs, *_ = env.step(np.zeros(1, np.float32))
    layout = env.unwrapped.nominal_model.layout
    age, delay = obs[layout.index("measurement_age")], obs[layout.index("command_delay")]
    assert age > 0 and delay > 0
    previous = (np.array([0.01]), np.array([0.02]))
    plain = HistoryFeatures(200, 10)(obs[None, : layout["commands"].stop], *previous)[0]
    both = HistoryFeatures(200, 10, network=True)
    for out in (both(obs[None, :], *previous)[0], both.array_features(obs[None, :], *previous)[0]):
        np.testing.assert_array_equal(out[:-2], plain)
        np.testing.assert_allclose(out[-2:], [age / 0.1, delay / 0.1], rtol=1e-6)
    with pytest.raises(ValueError, match=r"network features need the network fields: .*observe_network=True"):
        wrap(gym.make(NETWORK, **SHORT), network=True)
