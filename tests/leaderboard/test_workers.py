"""A policy that hangs, exits or crashes is that policy's failure: the run ends, and the others are scored."""

from __future__ import annotations

import time

import pytest

from leaderboard.runner import run_suite
from tests.leaderboard.conftest import P


def run(suite, policies, out, **kwargs):
    return run_suite(suite, policies, out, progress=False, **kwargs)


def reasons(document):
    return {(f["policy"], f["scenario"]): f["error"] for f in document["failures"]}


@pytest.mark.parametrize("jobs", [1, 2])
def test_hanging_exiting_and_crashing_policies_fail_alone_within_the_time_limit(tmp_path, suite, jobs):
    policies = {
        "good": f"{P}:proportional",
        "sleeps": f"{P}:sleeps",
        "ends-process": f"{P}:ends_process",
        "calls-exit": f"{P}:calls_exit",
        "sleeps-in-a-job": f"{P}:sleeps_on_three",
    }
    start = time.perf_counter()
    document = run(suite, policies, tmp_path, jobs=jobs, isolate=True, timeout=8.0).document
    # two tasks hang (a probe and a job) and each costs its 8 s: the run ends well within the hour they sleep
    assert time.perf_counter() - start < 120
    found = reasons(document)
    assert found[("sleeps", None)].startswith("timed out after 8 s")
    assert found[("ends-process", None)].startswith("its worker process ended with exit code 3")
    assert found[("calls-exit", None)] == "called sys.exit(4)"
    hung = {s: e for (p, s), e in found.items() if p == "sleeps-in-a-job"}
    assert list(hung) == ["random-delay/random/20-150ms"]
    assert hung["random-delay/random/20-150ms"].startswith("timed out after 8 s")
    scored = {e["policy"] for e in document["episodes"]}
    assert "good" in scored and len([e for e in document["episodes"] if e["policy"] == "good"]) == suite.episodes
    # the one that hung in a job is scored on the other scenarios, and unranked
    assert len([e for e in document["episodes"] if e["policy"] == "sleeps-in-a-job"]) == 2


def test_sys_exit_in_a_policy_scored_in_this_process_is_its_failure(tmp_path, suite):
    document = run(suite, {"good": f"{P}:proportional", "calls-exit": f"{P}:calls_exit"}, tmp_path).document
    assert reasons(document)[("calls-exit", None)] == "called sys.exit(4)"
    assert {e["policy"] for e in document["episodes"]} == {"good"}


def test_a_bad_timeout_is_refused(tmp_path, suite):
    with pytest.raises(ValueError, match="timeout must be a number of seconds > 0 or None, got 0"):
        run(suite, {"good": f"{P}:proportional"}, tmp_path, timeout=0)
