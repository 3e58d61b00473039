"""Every user error of ``sbw-train`` and ``sbw-tune`` is one line and exit status 2, and leaves nothing behind."""

from __future__ import annotations

import pytest

from agents.training import cli, tune
from agents.training.hyperparams import ALGOS, HyperparamsError, load_hyperparams

ENTRY = "sbw_gym/SteerByWireRandom-v1:\n  n_timesteps: 600\n  n_envs: 4\n"


def run(main, args, tmp_path, monkeypatch, capsys):
    """Run ``main(args)`` in ``tmp_path``; the error's one line (exit status 2 asserted), nothing left there."""
    monkeypatch.chdir(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    assert sorted(tmp_path.rglob("*")) == before  # no empty run or log folder
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith(("sbw-train: error: ", "sbw-tune: error: ")) and "Traceback" not in "\n".join(err)
    return err[-1]


def yaml_file(tmp_path, text):
    path = tmp_path / "hp.yml"
    path.write_text(text)
    return path


def test_a_yaml_syntax_error_names_the_file_and_line(tmp_path, monkeypatch, capsys):
    yaml_file(tmp_path, ENTRY + "  n_steps: [32\n  gamma: 0.9\n")
    line = run(cli.main, ["--algo", "ppo", "--hyperparams", "hp.yml"], tmp_path, monkeypatch, capsys)
    assert "hp.yml, line 5" in line and "not valid YAML" in line and "<unicode string>" not in line


def test_an_unknown_hyperparameter_names_the_closest_accepted_one(tmp_path, monkeypatch, capsys):
    yaml_file(tmp_path, ENTRY + "  learnin_rate: 0.001\n")
    line = run(cli.main, ["--algo", "ppo", "--hyperparams", "hp.yml"], tmp_path, monkeypatch, capsys)
    assert "'learnin_rate'" in line and "did you mean 'learning_rate'?" in line


@pytest.mark.parametrize(
    ("setting", "expected"),
    [
        ("n_steps: abc", "n_steps must be a whole number, got 'abc'"),
        ("n_steps: 32.5", "n_steps must be a whole number, got 32.5"),
        ("gamma: high", "gamma must be a number, got 'high'"),
        ("learning_rate: 3e-4", "learning_rate must be a number or 'lin_<number>'"),
        ("use_sde: 1", "use_sde must be true or false, got 1"),
        ("n_timesteps: lots", "n_timesteps must be a positive whole number, got 'lots'"),
    ],
)
def test_a_bad_value_names_the_key_and_what_it_takes(tmp_path, monkeypatch, capsys, setting, expected):
    entry = ENTRY.replace("  n_timesteps: 600\n", "") if setting.startswith("n_timesteps") else ENTRY
    yaml_file(tmp_path, f"{entry}  {setting}\n")
    line = run(cli.main, ["--algo", "ppo", "--hyperparams", "hp.yml"], tmp_path, monkeypatch, capsys)
    assert expected in line


def test_a_missing_file_is_named(tmp_path, monkeypatch, capsys):
    line = run(cli.main, ["--algo", "ppo", "--hyperparams", "none.yml"], tmp_path, monkeypatch, capsys)
    assert line.endswith("no hyperparameter file none.yml")


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--env", "sbw_gym/SteerByWireRandm-v1"], "did you mean 'sbw_gym/SteerByWireRandom-v1'?"),
        (["--base", "lqq"], "did you mean 'lqr'?"),
        (["--seeds", "3-1"], "runs backwards"),
        (["--seeds", "0,0"], "names seed 0 twice"),
        (["--seeds", "0-1", "--out", "m"], "--out and --log-dir name one run's folders"),
        (["--ray-address", "auto"], "name them with --seeds"),
        (["--n-envs", "0"], "must be a whole number >= 1, got 0"),
        (["--eval-episodes", "51"], "--eval-episodes must be from 1 to 50"),
        (["--residual-scale", "-1"], "must be a number > 0"),
    ],
)
def test_a_bad_option_is_one_line(tmp_path, monkeypatch, capsys, args, expected):
    assert expected in run(cli.main, ["--algo", "ppo", *args], tmp_path, monkeypatch, capsys)


def test_an_existing_seed_run_folder_is_refused_before_ray_starts(tmp_path, monkeypatch, capsys):
    (tmp_path / "runs" / "ppo-plain-s1").mkdir(parents=True)
    line = run(cli.main, ["--algo", "ppo", "--seeds", "0-1"], tmp_path, monkeypatch, capsys)
    assert "runs/ppo-plain-s1 exists" in line


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--trials", "0"], "--trials must be a whole number >= 1, got 0"),
        (["--trials", "2", "--workers", "3"], "--workers must be from 1 to --trials (2), got 3"),
        (["--trials", "1", "--storage", "nosuch://x"], "--storage 'nosuch://x': cannot open the study"),
        (["--trials", "1", "--storage", "sqlite:///db/t.db", "--eval-episodes", "0"], "--eval-episodes must be"),
    ],
)
def test_a_bad_tune_option_is_one_line(tmp_path, monkeypatch, capsys, args, expected):
    assert expected in run(tune.main, ["--algo", "ppo", *args], tmp_path, monkeypatch, capsys)


def test_the_shipped_yamls_pass_the_checks():
    for algo in ALGOS:
        load_hyperparams(algo, "sbw_gym/SteerByWireRandom-v1")


def test_a_yaml_that_is_not_a_mapping_is_named(tmp_path):
    path = yaml_file(tmp_path, "- just\n- a list\n")
    with pytest.raises(HyperparamsError, match="must map env ids to settings"):
        load_hyperparams("ppo", "sbw_gym/SteerByWireRandom-v1", path)


def test_a_correction_filter_without_a_residual_is_one_line_and_base_gives_one(tmp_path, monkeypatch, capsys):
    yaml_file(tmp_path, ENTRY + "  correction_filter: 0.05\n")
    line = run(cli.main, ["--algo", "ppo", "--hyperparams", "hp.yml"], tmp_path, monkeypatch, capsys)
    assert line.endswith(
        "hp.yml: correction_filter filters a residual agent's decisions; give a residual (env_wrapper's residual or "
        "--base)"
    )
    monkeypatch.chdir(tmp_path)
    cli.check(cli._config(cli._parser().parse_args(["--algo", "ppo", "--hyperparams", "hp.yml", "--base", "lqr"]), []))
