"""The reproduction report's web page, from stand-in runs (the full study is tests/baselines/test_reproduction.py)."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import baselines.reproduction.cli as cli
from baselines.reproduction.experiments import (
    BENCH_INPUTS,
    DEFAULT_LAW,
    DESIGNS,
    FRICTION_LAWS,
    NO_FRICTION,
    PAPER_CONTROLLERS,
    Run,
    Study,
)
from baselines.reproduction.html import CLAIM_FIGURES, INDEX_NAME, render_html
from baselines.reproduction.paper import BENCH_RESULTS, SIM_RESULTS
from baselines.reproduction.sensitivity import Fit, Reading

FIGURES = (
    "fig3_tracking_90ms",
    "fig4_mean_error_vs_delay",
    "fig5_approximations_90ms",
    "fig6_approximations_vs_delay",
    "tables5_6_bench",
)
# Mean errors per delay shaped like the paper's Figs. 4 and 6: every sweep claim holds.
_DELAYS = np.array([0.03, 0.04, 0.09, 0.15])
_SWEEP = {
    "imc-allpole": [0.0046, 0.0048, 0.0044, 0.0047],
    "imc-nodelay": [0.005, 0.006, 0.0106, 0.02],
    "pid": [0.005, 0.0055, 0.0074, 0.009],
    "imc-pade": [0.0045, 0.0047, 0.0056, 0.007],
    "imc-taylor": [0.0044, 0.0046, 0.0061, 0.008],
}


def _run(max_error: float, mean_error: float) -> Run:
    return Run(max_error, mean_error, peak_current=10.0, saturation_fraction=0.0)


def stand_in_study() -> Study:
    """The paper's numbers under both friction laws; without friction IMC_d's 90 ms mean error is PID's x 1.1."""
    study = Study(controllers=PAPER_CONTROLLERS, laws=FRICTION_LAWS, delays=_DELAYS, bench_seeds=(0,))
    for variant in study.variants:
        sim = {name: _run(*SIM_RESULTS[name]) for name in PAPER_CONTROLLERS}
        if variant == NO_FRICTION:
            sim["imc-allpole"] = _run(SIM_RESULTS["imc-allpole"][0], 1.1 * SIM_RESULTS["pid"][1])
        study.sim[variant] = sim
        for design in DESIGNS:
            sweep = {name: [_run(0.0, m) for m in _SWEEP[name]] for name in PAPER_CONTROLLERS}
            study.sweep.setdefault(design, {})[variant] = sweep
    for law in FRICTION_LAWS:
        study.bench[law] = {
            ref: {name: _run(*BENCH_RESULTS[ref].get(name, (0.1, 0.05))) for name in PAPER_CONTROLLERS}
            for ref in BENCH_INPUTS
        }
    return study


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.images: list[str] = []
        self.rows: list[list[str]] = []
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "a":
            self.links.append(attrs["href"])
        if tag == "img":
            self.images.append(attrs["src"])
        if tag == "tr":
            self._row = []
            self.rows.append(self._row)
        if tag == "td" and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag == "td" and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _figures(folder: Path) -> list[Path]:
    paths = []
    for stem in FIGURES:
        path = folder / f"{stem}.png"
        path.write_bytes(b"\x89PNG stand-in")
        paths.append(path)
    return paths


def test_claims_table_links_each_claim_to_its_checks_and_figure(tmp_path):
    text = render_html(stand_in_study(), _figures(tmp_path), "sbw-reproduce --quick")
    page = _Page()
    page.feed(text)
    claims = {row[0]: row for row in page.rows if row and re.fullmatch(r"C\d", row[0])}
    assert sorted(claims) == ["C1", "C2", "C3", "C4", "C5", "C6"]
    # columns: claim, text, stick-slip, Coulomb, no friction, figure
    assert all(claims[c][2] == claims[c][3] == "reproduces" for c in claims)  # the paper's own numbers
    assert claims["C1"][4] == "partly"  # without friction IMC_d's mean error is not the smallest
    assert claims["C6"][4] == "n/a (bench)"
    for claim, prefix in CLAIM_FIGURES.items():
        assert f"#claim-{claim}" in page.links and f"claim-{claim}" in page.ids
        figure = next(stem for stem in FIGURES if stem.startswith(prefix))
        assert claims[claim][5] == f"{figure}.png"
        assert f"#figure-{figure}" in page.links and f"figure-{figure}" in page.ids
    for target in page.links:  # an anchor of the page, or REPORT.md beside it
        assert target[1:] in page.ids if target.startswith("#") else target == "REPORT.md"
    assert all((tmp_path / src).exists() for src in page.images)
    assert not re.search(r'(src|href)="(https?:)?//', text) and "<script" not in text
    assert render_html(stand_in_study(), _figures(tmp_path), "sbw-reproduce --quick") == text  # byte-stable


def test_sbw_reproduce_writes_the_page_beside_the_report(tmp_path, monkeypatch):
    study = stand_in_study()
    fit = Fit(Reading.default(DEFAULT_LAW), None, study.sim[DEFAULT_LAW])
    monkeypatch.setattr(cli, "run_study", lambda **kwargs: study)
    monkeypatch.setattr(cli, "run_sensitivity", lambda *args, **kwargs: SimpleNamespace(best=fit))
    chosen = SimpleNamespace(fit=fit, design=DESIGNS[0], claims=(), reading=fit.reading)
    monkeypatch.setattr(cli, "whole_paper_candidates", lambda *args: [chosen])
    monkeypatch.setattr(cli, "best_candidate", lambda candidates: chosen)
    monkeypatch.setattr(cli, "run_settings", lambda *args, **kwargs: {})
    monkeypatch.setattr(cli, "make_figures", lambda study, out, *args: _figures(out))
    monkeypatch.setattr(cli, "render_report", lambda *args: "# report\n")
    assert cli.main(["--out", str(tmp_path), "--quick"]) == 0
    text = (tmp_path / INDEX_NAME).read_text()
    assert (tmp_path / "REPORT.md").read_text() == "# report\n"
    assert "Generated by <code>sbw-reproduce --quick</code>" in text
    assert "the default reading (stick-slip)</strong>, 10 of the paper's 10 numbers" in text
    assert f"delay sweep design {DESIGNS[0]!r}" not in text or "Best-supported reading" in text
