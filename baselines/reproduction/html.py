"""The reproduction report as a static web page, ``index.html`` beside ``REPORT.md`` and the figures.

Built from the same runs as the Markdown report (:mod:`baselines.reproduction.report`),
not from its text: the claims table (a verdict per plant variant and under the
best-supported reading) links each claim to its evidence, the checks behind
its verdict under each friction law, and to the figure it rests on; then the
90 ms simulation and bench tables beside the paper's numbers, the delay
sweeps and every figure. The account of each difference and the sensitivity
study are in ``REPORT.md``, which the page links to.

The page is self-contained (an inline style sheet, no script, the figures by
relative path) and holds no time stamp, so the same runs give the same bytes.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from pathlib import Path

from baselines.reproduction.claims import ClaimVerdict
from baselines.reproduction.experiments import BENCH_INPUTS, DEFAULT_LAW, NO_FRICTION, Study
from baselines.reproduction.paper import BENCH_RESULTS, SIM_RESULTS
from baselines.reproduction.report import NAMES, VARIANT_NAMES, claim_verdicts, describe_reading
from baselines.reproduction.sensitivity import TOLERANCE, Sensitivity

__all__ = ["CLAIM_FIGURES", "INDEX_NAME", "render_html"]

INDEX_NAME = "index.html"

#: Claim -> the stem prefix of the figure it rests on (the paper's figure it reproduces, or the bench tables').
CLAIM_FIGURES = {"C1": "fig3", "C2": "fig4", "C3": "fig4", "C4": "fig5", "C5": "fig6", "C6": "tables5_6"}

_STYLE = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0 auto; padding: 1rem 1.5rem;
  max-width: 80rem; color: #1b1b1b; background: #fff; }
h1 { font-size: 1.5rem; } h2 { font-size: 1.2rem; margin-top: 2rem; } h3 { font-size: 1.05rem; }
code { font: 0.9em ui-monospace, Menlo, Consolas, monospace; background: #f3f3f3; padding: 0 0.2em; }
table { border-collapse: collapse; margin: 0.5rem 0; font-size: 14px; }
th, td { padding: 0.25rem 0.45rem; border-bottom: 1px solid #ddd; text-align: left; vertical-align: top; }
th { background: #f6f6f6; } td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.wide { overflow-x: auto; max-width: 100%; }
.reproduces { color: #05612a; font-weight: bold; } .partly { color: #8a4b00; font-weight: bold; }
.does-not-reproduce { color: #a0141e; font-weight: bold; }
li.pass::marker { content: "✓ "; color: #05612a; } li.fail::marker { content: "✗ "; color: #a0141e; }
blockquote { margin: 0.5rem 0; padding-left: 0.8rem; border-left: 3px solid #ccc; color: #333; }
figure { margin: 1rem 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #444; font-size: 0.9em; }
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _verdict(verdict: str) -> str:
    return f'<span class="{verdict.replace(" ", "-")}">{_e(verdict)}</span>'


def _figure_for(claim: str, figures: Sequence[Path]) -> Path | None:
    prefix = CLAIM_FIGURES.get(claim)
    return next((f for f in figures if prefix and f.stem.startswith(prefix)), None)


def _anchor(figure: Path) -> str:
    return f"figure-{figure.stem}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], numeric_from: int = 1) -> list[str]:
    head = "".join(f"<th>{_e(h)}</th>" for h in header)
    lines = ['<div class="wide"><table>', f"<thead><tr>{head}</tr></thead>"]
    lines.append("<tbody>")
    for row in rows:
        cells = [f"<td>{c}</td>" if i < numeric_from else f'<td class="num">{c}</td>' for i, c in enumerate(row)]
        lines.append("<tr>" + "".join(cells) + "</tr>")
    lines.append("</tbody></table></div>")
    return lines


def _checks(verdict: ClaimVerdict) -> list[str]:
    items = [
        f'<li class="{"pass" if c.passed else "fail"}">{_e(c.description)} (margin {_e(c.margin)})</li>'
        for c in verdict.checks
    ]
    return ["<ul>", *items, "</ul>"]


def _claims(
    study: Study, figures: Sequence[Path], best_sweep: list[ClaimVerdict] | None, best_label: str | None
) -> list[str]:
    verdicts = {v: {c.claim: c for c in claim_verdicts(study, v, with_bench=v != NO_FRICTION)} for v in study.variants}
    best = {v.claim: v for v in best_sweep or []}
    best_label = best_label if best else None
    header = ["claim", "what the paper says", *(VARIANT_NAMES[v] for v in study.variants)]
    if best_label:
        header.append(f"best-supported reading: {best_label}")
    header.append("figure")
    rows = []
    for claim, first in verdicts[DEFAULT_LAW].items():
        cells = [f'<a href="#claim-{claim}">{claim}</a>', _e(first.text)]
        for v in study.variants:
            cells.append(_verdict(verdicts[v][claim].verdict) if claim in verdicts[v] else "n/a (bench)")
        if best_label:
            cells.append(_verdict(best[claim].verdict) if claim in best else "n/a (bench)")
        figure = _figure_for(claim, figures)
        cells.append(f'<a href="#{_anchor(figure)}">{_e(figure.name)}</a>' if figure else "–")
        rows.append(cells)
    lines = [
        '<h2 id="claims">Claims</h2>',
        "<p>C1-C5 from the simulation under each plant variant (and under the best-supported reading, its delay "
        "sweep rerun); C6 from the bench under the same friction law. A claim reproduces when every one of its "
        "checks passes, partly when some do. Each claim links to its checks, each figure to the figure.</p>",
        *_table(header, rows, numeric_from=len(header)),
    ]
    for claim, first in verdicts[DEFAULT_LAW].items():
        lines += [f'<h3 id="claim-{claim}">{claim}</h3>', f"<blockquote>{_e(first.text)}</blockquote>"]
        for law in study.laws:
            if claim in verdicts[law]:
                v = verdicts[law][claim]
                lines += [f"<p>{_e(VARIANT_NAMES[law])}: {_verdict(v.verdict)}</p>", *_checks(v)]
        if claim in best and best_label:
            lines += [
                f"<p>Best-supported reading, {_e(best_label)} (delay sweep rerun there): "
                f"{_verdict(best[claim].verdict)}</p>",
                *_checks(best[claim]),
            ]
        figure = _figure_for(claim, figures)
        if figure is not None:
            lines.append(f'<p>Figure: <a href="#{_anchor(figure)}">{_e(figure.name)}</a></p>')
            lines.append(_img(figure))
    return lines


def _img(figure: Path) -> str:
    return f'<img src="{_e(figure.name)}" alt="{_e(figure.stem)}" style="max-width: 48rem">'


def _deviation(ours: float, paper: float) -> str:
    return f"{ours / paper - 1:+.0%}"


def _sim(study: Study) -> list[str]:
    header = ["controller", "paper max", "paper mean"]
    for v in study.variants:
        header += [f"max, {VARIANT_NAMES[v]}", f"mean, {VARIANT_NAMES[v]}"]
    rows = []
    for name in study.controllers:
        paper = SIM_RESULTS.get(name)
        cells = [_e(NAMES[name]), *((f"{paper[0]:.4g}", f"{paper[1]:.4g}") if paper else ("–", "–"))]
        for v in study.variants:
            run = study.sim[v][name]
            cells += [
                f"{run.max_error:.4f}" + (f" ({_deviation(run.max_error, paper[0])})" if paper else ""),
                f"{run.mean_error:.5f}" + (f" ({_deviation(run.mean_error, paper[1])})" if paper else ""),
            ]
        rows.append(cells)
    return [
        '<h2 id="simulation">Simulation, τ = 90 ms, paper ramp</h2>',
        "<p>Max and mean |r − δ| over 0-5 s (rad), ours beside the paper's, ours / paper − 1 in brackets.</p>",
        *_table(header, rows),
    ]


def _bench(study: Study) -> list[str]:
    laws = [law for law in study.laws if law in study.bench]
    if not laws:
        return []
    header = ["input", "controller", "paper max", "paper mean"]
    for law in laws:
        header += [f"max, {VARIANT_NAMES[law]}", f"mean, {VARIANT_NAMES[law]}"]
    rows = []
    for ref in BENCH_INPUTS:
        for name in study.controllers:
            paper = BENCH_RESULTS[ref].get(name)
            cells = [_e(ref), _e(NAMES[name]), *((f"{paper[0]:.4g}", f"{paper[1]:.4g}") if paper else ("–", "–"))]
            for law in laws:
                run = study.bench[law][ref][name]
                cells += [f"{run.max_error:.4f}", f"{run.mean_error:.5f}"]
            rows.append(cells)
    return [
        '<h2 id="bench">Bench preset (Tables 5 and 6 analogue)</h2>',
        f"<p>Bench env (45 ms transport delay, 35 ms sensor filter, 1 mrad noise), mean over seeds "
        f"{_e(list(study.bench_seeds))}; the bench references are reconstructions (the paper gives no amplitudes "
        "or frequencies).</p>",
        *_table(header, rows, numeric_from=2),
    ]


def _sweeps(study: Study) -> list[str]:
    lines = []
    header = ["controller", *(f"{d * 1e3:.0f} ms" for d in study.delays)]
    for design, variants in study.sweep.items():
        for variant, sweep in variants.items():
            rows = [[_e(NAMES[name]), *(f"{run.mean_error:.5f}" for run in runs)] for name, runs in sweep.items()]
            title = f"Delay sweep, {VARIANT_NAMES[variant]}, design {design!r} (mean error, rad)"
            lines += [f"<h2>{_e(title)}</h2>", *_table(header, rows)]
    return lines


def _summary(sensitivity: Sensitivity | None) -> list[str]:
    if sensitivity is None:
        return []
    best = sensitivity.best
    worst = "" if math.isnan(best.worst) else f", worst {best.worst:.0%}"
    return [
        f"<p>Best-supported reading (the most of the paper's numbers within {TOLERANCE:.0%}, then the fewest "
        f"changes from the default): <strong>{_e(describe_reading(best))}</strong>, {best.within} of the paper's "
        f"{len(best.deviations)} numbers at 90 ms within {TOLERANCE:.0%}{worst}.</p>"
    ]


def render_html(
    study: Study,
    figures: Sequence[Path],
    command: str,
    sensitivity: Sensitivity | None = None,
    best_sweep: list[ClaimVerdict] | None = None,
    best_label: str | None = None,
) -> str:
    """The page's HTML text, from the runs ``render_report`` takes (``figures``: the PNGs beside it, by name).

    ``best_sweep`` are the claims' verdicts under the whole paper's best-supported reading, ``best_label`` its name.
    """
    body = [
        "<h1>Reproduction of Du, Chen, Liu, Chen (2021): 2DOF IMC for steer-by-wire with time delay</h1>",
        f'<p>Generated by <code>{_e(command)}</code> with <a href="REPORT.md">REPORT.md</a>, which gives the '
        "account of every difference and the sensitivity study; every number and verdict is computed by the run. "
        'Contents: <a href="#claims">claims</a>, <a href="#simulation">simulation at 90 ms</a>, '
        '<a href="#bench">bench</a>, <a href="#figures">figures</a>.</p>',
        *_summary(sensitivity),
        *_claims(study, figures, best_sweep, best_label),
        *_sim(study),
        *_bench(study),
        '<h2 id="figures">Figures</h2>',
    ]
    for figure in figures:
        body.append(
            f'<figure id="{_anchor(figure)}"><img src="{_e(figure.name)}" alt="{_e(figure.stem)}">'
            f"<figcaption>{_e(figure.name)}</figcaption></figure>"
        )
    body += _sweeps(study)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>sbw-gym: reproduction of the paper</title>",
        f"<style>{_STYLE}</style>",
        "</head>",
        "<body>",
        *body,
        "</body>",
        "</html>",
    ]
    return "\n".join(parts) + "\n"
