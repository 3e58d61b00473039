from __future__ import annotations

import copy
import json
import os

import pytest

from leaderboard import results as results_module
from leaderboard.results import CSV_COLUMNS, atomic_write_text, episodes_csv, read_results, validate, write_results
from leaderboard.runner import run_suite


@pytest.fixture(scope="module")
def document(tmp_path_factory):
    from tests.leaderboard.conftest import tiny_suite

    out = tmp_path_factory.mktemp("results")
    return run_suite(tiny_suite(), {"zero": "tests.leaderboard.policies:zero"}, out, progress=False).document


def test_a_run_validates_and_has_every_documented_field(document):
    validate(document)
    e = document["episodes"][0]
    assert set(e) == {"policy", "scenario", "group", "plant", "reference", "delay", "seed", "terminated", "metrics"}
    assert document["suite"]["name"] == "tiny" and document["package_version"] == "0.1.0"
    assert document["complete"] is True and document["failures"] == []


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda d: d["episodes"][0]["metrics"].__setitem__("rms_error", "x"),
            r"results.episodes\[0\].metrics.rms_error must be of type number",
        ),
        (
            lambda d: d["episodes"][0]["metrics"].__setitem__("max_abs_error", float("nan")),
            r"results.episodes\[0\].metrics.max_abs_error must be of type number",
        ),
        (lambda d: d["episodes"][1].__setitem__("seed", -1), r"results.episodes\[1\].seed must be >= 0"),
        (lambda d: d.pop("suite"), "results is missing the required key 'suite'"),
        (lambda d: d.__setitem__("schema_version", 99), "results.schema_version must be one of"),
        (lambda d: d["episodes"][0].__setitem__("scenario", "nowhere"), "is not a scenario of the suite"),
        (lambda d: d["episodes"][0].__setitem__("policy", "ghost"), "is not in results.policies"),
        (lambda d: d["episodes"].append(copy.deepcopy(d["episodes"][0])), "repeats"),
        (lambda d: d["episodes"][0].__setitem__("extra", 1), "unknown key 'extra'"),
    ],
)
def test_invalid_documents_are_refused_naming_the_path(document, edit, message):
    bad = copy.deepcopy(document)
    edit(bad)
    with pytest.raises(ValueError, match=message):
        validate(bad)


def test_failed_write_leaves_the_previous_file_whole(tmp_path, document, monkeypatch):
    path = tmp_path / "results.json"
    write_results(path, document)
    before = path.read_bytes()

    def crash(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(results_module.os, "replace", crash)
    with pytest.raises(KeyboardInterrupt):
        write_results(path, {**document, "complete": False})
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["results.json"]  # no temporary file left behind
    # an invalid document is refused before anything is written
    monkeypatch.undo()
    with pytest.raises(ValueError):
        write_results(path, {**document, "episodes": "oops"})
    assert path.read_bytes() == before


def test_atomic_write_gives_the_permissions_of_a_plain_open(tmp_path):
    previous = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.txt", "hello")
    finally:
        os.umask(previous)
    assert (tmp_path / "a.txt").read_text() == "hello"
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644


def test_read_results_names_the_file_when_json_is_broken(tmp_path):
    (tmp_path / "results.json").write_text('{"schema": ')
    with pytest.raises(ValueError, match=r"results\.json is not valid JSON"):
        read_results(tmp_path / "results.json")


def test_csv_has_one_row_per_episode(document):
    lines = episodes_csv(document["episodes"]).splitlines()
    assert lines[0].split(",") == list(CSV_COLUMNS)
    assert len(lines) == len(document["episodes"]) + 1
    first = dict(zip(CSV_COLUMNS, lines[1].split(","), strict=True))
    assert float(first["mean_abs_error"]) == document["episodes"][0]["metrics"]["mean_abs_error"]
    assert json.loads(json.dumps(document)) == document
