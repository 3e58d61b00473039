"""A quick end: a process that imports this module skips collecting its objects' garbage as it exits.

As the interpreter exits it runs the garbage collector over every object of
every loaded package (numba, SciPy, matplotlib, and torch in the workers'
server), which costs far more than anything a run does at its end: measured
on the project's 2-core machine, 0.4 s for the command's own process and
1.0-1.7 s for the workers' server, 0.05 s and 0.27 s with the objects frozen
first (:func:`gc.freeze`, which this module registers to run at exit). The
server's end counts: whoever reads the command's output through a pipe
waits for it, since it holds the pipe open until it exits.

Nothing else changes at exit: the other exit handlers still run, the output
is flushed and the files are closed; only the collection of reference
cycles, which the interpreter does not promise at exit anyway, is skipped.
The command-line entry imports it, and the workers' server preloads it
(:func:`leaderboard.workers.start_server`).
"""

from __future__ import annotations

import atexit
import gc

__all__: list[str] = []

atexit.register(gc.freeze)
