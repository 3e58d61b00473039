from __future__ import annotations

import re

import numpy as np
import pytest

from agents.supervisor import HoldSupervisor

DT = 0.01  # a decision every 10 ms


def run(settings: HoldSupervisor, references: np.ndarray, decisions: np.ndarray) -> tuple[np.ndarray, object]:
    """What the supervisor lets through of ``decisions`` (steps, rows) under ``references`` (steps, rows)."""
    state = settings.state(references.shape[1], DT)
    out = np.empty_like(decisions)
    due = np.ones(references.shape[1], dtype=bool)
    for k in range(len(references)):
        held = decisions[k].copy()
        state.supervise(references[k], due, held)
        out[k] = held
    return out, state


def alternating(steps: int, rows: int = 1, size: float = 0.5) -> np.ndarray:
    return np.tile(size * (-1.0) ** np.arange(steps)[:, None], (1, rows))


def test_a_swinging_correction_on_a_hold_is_frozen_at_its_mean_over_the_hold_once_armed():
    settings = HoldSupervisor(threshold=0.3, arm=0.055, time_constant=0.02)
    decisions = alternating(20)
    out, state = run(settings, np.zeros((20, 1)), decisions)
    # The running moments by their definition: weight DT / time_constant, starting at the hold's first decision.
    w, mean, square = 0.5, decisions[0, 0], decisions[0, 0] ** 2
    for k in range(1, 7):
        mean += w * (decisions[k, 0] - mean)
        square += w * (decisions[k, 0] ** 2 - square)
    assert np.sqrt(square - mean**2) > 0.3
    # Held 0.06 s > arm at the 7th decision (the 6th after the hold's first): frozen from then on.
    np.testing.assert_array_equal(out[:6, 0], decisions[:6, 0])
    np.testing.assert_allclose(out[6:, 0], decisions[:7, 0].mean(), rtol=0, atol=1e-15)  # 0.5 / 7
    assert state.freezes[0] == 1


def test_a_steady_correction_on_a_hold_passes_untouched():
    decisions = np.full((200, 1), 0.7)
    out, state = run(HoldSupervisor(), np.full((200, 1), 0.1), decisions)
    np.testing.assert_array_equal(out, decisions)
    assert state.freezes[0] == 0


def test_a_moving_reference_never_freezes_a_swinging_correction():
    decisions = alternating(200)
    references = 1e-3 * np.arange(200.0)[:, None]  # 0.1 rad/s: 1 mrad per decision, above `still`
    out, state = run(HoldSupervisor(threshold=0.01, arm=0.0), references, decisions)
    np.testing.assert_array_equal(out, decisions)
    assert state.freezes[0] == 0


def test_the_correction_is_released_when_the_reference_moves_again():
    settings = HoldSupervisor(threshold=0.1, arm=0.05, time_constant=0.05)
    references = np.zeros((60, 1))
    references[40:, 0] = 0.2 + 1e-3 * np.arange(20)  # the hold ends at decision 40
    decisions = alternating(60)
    out, state = run(settings, references, decisions)
    assert np.ptp(out[20:40, 0]) == 0  # frozen during the hold
    np.testing.assert_array_equal(out[40:, 0], decisions[40:, 0])
    assert state.freezes[0] == 1


def test_rows_are_supervised_apart_and_restart_with_their_episode():
    settings = HoldSupervisor(threshold=0.1, arm=0.05, time_constant=0.05)
    references = np.zeros((30, 2))
    references[:, 1] = 1e-3 * np.arange(30)  # row 1 moves, row 0 holds
    out, state = run(settings, references, alternating(30, rows=2))
    assert state.freezes.tolist() == [1, 0]
    np.testing.assert_array_equal(out[:, 1], alternating(30)[:, 0])
    state.start(np.array([True, False]))
    held = np.array([0.5, -0.5])
    state.supervise(np.zeros(2), np.ones(2, dtype=bool), held)
    assert state.freezes.tolist() == [0, 0] and not state.frozen[0]
    np.testing.assert_array_equal(held, [0.5, -0.5])


def test_rows_not_due_keep_their_state():
    state = HoldSupervisor(threshold=0.1, arm=0.0, time_constant=0.05).state(2, DT)
    due = np.array([True, False])
    for k in range(10):
        held = np.array([0.5, 0.5]) * (-1.0) ** k
        state.supervise(np.zeros(2), due, held)
    assert state.freezes.tolist() == [1, 0] and state.held_for[1] < 0


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"threshold": 0.0}, "supervisor threshold must be a finite number > 0, got 0.0"),
        ({"arm": -1.0}, "supervisor arm must be a finite number >= 0, got -1.0"),
        ({"time_constant": float("nan")}, "supervisor time_constant must be a finite number > 0, got nan"),
        ({"still": "0"}, "supervisor still must be a finite number >= 0, got '0'"),
        ({"thresold": 0.1}, "supervisor has unknown key(s) ['thresold']; the keys are"),
    ],
)
def test_bad_settings_name_the_key_and_the_range(settings, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        HoldSupervisor.from_dict(settings)


def test_only_a_residual_agent_with_one_command_per_step_is_supervised():
    from agents.policy import AgentPolicy
    from sbw_gym.features import HistoryFeatures

    class Zero:
        def predict(self, features, deterministic=True):
            return np.zeros((len(features), 1)), None

    with pytest.raises(ValueError, match="supervisor: 'plain' must be a residual agent"):
        AgentPolicy(Zero(), HistoryFeatures(), supervisor=HoldSupervisor(), name="plain")
    with pytest.raises(ValueError, match="supervisor must be a HoldSupervisor or None"):
        AgentPolicy(Zero(), HistoryFeatures(), supervisor={"threshold": 0.1})


def test_the_shipped_agent_holds_the_paper_ramp_at_150_ms_with_and_without_its_supervisor():
    """The previous agent's network held a limit cycle there (2.6 A, research/agents_v3/hold.md) that the supervisor
    cut; the longer slopes' network holds by itself (research/agents_v3/past/hold.md); supervised it holds too."""
    import agents
    from agents.registry import MODELS_DIR, agent_policy, read_metadata
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    name = "ppo-residual-every"
    meta = read_metadata(name)
    assert meta["agent"].get("supervisor") is not None, "the shipped agent acts with its supervisor"
    unsupervised = {**meta, "agent": {**meta["agent"], "supervisor": None}}
    folder = MODELS_DIR / name
    import gymnasium as gym

    kwargs = {**gym.spec("sbw_gym/SteerByWire-v2").kwargs, "delay": 0.15}
    spread = {}
    for label, build in (
        ("supervised", lambda env: agents.load(name, env=env)),
        ("network alone", lambda env: agent_policy(unsupervised, folder / "model.zip", folder / "vecnormalize.pkl",
                                                   env, name)),
    ):  # fmt: skip
        env = SteerByWireVectorEnv(num_envs=1, **kwargs)
        (result,) = evaluate(build(env), env=env, seeds=[0], record=True)
        late = np.arange(len(result.trajectory.current)) * 1e-3 > 2.0
        spread[label] = float(result.trajectory.current[late].std())
    assert spread["network alone"] < 0.5  # 0.24 A; the previous network's cycle: 2.6 A
    assert spread["supervised"] < 0.5  # the base alone: 0.42 A
