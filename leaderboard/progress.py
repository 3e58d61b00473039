"""What a run tells while it runs: one line per policy as it finishes, and an estimate of the time left.

The estimate weighs every job to score by its expected cost, measured before
the run: each policy is probed once (:func:`leaderboard.probes.probe_entry`,
a short and a long run on a typical batch of the suite), which
gives its seconds per job and per control step; a job's expected cost is the
first plus the second times the job's control steps. Cached policies cost nothing and are left out of the
estimate. As a policy's jobs finish, its remaining jobs' expected costs are
scaled by how long its finished ones took against what was expected of
them; no policy's pace is taken for another's (a held linear controller
runs a hundred times faster than a network stepped at every control period),
so the estimate is sensible from the first line and corrects itself as the
run goes::

    scoring 12 policies (1260 episodes), 4 cached; expected about 41 s with 2 workers
    imc-allpole: 105 episodes, cached
    pid: 105 episodes in 6.1 s, scored            [ 18% done, 9 s elapsed, about 38 s left]
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import TextIO

__all__ = ["Progress"]

#: Seconds between two status lines while no policy finishes.
_STATUS_SECONDS = 10.0


class Progress:
    """Per-policy lines and the estimate of the time left, on ``stream`` (stderr by default), or nothing.

    Parameters
    ----------
    expected
        (policy, job index) -> the job's expected cost (s), for every job to score.
    workers
        Processes the jobs share.
    enabled
        Write anything at all.
    stream
        Where to write (default ``sys.stderr``).
    start
        When the run started (``time.perf_counter()``; default now): the
        elapsed time counts from it, so that it includes what came before the
        jobs (the probes, and on a first run the kernels' compilation).
    """

    def __init__(
        self,
        expected: Mapping[tuple[str, int], float],
        workers: int,
        enabled: bool = True,
        stream: TextIO | None = None,
        start: float | None = None,
    ) -> None:
        self.expected = dict(expected)
        self.workers = max(1, workers)
        self.enabled = enabled
        self.stream = stream
        self.start = time.perf_counter() if start is None else start
        self._remaining: dict[str, float] = {}
        for (policy, _), cost in self.expected.items():
            self._remaining[policy] = self._remaining.get(policy, 0.0) + cost
        self._done_expected = dict.fromkeys(self._remaining, 0.0)
        self._done_actual = dict.fromkeys(self._remaining, 0.0)
        self._total = sum(self.expected.values())
        self._last_status = time.perf_counter()

    def write(self, message: str) -> None:
        """One line, if enabled."""
        if self.enabled:
            print(message, file=self.stream or sys.stderr, flush=True)

    def elapsed(self) -> float:
        """Seconds since the run started."""
        return time.perf_counter() - self.start

    def seconds_left(self) -> float:
        """The expected cost of the jobs not yet done, each policy's scaled by its done ones, over the workers."""
        left = 0.0
        for policy, remaining in self._remaining.items():
            done = self._done_expected[policy]
            left += remaining * (self._done_actual[policy] / done if done > 0 else 1.0)
        return max(0.0, left) / self.workers

    def _status(self) -> str:
        remaining = sum(self._remaining.values())
        done = 1.0 - remaining / self._total if self._total > 0 else 1.0
        return f"[{100 * done:3.0f}% done, {self.elapsed():.0f} s elapsed, about {self.seconds_left():.0f} s left]"

    def started(self, scored: int, episodes: int, cached: int) -> None:
        """The opening line: what will be scored, what comes from the cache, the first estimate."""
        elapsed = self.elapsed()
        so_far = f"{elapsed:.0f} s so far, " if elapsed >= 1.0 else ""
        self.write(
            f"scoring {scored} policies ({episodes} episodes), {cached} cached; "
            f"{so_far}expected about {self.seconds_left():.0f} s {'more ' if so_far else ''}"
            f"with {self.workers} worker(s)"
        )

    def job_done(self, job: tuple[str, int], seconds: float) -> None:
        """A job finished after ``seconds`` of work; a status line now and then."""
        expected = self.expected.get(job, 0.0)
        policy = job[0]
        if policy in self._remaining:
            self._remaining[policy] -= expected
            self._done_expected[policy] += expected
            self._done_actual[policy] += seconds
        now = time.perf_counter()
        if now - self._last_status > _STATUS_SECONDS:
            self._last_status = now
            self.write(f"  {self._status()}")

    def policy_done(self, policy: str, episodes: int, seconds: float | None, failed: bool = False) -> None:
        """The line of a finished policy: scored (with its seconds of work), cached (None) or failed."""
        if seconds is None:
            self.write(f"{policy}: {episodes} episodes, cached")
            return
        self._last_status = time.perf_counter()
        outcome = "FAILED" if failed else "scored"
        self.write(f"{policy}: {episodes} episodes in {seconds:.1f} s, {outcome}  {self._status()}")
