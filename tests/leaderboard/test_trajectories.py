"""The trajectories of the tracking figures (``leaderboard.trajectories``)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines import POLICIES
from leaderboard.runner import run_suite
from tests.leaderboard.conftest import P, tiny_suite


def run(suite, policies, out, **kwargs):
    return run_suite(suite, policies, out, progress=False, **kwargs)


FIELDS = ("time", "reference", "angle", "current", "command")


@pytest.mark.parametrize("entry", [f"{P}:proportional", POLICIES["lqr"]])
def test_the_jobs_record_the_tracking_episodes_as_a_run_alone_would(tmp_path, entry, monkeypatch):
    from dataclasses import replace

    from leaderboard import trajectories

    # the tracked episode (seed 0) inside a batch of three, the job of a scenario that is not tracked records nothing
    base = tiny_suite()
    suite = replace(base, scenarios=(replace(base.scenarios[1], seeds=(0, 1, 2)), base.scenarios[2]))
    summary = run(suite, {"p": entry}, tmp_path)
    tracked = suite.scenarios[0]
    assert set(summary.trajectories) == {("p", tracked.name)}
    seed, recorded = summary.trajectories[("p", tracked.name)]
    alone = trajectories.record_trajectories(entry, tracked, (0,))[0].trajectory
    assert seed == 0 and all(np.array_equal(getattr(recorded, f), getattr(alone, f)) for f in FIELDS)
    assert np.abs(recorded.angle).max() > 0

    # the figures then take them from the run, or from the cache it filled: nothing is recorded again
    monkeypatch.setattr(trajectories, "record_trajectories", _no_recording)
    from leaderboard.cache import ResultCache, default_folder

    for known, store in ((summary.trajectories, None), (None, ResultCache(default_folder()))):
        found = trajectories.tracking_trajectories(summary.document, ["p"], store, known, summary.fingerprints)
        assert all(np.array_equal(getattr(found[("p", tracked.name)][1], f), getattr(alone, f)) for f in FIELDS)


def _no_recording(*args, **kwargs):
    raise AssertionError("recorded again")


def test_tracking_trajectories_are_recorded_once_then_read_from_the_cache(tmp_path, suite, monkeypatch):
    from leaderboard import trajectories
    from leaderboard.cache import ResultCache

    document = run(suite, {"prop": f"{P}:proportional"}, tmp_path / "run").document
    store = ResultCache(tmp_path / "empty")  # a cache without the run's trajectories: recorded here
    first = trajectories.tracking_trajectories(document, ["prop"], store)
    assert set(first) == {("prop", "paper/paper-ramp/90ms")}

    monkeypatch.setattr(trajectories, "record_trajectories", _no_recording)
    second = trajectories.tracking_trajectories(document, ["prop"], store)
    (seed, a), (again, b) = first[("prop", "paper/paper-ramp/90ms")], second[("prop", "paper/paper-ramp/90ms")]
    assert seed == again == 0
    assert all(np.array_equal(getattr(a, name), getattr(b, name)) for name in ("time", "reference", "angle", "command"))
