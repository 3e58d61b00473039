"""The web pages in a real browser: headless Chromium opens them from disk, sorts by clicking, finds no error.

The leaderboard's page (:mod:`leaderboard.html`) and the reproduction's
(:mod:`baselines.reproduction.html`), in one browser for both.

Needs Debian's ``chromium`` (``apt-get install chromium``; CI installs it) and
Playwright's Python package (a dev dependency), which drives that binary:
Playwright's own browser download is never used. Without the binary the test
skips, saying so, unless ``SBW_BROWSER_TEST=required`` (set by CI), where it fails.
"""

from __future__ import annotations

import os
import shutil

import pytest

from leaderboard.html import INDEX_NAME, POLICY_DIR, write_html
from tests.leaderboard.test_html import synthetic_document

_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _chromium() -> str:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    reason = "headless Chromium is not installed (Debian: apt-get install chromium)"
    if os.environ.get("SBW_BROWSER_TEST") == "required":
        pytest.fail(reason + "; SBW_BROWSER_TEST=required")
    pytest.skip(reason)


def _figure(path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([30, 90, 150], [1.0, 2.0, 4.0], marker="o")
    fig.savefig(path, format="png", metadata={"Software": None})
    plt.close(fig)


def _column(page, table: str, index: int) -> list[str]:
    return page.eval_on_selector_all(
        f"#{table} tbody tr", f"rows => rows.map(r => r.cells[{index}].dataset.value ?? r.cells[{index}].textContent)"
    )


def _policies(page) -> list[str]:
    return page.eval_on_selector_all("#leaderboard tbody tr", "rows => rows.map(r => r.dataset.policy)")


@pytest.fixture(scope="module")
def browser():
    executable = _chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=_ARGS)
        try:
            yield browser
        finally:
            browser.close()


class _Watch:
    """What a page did wrong (console errors, script errors, failed requests) and every URL it requested."""

    def __init__(self, page) -> None:
        self.problems: list[str] = []
        self.requests: list[str] = []
        page.on("console", lambda m: self.problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda error: self.problems.append(f"page error: {error}"))
        page.on("requestfailed", lambda r: self.problems.append(f"request failed: {r.url}"))
        page.on("request", lambda r: self.requests.append(r.url))

    def check(self) -> None:
        assert self.problems == []
        assert self.requests and all(url.startswith("file://") for url in self.requests), self.requests


def _images_loaded(page) -> list[bool]:
    return page.eval_on_selector_all("img", "images => images.map(i => i.complete && i.naturalWidth > 0)")


def test_the_page_opens_sorts_and_shows_its_figures_in_chromium(tmp_path, browser):
    out = tmp_path / "leaderboard"
    out.mkdir()
    _figure(out / "delay.png")
    _figure(out / "tracking-paper-ramp.png")
    write_html(synthetic_document(), out, tracked=1)
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    watch = _Watch(page)
    page.goto((out / INDEX_NAME).as_uri(), wait_until="load")
    page.screenshot(path=str(tmp_path / "index.png"), full_page=True)
    assert (tmp_path / "index.png").stat().st_size > 10_000
    assert page.title() == "sbw-gym leaderboard"
    assert _images_loaded(page) == [True, True]

    assert _policies(page) == ["a", "b", "c", "d"]  # by rank: a and b tied first, d unranked
    header = page.locator("#leaderboard thead th").nth(4)  # the random-delay group
    assert header.inner_text().strip() == "random-delay"
    header.locator("button").click()
    assert header.get_attribute("aria-sort") == "ascending"
    values = [float(v) for v in _column(page, "leaderboard", 4)]
    assert values == sorted(values) and _policies(page) == ["d", "a", "b", "c"]
    header.locator("button").click()
    assert header.get_attribute("aria-sort") == "descending"
    assert _policies(page) == ["c", "a", "b", "d"]  # the tie keeps its order
    rank = page.locator("#leaderboard thead th").nth(0)
    rank.locator("button").click()
    assert _policies(page) == ["a", "b", "c", "d"] and header.get_attribute("aria-sort") is None
    rank.locator("button").click()
    assert _policies(page) == ["c", "a", "b", "d"]  # the unranked stay last either way
    page.locator("#leaderboard thead th").nth(1).locator("button").click()  # by name, as text
    assert _policies(page) == ["a", "b", "c", "d"]
    page.screenshot(path=str(tmp_path / "index-sorted.png"))

    page.click("#leaderboard a[href='policies/c.html']")
    page.wait_for_load_state("load")
    assert page.url.endswith(f"/{POLICY_DIR}/c.html")
    assert page.locator("h1").inner_text() == "c †"
    assert _images_loaded(page) == [True]  # delay.png; c is not the tracked top policy
    page.locator("#groups thead th").nth(2).locator("button").click()
    page.screenshot(path=str(tmp_path / "policy.png"), full_page=True)
    page.click("nav a")
    page.wait_for_load_state("load")
    assert page.url.endswith(f"/{INDEX_NAME}")
    page.close()
    watch.check()


def test_the_reproduction_page_opens_and_its_claims_link_to_evidence_and_figures(tmp_path, browser):
    from baselines.reproduction.html import render_html
    from tests.baselines.test_reproduction_html import FIGURES, stand_in_study

    figures = []
    for stem in FIGURES:
        _figure(tmp_path / f"{stem}.png")
        figures.append(tmp_path / f"{stem}.png")
    (tmp_path / "index.html").write_text(render_html(stand_in_study(), figures, "sbw-reproduce"))
    (tmp_path / "REPORT.md").write_text("# report\n")
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    watch = _Watch(page)
    page.goto((tmp_path / "index.html").as_uri(), wait_until="load")
    assert all(_images_loaded(page)) and len(_images_loaded(page)) > len(FIGURES)
    page.click("a[href='#claim-C2']")
    assert page.url.endswith("#claim-C2") and page.locator("#claim-C2").is_visible()
    page.click("a[href='#figure-fig4_mean_error_vs_delay']")
    assert page.url.endswith("#figure-fig4_mean_error_vs_delay")
    page.screenshot(path=str(tmp_path / "reproduction.png"))
    page.close()
    watch.check()
