"""The leaderboard as a static web page: ``index.html`` and a page per policy.

:func:`write_html` writes, into the results folder, ``index.html`` (the ranked
table, sortable by every column, and the figures) and
``policies/<name>.html`` (one policy: what it is and where it comes from, its
rank and score, its metrics per group and per scenario, and the figures it is
drawn in). The pages are built from the results document alone
(:func:`leaderboard_pages`): ranks, ties, scores and intervals are those of
:func:`leaderboard.table.standings` and :func:`leaderboard.aggregate.summarize`,
what a policy is comes from the document's ``about`` block
(:mod:`leaderboard.about`), and the figures are the PNG files beside
``index.html``, referenced by relative path.

The pages need no server and no network: the style sheet and the sorting
script are inline, nothing is fetched when they are viewed, so they open
from disk (``file://``). They hold no time stamp and list everything in a
fixed order, so the same results and figures give the same bytes.
"""

from __future__ import annotations

import html
import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from leaderboard.aggregate import GroupSummary, Interval, Standing, summarize
from leaderboard.policies import is_privileged
from leaderboard.results import atomic_write_text
from leaderboard.table import standings

__all__ = ["INDEX_NAME", "POLICY_DIR", "leaderboard_pages", "policy_page_names", "write_html"]

INDEX_NAME = "index.html"
POLICY_DIR = "policies"

_MISSING = "–"

_STYLE = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0 auto; padding: 1rem 1.5rem;
  max-width: 110rem; color: #1b1b1b; background: #fff; }
h1 { font-size: 1.5rem; margin: 0.5rem 0; } h2 { font-size: 1.2rem; margin-top: 2rem; }
code { font: 0.9em ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; background: #f3f3f3; padding: 0 0.2em; }
pre { background: #f3f3f3; padding: 0.5rem; overflow-x: auto; white-space: pre-wrap; }
table { border-collapse: collapse; margin: 0.5rem 0; font-size: 14px; }
th, td { padding: 0.25rem 0.45rem; border-bottom: 1px solid #ddd; vertical-align: top; text-align: left; }
td.name { white-space: nowrap; }
.wide { overflow-x: auto; max-width: 100%; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
th { background: #f6f6f6; position: sticky; top: 0; }
th button { font: inherit; font-weight: bold; background: none; border: 0; padding: 0; cursor: pointer;
  color: inherit; }
th[aria-sort="ascending"] button::after { content: " \\25B2"; }
th[aria-sort="descending"] button::after { content: " \\25BC"; }
.ci { display: block; font-size: 0.78em; color: #666; }
.tie { color: #8a4b00; }
tr.privileged { background: #fff6e0; }
tr.unranked { color: #666; }
.legend, .note { color: #444; max-width: 60rem; }
.warning { background: #fde8e8; padding: 0.5rem; }
figure { margin: 1rem 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #444; font-size: 0.9em; }
dl { display: grid; grid-template-columns: max-content auto; gap: 0.2rem 1rem; }
dt { font-weight: bold; } dd { margin: 0; }
nav { font-size: 0.9em; margin-bottom: 0.5rem; }
"""

# Sorts a table by the column whose header button is clicked: numbers by value (a cell's data-value), the rest
# as text; empty values last in either direction; equal values keep their rank order (the sort is stable).
_SCRIPT = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  var headers = table.querySelectorAll("thead th");
  var body = table.tBodies[0];
  Array.prototype.forEach.call(body.rows, function (row, i) { row.dataset.order = i; });
  headers.forEach(function (th, column) {
    var button = th.querySelector("button");
    if (!button) { return; }
    button.addEventListener("click", function () {
      var ascending = th.getAttribute("aria-sort") !== "ascending";
      headers.forEach(function (other) { other.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
      var numeric = th.dataset.type === "number";
      var rows = Array.prototype.slice.call(body.rows);
      function key(row) {
        var cell = row.cells[column];
        var value = cell.dataset.value !== undefined ? cell.dataset.value : cell.textContent.trim();
        return numeric ? (value === "" ? null : parseFloat(value)) : (value === "" ? null : value.toLowerCase());
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b), order = a.dataset.order - b.dataset.order;
        if (x === null || y === null) { return x === y ? order : (x === null ? 1 : -1); }
        if (x === y) { return order; }
        var less = numeric ? x < y : x.localeCompare(y) < 0;
        return (less ? -1 : 1) * (ascending ? 1 : -1);
      });
      rows.forEach(function (row) { body.appendChild(row); });
    });
  });
});
"""


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)


def _page(title: str, body: Sequence[str], script: bool = False) -> str:
    """A whole HTML document: inline style, optional inline sorting script, no external resource."""
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title>",
        f"<style>{_STYLE}</style>",
        "</head>",
        "<body>",
        *body,
    ]
    if script:
        parts.append(f"<script>{_SCRIPT}</script>")
    parts += ["</body>", "</html>"]
    return "\n".join(parts) + "\n"


def _finite(value: float | None) -> bool:
    return value is not None and not math.isnan(value)


def _value(value: float | None) -> str:
    """A cell's sort key: the number as Python writes it (exact, stable), empty when missing."""
    return repr(float(value)) if _finite(value) else ""


def _num(value: float | None, text: str, extra: str = "") -> str:
    return f'<td class="num" data-value="{_value(value)}">{text}{extra}</td>'


def _interval(interval: Interval, scale: float = 1e3, digits: int = 2) -> str:
    """A mean with its interval and run count below it (the interval's bounds as the aggregate gives them)."""
    mean = f"{interval.mean * scale:.{digits}f}"
    if _finite(interval.low) and _finite(interval.high):
        low, high = interval.low * scale, interval.high * scale
        below = f"{low:.{digits}f}–{high:.{digits}f}, n={interval.n}"
    else:
        below = f"n={interval.n}"
    return _num(interval.mean * scale, mean, f'<span class="ci">{_e(below)}</span>')


def policy_page_names(policies: Sequence[str]) -> dict[str, str]:
    """Policy -> its page's file name, ``<name>.html`` with characters unsafe in a file name replaced by ``_``.

    >>> policy_page_names(["pid", "mine:make", "mine_make"])
    {'mine:make': 'mine_make.html', 'mine_make': 'mine_make-2.html', 'pid': 'pid.html'}
    """
    names: dict[str, str] = {}
    taken: set[str] = set()
    for policy in sorted(policies):
        stem = re.sub(r"[^A-Za-z0-9._+-]", "_", policy).lstrip(".") or "policy"
        candidate, i = stem, 1
        while candidate.lower() in taken:
            i += 1
            candidate = f"{stem}-{i}"
        taken.add(candidate.lower())
        names[policy] = f"{candidate}.html"
    return names


def _tied(rank: int | None, ranks: Sequence[int | None]) -> bool:
    return rank is not None and sum(r == rank for r in ranks) > 1


def _rank_cell(rank: int | None, ranks: Sequence[int | None]) -> str:
    if rank is None:
        return f'<td class="num" data-value="">{_MISSING}</td>'
    if _tied(rank, ranks):
        return f'<td class="num tie" data-value="{rank}" title="tied">={rank}</td>'
    return f'<td class="num" data-value="{rank}">{rank}</td>'


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values) if values else math.nan


def _overall(s: Standing) -> tuple[float, float, float]:
    """RMS current (A), saturated and terminated fractions over the groups, as the Markdown table gives them."""
    summaries = list(s.groups.values())
    episodes = sum(g.episodes for g in summaries)
    terminated = sum(g.terminated_fraction * g.episodes for g in summaries) / episodes if episodes else math.nan
    current = _mean([g.metrics["rms_current"].mean for g in summaries])
    saturated = _mean([g.metrics["saturation_fraction"].mean for g in summaries])
    return current, saturated, terminated


def _fmt(value: float, spec: str) -> str:
    return format(value, spec) if _finite(value) else _MISSING


def _groups(document: Mapping[str, Any]) -> list[str]:
    return list(dict.fromkeys(s["group"] for s in document["suite"]["scenarios"]))


def _about(document: Mapping[str, Any], policy: str) -> dict[str, Any]:
    return dict((document.get("about") or {}).get(policy) or {})


def _privileged(document: Mapping[str, Any], policy: str) -> bool:
    """From the ``about`` block; for a file written before it, by the rule the Markdown table applies."""
    about = _about(document, policy)
    if "privileged" in about:
        return bool(about["privileged"])
    return is_privileged(document["policies"][policy])


def _suite_line(document: Mapping[str, Any]) -> str:
    suite = document["suite"]
    return (
        f"Suite <code>{_e(suite['name'])}</code> version {_e(suite['version'])} (fingerprint "
        f"<code>{_e(suite['fingerprint'])}</code>), package {_e(document['package_version'])}, "
        f"{len(document['episodes'])} episodes, {len(document['policies'])} policies."
    )


def _incomplete(document: Mapping[str, Any]) -> list[str]:
    if document.get("complete", True):
        return []
    return ['<p class="warning"><strong>Incomplete run</strong>: some policies have not run every scenario.</p>']


def _figure(src: str, caption: str) -> str:
    return f'<figure><img src="{_e(src)}" alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>'


def _figure_caption(name: str) -> str:
    stem = name[:-4]
    if stem == "delay":
        return "delay.png: mean absolute tracking error against the delay (every policy; the top ones highlighted)"
    if stem == "network":
        return "network.png: mean absolute tracking error against the packet loss rate (the network group)"
    if stem.startswith("tracking-"):
        return f"{name}: angle and tracking error of the top policies on {stem[len('tracking-') :]}"
    return name


def _index(
    document: Mapping[str, Any], rows: Sequence[Standing], figures: Sequence[str], pages: Mapping[str, str]
) -> str:
    groups = _groups(document)
    ranks = [s.rank for s in rows]
    labels = ["Rank", "Policy", "Score", *groups, "Mean err.", "Max err.", "RMS current (A)", "Sat. %", "Term. %"]
    header = _header([(label, "text" if label == "Policy" else "number") for label in labels])
    body = []
    notes = []
    for s in rows:
        classes = []
        privileged = _privileged(document, s.policy)
        if privileged:
            classes.append("privileged")
        if s.rank is None:
            classes.append("unranked")
        mark = ' <span title="uses privileged information">†</span>' if privileged else ""
        link = f'<a href="{POLICY_DIR}/{_e(pages[s.policy])}">{_e(s.policy)}</a>'
        cells = [
            _rank_cell(s.rank, ranks),
            f'<td class="name" data-value="{_e(s.policy)}">{link}{mark}</td>',
            _num(s.score, _fmt(s.score if s.score is not None else math.nan, ".2f")),
        ]
        for g in groups:
            summary = s.groups.get(g)
            if summary is None:
                cells.append(_num(None, _MISSING))
            else:
                cells.append(_interval(summary.metrics["mean_abs_error"]))
        current, saturated, terminated = _overall(s)
        cells += [
            _num(s.mean_abs_error * 1e3, _fmt(s.mean_abs_error * 1e3, ".2f")),
            _num(s.max_abs_error * 1e3, _fmt(s.max_abs_error * 1e3, ".1f")),
            _num(current, _fmt(current, ".1f")),
            _num(100 * saturated, _fmt(100 * saturated, ".1f")),
            _num(100 * terminated, _fmt(100 * terminated, ".1f")),
        ]
        attributes = f' class="{" ".join(classes)}"' if classes else ""
        body.append(f'<tr data-policy="{_e(s.policy)}"{attributes}>' + "".join(cells) + "</tr>")
        if s.reason:
            notes.append(f"<li><code>{_e(s.policy)}</code> is unranked: {_e(s.reason)}</li>")
    tied = sorted({r for r in ranks if _tied(r, ranks)})
    legend = (
        "Click a column's header to sort by it (again to reverse). Group columns: the paper's average tracking "
        "error mean|r − δ| in mrad, the group's mean over its episodes, with the 95% interval and the number of "
        "episodes n below it. Score: mean over groups of the policy's rank in the group; lower is better. Mean/Max "
        "err.: mean over groups of the group means of the average and maximum tracking errors (mrad). Sat.: steps "
        "at the current limit; Term.: episodes ended by |δ| > max angle."
    )
    if tied:
        legend += " =k: tied with another policy at rank k (" + ", ".join(f"={r}" for r in tied) + ")."
    if any(_privileged(document, s.policy) for s in rows):
        legend += (
            " † and a shaded row: uses privileged information (told each episode's true delay, which no real "
            "controller is): an oracle that shows the headroom, not a competitor."
        )
    parts = [
        "<h1>sbw-gym leaderboard</h1>",
        f"<p>{_suite_line(document)}</p>",
        *_incomplete(document),
        '<div class="wide"><table class="sortable" id="leaderboard">',
        header,
        "<tbody>",
        *body,
        "</tbody>",
        "</table></div>",
        f'<p class="legend">{_e(legend)}</p>',
    ]
    if notes:
        parts += ["<ul>", *notes, "</ul>"]
    parts += _scenarios_table(document)
    if figures:
        parts.append("<h2>Figures</h2>")
        parts += [_figure(name, _figure_caption(name)) for name in figures]
    parts += [
        "<h2>Data</h2>",
        '<p>This page is generated from <a href="results.json">results.json</a> by <code>sbw-leaderboard html</code>'
        ' (and by every <code>sbw-leaderboard</code> run). Per episode: <a href="results.csv">results.csv</a>; per '
        'group and scenario, means with 95% intervals: <a href="summary.csv">summary.csv</a>; the Markdown table: '
        '<a href="leaderboard.md">leaderboard.md</a>.</p>',
    ]
    return _page("sbw-gym leaderboard", parts, script=True)


def _scenarios_table(document: Mapping[str, Any]) -> list[str]:
    rows = []
    for s in document["suite"]["scenarios"]:
        delay = s["delay"]
        delay_text = " – ".join(f"{d * 1e3:g}" for d in delay) if isinstance(delay, list) else f"{delay * 1e3:g}"
        rows.append(
            f"<tr><td>{_e(s['group'])}</td><td>{_e(s['name'])}</td><td>{_e(s['plant'])}</td>"
            f'<td>{_e(s["reference"])}</td><td class="num">{_e(delay_text)}</td>'
            f'<td class="num">{s["delay_jitter"] * 1e3:g}</td><td class="num">{len(s["seeds"])}</td></tr>'
        )
    return [
        "<h2>Scenarios</h2>",
        '<div class="wide"><table class="sortable" id="suite-scenarios">',
        _header(
            [
                ("Group", "text"),
                ("Scenario", "text"),
                ("Plant", "text"),
                ("Reference", "text"),
                ("Delay (ms)", "text"),
                ("Jitter (ms)", "number"),
                ("Seeds", "number"),
            ]
        ),
        "<tbody>",
        *rows,
        "</tbody></table></div>",
    ]


def _metric_cells(summary: GroupSummary) -> list[str]:
    m = summary.metrics
    return [
        _interval(m["mean_abs_error"]),
        _interval(m["max_abs_error"], digits=1),
        _interval(m["rms_error"]),
        _num(m["rms_current"].mean, f"{m['rms_current'].mean:.1f}"),
        _num(100 * m["saturation_fraction"].mean, f"{100 * m['saturation_fraction'].mean:.2f}"),
        _num(100 * summary.terminated_fraction, f"{100 * summary.terminated_fraction:.1f}"),
        _num(summary.episodes, str(summary.episodes)),
    ]


_METRIC_HEADERS = (
    "Mean err. (mrad)",
    "Max err. (mrad)",
    "RMS err. (mrad)",
    "RMS current (A)",
    "Sat. %",
    "Term. %",
    "Episodes",
)


def _header(labels: Sequence[tuple[str, str]]) -> str:
    cells = []
    for label, kind in labels:
        css = ' class="num"' if kind == "number" else ""
        cells.append(f'<th scope="col"{css} data-type="{kind}"><button type="button">{_e(label)}</button></th>')
    return "<thead><tr>" + "".join(cells) + "</tr></thead>"


def _json_value(value: Any, nested: bool = False) -> str:
    """A JSON value as text: ``key = value`` pairs, nested objects and lists in brackets."""
    if isinstance(value, dict):
        text = ", ".join(f"{k} = {_json_value(v, True)}" for k, v in value.items())
        return f"({text})" if nested else text
    if isinstance(value, list):
        text = ", ".join(_json_value(v, True) for v in value)
        return f"[{text}]" if nested else text
    return str(value)


def _about_section(about: Mapping[str, Any]) -> list[str]:
    if not about:
        return ['<p class="note">This results file holds no description of the policy (no <code>about</code> '
                "block: written before it existed). Rerun <code>sbw-leaderboard</code> to add it.</p>"]  # fmt: skip
    items = [("Kind", _e(about.get("kind", "")))]
    items.append(("Entry", f"<code>{_e(about.get('entry', ''))}</code>"))
    if "source" in about:
        items.append(("Source", f"<code>{_e(about['source'])}</code>"))
    items.append(("Privileged", "yes: it is told each episode's true delay" if about.get("privileged") else "no"))
    parts = [f"<p>{_e(about.get('description', ''))}</p>", "<dl>"]
    parts += [f"<dt>{label}</dt><dd>{value}</dd>" for label, value in items]
    parts.append("</dl>")
    tuning = about.get("tuning") or []
    if tuning:
        parts += ["<h3>Design and tuning</h3>", "<table><thead><tr><th>Plant</th><th>Controller</th>"
                  "<th>Arguments</th><th>Source</th></tr></thead><tbody>"]  # fmt: skip
        for t in tuning:
            parts.append(
                f"<tr><td>{_e(t.get('plant', ''))}</td><td><code>{_e(t.get('controller', ''))}</code></td>"
                f"<td><code>{_e(_json_value(t.get('kwargs', {})))}</code></td><td>{_e(t.get('source', ''))}</td></tr>"
            )
        parts.append("</tbody></table>")
    training = dict(about.get("training") or {})
    if training:
        parts.append("<h3>Training</h3>")
        command = training.pop("command", None)
        if command:
            parts.append(f"<pre><code>{_e(command)}</code></pre>")
        parts.append("<dl>")
        parts += [
            f"<dt>{_e(key.replace('_', ' '))}</dt><dd>{_e(_json_value(value)) if value != {} else '(none)'}</dd>"
            for key, value in training.items()
        ]
        parts.append("</dl>")
    return parts


def _policy_page(
    document: Mapping[str, Any],
    standing: Standing,
    rows: Sequence[Standing],
    by_scenario: Mapping[tuple[str, str], GroupSummary],
    figures: Sequence[str],
    drawn: Sequence[str],
) -> str:
    policy = standing.policy
    about = _about(document, policy)
    ranks = [s.rank for s in rows]
    if standing.rank is None:
        place = f"Unranked: {_e(standing.reason or 'not every episode scored')}."
    else:
        tie = " (tied)" if _tied(standing.rank, ranks) else ""
        place = f"Rank {standing.rank}{tie} of {sum(r is not None for r in ranks)}, score {standing.score:.2f}."
    privileged = " †" if _privileged(document, policy) else ""
    parts = [
        '<nav><a href="../index.html">← leaderboard</a></nav>',
        f"<h1>{_e(policy)}{privileged}</h1>",
        f"<p><strong>{place}</strong> {_suite_line(document)}</p>",
        *_incomplete(document),
        *_about_section(about),
    ]
    group_ranks = {g: [s.group_ranks.get(g) for s in rows] for g in _groups(document)}
    header = _header([("Group", "text"), ("Rank in group", "number"), *((h, "number") for h in _METRIC_HEADERS)])
    body = []
    for g in _groups(document):
        summary = standing.groups.get(g)
        if summary is None:
            continue
        body.append(
            f"<tr><td>{_e(g)}</td>{_rank_cell(standing.group_ranks.get(g), group_ranks[g])}"
            + "".join(_metric_cells(summary))
            + "</tr>"
        )
    parts += [
        "<h2>Per group</h2>",
        '<div class="wide"><table class="sortable" id="groups">',
        header,
        "<tbody>",
        *body,
        "</tbody></table></div>",
        '<p class="legend">Each metric: the mean over the group\'s episodes, with its 95% interval and the number of '
        "episodes n below it. Rank in group: by mean error, ties by max error (=k: tied).</p>",
    ]
    scenarios = [s for s in document["suite"]["scenarios"] if (policy, s["name"]) in by_scenario]
    header = _header([("Scenario", "text"), ("Group", "text"), *((h, "number") for h in _METRIC_HEADERS)])
    body = [
        f"<tr><td>{_e(s['name'])}</td><td>{_e(s['group'])}</td>"
        + "".join(_metric_cells(by_scenario[(policy, s["name"])]))
        + "</tr>"
        for s in scenarios
    ]
    parts += [
        "<h2>Per scenario</h2>",
        '<div class="wide"><table class="sortable" id="scenarios">',
        header,
        "<tbody>",
        *body,
        "</tbody></table></div>",
    ]
    failures = [f for f in document["failures"] if f["policy"] == policy]
    if failures:
        parts += ["<h2>Failures</h2>", "<ul>"]
        parts += [f"<li>{_e(f['scenario'] or 'check')}: {_e(f['error'])}</li>" for f in failures]
        parts.append("</ul>")
    tracking = [name for name in figures if name.startswith("tracking-")]
    shown = [name for name in figures if name.startswith("delay")]
    if policy in drawn:
        shown += tracking
    if shown or tracking:
        parts.append("<h2>Figures</h2>")
    parts += [_figure(f"../{name}", _figure_caption(name)) for name in shown]
    if tracking and policy not in drawn:
        parts.append(
            f'<p class="note">The tracking figures draw the top {_count(len(drawn))} ({_e(", ".join(drawn))}); '
            f"this one is not among them. Its tracking on each scenario is in the table above.</p>"
        )
    return _page(f"{policy}: sbw-gym leaderboard", parts, script=True)


def _count(n: int) -> str:
    return f"{n} {'policy' if n == 1 else 'policies'}"


def _drawn(rows: Sequence[Standing], top: int) -> list[str]:
    """The policies the tracking figures draw: the first ``top`` ranked, then unranked ones with results."""
    order = [s.policy for s in rows if s.rank is not None] + [s.policy for s in rows if s.rank is None and s.groups]
    return order[:top]


def leaderboard_pages(document: Mapping[str, Any], figures: Sequence[str] = (), tracked: int = 3) -> dict[str, str]:
    """Relative path -> HTML text of every page: ``index.html`` and ``policies/<name>.html``.

    Parameters
    ----------
    document
        A results document (:mod:`leaderboard.results`).
    figures
        The PNG file names beside ``index.html`` to show (in this order).
    tracked
        How many of the top policies the tracking figures draw (a policy's
        page shows them only if it is one of those).
    """
    rows = standings(document)
    pages = policy_page_names([s.policy for s in rows])
    by_scenario = summarize(document["episodes"], by="scenario")
    drawn = _drawn(rows, tracked)
    out = {INDEX_NAME: _index(document, rows, figures, pages)}
    for s in rows:
        out[f"{POLICY_DIR}/{pages[s.policy]}"] = _policy_page(document, s, rows, by_scenario, figures, drawn)
    return out


def write_html(document: Mapping[str, Any], out: str | os.PathLike, tracked: int = 3) -> list[Path]:
    """Write the pages of :func:`leaderboard_pages` into ``out`` (atomically); returns their paths.

    The figures are the PNG files in ``out``; pages in ``out/policies/`` of
    policies no longer in the document are removed.
    """
    out = Path(out)
    figures = sorted(p.name for p in out.glob("*.png"))
    pages = leaderboard_pages(document, figures, tracked)
    (out / POLICY_DIR).mkdir(parents=True, exist_ok=True)
    written = []
    for relative, text in pages.items():
        path = out / relative
        atomic_write_text(path, text)
        written.append(path)
    for stale in sorted((out / POLICY_DIR).glob("*.html")):
        if f"{POLICY_DIR}/{stale.name}" not in pages:
            stale.unlink()
    return written
