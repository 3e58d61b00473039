from __future__ import annotations

import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import optuna
import pytest

from agents.training.tune import main


def test_tune_with_the_sqlite_default_records_a_finished_trial(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["--algo", "ppo", "--trials", "1", "--timesteps", "256", "--eval-episodes", "1"]) == 0
    study = optuna.load_study(study_name="sbw-ppo", storage="sqlite:///runs/sbw-tune.db")
    (trial,) = study.trials
    assert trial.state == optuna.trial.TrialState.COMPLETE
    assert 0 < trial.value < 1  # a mean tracking error in rad
    assert set(trial.params) >= {"learning_rate", "gamma", "decision_period"}


def _server_binary(name):
    """PostgreSQL's ``name`` (initdb, pg_ctl): on the PATH or where Debian's packages put it."""
    found = shutil.which(name)
    if found:
        return found
    versions = sorted(Path("/usr/lib/postgresql").glob(f"*/bin/{name}"), key=lambda p: int(p.parts[-3]))
    return str(versions[-1]) if versions else None


@pytest.fixture(scope="module")
def postgres_url():
    """A PostgreSQL server of its own on a free loopback port, in a temporary data folder; its URL."""
    initdb, pg_ctl = _server_binary("initdb"), _server_binary("pg_ctl")
    if not (initdb and pg_ctl):
        pytest.skip("no PostgreSQL server binaries (initdb, pg_ctl); `apt-get install postgresql` brings them")
    root = Path(tempfile.mkdtemp(prefix="sbw-postgres-"))
    as_user = []
    if os.geteuid() == 0:  # PostgreSQL refuses to run as root: the server runs as the postgres user
        try:
            pwd.getpwnam("postgres")
        except KeyError:
            pytest.skip("running as root and there is no postgres user to run the server as")
        shutil.chown(root, "postgres")
        as_user = ["runuser", "-u", "postgres", "--"]
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    data, log = root / "data", root / "server.log"
    subprocess.run([*as_user, initdb, "-D", str(data), "-A", "trust", "-U", "sbw"], check=True, capture_output=True)
    options = f"-p {port} -k {root} -c listen_addresses=127.0.0.1 -c fsync=off"
    subprocess.run([*as_user, pg_ctl, "-D", str(data), "-l", str(log), "-o", options, "-w", "start"], check=True)
    yield f"postgresql+psycopg://sbw@127.0.0.1:{port}/postgres"  # psycopg 3, whatever SQLAlchemy's default
    subprocess.run([*as_user, pg_ctl, "-D", str(data), "-m", "immediate", "-w", "stop"], check=False)
    shutil.rmtree(root, ignore_errors=True)


@pytest.mark.slow
def test_two_workers_share_one_study_on_a_postgresql_server(postgres_url):
    args = ["--algo", "ppo", "--timesteps", "256", "--eval-episodes", "1", "--storage", postgres_url]
    assert main([*args, "--trials", "2", "--workers", "2", "--study", "shared"]) == 0
    study = optuna.load_study(study_name="shared", storage=postgres_url)
    assert len(study.trials) == 2
    assert all(t.state == optuna.trial.TrialState.COMPLETE and 0 < t.value < 1 for t in study.trials)
    assert len({t.user_attrs["worker"] for t in study.trials}) == 2  # one trial from each worker process
    # a later command with the same storage and study adds its trial to the same study
    assert main([*args, "--trials", "1", "--study", "shared"]) == 0
    trials = optuna.load_study(study_name="shared", storage=postgres_url).trials
    assert len(trials) == 3 and trials[-1].state == optuna.trial.TrialState.COMPLETE
