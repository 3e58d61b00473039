"""Checkpoint selection: the target ratio, the checkpoints found, and a tiny run selected end to end."""

from __future__ import annotations

import json

import pytest

from agents.training.selection import SELECTION_SEEDS, candidates, main, scenario_score, select, target_ratio

IMC, LQR = (0.020, 0.100), (0.015, 0.090)


def test_target_ratio_is_the_worst_of_the_three_and_one_exactly_at_the_targets():
    # at the targets: mean 0.8x the LQR's (12 mrad) with the IMC's 0.5x above it, max 0.9x the IMC's
    assert target_ratio((0.012, 0.090), (0.024, 0.100), LQR) == pytest.approx(1.0)
    assert target_ratio((0.006, 0.045), IMC, LQR) == pytest.approx(0.6)  # mean 0.6x half the IMC's binds
    assert target_ratio((0.006, 0.081), IMC, LQR) == pytest.approx(0.9)  # then max: 81 / 90 mrad
    strong_lqr = (0.005, 0.090)  # 0.8x the LQR is 4 mrad, under half the IMC's
    assert target_ratio((0.006, 0.045), IMC, strong_lqr) == pytest.approx(1.5)


def _fake_run(tmp_path, steps, normalize=True):
    run = tmp_path / "run"
    (run / "model").mkdir(parents=True)
    (run / "model" / "metadata.json").write_text("{}")
    (run / "checkpoints").mkdir()
    for n in steps:
        (run / "checkpoints" / f"model_{n}_steps.zip").write_bytes(b"")
        if normalize:
            (run / "checkpoints" / f"model_vecnormalize_{n}_steps.pkl").write_bytes(b"")
    (run / "checkpoints" / "notes.zip").write_bytes(b"")
    return run


def test_candidates_are_the_checkpoints_at_multiples_of_every_in_order(tmp_path):
    run = _fake_run(tmp_path, [1000000, 250000, 500000, 750000, 50000])
    found = candidates(run, 250000)
    assert [c.timesteps for c in found] == [250000, 500000, 750000, 1000000]
    assert found[0].network.name == "model_250000_steps.zip"
    assert found[0].normalize.name == "model_vecnormalize_250000_steps.pkl"
    assert [c.timesteps for c in candidates(run, 50000)] == [50000, 250000, 500000, 750000, 1000000]


def test_a_checkpoint_without_statistics_has_none(tmp_path):
    assert candidates(_fake_run(tmp_path, [100], normalize=False), 100)[0].normalize is None


@pytest.mark.parametrize("every", [0, -5, 2.5, True])
def test_every_must_be_a_positive_whole_number(tmp_path, every):
    with pytest.raises(ValueError, match="every must be a positive whole number of decisions"):
        candidates(_fake_run(tmp_path, [100]), every)


def test_a_folder_that_is_no_run_or_has_no_checkpoint_is_named(tmp_path):
    with pytest.raises(ValueError, match="run must be an sbw-train log folder"):
        candidates(tmp_path / "nothing", 100)
    with pytest.raises(ValueError, match="no checkpoint at a multiple of 300"):
        candidates(_fake_run(tmp_path, [100, 200]), 300)


def test_a_run_whose_checkpoints_miss_every_multiple_is_told_their_spacing(tmp_path):
    run = _fake_run(tmp_path, [49984, 99968, 149952, 199936, 249920, 299904])  # 64 sub-envs: 781 steps apart
    with pytest.raises(ValueError, match="its checkpoints are 49984 decisions apart: pass a multiple of that"):
        candidates(run, 250000)
    assert [c.timesteps for c in candidates(run, 5 * 49984)] == [249920]


def test_the_command_line_names_bad_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main([str(tmp_path / "nothing")])
    assert "run must be an sbw-train log folder" in capsys.readouterr().err
    run = str(_fake_run(tmp_path, [100]))
    for episodes in ("0", "201"):
        with pytest.raises(SystemExit):
            main([run, "--every", "100", "--episodes", episodes])
        assert "--episodes must be from 1 to 200" in capsys.readouterr().err


def test_select_names_a_bad_episode_count_before_scoring_anything(tmp_path):
    run = _fake_run(tmp_path, [100])  # its checkpoints are empty files: scoring one would fail otherwise
    for episodes in (0, 201, 2.5, True):
        with pytest.raises(ValueError, match=r"episodes must be a whole number from 1 to 200, got"):
            select(run, every=100, episodes=episodes)


def test_the_selection_episodes_start_with_the_training_validation_and_keep_apart_from_the_held_out_ones():
    from agents.training.train import TRAINING_SEEDS
    from agents.training.validation import VALIDATION_SEEDS
    from research.compare import TEST_SEED
    from research.per_scenario import HELD_OUT_SEED

    # the default 50 episodes are the training's validation set, so a run's own validation and its selection agree
    assert SELECTION_SEEDS[: len(VALIDATION_SEEDS)] == VALIDATION_SEEDS
    assert len(set(SELECTION_SEEDS)) == 200
    assert max(SELECTION_SEEDS) < min(TEST_SEED, HELD_OUT_SEED, TRAINING_SEEDS)


@pytest.mark.slow
def test_a_tiny_run_is_selected_by_its_worst_scenario_and_its_check_replays(tmp_path):
    """Each checkpoint rescored here on its own; the selected one is the least worst ratio, and ships like a model."""
    pytest.importorskip("baselines")
    import agents
    from agents.residual import design_env
    from agents.training.cli import main as train
    from agents.training.train import CHECK_SEED
    from baselines import make_policy
    from sbw_gym.evaluation import evaluate
    from tests.agents.training.test_train import write_yaml

    logs = tmp_path / "logs"
    args = ["--algo", "ppo", "--hyperparams", str(write_yaml(tmp_path, "ppo")), "--log-dir", str(logs)]
    args += ["--checkpoint-freq", "256", "--eval-freq", "10000", "--eval-episodes", "2", "--no-progress-bar"]
    assert train(args) == 0
    scenarios = {
        "sbw_gym/SteerByWireRandom-v1": {"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.3},
        "sbw_gym/SteerByWireJitter-v1": {"delay": 0.09, "delay_jitter": 0.03, "reference": "random",
                                         "episode_duration": 0.3},
    }  # fmt: skip
    lines = []
    selection = select(logs, every=256, episodes=3, scenarios=scenarios, report=lines.append)
    assert [c.timesteps for c in candidates(logs, 256)] == [256, 512] and len(lines) == 2

    seeds = (100_000, 100_001, 100_002)
    expected = {}
    for candidate in candidates(logs, 256):
        folder = tmp_path / f"by-hand-{candidate.timesteps}"
        folder.mkdir()
        (folder / "model.zip").write_bytes(candidate.network.read_bytes())
        (folder / "vecnormalize.pkl").write_bytes(candidate.normalize.read_bytes())
        (folder / "metadata.json").write_text((logs / "model" / "metadata.json").read_text())
        ratios = []
        for kwargs in scenarios.values():
            imc = scenario_score(lambda env: make_policy("imc-allpole", env), kwargs, seeds)
            lqr = scenario_score(lambda env: make_policy("lqr", env), kwargs, seeds)
            agent = scenario_score(lambda env, f=str(folder): agents.load(f, env=env), kwargs, seeds)
            ratios.append(target_ratio(agent, imc, lqr))
        expected[candidate.timesteps] = max(ratios)
    assert [s["worst_target_ratio"] for s in selection["scored"]] == pytest.approx(list(expected.values()))
    assert selection["timesteps"] == min(expected, key=expected.get)

    out = logs / "selected-model"
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["kept"] == "selected" and meta["timesteps"] == selection["timesteps"]
    assert meta["selection"]["worst_target_ratio"] == pytest.approx(min(expected.values()))
    chosen = logs / "checkpoints" / f"model_{selection['timesteps']}_steps.zip"
    assert (out / "model.zip").read_bytes() == chosen.read_bytes()
    check = evaluate(
        agents.load(str(out), design_env(meta["env_id"], meta["env_kwargs"])), seeds=(CHECK_SEED,),
        env_kwargs={"delay": (0.02, 0.15), "reference": "random", "episode_duration": 0.2},
    )[0]  # fmt: skip
    assert check.metrics._asdict() == pytest.approx(meta["check"]["metrics"], rel=1e-9)
