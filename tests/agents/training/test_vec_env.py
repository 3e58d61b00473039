from __future__ import annotations

import numpy as np
import pytest

from agents.training.vec_env import SB3VecEnv
from baselines import IMC2DOF, PredictorLQR
from sbw_gym import SteerByWireVectorEnv
from sbw_gym.features import HistoryFeatures

KWARGS = {"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.1}


def test_action_repeat_sums_the_raw_env_rewards_and_holds_the_command():
    env = SB3VecEnv(SteerByWireVectorEnv(num_envs=3, **KWARGS), HistoryFeatures(decision_period=10))
    raw = SteerByWireVectorEnv(num_envs=3, **KWARGS)
    env.seed(5)
    env.reset()
    raw.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(4):
        action = rng.uniform(-1, 1, (3, 1))
        features, reward, done, _ = env.step(action)
        expected = np.zeros(3)
        for _ in range(10):
            obs, r, *_ = raw.step(action)
            expected += r
        np.testing.assert_allclose(reward, expected, rtol=1e-6)
        assert not done.any()
    # the env's record holds each decision for 10 control periods; its block mean is the last feature block
    np.testing.assert_array_equal(obs[:, 4:14], np.repeat(np.clip(action, -1, 1), 10, axis=1).astype(np.float32))
    np.testing.assert_allclose(features[:, 6], np.clip(action[:, 0], -1, 1), rtol=1e-6)


def test_episode_end_follows_sb3_conventions():
    features = HistoryFeatures(decision_period=10)
    venv = SteerByWireVectorEnv(num_envs=2, **KWARGS)  # 100 control steps: 10 decisions
    env = SB3VecEnv(venv, features)
    env.seed(1)
    first = env.reset()
    for step in range(10):
        obs, _, done, infos = env.step(np.full((2, 1), 0.2))
        if step < 9:
            assert not done.any()
    assert done.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == (features.size,)
        assert info["episode"]["l"] == 100
        assert set(info["episode_metrics"]) >= {"mean_abs_error", "max_abs_error"}
    # the returned observation is the next episode's first one: no command in the record yet
    assert np.all(obs[:, 6:] == 0)
    assert not np.allclose(infos[0]["terminal_observation"][6:], 0)
    assert first.shape == obs.shape


def test_seeded_reset_is_reproducible():
    envs = [SB3VecEnv(SteerByWireVectorEnv(num_envs=2, **KWARGS)) for _ in range(2)]
    outs = []
    for env in envs:
        env.seed(3)
        env.reset()
        outs.append(env.step(np.full((2, 1), -0.3))[0])
    np.testing.assert_array_equal(outs[0], outs[1])


def test_single_sub_env_methods_are_refused():
    env = SB3VecEnv(SteerByWireVectorEnv(num_envs=1, **KWARGS))
    with pytest.raises(AttributeError, match="cannot set"):
        env.set_attr("x", 1)
    assert env.get_attr("num_envs") == [1]


class _StepOnly:
    """The vector env without its ``step_held``: the adapter then steps every control period."""

    def __init__(self, venv):
        self._venv = venv

    def __getattr__(self, name):
        if name == "step_held":
            raise AttributeError(name)
        return getattr(self._venv, name)


def _pair(residual: str | None, **kwargs) -> tuple[SB3VecEnv, SB3VecEnv]:
    """The adapter over the vector env, and over the same env without ``step_held``."""
    envs = []
    for wrap in (lambda v: v, _StepOnly):
        venv = SteerByWireVectorEnv(num_envs=3, **kwargs)
        base = {"imc": IMC2DOF, "lqr": PredictorLQR}[residual].from_env(venv) if residual else None
        envs.append(SB3VecEnv(wrap(venv), HistoryFeatures(decision_period=10), base, 0.2))
    return envs[0], envs[1]


@pytest.mark.parametrize("residual", [None, "imc", "lqr"])
def test_a_hold_in_one_call_has_the_same_result(residual):
    """The one-call hold (plain, or residual on the IMC's law or the LQR's compiled step) equals stepping.

    Across episode ends, and bit for bit: the controller's own steps and the
    env's run of its law are the same compiled arithmetic.
    """
    kwargs = {**KWARGS, "episode_duration": 0.075}  # 75 steps: the 8th hold of 10 ends after 5
    fast, slow = _pair(residual, **kwargs)
    assert hasattr(fast.venv, "step_held") and not hasattr(slow.venv, "step_held")
    holds = []
    step_held = fast.venv.step_held
    fast.venv.step_held = lambda *args, **kwargs: holds.append(kwargs) or step_held(*args, **kwargs)
    for env in (fast, slow):
        env.seed(4)
    np.testing.assert_array_equal(fast.reset(), slow.reset())
    rng = np.random.default_rng(5)
    for _ in range(20):
        action = rng.uniform(-1, 1, (3, 1))
        a, b = fast.step(action), slow.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])
        for info_a, info_b in zip(a[3], b[3], strict=True):
            assert info_a.keys() == info_b.keys()
            if "episode" in info_a:
                assert info_a["episode"]["l"] == info_b["episode"]["l"]
                np.testing.assert_array_equal(info_a["terminal_observation"], info_b["terminal_observation"])
    # every hold in one call of the env: the IMC's linear law inside its kernel, the LQR's compiled step beside it
    assert len(holds) == 20
    assert all(("feedback" in kwargs) == (residual is not None) for kwargs in holds)


def test_the_action_rate_penalty_is_subtracted_from_each_decision_reward():
    """Reward shaping: w * (a_j - a_{j-1})^2 off each decision's summed reward, from 0 at the episode start."""
    design = HistoryFeatures(decision_period=10)
    shaped = SB3VecEnv(SteerByWireVectorEnv(num_envs=2, **KWARGS), design, action_rate_weight=0.5)
    plain = SB3VecEnv(SteerByWireVectorEnv(num_envs=2, **KWARGS), design)
    for env in (shaped, plain):
        env.seed(1)
        env.reset()
    previous = np.zeros(2)
    for action in ([0.2, -0.4], [0.2, 0.6], [-1.0, 0.6]):
        action = np.array(action).reshape(2, 1)
        a, b = shaped.step(action), plain.step(action)
        np.testing.assert_allclose(a[1], b[1] - 0.5 * (action[:, 0] - previous) ** 2, rtol=1e-6)
        previous = action[:, 0]
    for bad in (-0.1, np.nan):
        with pytest.raises(ValueError, match="action_rate_weight must be a finite number >= 0"):
            SB3VecEnv(SteerByWireVectorEnv(num_envs=2, **KWARGS), design, action_rate_weight=bad)


@pytest.mark.parametrize(("residual", "align"), [(None, False), ("lqr", False), ("lqr", True)])
def test_a_plan_sends_each_steps_packet_as_a_replay_of_the_raw_env(residual, align):
    """Horizon packets in the batched training env, against a raw env stepped with packets built by hand.

    Across an episode end (the 8th hold of 10 ends after 5 steps), rewards summed per decision; an aligned
    plan starts at the command delay reported at the decision, in whole periods.
    """
    from sbw_gym.plans import HorizonPlan

    horizon = 40 if align else 4
    kwargs = {**KWARGS, "episode_duration": 0.075, "horizon": horizon, "packet_loss": 0.3, "observe_network": True}
    kwargs["delay"] = (0.01, 0.03)  # command packets arrive within the 75 ms episode
    period, step, scale = 10, 2, 0.2
    plan = HorizonPlan(horizon, 7, step, align=True) if align else HorizonPlan.covering(period, horizon, step)
    venv = SteerByWireVectorEnv(num_envs=3, **kwargs)
    raw = SteerByWireVectorEnv(num_envs=3, **kwargs)
    base = PredictorLQR.from_env(venv) if residual else None
    replay_base = PredictorLQR.from_env(raw) if residual else None
    features = HistoryFeatures(decision_period=period, network=True)
    env = SB3VecEnv(venv, features, base=base, residual_scale=scale, plan=plan)
    assert env.action_space.shape == (plan.length,) == (7,)
    env.seed(3)
    env.reset()
    obs, _ = raw.reset(seed=[3, 4, 5])
    rng = np.random.default_rng(2)
    fresh = np.ones(3, bool)
    shifts = []
    for decision in range(8):
        plans = rng.uniform(-1.5, 1.5, (3, plan.length))
        _, reward, done, _ = env.step(plans)
        expected = np.zeros(3)
        clipped = np.clip(plans, -1, 1)
        shift = np.rint(obs[:, -1] / 1e-3).astype(int) if align else np.zeros(3, int)  # the reported delay
        shifts.append(shift)
        for i in range(period):
            packets = np.array([[clipped[n, min(max((i + j - shift[n]) // step, 0), plan.length - 1)]
                                 for j in range(horizon)] for n in range(3)])  # fmt: skip
            if replay_base is not None:
                command, _ = replay_base.predict(obs, episode_start=fresh)
                packets = np.clip(np.asarray(command).reshape(3, 1) + scale * packets, -1, 1)
                fresh = np.zeros(3, bool)
            obs, r, terminated, truncated, _ = raw.step(packets)
            expected += r
            if (terminated | truncated).any():
                break
        np.testing.assert_allclose(reward, expected, rtol=1e-6)  # SB3 rewards are float32
        assert done.all() == (decision == 7)
    assert np.max(shifts) >= 10 if align else not np.any(shifts)


def test_a_plan_needs_the_envs_horizon():
    from sbw_gym.plans import HorizonPlan

    with pytest.raises(ValueError, match=r"the agent sends packets of 1 command\(s\) but the env takes 4"):
        SB3VecEnv(SteerByWireVectorEnv(num_envs=2, horizon=4, **KWARGS))
    with pytest.raises(ValueError, match=r"the agent sends packets of 4 command\(s\) but the env takes 1"):
        SB3VecEnv(SteerByWireVectorEnv(num_envs=2, **KWARGS), plan=HorizonPlan(4, 13))


def test_a_filtered_env_acts_as_an_unfiltered_one_given_the_filtered_decisions_by_hand():
    """The correction filter in training: a first-order lag over the decisions, restarted with each episode."""
    from agents.smoothing import CorrectionFilter

    kwargs = {**KWARGS, "episode_duration": 0.08}  # 80 steps: 8 decisions an episode
    envs = []
    for smoothing in (CorrectionFilter(0.03), None):
        venv = SteerByWireVectorEnv(num_envs=2, **kwargs)
        envs.append(SB3VecEnv(venv, HistoryFeatures(decision_period=10), PredictorLQR.from_env(venv), 0.2,
                              correction_filter=smoothing))  # fmt: skip
    for env in envs:
        env.seed(6)
    filtered, by_hand = envs
    np.testing.assert_array_equal(filtered.reset(), by_hand.reset())
    w = 0.01 / (0.03 + 0.01)
    value = np.zeros(2)
    rng = np.random.default_rng(7)
    ends = 0
    for k in range(20):
        if k % 8 == 0:
            value[:] = 0.0  # a new episode: the filter restarts from 0
        action = rng.uniform(-1, 1, (2, 1))
        value += w * (action[:, 0] - value)
        a, b = filtered.step(action), by_hand.step(value[:, None].copy())
        np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(a[1], b[1], rtol=0, atol=1e-6)
        np.testing.assert_array_equal(a[2], b[2])
        ends += int(a[2].sum())
    assert ends == 4  # the run crossed the episode ends after 8 and 16 decisions, in both rows


def test_only_a_residual_training_env_has_a_correction_filter():
    from agents.smoothing import CorrectionFilter

    with pytest.raises(ValueError, match="correction_filter: only a residual agent that sends one command per step"):
        SB3VecEnv(SteerByWireVectorEnv(num_envs=1, **KWARGS), correction_filter=CorrectionFilter(0.05))


def test_the_training_env_sees_the_wrappers_longer_slopes_to_the_episodes_end():
    """SB3VecEnv with past=3 observes what wrap(gym.make(id), past=3) does, decision by decision."""
    import gymnasium as gym

    from sbw_gym.wrappers import wrap

    kwargs = {**KWARGS, "episode_duration": 0.05}  # 5 decisions an episode
    env = SB3VecEnv(SteerByWireVectorEnv(num_envs=1, **kwargs), HistoryFeatures(decision_period=10, past=3))
    single = wrap(gym.make("sbw_gym/SteerByWireRandom-v1", **kwargs), history=150, past=3)
    env.seed(7)
    ours = [env.reset()[0]]
    theirs = [single.reset(seed=7)[0]]
    rng = np.random.default_rng(1)
    for _ in range(5):
        action = rng.uniform(-1, 1, (1, 1))
        obs, _, done, infos = env.step(action)
        ours.append(infos[0]["terminal_observation"] if done[0] else obs[0])
        theirs.append(single.step(action[0].astype(np.float32))[0])
    np.testing.assert_allclose(np.array(ours), np.array(theirs), rtol=1e-6, atol=1e-7)
    assert np.abs(np.array(theirs)[2:, -6:]).max() > 0  # the longer slopes moved
    assert np.array(ours).shape == (6, 6 + 15 + 6)
