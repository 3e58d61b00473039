"""The trajectories of the tracking figures (``leaderboard.trajectories``)."""

from __future__ import annotations

import numpy as np

from leaderboard.cache import CACHE_NAME
from leaderboard.runner import run_suite
from tests.leaderboard.conftest import P


def run(suite, policies, out, **kwargs):
    return run_suite(suite, policies, out, progress=False, **kwargs)


def test_tracking_trajectories_are_recorded_once_then_read_from_the_cache(tmp_path, suite, monkeypatch):
    from leaderboard import trajectories
    from leaderboard.cache import ResultCache

    document = run(suite, {"prop": f"{P}:proportional"}, tmp_path).document
    store = ResultCache(tmp_path / CACHE_NAME)
    first = trajectories.tracking_trajectories(document, ["prop"], store)
    assert set(first) == {("prop", "paper/paper-ramp/90ms")}

    def no_recording(*args, **kwargs):
        raise AssertionError("recorded again")

    monkeypatch.setattr(trajectories, "record_trajectories", no_recording)
    second = trajectories.tracking_trajectories(document, ["prop"], store)
    (seed, a), (again, b) = first[("prop", "paper/paper-ramp/90ms")], second[("prop", "paper/paper-ramp/90ms")]
    assert seed == again == 0
    assert all(np.array_equal(getattr(a, name), getattr(b, name)) for name in ("time", "reference", "angle", "command"))
