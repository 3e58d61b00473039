"""A process that imports leaderboard.exiting ends without collecting its garbage, and ends otherwise as before."""

from __future__ import annotations

import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent(
    """
    import atexit
    atexit.register(lambda: print("exit handler ran", flush=True))
    {imports}
    class Cycle:
        def __del__(self):
            print("collected", flush=True)
    cycle = Cycle()
    cycle.itself = cycle
    del cycle
    print("done")
    """
)


def ending(imports: str) -> list[str]:
    run = subprocess.run([sys.executable, "-c", SCRIPT.format(imports=imports)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return run.stdout.splitlines()


def test_importing_it_skips_collecting_the_cycles_left_at_exit_and_keeps_the_rest_of_the_exit():
    assert ending("") == ["done", "exit handler ran", "collected"]  # what the interpreter does by itself
    assert ending("import leaderboard.exiting") == ["done", "exit handler ran"]


def test_the_command_and_the_workers_server_import_it():
    from leaderboard import cli  # noqa: F401  (imports it)
    from leaderboard.workers import _preloaded_modules

    assert "leaderboard.exiting" in sys.modules
    assert "leaderboard.exiting" in _preloaded_modules([]) and "leaderboard.exiting" in _preloaded_modules(["agent:x"])
