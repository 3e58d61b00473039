"""The Markdown table's legend says when no interval could be given."""

from __future__ import annotations

from leaderboard.table import leaderboard_markdown
from tests.leaderboard.test_html import synthetic_document


def test_a_suite_without_an_interval_anywhere_is_called_a_smoke_check():
    document = synthetic_document()  # one episode per paper scenario, three per random-delay one: under four
    assert "No group has episodes enough for an interval: a smoke check" in leaderboard_markdown(document)


def test_a_suite_with_intervals_somewhere_is_not():
    document = synthetic_document()
    more = []
    for e in document["episodes"]:
        if e["scenario"].startswith("random-delay"):
            more.append({**e, "seed": e["seed"] + 100})
    for s in document["suite"]["scenarios"]:
        if s["name"].startswith("random-delay"):
            s["seeds"] = s["seeds"] + [seed + 100 for seed in s["seeds"]]
    document = {**document, "episodes": document["episodes"] + more}
    assert "smoke check" not in leaderboard_markdown(document)
