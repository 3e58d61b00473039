"""Every test gets a result cache of its own: no test reads or writes the user's cache, none sees another's."""

from __future__ import annotations

import pytest

from leaderboard.cache import CACHE_ENVIRONMENT_VARIABLE


@pytest.fixture(autouse=True)
def private_result_cache(tmp_path_factory, monkeypatch):
    folder = tmp_path_factory.mktemp("result-cache")
    monkeypatch.setenv(CACHE_ENVIRONMENT_VARIABLE, str(folder))
    return folder
