from __future__ import annotations

import optuna

from agents.training.tune import main


def test_tune_with_the_sqlite_default_records_a_finished_trial(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["--algo", "ppo", "--trials", "1", "--timesteps", "256", "--eval-episodes", "1"]) == 0
    study = optuna.load_study(study_name="sbw-ppo", storage="sqlite:///runs/sbw-tune.db")
    (trial,) = study.trials
    assert trial.state == optuna.trial.TrialState.COMPLETE
    assert 0 < trial.value < 1  # a mean tracking error in rad
    assert set(trial.params) >= {"learning_rate", "gamma", "decision_period"}
