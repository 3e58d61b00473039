"""The cache cannot lie: what a policy does is part of its key, and a record is used only if it reads whole."""

from __future__ import annotations

import json

import numpy as np
import pytest

from leaderboard import cache
from leaderboard.cache import CacheError, ResultCache, default_folder
from leaderboard.runner import run_suite
from tests.leaderboard.conftest import P


def run(suite, policies, out, **kwargs):
    return run_suite(suite, policies, out, progress=False, **kwargs)


def errors(document, policy):
    return [e["metrics"]["mean_abs_error"] for e in document["episodes"] if e["policy"] == policy]


def test_a_changed_data_file_gets_the_policy_scored_again_and_a_missing_one_fails_with_no_cached_score(
    tmp_path, suite, monkeypatch
):
    gain = tmp_path / "gain.json"
    monkeypatch.setenv("SBW_TEST_GAIN_FILE", str(gain))
    policies = {"mine": f"{P}:gain_from_file"}
    gain.write_text(json.dumps({"gain": 300.0}))
    first = run(suite, policies, tmp_path / "out").document
    calls = []
    again = run(suite, policies, tmp_path / "out", on_outcome=calls.append).document
    assert calls == [] and again == first  # nothing changed: cached

    gain.write_text(json.dumps({"gain": 100.0}))  # the "retrained model": the file the rule cannot see
    changed = run(suite, policies, tmp_path / "out", on_outcome=calls.append).document
    assert len(calls) == len(suite.scenarios)
    assert errors(changed, "mine") != errors(first, "mine")

    gain.unlink()  # gone: the run fails, and never falls back to the cached score
    gone = run(suite, policies, tmp_path / "out").document
    assert gone["episodes"] == []
    [failure] = gone["failures"]
    assert failure["policy"] == "mine" and failure["scenario"] is None
    assert "FileNotFoundError" in failure["error"] and str(gain) in failure["error"]


def test_an_environment_variable_that_changes_the_actions_gets_the_policy_scored_again(tmp_path, suite, monkeypatch):
    policies = {"mine": f"{P}:gain_from_environment"}
    monkeypatch.setenv("SBW_TEST_GAIN", "300")
    first = run(suite, policies, tmp_path).document
    monkeypatch.setenv("SBW_TEST_GAIN", "301")
    calls = []
    second = run(suite, policies, tmp_path, on_outcome=calls.append).document
    assert len(calls) == len(suite.scenarios) and errors(first, "mine") != errors(second, "mine")


def test_a_policy_that_raises_is_never_taken_from_the_cache(tmp_path, suite, monkeypatch):
    policies = {"mine": f"{P}:gain_from_environment"}
    monkeypatch.setenv("SBW_TEST_GAIN", "300")
    run(suite, policies, tmp_path)
    monkeypatch.setenv("SBW_TEST_GAIN", "not a number")  # its factory now raises
    document = run(suite, policies, tmp_path).document
    assert document["episodes"] == []
    assert document["failures"] == [
        {"policy": "mine", "scenario": None, "error": "factory raised ValueError: could not convert string to float: "
         "'not a number'"}
    ]  # fmt: skip


def test_the_behaviour_fingerprint_follows_the_actions_and_ignores_the_name(suite):
    from leaderboard.behaviour import behaviour_fingerprint

    a = behaviour_fingerprint(f"{P}:proportional", suite)
    assert a == behaviour_fingerprint(f"{P}:proportional", suite)  # deterministic
    assert a != behaviour_fingerprint(f"{P}:soft_proportional", suite)
    assert behaviour_fingerprint(f"{P}:zero", suite, batch=1) == behaviour_fingerprint(f"{P}:single_only", suite, 1)


def test_the_probe_observations_are_recorded_once_and_no_policy_can_change_them_for_another(suite, monkeypatch):
    from leaderboard import behaviour

    monkeypatch.setattr(behaviour, "_OBSERVATIONS", {})
    first = behaviour.behaviour_fingerprint(f"{P}:proportional", suite)
    kept = dict(behaviour._OBSERVATIONS)
    assert len(kept) == len(behaviour.probe_scenarios(suite))  # one recording per family, kept for the others
    behaviour.behaviour_fingerprint(f"{P}:scribbles", suite)  # writes into every observation it is given
    assert behaviour._OBSERVATIONS == kept
    assert behaviour.behaviour_fingerprint(f"{P}:proportional", suite) == first
    monkeypatch.setattr(behaviour, "_OBSERVATIONS", {})  # recorded afresh: the same
    assert behaviour.behaviour_fingerprint(f"{P}:proportional", suite) == first


def _record(folder):
    [path] = [p for p in folder.glob("*.json") if p.name != "last-run.json"]
    return path


@pytest.mark.parametrize(
    "damage",
    ["null", "list", "no episodes", "not json", "empty", "one episode removed", "a metric edited", "wrong shape"],
)
def test_a_damaged_record_is_reported_by_file_and_scored_again(tmp_path, suite, damage):
    policies = {"prop": f"{P}:proportional"}
    first = run(suite, policies, tmp_path).document
    path = _record(default_folder())
    record = json.loads(path.read_text())
    damaged = {
        "null": "null",
        "list": "[1, 2]",
        "no episodes": json.dumps({k: v for k, v in record.items() if k != "episodes"}),
        "not json": path.read_text()[: len(path.read_text()) // 2],
        "empty": "",
        "one episode removed": json.dumps({**record, "episodes": record["episodes"][1:]}),
        "a metric edited": path.read_text().replace('"mean_abs_error":', '"mean_abs_error":1', 1),
        "wrong shape": json.dumps({**record, "episodes": [{"scenario": 1}]}),
    }[damage]
    path.write_text(damaged)
    calls = []
    summary = run(suite, policies, tmp_path, on_outcome=calls.append)
    assert len(calls) == len(suite.scenarios)  # scored again
    assert summary.document == first
    [warning] = summary.warnings
    assert str(path) in warning and "scored again" in warning
    assert json.loads(path.read_text()) == record  # rewritten whole


def test_a_record_with_a_missing_episode_is_incomplete_even_with_a_matching_checksum(tmp_path, suite):
    run(suite, {"prop": f"{P}:proportional"}, tmp_path)
    path = _record(default_folder())
    record = json.loads(path.read_text())
    episodes = record["episodes"][1:]
    path.write_text(json.dumps({**record, "episodes": episodes, "checksum": cache._checksum(episodes)}))
    summary = run(suite, {"prop": f"{P}:proportional"}, tmp_path)
    assert "incomplete" in summary.warnings[0] and summary.episodes_run == suite.episodes


@pytest.mark.parametrize("damage", ["truncated", "empty", "garbage", "edited"])
def test_a_damaged_trajectory_is_recorded_again_not_read(tmp_path, suite, damage):
    from leaderboard import trajectories

    summary = run(suite, {"prop": f"{P}:proportional"}, tmp_path)
    [path] = default_folder().glob("*.npz")
    data = path.read_bytes()
    if damage == "edited":
        with np.load(path) as stored:
            arrays = {name: stored[name] for name in stored.files}
        arrays["angle"] = arrays["angle"] + 1.0
        with open(path, "wb") as file:
            np.savez(file, **arrays)
    else:
        path.write_bytes({"truncated": data[: len(data) // 2], "empty": b"", "garbage": b"not an npz"}[damage])
    store = ResultCache(default_folder())
    tracked = suite.tracking_scenarios()[0]
    files, behaviour = summary.fingerprints["prop"]
    assert store.load_trajectory(suite, files, behaviour, tracked, tracked.seeds[0]) is None
    found = trajectories.tracking_trajectories(summary.document, ["prop"], store, None, summary.fingerprints)
    expected = trajectories.record_trajectories(f"{P}:proportional", tracked, tracked.seeds[:1])[0].trajectory
    assert np.array_equal(found[("prop", tracked.name)][1].angle, expected.angle)


def test_a_cache_folder_that_is_a_file_is_a_clear_error(tmp_path, suite):
    (tmp_path / "cache").write_text("")
    with pytest.raises(CacheError, match=f"the cache folder {tmp_path / 'cache'} is a file"):
        run(suite, {"prop": f"{P}:proportional"}, tmp_path, cache=tmp_path / "cache")


def test_the_default_folder_is_the_users_and_the_environment_variable_overrides_it(monkeypatch, tmp_path):
    import platformdirs

    monkeypatch.delenv(cache.CACHE_ENVIRONMENT_VARIABLE)
    assert default_folder() == cache.Path(platformdirs.user_cache_dir("sbw-gym")) / "leaderboard"
    monkeypatch.setenv(cache.CACHE_ENVIRONMENT_VARIABLE, str(tmp_path))
    assert default_folder() == tmp_path


def test_the_same_policy_scored_from_two_output_folders_is_scored_once(tmp_path, suite):
    run(suite, {"prop": f"{P}:proportional"}, tmp_path / "a")
    calls = []
    run(suite, {"prop": f"{P}:proportional"}, tmp_path / "b", on_outcome=calls.append)
    assert calls == []
