"""The web page without a browser: what the HTML holds, and the ``html`` command (in a browser: test_html_browser)."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from leaderboard import cli
from leaderboard.html import INDEX_NAME, POLICY_DIR, leaderboard_pages, policy_page_names, write_html
from leaderboard.results import validate
from tests.leaderboard.conftest import P, tiny_suite

# (mean_abs_error, max_abs_error) per policy: "a" and "b" alike (a tie at rank 1), "c" worse, "d" misses an episode.
_ERRORS = {"a": (0.002, 0.02), "b": (0.002, 0.02), "c": (0.004, 0.03), "d": (0.001, 0.01)}


def synthetic_document() -> dict:
    """A valid results document with known ranks: a and b tied first, c third, d unranked; c privileged."""
    suite = tiny_suite().to_dict()
    episodes = []
    for policy, (mean, peak) in sorted(_ERRORS.items()):
        for scenario in suite["scenarios"]:
            for seed in scenario["seeds"]:
                if policy == "d" and seed == 2:
                    continue
                scale = 1.0 + 0.1 * seed  # spread over the seeds, so a group has an interval
                episodes.append(
                    {
                        "policy": policy,
                        "scenario": scenario["name"],
                        "group": scenario["group"],
                        "plant": scenario["plant"],
                        "reference": scenario["reference"],
                        "delay": 0.09,
                        "seed": seed,
                        "terminated": False,
                        "metrics": {
                            "max_abs_error": peak * scale,
                            "mean_abs_error": mean * scale,
                            "rms_error": 1.2 * mean * scale,
                            "rms_current": 10.0,
                            "saturation_fraction": 0.0,
                            "steps": 200,
                        },
                    }
                )
    policies = {name: f"{P}:proportional" for name in _ERRORS}
    about = {
        name: {"kind": "user", "entry": entry, "privileged": name == "c", "description": f"policy {name} <&>"}
        for name, entry in policies.items()
    }
    document = {
        "schema": "sbw-leaderboard/results",
        "schema_version": 2,
        "suite": suite,
        "package_version": "0.1.0",
        "complete": True,
        "policies": policies,
        "episodes": episodes,
        "failures": [],
        "about": about,
    }
    validate(document)
    return document


class _Tables(HTMLParser):
    """The leaderboard table's header cells and rows (each a list of (attributes, text) per cell)."""

    def __init__(self) -> None:
        super().__init__()
        self.headers: list[dict] = []
        self.rows: list[dict] = []
        self.links: list[str] = []
        self.images: list[str] = []
        self._in, self._cell, self._row = False, None, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "a":
            self.links.append(attrs["href"])
        if tag == "img":
            self.images.append(attrs["src"])
        if tag == "table":
            self._in = attrs.get("id") == "leaderboard"
        if not self._in:
            return
        if tag == "th":
            self._cell = {**attrs, "button": False, "text": ""}
            self.headers.append(self._cell)
        elif tag == "button" and self._cell is not None:
            self._cell["button"] = True
        elif tag == "tr" and "data-policy" in attrs:
            self._row = {**attrs, "cells": []}
            self.rows.append(self._row)
        elif tag == "td" and self._row is not None:
            self._cell = {**attrs, "text": ""}
            self._row["cells"].append(self._cell)

    def handle_endtag(self, tag):
        if tag == "table":
            self._in = False
        if tag in ("td", "th"):
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell["text"] += data


def _parse(text: str) -> _Tables:
    parser = _Tables()
    parser.feed(text)
    return parser


def test_the_table_is_sortable_by_every_column_and_shows_ties_as_ties():
    document = synthetic_document()
    index = _parse(leaderboard_pages(document)[INDEX_NAME])
    labels = [h["text"].strip() for h in index.headers]
    assert labels[:5] == ["Rank", "Policy", "Score", "paper", "random-delay"]
    assert all(h["button"] and h["data-type"] in ("number", "text") for h in index.headers)
    assert [r["data-policy"] for r in index.rows] == ["a", "b", "c", "d"]
    ranks = [r["cells"][0]["text"] for r in index.rows]
    assert ranks == ["=1", "=1", "3", "–"]  # competition ranking: the tie shares 1, the next is 3
    assert [r["cells"][0].get("data-value") for r in index.rows] == ["1", "1", "3", ""]
    # every cell of a numeric column carries its number (or nothing), so the script sorts by value
    for column, header in enumerate(index.headers):
        if header["data-type"] == "number":
            for row in index.rows:
                value = row["cells"][column]["data-value"]
                assert value == "" or float(value) == float(value)


def test_intervals_show_their_run_counts_and_privileged_rows_are_marked():
    document = synthetic_document()
    index = _parse(leaderboard_pages(document)[INDEX_NAME])
    a = index.rows[0]["cells"]
    # the random-delay group of "a": three seeds, errors 2.0, 2.2, 2.4 mrad: mean 2.2, and no interval (a scenario
    # needs leaderboard.intervals.MIN_RUNS = 4 episodes for one)
    assert abs(float(a[4]["data-value"]) - 2.2) < 1e-12
    assert a[4]["text"].startswith("2.20") and "n=3" in a[4]["text"] and "–" not in a[4]["text"]
    assert "n=2" in a[3]["text"]  # the paper group: two deterministic scenarios, one episode each
    d = index.rows[3]["cells"]
    assert "n=2" in d[4]["text"]  # d ran two of the three random-delay seeds
    classes = {r["data-policy"]: r.get("class", "") for r in index.rows}
    assert "privileged" in classes["c"] and "privileged" not in classes["a"]
    assert "unranked" in classes["d"]
    text = leaderboard_pages(document)[INDEX_NAME]
    assert "<code>d</code> is unranked: incomplete: 1 of 5 episodes missing" in text


def test_every_policy_has_a_page_and_every_link_and_figure_resolves(tmp_path):
    document = synthetic_document()
    (tmp_path / "delay.png").write_bytes(b"\x89PNG fake")
    (tmp_path / "tracking-paper-ramp.png").write_bytes(b"\x89PNG fake")
    for data in ("results.json", "results.csv", "summary.csv", "leaderboard.md"):  # what a run writes beside
        (tmp_path / data).write_text("")
    (tmp_path / POLICY_DIR).mkdir()
    (tmp_path / POLICY_DIR / "gone.html").write_text("a policy no longer in the results")
    written = write_html(document, tmp_path, tracked=1)
    assert sorted(p.relative_to(tmp_path).as_posix() for p in written) == [
        INDEX_NAME,
        *(f"{POLICY_DIR}/{name}.html" for name in "abcd"),
    ]
    assert not (tmp_path / POLICY_DIR / "gone.html").exists()
    index = _parse((tmp_path / INDEX_NAME).read_text())
    assert index.images == ["delay.png", "tracking-paper-ramp.png"]
    for page in [tmp_path / INDEX_NAME, *(tmp_path / POLICY_DIR).glob("*.html")]:
        text = page.read_text()
        assert not re.search(r'(src|href)="(https?:)?//', text), page  # nothing fetched from a network
        assert "<script src" not in text and "<link" not in text
        parsed = _parse(text)
        for target in parsed.links + parsed.images:
            assert (page.parent / target).resolve().exists(), (page, target)
    a, b = (tmp_path / POLICY_DIR / "a.html").read_text(), (tmp_path / POLICY_DIR / "b.html").read_text()
    assert "policy a &lt;&amp;&gt;" in a  # the description, escaped
    assert "Rank 1 (tied) of 3, score 1.00." in a
    assert "../tracking-paper-ramp.png" in a and "../tracking-paper-ramp.png" not in b  # only "a" is drawn
    assert "../delay.png" in b
    assert "Unranked: incomplete" in (tmp_path / POLICY_DIR / "d.html").read_text()
    assert 'id="scenarios"' in a and "random-delay/random/20-150ms" in a


def test_pages_are_byte_stable_and_follow_the_document(tmp_path):
    document = synthetic_document()
    first = leaderboard_pages(document, ["delay.png"])
    assert leaderboard_pages(json.loads(json.dumps(document)), ["delay.png"]) == first
    write_html(document, tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*.html")}
    write_html(document, tmp_path)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*.html")} == before
    worse = json.loads(json.dumps(document))
    for e in worse["episodes"]:
        if e["policy"] == "a":
            e["metrics"]["mean_abs_error"] *= 3
    rows = _parse(leaderboard_pages(worse)[INDEX_NAME]).rows
    assert [r["data-policy"] for r in rows] == ["b", "c", "a", "d"]
    assert [r["cells"][0]["text"] for r in rows][:3] == ["1", "2", "3"]


def test_a_document_without_about_still_renders_and_marks_the_oracle_by_its_entry():
    document = synthetic_document()
    del document["about"]
    document["policies"]["c"] = "baselines.factories:lqr_delay_oracle"
    pages = leaderboard_pages(document)
    assert "no <code>about</code>" in pages[f"{POLICY_DIR}/a.html"]
    rows = _parse(pages[INDEX_NAME]).rows
    assert "privileged" in rows[2].get("class", "") and "privileged" not in rows[0].get("class", "")


def test_page_names_are_safe_and_distinct():
    names = policy_page_names(["mine:make", "mine_make", "../up", "A", "a"])
    assert len(set(names.values())) == 5
    assert all(re.fullmatch(r"[A-Za-z0-9_+-][A-Za-z0-9._+-]*\.html", n) for n in names.values())


def _write(path: Path, document: dict) -> None:
    path.mkdir(parents=True, exist_ok=True)
    (path / "results.json").write_text(json.dumps(document))


def test_html_command_regenerates_the_pages_from_results_json(tmp_path, capsys):
    _write(tmp_path, synthetic_document())
    assert cli.main(["html", "--out", str(tmp_path)]) == 0
    assert (tmp_path / INDEX_NAME).exists() and len(list((tmp_path / POLICY_DIR).glob("*.html"))) == 4
    assert "4 policy pages" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (None, "No such file"),
        ("{not json", "not valid JSON"),
        ('{"schema": "sbw-leaderboard/results"}', "missing the required key"),
    ],
)
def test_html_command_says_in_one_line_why_it_cannot_read(tmp_path, capsys, content, reason):
    if content is not None:
        (tmp_path / "results.json").write_text(content)
    assert cli.main(["html", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sbw-leaderboard html: cannot read ") and reason in err
    assert not (tmp_path / INDEX_NAME).exists()


def test_a_run_writes_the_page_unless_told_not_to(tmp_path, monkeypatch):
    monkeypatch.setattr(cli, "DEFAULT_SUITE", tiny_suite())
    args = ["--jobs", "1", "--no-progress", "--no-plots", "--policy", f"prop={P}:proportional", "--only", "pid"]
    assert cli.main([*args, "--out", str(tmp_path), "--no-html"]) == 0
    assert not (tmp_path / INDEX_NAME).exists()
    assert cli.main([*args, "--out", str(tmp_path)]) == 0  # the same again, from the cache, with the page
    text = (tmp_path / INDEX_NAME).read_text()
    assert 'data-policy="pid"' in text and 'data-policy="prop"' in text
    pid = (tmp_path / POLICY_DIR / "pid.html").read_text()
    assert "The paper&#x27;s PID baseline." in pid and "section 4.1" in pid  # its about block and tuning
