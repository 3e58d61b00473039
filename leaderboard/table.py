"""The leaderboard as Markdown, and the README block generated from it.

The README's leaderboard lives between ``<!-- leaderboard:start -->`` and
``<!-- leaderboard:end -->`` and is rewritten from ``results.json`` by
``sbw-leaderboard readme`` (:func:`update_readme`), never by hand.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from leaderboard.aggregate import Interval, Standing, rank_policies
from leaderboard.intervals import MIN_RUNS
from leaderboard.policies import is_privileged
from leaderboard.precision import RANK_DIGITS, stored
from leaderboard.results import atomic_write_text

__all__ = [
    "END_MARKER",
    "START_MARKER",
    "leaderboard_markdown",
    "readme_block",
    "references_markdown",
    "standings",
    "summary_csv",
    "update_readme",
]

START_MARKER = "<!-- leaderboard:start -->"
END_MARKER = "<!-- leaderboard:end -->"


def standings(document: Mapping[str, Any]) -> list[Standing]:
    """The ranked standings of a results document."""
    return rank_policies(
        document["episodes"], document["failures"], document["suite"]["scenarios"], document["policies"]
    )


def _mrad(interval: Interval) -> str:
    if math.isnan(interval.low):
        return f"{interval.mean * 1e3:.2f}"
    return f"{interval.mean * 1e3:.2f} [{interval.low * 1e3:.2f}, {interval.high * 1e3:.2f}]"


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def _group_sizes(suite: Mapping[str, Any]) -> tuple[dict[str, int], dict[str, int]]:
    """Episodes per group of a results document's suite, and the fewest episodes of a scenario in each group."""
    sizes: dict[str, int] = {}
    fewest: dict[str, int] = {}
    for s in suite["scenarios"]:
        sizes[s["group"]] = sizes.get(s["group"], 0) + len(s["seeds"])
        fewest[s["group"]] = min(fewest.get(s["group"], len(s["seeds"])), len(s["seeds"]))
    return sizes, fewest


def leaderboard_markdown(document: Mapping[str, Any]) -> str:
    """The leaderboard table, sorted by rank, with its legend and the unranked policies' reasons."""
    suite = document["suite"]
    groups = list(dict.fromkeys(s["group"] for s in suite["scenarios"]))
    rows = standings(document)
    sizes, fewest = _group_sizes(suite)
    columns = [f"{g} (n={sizes[g]})" for g in groups]
    header = ["Rank", "Policy", "Score", *columns, "Mean err.", "Max err.", "RMS current (A)", "Sat. %", "Term. %"]
    lines = [
        "| " + " | ".join(header) + " |",
        "|" + "|".join(["---:", ":---", "---:"] + ["---:"] * (len(header) - 3)) + "|",
    ]
    notes = []
    privileged = {name for name, entry in document["policies"].items() if is_privileged(entry)}
    for s in rows:
        summaries = list(s.groups.values())
        episodes = sum(g.episodes for g in summaries)
        terminated = sum(g.terminated_fraction * g.episodes for g in summaries) / episodes if episodes else math.nan
        cells = [
            str(s.rank) if s.rank is not None else "–",
            f"`{s.policy}`" + (" †" if s.policy in privileged else ""),
            f"{s.score:.2f}" if s.score is not None else "–",
            *(_mrad(s.groups[g].metrics["mean_abs_error"]) if g in s.groups else "–" for g in groups),
            f"{s.mean_abs_error * 1e3:.2f}" if not math.isnan(s.mean_abs_error) else "–",
            f"{s.max_abs_error * 1e3:.1f}" if not math.isnan(s.max_abs_error) else "–",
            f"{_mean([g.metrics['rms_current'].mean for g in summaries]):.1f}" if summaries else "–",
            f"{100 * _mean([g.metrics['saturation_fraction'].mean for g in summaries]):.1f}" if summaries else "–",
            f"{100 * terminated:.1f}" if summaries else "–",
        ]
        lines.append("| " + " | ".join(cells) + " |")
        if s.reason:
            notes.append(f"- `{s.policy}` is unranked: {s.reason}")
    legend = (
        f"Suite `{suite['name']}` version {suite['version']} (fingerprint `{suite['fingerprint']}`), "
        f"package {document['package_version']}, {len(document['episodes'])} episodes. "
        "Group columns: the paper's average tracking error mean|r − δ| in mrad over the group's n episodes, with "
        "its 95% stratified bootstrap interval [low, high] (rliable's estimator, each scenario a stratum; none "
        f"where a scenario has fewer than {MIN_RUNS} episodes). Score: mean over groups of the policy's rank in "
        "the group (by mean error, ties by max error); lower is better. Means equal to "
        f"{RANK_DIGITS} significant digits are tied: tied policies share a rank and are listed by name. Mean/Max "
        "err.: mean over groups of the group means of the average and maximum tracking errors (mrad). Sat.: steps "
        "at the current limit; Term.: episodes ended by |δ| > max angle."
    )
    if all(n < MIN_RUNS for n in fewest.values()):
        legend += " No group has episodes enough for an interval: a smoke check, not a measurement."
    if privileged & {s.policy for s in rows}:
        legend += (
            " †: uses privileged information (told each episode's true delay, which no real controller is): "
            "an oracle that shows the headroom, not a competitor."
        )
    if not document.get("complete", True):
        legend += " **Incomplete run.**"
    parts = [*lines, "", legend, *(["", *notes] if notes else [])]
    references = references_markdown(document, [s.policy for s in rows])
    if references:
        parts += ["", references.rstrip("\n")]
    return "\n".join(parts) + "\n"


def references_markdown(document: Mapping[str, Any], order: Sequence[str]) -> str:
    """The paper's two metrics on each named reference (its Tables 5-6 layout), policies in ``order``.

    The scenarios are :meth:`leaderboard.suite.Suite.tracking_scenarios`; each
    cell is ``max / mean`` absolute tracking error in mrad, averaged over the
    scenario's seeds. Empty when the suite has none of those scenarios.
    """
    from leaderboard.aggregate import summarize
    from leaderboard.suite import Suite

    scenarios = Suite.from_dict(document["suite"]).tracking_scenarios()
    if not scenarios:
        return ""
    by_scenario = summarize(document["episodes"], by="scenario")
    header = ["Policy", *(f"{s.reference} ({s.plant}, {s.condition})" for s in scenarios)]
    lines = ["| " + " | ".join(header) + " |", "|:---|" + "---:|" * len(scenarios)]
    for policy in order:
        cells = [f"`{policy}`"]
        for s in scenarios:
            summary = by_scenario.get((policy, s.name))
            if summary is None:
                cells.append("–")
            else:
                m = summary.metrics
                cells.append(f"{m['max_abs_error'].mean * 1e3:.1f} / {m['mean_abs_error'].mean * 1e3:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    legend = (
        "The paper's metrics on its references: maximum / average absolute tracking error (mrad), "
        "mean over each scenario's seeds, in leaderboard order."
    )
    return "\n".join([*lines, "", legend]) + "\n"


def summary_csv(document: Mapping[str, Any]) -> str:
    """Per (policy, group) and (policy, scenario): episodes, termination, each metric's mean, 95% low and high.

    The interval is the stratified bootstrap's (:mod:`leaderboard.intervals`), empty where there is none;
    numbers carry :data:`leaderboard.precision.STORED_DIGITS` significant digits.
    """
    from leaderboard.aggregate import summarize

    metrics = ("mean_abs_error", "max_abs_error", "rms_error", "rms_current", "saturation_fraction")
    header = ["level", "policy", "name", "episodes", "terminated_fraction"]
    header += [f"{m}_{part}" for m in metrics for part in ("mean", "low", "high")]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for level in ("group", "scenario"):
        for (policy, name), summary in summarize(document["episodes"], by=level).items():
            row = [level, policy, name, summary.episodes, stored(summary.terminated_fraction)]
            for m in metrics:
                interval = summary.metrics[m]
                row += [
                    stored(interval.mean),
                    "" if math.isnan(interval.low) else stored(interval.low),
                    "" if math.isnan(interval.high) else stored(interval.high),
                ]
            writer.writerow(row)
    return buffer.getvalue()


def readme_block(document: Mapping[str, Any], out: str | os.PathLike, readme_dir: str | os.PathLike) -> str:
    """The README's leaderboard section (markers included) for results in ``out``."""
    out = Path(out)
    relative = Path(os.path.relpath(out.resolve(), Path(readme_dir).resolve())).as_posix()
    figures = sorted(p.name for p in out.glob("*.png"))
    images = [f"![{name[:-4]}]({relative}/{name})" for name in figures if name.startswith("delay")]
    tracking = [f"[{name[:-4]}]({relative}/{name})" for name in figures if name.startswith("tracking")]
    parts = [
        START_MARKER,
        "<!-- generated by `sbw-leaderboard readme` from " + f"{relative}/results.json; do not edit by hand -->",
        "",
        leaderboard_markdown(document).rstrip("\n"),
        "",
        *images,
    ]
    if tracking:
        parts += ["", "Tracking of the top policies: " + ", ".join(tracking) + "."]
    parts += [
        "",
        "Add your policy with `sbw-leaderboard --policy NAME=model.zip` (a saved SB3 model or a zoo run folder) or "
        "`--policy NAME=package.module:factory` (`factory(env)` returns a Stable-Baselines3 `PolicyPredictor`): only "
        "it is scored, the shipped policies come from your result cache (kept per user, keyed on what each policy "
        "does; `--no-cache` scores everything). Per-episode results: "
        f"`{relative}/results.csv`; per-group and per-scenario means with 95% bootstrap intervals: "
        f"`{relative}/summary.csv`.",
        "",
        f"Regenerate: `sbw-leaderboard` then `sbw-leaderboard readme` (files in `{relative}/`).",
        END_MARKER,
    ]
    return "\n".join(parts) + "\n"


def update_readme(readme: str | os.PathLike, block: str) -> bool:
    """Replace the marked block of ``readme`` (appending the markers if absent); True if the file changed."""
    readme = Path(readme)
    text = readme.read_text(encoding="utf-8") if readme.exists() else ""
    start, end = text.find(START_MARKER), text.find(END_MARKER)
    if (start == -1) != (end == -1) or end < start:
        raise ValueError(f"{readme} must hold both {START_MARKER} and {END_MARKER}, in that order, or neither")
    if start == -1:
        new = text.rstrip("\n") + ("\n\n" if text.strip() else "") + block
    else:
        tail = text[end + len(END_MARKER) :]
        new = text[:start] + block.rstrip("\n") + (tail if tail.startswith("\n") else "\n" + tail)
    if new == text:
        return False
    atomic_write_text(readme, new)
    return True
