"""The worker pool: a run's tasks in fresh processes, each within a time limit.

Everything a run executes of a policy's own code (building it, its behaviour
probe, its timing probe, its jobs) is a *task*. In an isolated run (every run
of the command line; :func:`leaderboard.runner.run_suite` with
``isolate=True``) the tasks run in worker processes: a task that raises,
calls ``sys.exit``, ends its process (``os._exit``, a crash in compiled code,
a signal) or runs past the time limit becomes that task's failure, its worker
is replaced, and the other tasks go on. Pebble's ``ProcessPool`` does the
bookkeeping (it kills a worker whose task is late and restarts a worker that
died, and says which of the two happened), which the standard library's pools
do not: theirs wait forever for the result of a worker that died.

The workers start from a forkserver where available (else they are spawned);
the server imports the packages once (:func:`start_server`), so workers start
warm. The pool starts in a background thread, so that its start-up overlaps
this process's own.

A run that is not isolated (``jobs=1`` from Python, as the tests do) runs
each task in this process, with no time limit: a policy that hangs hangs it.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from leaderboard.jobs import describe, limit_threads
from leaderboard.policies import AGENT_PREFIX, SAVED_PREFIX

__all__ = ["DEFAULT_TIMEOUT", "TaskFailure", "TaskTime", "Workers", "start_server"]

#: The default time limit of one task (s). A job of the full suite takes at most a few seconds once the kernels
#: are compiled; the first task of a worker may compile a controller's kernels (up to about a minute each on the
#: project's 2-core machine), so the limit leaves room for that.
DEFAULT_TIMEOUT = 300.0


@dataclass(frozen=True)
class TaskFailure:
    """Why a task produced no result: its exception, its process's end, or its time limit."""

    reason: str


@dataclass(frozen=True)
class TaskTime:
    """What one finished task cost where it ran: its function's name, the call's label, wall and CPU seconds.

    ``started`` is when it started (``time.time()``, comparable across processes) and ``process`` the id of the
    process that ran it.
    """

    function: str
    label: str
    wall_time: float
    cpu_time: float
    started: float = 0.0
    process: int = 0


def _timed(function: Callable[..., Any], call: tuple) -> tuple[Any, float, float, float, int]:
    """``function(*call)`` with when it started, the wall and CPU seconds it took and the process that ran it."""
    started, start, cpu_start = time.time(), time.perf_counter(), time.process_time()
    result = function(*call)
    return result, time.perf_counter() - start, time.process_time() - cpu_start, started, os.getpid()


class Workers:
    """Runs tasks in worker processes with a time limit, or in this process (see the module docstring).

    Parameters
    ----------
    workers
        Processes to run side by side (at most ``tasks_hint``).
    entries
        The policies' entries, to decide what the forkserver imports.
    tasks_hint
        How many tasks there will be at most at once (no more workers are started).
    isolate
        Run the tasks in worker processes (even with one worker); False runs them here.
    timeout
        A task's time limit (s) in worker processes; None for no limit.

    Attributes
    ----------
    times
        A :class:`TaskTime` for every task that returned, in the order they finished (the run's timings).
    ready_at
        When the pool had started (``time.perf_counter()``), None before or when not isolated.
    """

    def __init__(
        self,
        workers: int,
        entries: Sequence[str],
        tasks_hint: int,
        isolate: bool = True,
        timeout: float | None = DEFAULT_TIMEOUT,
    ) -> None:
        self.size = max(1, min(workers, tasks_hint))
        self.isolate = isolate
        self.timeout = timeout
        self._entries = list(entries)
        self._pool: Any = None
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self.times: list[TaskTime] = []
        self.ready_at: float | None = None
        if isolate:
            self._thread = threading.Thread(target=self._start, daemon=True)
            self._thread.start()

    def _start(self) -> None:
        try:
            import pebble

            self._pool = pebble.ProcessPool(
                max_workers=self.size, initializer=_worker_init, context=_pool_context(self._entries)
            )
            self.ready_at = time.perf_counter()
        except BaseException as error:  # re-raised in the main thread
            self._error = error

    def run(
        self, function: Callable[..., Any], calls: Sequence[tuple], labels: Sequence[str] | None = None
    ) -> Iterator[tuple[int, Any]]:
        """``function(*call)`` for each call, as they finish: (index of the call, its result or a :class:`TaskFailure`).

        ``function`` must be importable by name (it runs in another process)
        and should catch what it can itself; whatever escapes it becomes a
        :class:`TaskFailure`, as do its process's end and its time limit.
        Each call that returns adds its :class:`TaskTime` to :attr:`times`,
        under its ``labels`` entry (default: its index).
        """
        name = getattr(function, "__name__", repr(function))
        labels = [str(i) for i in range(len(calls))] if labels is None else list(labels)
        if not self.isolate:
            for index, call in enumerate(calls):
                try:
                    result, *timing = _timed(function, call)
                except (Exception, SystemExit) as error:
                    yield index, TaskFailure(describe(error))
                    continue
                self.times.append(TaskTime(name, labels[index], *timing))
                yield index, result
            return
        assert self._thread is not None
        self._thread.join()
        if self._error is not None:
            raise self._error
        futures = {
            self._pool.schedule(_timed, args=(function, call), timeout=self.timeout): i for i, call in enumerate(calls)
        }
        for future in concurrent.futures.as_completed(futures):
            index = futures[future]
            result = self._result(future)
            if not isinstance(result, TaskFailure):
                result, *timing = result
                self.times.append(TaskTime(name, labels[index], *timing))
            yield index, result

    def _result(self, future: concurrent.futures.Future) -> Any:
        import pebble

        try:
            return future.result()
        except concurrent.futures.TimeoutError:
            return TaskFailure(
                f"timed out after {self.timeout:g} s (the time limit of a task; change it with --timeout)"
            )
        except pebble.ProcessExpired as error:
            return TaskFailure(
                f"its worker process ended with exit code {error.exitcode} (os._exit, a crash or a signal)"
            )
        except (Exception, SystemExit) as error:
            return TaskFailure(describe(error))

    def close(self) -> None:
        """Stop the workers (at once: on an error or Ctrl-C, nothing of theirs is wanted)."""
        if self._thread is not None:
            self._thread.join()
        if self._pool is not None:
            self._pool.stop()
            self._pool.join()


def _preloaded_modules(entries: Sequence[str]) -> list[str]:
    """What the forkserver imports once for all workers: the simulator and baselines, the agents and SB3 if needed.

    Loading the first SB3 model imports Stable-Baselines3 and torch (seconds);
    done in the server, no worker pays it, and only when an agent is to be
    scored. A module that is not installed is skipped. :mod:`leaderboard.exiting`
    makes the server's own exit quick.
    """
    modules = ["leaderboard.exiting", "leaderboard.jobs", "leaderboard.behaviour", "baselines"]
    if any(entry.startswith((AGENT_PREFIX, SAVED_PREFIX)) for entry in entries):
        modules += ["agents", "agents.algorithms", "sb3_contrib"]
    return modules


def start_server(agents: bool) -> None:
    """Start the forkserver now, so that it imports the packages while this process does its own start-up.

    Its imports (the simulator, the baselines and, with ``agents``, SB3 and
    torch) take seconds; started early, they overlap this process's imports
    and checks instead of delaying the first task. A later :class:`Workers`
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
    # (stop the pool), so workers die quietly.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("MKL_NUM_THREADS", "1")
    limit_threads()
