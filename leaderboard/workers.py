"""The worker pool: the jobs of a run in fresh processes, side by side.

With ``jobs > 1`` and more than one policy to score, the jobs
(:mod:`leaderboard.jobs`) run in a pool of fresh processes (forkserver where
available, else spawn; the forkserver imports the packages once, so workers
start warm); each worker imports the policy's factory and builds its own env
and policy. The pool starts in a background thread, so that its start-up
overlaps the probes (:mod:`leaderboard.probes`).
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.pool
import os
import signal
import threading
from collections.abc import Iterator, Sequence

from leaderboard.jobs import Job, JobOutcome, limit_threads, run_job
from leaderboard.policies import AGENT_PREFIX

__all__ = ["Workers", "start_server"]


class Workers:
    """The pool of worker processes, started in a background thread so that its start-up overlaps the probes.

    With one worker (or one job) the jobs run in this process.
    """

    def __init__(self, workers: int, entries: Sequence[str], jobs_hint: int) -> None:
        self.size = min(workers, jobs_hint)
        self._entries = list(entries)
        self._pool: multiprocessing.pool.Pool | None = None
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        if self.size > 1:
            self._thread = threading.Thread(target=self._start, daemon=True)
            self._thread.start()

    def _start(self) -> None:
        try:
            self._pool = _pool_context(self._entries).Pool(self.size, initializer=_worker_init)
        except BaseException as error:  # re-raised in the main thread
            self._error = error

    def outcomes(self, jobs: Sequence[Job]) -> Iterator[JobOutcome]:
        """The jobs' outcomes as they finish."""
        if self._thread is None or len(jobs) <= 1:
            for job in jobs:
                yield run_job(job)
            return
        self._thread.join()
        if self._error is not None:
            raise self._error
        assert self._pool is not None
        yield from self._pool.imap_unordered(run_job, jobs)

    def close(self) -> None:
        """Stop the workers (at once: on an error or Ctrl-C, nothing of theirs is wanted)."""
        if self._thread is not None:
            self._thread.join()
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()


def _preloaded_modules(entries: Sequence[str]) -> list[str]:
    """What the forkserver imports once for all workers: the simulator and baselines, the agents and SB3 if needed.

    Loading the first SB3 model imports Stable-Baselines3 and torch (seconds);
    done in the server, no worker pays it, and only when an agent is to be
    scored. A module that is not installed is skipped.
    """
    modules = ["leaderboard.jobs", "baselines"]
    if any(entry.startswith(AGENT_PREFIX) for entry in entries):
        modules += ["agents", "agents.algorithms", "sb3_contrib"]
    return modules


def start_server(agents: bool) -> None:
    """Start the forkserver now, so that it imports the packages while this process does its own start-up.

    Its imports (the simulator, the baselines and, with ``agents``, SB3 and
    torch) take seconds; started early, they overlap this process's imports
    and probes instead of delaying the first job. A later :class:`Workers`
    forks its workers from this server. Nothing where the forkserver is not
    available (the pool then spawns).
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return
    from multiprocessing import forkserver

    _pool_context([AGENT_PREFIX] if agents else [])
    forkserver.ensure_running()


def _pool_context(entries: Sequence[str]) -> multiprocessing.context.BaseContext:
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        # the server imports these once; every worker forked from it starts with them
        context.set_forkserver_preload(_preloaded_modules(entries))
        return context
    return multiprocessing.get_context("spawn")


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group; the main process alone handles it
    # (terminate the pool), so workers die quietly.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    limit_threads()
