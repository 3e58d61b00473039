"""The README's commands and examples are the ones that work."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text()


def _bash_commands() -> list[str]:
    block = re.search(r"```bash\n(.*?)```", README, flags=re.S).group(1)
    return [line.split("#")[0].strip() for line in block.strip().splitlines()]


def test_ci_runs_the_readme_test_command():
    main_job, tests = _bash_commands()
    assert "sbw-leaderboard" in main_job and "pytest" in tests
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert tests in [line.strip() for line in ci]


def test_python_examples_run_and_print_what_the_readme_says(capsys):
    checked = 0
    for block in re.findall(r"```python\n(.*?)```", README, flags=re.S):
        exec(compile(block, "README.md", "exec"), {})
        printed = capsys.readouterr().out
        if "# prints:\n" in block:
            expected = [line[2:] for line in block.split("# prints:\n")[1].strip().splitlines()]
            assert printed.strip().splitlines() == expected
            checked += 1
    assert checked == 3  # every example says what it prints


def test_baseline_tunings_in_the_readme_are_the_presets():
    from baselines.presets import BENCH, SIM

    rows = {m.group(1): m.group(0) for m in re.finditer(r"^\| `([\w-]+)` \|.*$", README, flags=re.M)}
    for name in SIM:
        row = rows[name]
        for table in (SIM, BENCH):
            if name in table and name not in ("smith-pid", "lqr"):
                for key, value in table[name].kwargs.items():
                    if isinstance(value, float) and key != "N" and value != 0.0:
                        assert f"{value:g}" in row, (name, key, value)
