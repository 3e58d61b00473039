from __future__ import annotations

import json
import re

import pytest

from leaderboard import cli
from leaderboard.results import SCHEMA, deterministic_content, read_results, validate
from leaderboard.table import END_MARKER, START_MARKER, leaderboard_markdown, update_readme
from tests.leaderboard.conftest import P, tiny_suite


@pytest.fixture
def tiny(monkeypatch):
    """Make the CLI's default suite the tiny one."""
    monkeypatch.setattr(cli, "DEFAULT_SUITE", tiny_suite())


def test_quick_suite_end_to_end_validates_against_the_schema(tmp_path, capsys):
    out = tmp_path / "quick"
    code = cli.main(
        [
            "--quick",
            "--only",
            "imc-allpole",
            "--out",
            str(out),
            "--no-progress",
            "--jobs",
            "1",
            "--policy",
            f"prop={P}:proportional",
        ]
    )
    assert code == 0
    document = read_results(out / "results.json")
    validate(document)
    assert document["suite"]["name"] == "sbw-suite-quick" and document["complete"]
    assert {e["policy"] for e in document["episodes"]} == {"imc-allpole", "prop"}
    assert (out / "results.csv").exists() and (out / "leaderboard.md").exists()
    assert json.loads((out / "results.schema.json").read_text()) == SCHEMA
    assert (out / "tracking-paper-ramp-v2.png").stat().st_size > 10_000
    printed = capsys.readouterr()
    assert printed.out == leaderboard_markdown(document) + "\n"
    assert "episodes/s" in printed.err
    # the table is sorted by rank: the paper's IMC beats a bare proportional gain
    rows = [line for line in printed.out.splitlines() if line.startswith("| 1 ") or line.startswith("| 2 ")]
    assert rows[0].startswith("| 1 | `imc-allpole`") and rows[1].startswith("| 2 | `prop`")
    # the paper's two metrics on its ramp, in the references table
    ramp = next(e for e in document["episodes"] if e["policy"] == "imc-allpole" and e["reference"] == "paper-ramp-v2")
    cell = f"{ramp['metrics']['max_abs_error'] * 1e3:.1f} / {ramp['metrics']['mean_abs_error'] * 1e3:.2f}"
    assert f"| `imc-allpole` | {cell} |" in printed.out


def test_a_bad_policy_is_reported_by_name_and_sets_the_exit_status(tmp_path, capsys, tiny):
    code = cli.main(
        [
            "--jobs",
            "1",
            "--only",
            "pid",
            "--out",
            str(tmp_path),
            "--no-progress",
            "--no-plots",
            "--policy",
            "broken=nowhere.at_all:factory",
            "--policy",
            f"{P}:nan_actions",
        ]
    )
    err = capsys.readouterr().err
    assert code == 1
    assert "FAILED broken (check): cannot import module 'nowhere.at_all'" in err
    assert f"FAILED {P}:nan_actions (check): predict returned non-finite actions" in err
    document = read_results(tmp_path / "results.json")
    assert {e["policy"] for e in document["episodes"]} == {"pid"}


def test_usage_errors(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["--policy", "not a spec", "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "--policy must look like [NAME=]package.module:factory, got 'not a spec'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--only", "no-such-baseline", "--out", str(tmp_path)])
    assert "--only: unknown policy 'no-such-baseline'" in capsys.readouterr().err


def test_only_with_a_retired_agent_name_points_to_its_own_name(tmp_path, capsys):
    with pytest.raises(SystemExit):
        cli.main(["--only", "sb3-ppo-plain", "--out", str(tmp_path)])
    assert "use 'ppo-plain'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["--jobs", "0", "--out", str(tmp_path)])
    assert "--jobs must be >= 1" in capsys.readouterr().err


def test_a_new_policy_alone_is_scored_and_ranked_with_the_cached_ones(tmp_path, capsys, tiny):
    args = ["--jobs", "1", "--out", str(tmp_path), "--no-progress", "--no-plots", "--only", "pid"]
    assert cli.main(args) == 0
    first = read_results(tmp_path / "results.json")
    capsys.readouterr()
    assert cli.main([*args, "--policy", f"prop={P}:proportional"]) == 0
    printed = capsys.readouterr()
    episodes = tiny_suite().episodes
    assert f"{episodes} episodes scored" in printed.err and f"{episodes} cached (1 of 2 policies)" in printed.err
    document = read_results(tmp_path / "results.json")
    assert [e for e in document["episodes"] if e["policy"] == "pid"] == first["episodes"]
    assert {e["policy"] for e in document["episodes"]} == {"pid", "prop"}
    assert "`prop`" in printed.out and "`pid`" in printed.out
    assert cli.main([*args, "--no-cache"]) == 0
    assert "0 cached" in capsys.readouterr().err
    assert deterministic_content(read_results(tmp_path / "results.json")) == deterministic_content(first)


def test_progress_says_one_line_per_policy_cached_or_scored(tmp_path, capsys, tiny):
    args = ["--jobs", "1", "--out", str(tmp_path), "--no-plots", "--only", "pid", "--policy", f"z={P}:zero"]
    assert cli.main(args) == 0
    err = capsys.readouterr().err
    episodes = tiny_suite().episodes
    # the seconds so far are said once there is at least one (a busy machine's worker start-up)
    assert re.search(r"^scoring 2 policies \(10 episodes\), 0 cached; ([0-9]+ s so far, )?expected about", err, re.M)
    assert re.search(rf"^pid: {episodes} episodes in [0-9.]+ s, scored  \[ *[0-9]+% done", err, re.M)
    assert re.search(rf"^z: {episodes} episodes in [0-9.]+ s, scored  \[100% done", err, re.M)
    assert cli.main(args) == 0
    err = capsys.readouterr().err
    assert f"pid: {episodes} episodes, cached" in err and f"z: {episodes} episodes, cached" in err
    assert "scoring 0 policies (0 episodes), 2 cached" in err


def test_readme_block_is_generated_between_the_markers(tmp_path, tiny):
    out = tmp_path / "results" / "leaderboard"
    assert cli.main(["--jobs", "1", "--out", str(out), "--no-progress", "--only", "pid", "--policy", f"{P}:zero"]) == 0
    readme = tmp_path / "README.md"
    readme.write_text("# title\n\nintro\n")
    assert cli.main(["readme", "--out", str(out), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("# title\n\nintro\n\n" + START_MARKER)
    assert text.rstrip().endswith(END_MARKER)
    assert "| 1 | `pid` |" in text and "(results/leaderboard/delay.png)" in text
    # regenerating is idempotent and keeps what surrounds the block
    surrounded = text.replace(END_MARKER, END_MARKER + "\n\n## More\n")
    readme.write_text(surrounded)
    assert cli.main(["readme", "--out", str(out), "--readme", str(readme)]) == 0
    again = readme.read_text()
    assert again == surrounded
    assert update_readme(readme, again[again.index(START_MARKER) : again.index(END_MARKER) + len(END_MARKER)]) is False
    readme.write_text(f"{END_MARKER}\n{START_MARKER}\n")
    assert cli.main(["readme", "--out", str(out), "--readme", str(readme)]) == 2


def test_schema_command_prints_the_json_schema(capsys):
    assert cli.main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == SCHEMA


def test_ctrl_c_exits_130_and_says_how_to_continue(tmp_path, capsys, monkeypatch, tiny):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "run_suite", interrupted)
    assert cli.main(["--jobs", "1", "--out", str(tmp_path), "--only", "pid", "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "interrupted:" in err and "Run the same command again" in err
