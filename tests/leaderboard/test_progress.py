from __future__ import annotations

import io
import time

import pytest

from leaderboard.progress import Progress


def test_the_estimate_weighs_jobs_by_their_expected_cost_and_learns_each_policys_pace():
    stream = io.StringIO()
    expected = {("a", 0): 1.0, ("a", 1): 1.0, ("a", 2): 2.0, ("b", 0): 8.0}
    progress = Progress(expected, workers=2, stream=stream)
    assert progress.seconds_left() == pytest.approx(6.0)  # 12 s of expected work over two workers
    progress.job_done(("a", 0), 2.0)  # took twice what was expected: a's other jobs will too, b's not
    assert progress.seconds_left() == pytest.approx((3.0 * 2 + 8.0) / 2)
    progress.job_done(("a", 1), 0.5)  # a: 2.5 s for 2 s expected so far
    progress.job_done(("a", 2), 2.5)
    assert progress.seconds_left() == pytest.approx(8.0 / 2)
    progress.policy_done("a", 4, 3.0)
    progress.job_done(("b", 0), 12.0)
    assert progress.seconds_left() == 0.0
    progress.policy_done("b", 2, 12.0, failed=True)
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("a: 4 episodes in 3.0 s, scored  [ 33% done,")
    assert lines[1].startswith("b: 2 episodes in 12.0 s, FAILED  [100% done,")


def test_cached_policies_say_so_and_cost_nothing():
    stream = io.StringIO()
    progress = Progress({("new", 0): 3.0}, workers=1, stream=stream)
    progress.started(scored=1, episodes=5, cached=1)
    progress.policy_done("old", 105, None)
    assert progress.seconds_left() == pytest.approx(3.0)  # the cached policy is not in the estimate
    assert stream.getvalue().splitlines() == [
        "scoring 1 policies (5 episodes), 1 cached; expected about 3 s with 1 worker(s)",
        "old: 105 episodes, cached",
    ]


def test_disabled_progress_writes_nothing():
    stream = io.StringIO()
    progress = Progress({("a", 0): 1.0}, workers=1, enabled=False, stream=stream)
    progress.started(1, 1, 0)
    progress.policy_done("a", 1, 0.5)
    assert stream.getvalue() == ""


def test_the_elapsed_time_counts_from_the_runs_start_and_the_first_line_says_so():
    # a run that compiled its kernels before the jobs: the time so far is in the first line and every status
    stream = io.StringIO()
    progress = Progress({("a", 0): 4.0}, workers=1, stream=stream, start=time.perf_counter() - 120.0)
    progress.started(scored=1, episodes=3, cached=0)
    assert progress.elapsed() >= 120.0
    progress.job_done(("a", 0), 4.0)  # no status line for a job right after the opening one
    progress.policy_done("a", 3, 4.0)
    first, last = stream.getvalue().splitlines()
    assert first == "scoring 1 policies (3 episodes), 0 cached; 120 s so far, expected about 4 s more with 1 worker(s)"
    assert last.startswith("a: 3 episodes in 4.0 s, scored  [100% done, 120 s elapsed, about 0 s left]")
