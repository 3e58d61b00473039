"""The leaderboard's figures (PNG), readable with any number of policies.

- ``delay.png``: mean absolute tracking error against the delay, on the
  paper's ramp (the paper's Fig. 4) and on the seeded random references
  (mean and 95% interval over seeds), from the fixed-delay scenarios on the
  simulation plant. One row of panels per family (classical baselines, SB3
  agents, other policies), the rows sharing each column's error axis so the
  families compare. The leaderboard's top policies, and the best of each
  family, are highlighted, each with its own colour and marker and listed in
  the legend; the rest are thin grey lines. Every line is labelled at its end
  with its place in the leaderboard and its name.
- ``network.png``: mean absolute tracking error against the packet loss
  rate, from the network group (:mod:`leaderboard.network_plot`).
- ``tracking-<reference>.png``: the angle and the tracking error of the top
  policies on each named reference (:meth:`leaderboard.suite.Suite.tracking_scenarios`:
  the paper ramp on the sim plant at 90 ms, the bench references on the bench),
  first seed, as the run recorded it (re-simulated when resumed), each policy
  in the colour and marker it has in ``delay.png``, the dashed reference on top.

A curve equal to an earlier one (:func:`identical_curves`) would hide it: it
is drawn dashed, its dashes interleaved with those of the other copies so that
every colour shows, and its label says which policy it equals ("= lqr"). An
interval's lower end at or below the log axis's floor is cut there and marked
with a "v". Every figure is written atomically (:func:`sbw_gym.files.atomic_path`).
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from leaderboard.aggregate import mean_interval
from leaderboard.policies import AGENT_PREFIX
from leaderboard.suite import Scenario, Suite
from leaderboard.trajectories import record_trajectories
from sbw_gym.evaluation import Trajectory
from sbw_gym.files import atomic_path

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "FAMILIES",
    "HIGHLIGHT",
    "PolicyStyle",
    "delay_figure",
    "draw_delay_figure",
    "draw_tracking_figure",
    "highlighted_policies",
    "identical_curves",
    "policy_family",
    "policy_styles",
    "tracking_figures",
    "write_figures",
]

_SWEEP_REFERENCES = {
    "paper-ramp": "paper ramp (0.25 rad/s for 1 s)",
    "paper-ramp-v2": "paper ramp (0.175 rad/s for 1 s, eq. 2 friction)",
    "random": "seeded random references",
}

FAMILIES = ("classical baselines", "SB3 agents", "other policies")
"""The families the delay figure groups policies in, in the order of its rows."""


class PolicyStyle(NamedTuple):
    """How a highlighted policy is drawn: a colour and a marker of its own."""

    color: str
    marker: str


# Okabe and Ito's colour-blind safe qualitative palette without its yellow,
# which is too pale against white; each colour paired with its own marker so
# that a policy stays recognizable in greyscale too.
_STYLES = tuple(
    PolicyStyle(c, m)
    for c, m in zip(
        ("#000000", "#E69F00", "#56B4E9", "#009E73", "#0072B2", "#D55E00", "#CC79A7"),
        ("o", "s", "^", "D", "v", "P", "X"),
        strict=True,
    )
)
HIGHLIGHT = 5
"""How many of the leaderboard's top policies the delay figure highlights by default."""
_MAX_HIGHLIGHT = len(_STYLES) - (len(FAMILIES) - 1)
_OTHERS_COLOR = "0.62"
_LABEL_POINTS = 7.0


IDENTICAL_RTOL = 1e-3
"""Curves closer than this, relative to their largest magnitude, count as one: less than a pixel apart in these
figures (about 400 pixels span each axis), so that one would hide the other. The policies that agree on a scenario
agree far closer (``lqr-delay-estimate`` and ``lqr-delay-oracle`` on the bench: tracking errors within 8e-7 rad)."""


def identical_curves(curves: Mapping[str, np.ndarray], rtol: float = IDENTICAL_RTOL) -> dict[str, str]:
    """Policy -> the first policy before it in ``curves`` whose curve equals its own within ``rtol``.

    Within ``rtol`` means every point within ``rtol`` times the larger curve's
    largest magnitude (a curve's scale, so that points near zero do not count
    float noise as a difference). Curves of different shapes never match; NaNs
    match NaNs (a missing point in both).

    >>> identical_curves({"lqr": np.array([1.0, 2.0]), "oracle": np.array([1.0, 2.0 + 1e-6]), "pid": np.ones(2)})
    {'oracle': 'lqr'}
    """
    same: dict[str, str] = {}
    names = list(curves)
    for i, name in enumerate(names):
        values = np.asarray(curves[name], dtype=float)
        for earlier in names[:i]:
            other = np.asarray(curves[earlier], dtype=float)
            if other.shape != values.shape or not np.array_equal(np.isnan(values), np.isnan(other)):
                continue
            finite = ~np.isnan(values)
            scale = max(np.max(np.abs(values[finite]), initial=0.0), np.max(np.abs(other[finite]), initial=0.0))
            if np.all(np.abs(values[finite] - other[finite]) <= rtol * scale):
                same[name] = same.get(earlier, earlier)
                break
    return same


def _copy_dashes(same: Mapping[str, str], policy: str, order: Sequence[str]) -> tuple[float, tuple[float, float]]:
    """The dash pattern of ``policy``, the j-th of m copies of one curve: its dashes fill the j-th gap of m+1."""
    original = same[policy]
    copies = [p for p in order if same.get(p) == original]
    j, m = copies.index(policy) + 1, len(copies)
    return (4.0 * (j - 1), (4.0, 4.0 * m))


def _save(figure: Figure, path: str | os.PathLike) -> None:
    """``figure`` as a PNG at ``path``, written atomically (an interrupted write leaves the previous file whole)."""
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=110, format="png")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def policy_family(entry: str) -> str:
    """The family (one of :data:`FAMILIES`) of a policy, from its entry string.

    >>> policy_family("baselines.factories:lqr"), policy_family("agent:ppo-plain"), policy_family("mine:make")
    ('classical baselines', 'SB3 agents', 'other policies')
    """
    if entry.startswith(AGENT_PREFIX):
        return FAMILIES[1]
    if entry.partition(":")[0].split(".")[0] == "baselines":
        return FAMILIES[0]
    return FAMILIES[2]


def highlighted_policies(families: Mapping[str, str], order: Sequence[str], highlight: int = HIGHLIGHT) -> list[str]:
    """The first ``highlight`` policies of ``order`` and the best of every other family, in ``order``.

    Parameters
    ----------
    families
        Policy -> family (:func:`policy_family`); a policy missing here counts
        as one of the "other policies".
    order
        The policies by leaderboard rank.
    highlight
        How many of the top policies to highlight, 1 to 5 (with the best of
        up to two more families that makes at most 7, one per colour).
    """
    if not 1 <= highlight <= _MAX_HIGHLIGHT:
        raise ValueError(f"highlight must be in [1, {_MAX_HIGHLIGHT}], got {highlight!r}")
    chosen = list(order)[:highlight]
    seen = {families.get(p, FAMILIES[2]) for p in chosen}
    for policy in list(order)[highlight:]:
        family = families.get(policy, FAMILIES[2])
        if family not in seen:
            seen.add(family)
            chosen.append(policy)
    return chosen


def policy_styles(policies: Sequence[str]) -> dict[str, PolicyStyle]:
    """A distinct (colour, marker) pair for each of up to 7 ``policies``, by position.

    The i-th policy always gets the i-th pair, so a figure drawing the first
    few policies of :func:`highlighted_policies` draws them as the delay figure does.
    """
    if len(policies) > len(_STYLES):
        raise ValueError(f"policies must hold at most {len(_STYLES)} names (one per colour), got {len(policies)}")
    if len(set(policies)) != len(policies):
        raise ValueError(f"policies must not repeat a name, got {list(policies)}")
    return dict(zip(policies, _STYLES, strict=False))


def _sweep_scenarios(scenarios: Sequence[Mapping[str, Any]], reference: str) -> dict[str, float]:
    return {
        s["name"]: float(s["delay"])
        for s in scenarios
        if s["plant"] == "sim"
        and s["reference"] == reference
        and not isinstance(s["delay"], list)
        and s["delay_jitter"] == 0
        and s["group"] in ("paper", "delay-sweep")
    }


def _spread_labels(wanted: Sequence[float], gap: float, low: float, high: float) -> np.ndarray:
    """Positions near ``wanted`` (any order), at least ``gap`` apart and within [low, high] where they fit."""
    wanted = np.asarray(wanted, dtype=float)
    order = np.argsort(wanted)
    placed = wanted[order].copy()
    if len(placed):
        placed[0] = max(placed[0], low)
    for i in range(1, len(placed)):
        placed[i] = max(placed[i], placed[i - 1] + gap)
    overflow = placed[-1] - high if len(placed) else 0.0
    if overflow > 0:
        placed[-1] -= overflow
        for i in range(len(placed) - 2, -1, -1):
            placed[i] = min(placed[i], placed[i + 1] - gap)
        placed = placed + max(0.0, low - placed[0])
    result = np.empty_like(placed)
    result[order] = placed
    return result


def draw_delay_figure(document: Mapping[str, Any], order: Sequence[str], highlight: int = HIGHLIGHT) -> Figure | None:
    """The delay figure (see the module docstring) as a matplotlib Figure; None if the suite has no delay sweep.

    Parameters
    ----------
    document
        A results document (``results.json``).
    order
        The policies to draw, by leaderboard rank; each is numbered by its
        place here.
    highlight
        How many of the top policies to highlight (:func:`highlighted_policies`).

    Returns
    -------
    Figure or None
        The caller saves and closes it. None when no reference has at least
        two fixed delays.
    """
    order = list(order)
    families = {p: policy_family(str(document["policies"].get(p, ""))) for p in order}
    styles = policy_styles(highlighted_policies(families, order, highlight))
    scenarios = document["suite"]["scenarios"]
    panels = {r: _sweep_scenarios(scenarios, r) for r in _SWEEP_REFERENCES}
    panels = {r: names for r, names in panels.items() if len(set(names.values())) >= 2}
    if not panels:
        return None
    values: dict[tuple[str, str, float], list[float]] = defaultdict(list)
    for e in document["episodes"]:
        for reference, names in panels.items():
            if e["scenario"] in names:
                values[(reference, e["policy"], names[e["scenario"]])].append(e["metrics"]["mean_abs_error"])
    drawn = {p for (_, p, _) in values}
    rows = [f for f in FAMILIES if any(families[p] == f and p in drawn for p in order)]
    if not rows:
        return None
    plt = _pyplot()

    # each row tall enough for its family's line labels to fit beside one another
    heights = [max(3.2, 0.9 + 1.25 * _LABEL_POINTS / 72 * sum(families[p] == f for p in order)) for f in rows]
    figure, axes = plt.subplots(
        len(rows),
        len(panels),
        figsize=(6.6 * len(panels) + 0.4, sum(heights) + 1.4),
        squeeze=False,
        sharex="col",
        sharey="col",
        layout="constrained",
        gridspec_kw={"height_ratios": heights},
    )
    labels: list[tuple[Any, float, float, str, str]] = []
    for column, (reference, names) in enumerate(panels.items()):
        delays = sorted(set(names.values()))
        delays_ms = np.array(delays) * 1e3
        seeds = max(len(v) for (r, _, _), v in values.items() if r == reference)
        step = float(np.min(np.diff(delays_ms)))
        column_means: list[float] = []
        bars: list[tuple[Any, np.ndarray, np.ndarray, np.ndarray, np.ndarray, str]] = []
        series = {
            p: np.array([mean_interval(values[(reference, p, d)]).mean if values[(reference, p, d)] else np.nan
                         for d in delays])
            for p in order
            if any(values[(reference, p, d)] for d in delays)
        }  # fmt: skip
        same = identical_curves(series)
        for row, family in enumerate(rows):
            axis = axes[row][column]
            members = [p for p in order if families[p] == family]
            bright = [p for p in members if p in styles]
            for policy in members:
                points = [
                    (d, mean_interval(values[(reference, policy, d)])) for d in delays if values[(reference, policy, d)]
                ]
                if not points:
                    continue
                x = np.array([d for d, _ in points]) * 1e3
                mean = np.array([i.mean for _, i in points]) * 1e3
                column_means.extend(mean)
                place = order.index(policy) + 1
                label = f"{place} {policy}" + (f" (= {same[policy]})" if policy in same else "")
                dashes = {"linestyle": _copy_dashes(same, policy, order)} if policy in same else {}
                if policy not in styles:
                    axis.plot(x, mean, "-", lw=0.9, color=_OTHERS_COLOR, zorder=1, gid=policy, **dashes)
                    labels.append((axis, x[-1], mean[-1], label, _OTHERS_COLOR))
                    continue
                style = styles[policy]
                if seeds > 1:
                    # dodge the highlighted policies in delay so that their interval bars do not hide each other
                    x = x + 0.5 * step * (bright.index(policy) - (len(bright) - 1) / 2) / len(bright)
                # a copy's markers larger and hollow, around those of the curve it equals
                copy = {"ms": 8, "mfc": "none", "mew": 1.3} if policy in same else {"ms": 5}
                axis.plot(x, mean, lw=1.8, color=style.color, marker=style.marker, zorder=3, gid=policy,
                          **{"linestyle": "-", **dashes}, **copy)  # fmt: skip
                low = np.array([i.low for _, i in points]) * 1e3
                high = np.array([i.high for _, i in points]) * 1e3
                if np.all(np.isfinite(low)):
                    bars.append((axis, x, mean, low, high, style.color))
                labels.append((axis, x[-1], mean[-1], label, style.color))
            _log_error_axis(axis)
            axis.tick_params(labelbottom=True)
            axis.set_xlabel("delay τ (ms)")
            axis.set_ylabel("mean |r − δ| (mrad)")
            interval = f"; mean and 95% interval over {seeds} seeds" if seeds > 1 else ""
            axis.set_title(f"{family}: {_SWEEP_REFERENCES[reference]}{interval}", fontsize=9, loc="left")
            axis.grid(True, which="major", alpha=0.3)
            axis.grid(True, which="minor", axis="y", alpha=0.12)
            axis.set_xticks(delays_ms)
        span = delays_ms[-1] - delays_ms[0]
        # room on the right of each panel for the labels at the lines' ends
        axes[0][column].set_xlim(delays_ms[0] - 0.3 * step, delays_ms[-1] + 0.6 * span)
        _error_bars(axes[0][column], column_means, bars)
    handles = [
        plt.Line2D([], [], color=s.color, marker=s.marker, lw=1.8, ms=5, label=f"{order.index(p) + 1}  {p}")
        for p, s in styles.items()
    ]
    handles.append(plt.Line2D([], [], color=_OTHERS_COLOR, lw=0.9, label="others: thin grey, labelled at the end"))
    figure.legend(
        handles=handles,
        loc="outside lower center",
        ncols=min(len(handles), 4),
        fontsize=8,
        title="highlighted: leaderboard place, policy (the top ones and the best of each family)",
        title_fontsize=8,
        frameon=False,
    )
    figure.suptitle(
        f"Mean tracking error against delay ({document['suite']['name']} v{document['suite']['version']}, "
        "sim plant, controllers designed for the true delay)",
        fontsize=10,
    )
    _place_end_labels(figure, labels)
    return figure


def _log_error_axis(axis: Any) -> None:
    """Make ``axis``'s y a log scale of errors, ticked at 1, 2 and 5 of each decade."""
    from matplotlib import ticker

    axis.set_yscale("log")
    axis.yaxis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
    axis.yaxis.set_minor_formatter(ticker.NullFormatter())


def _error_bars(limits: Any, means: Sequence[float], bars: Sequence[tuple]) -> None:
    """Set the y range of ``limits`` (an axis; those sharing its y follow) and draw the interval ``bars``.

    The range holds every mean and interval, except lower ends far below the smallest mean (at or below zero,
    say): those are cut at the floor, a tenth of the smallest mean, and marked there. ``bars`` holds
    ``(axis, x, mean, low, high, color)``.
    """
    positive = [m for m in means if m > 0]
    if not positive:
        return
    lows = [v for *_, low, _, _ in bars for v in low if v > 0]
    highs = [v for *_, high, _ in bars for v in high]
    floor = min(positive) / 10
    bottom = max(min([*positive, *lows]) / 1.3, floor)
    limits.set_ylim(bottom, max([*positive, *highs]) * 1.3)
    for axis, x, mean, low, high, color in bars:
        cut = low < bottom
        shown = np.where(cut, bottom, low)
        axis.errorbar(x, mean, yerr=[mean - shown, high - mean], fmt="none", ecolor=color, elinewidth=1.0,
                      capsize=2.5, zorder=2)  # fmt: skip
        if cut.any():
            axis.plot(x[cut], np.full(cut.sum(), bottom), "v", color=color, ms=5, clip_on=False, zorder=2)


def _place_end_labels(figure: Figure, labels: Sequence[tuple[Any, float, float, str, str]]) -> None:
    """Write each line's label right of its end, nudged apart vertically so that none overlaps another."""
    figure.canvas.draw()  # fixes the layout, so the axes' heights in points are known
    by_axis: dict[Any, list[tuple[float, float, str, str]]] = defaultdict(list)
    for axis, x, y, text, color in labels:
        by_axis[axis].append((x, y, text, color))
    for axis, entries in by_axis.items():
        bottom, top = (np.log10(v) for v in axis.get_ylim())
        height = axis.get_window_extent().height * 72 / figure.dpi
        gap = (top - bottom) * 1.15 * _LABEL_POINTS / height
        wanted = np.log10(np.clip([y for _, y, _, _ in entries], 10**bottom, 10**top))
        placed = _spread_labels(wanted, gap, bottom + gap / 2, top - gap / 2)
        left, right = axis.get_xlim()
        x_text = max(x for x, _, _, _ in entries) + 0.05 * (right - left)
        for (x, y, text, color), where in zip(entries, placed, strict=True):
            weight = "normal" if color == _OTHERS_COLOR else "bold"
            axis.plot([x, x_text], [y, 10**where], "-", lw=0.5, color=color, alpha=0.6, zorder=0)
            axis.text(
                x_text, 10**where, f" {text}", fontsize=_LABEL_POINTS, color=color, va="center", fontweight=weight
            )


def delay_figure(
    document: Mapping[str, Any], path: str | os.PathLike, order: Sequence[str], highlight: int = HIGHLIGHT
) -> bool:
    """Write :func:`draw_delay_figure` to ``path``; False (nothing written) if the suite has no delay sweep."""
    figure = draw_delay_figure(document, order, highlight)
    if figure is None:
        return False
    _save(figure, path)
    _pyplot().close(figure)
    return True


def draw_tracking_figure(scenario: Scenario, seed: int, curves: Mapping[str, Trajectory]) -> Figure:
    """The angle and the tracking error of each policy in ``curves`` on one scenario, as a matplotlib Figure.

    Parameters
    ----------
    scenario, seed
        What the curves are an episode of (for the title).
    curves
        Policy -> trajectory, the leaderboard's first policies in order (at
        most 7): the i-th is drawn in the i-th colour and marker
        (:func:`policy_styles`), as in the delay figure.

    Returns
    -------
    Figure
        The caller saves and closes it.
    """
    if not curves:
        raise ValueError("curves must hold at least one policy's trajectory, got none")
    styles = policy_styles(list(curves))
    plt = _pyplot()
    figure, (angle_axis, error_axis) = plt.subplots(
        2, 1, figsize=(8, 6), sharex=True, gridspec_kw={"height_ratios": [3, 2]}, layout="constrained"
    )
    first = next(iter(curves.values()))
    # the reference on top of the curves, which follow it closely enough to hide it: dark dashes on a white halo
    angle_axis.plot(first.time, first.reference, color="white", lw=3.0, alpha=0.85, zorder=9)
    angle_axis.plot(first.time, first.reference, color="0.1", lw=1.2, dashes=(5, 3), label="reference r", zorder=10)
    # judged on the errors, the smaller curves: within a pixel there, within one in the angle panel too
    same = identical_curves({p: np.asarray(t.reference) - np.asarray(t.angle) for p, t in curves.items()})
    for place, (policy, trajectory) in enumerate(curves.items(), start=1):
        style = styles[policy]
        samples = len(trajectory.time)
        # markers thinned out and staggered between policies, so that they mark the lines without hiding them
        every = ((place - 1) * max(samples // 60, 1), max(samples // 12, 1))
        line = {"color": style.color, "marker": style.marker, "ms": 5, "markevery": every, "gid": policy}
        if policy in same:
            line["linestyle"] = _copy_dashes(same, policy, list(curves))
        label = f"{place}  {policy}" + (f" (= {same[policy]})" if policy in same else "")
        angle_axis.plot(trajectory.time, trajectory.angle, lw=1.2, label=label, **line)
        error_axis.plot(trajectory.time, (trajectory.reference - trajectory.angle) * 1e3, lw=1.0, **line)
    angle_axis.set_ylabel("front-wheel angle δ (rad)")
    angle_axis.set_title(
        f"{scenario.reference}: the leaderboard's top {len(curves)}, {scenario.plant} plant, "
        f"τ = {scenario.fixed_delay * 1e3:.0f} ms, seed {seed}",
        fontsize=10,
    )
    angle_axis.legend(fontsize=8, title="leaderboard place, policy", title_fontsize=8)
    error_axis.set_ylabel("error r − δ (mrad)")
    error_axis.set_xlabel("time t (s)")
    for axis in (angle_axis, error_axis):
        axis.grid(True, alpha=0.3)
    return figure


def tracking_figures(
    document: Mapping[str, Any],
    out: str | os.PathLike,
    top: Sequence[str],
    trajectories: Mapping[tuple[str, str], tuple[int, Trajectory]] | None = None,
) -> tuple[list[Path], list[str]]:
    """One figure per named reference with the ``top`` policies; (paths written, warnings).

    The scenarios are :meth:`Suite.tracking_scenarios`, at their first seed;
    ``trajectories`` ((policy, scenario) -> (seed, trajectory), as the run
    recorded them) are used where they hold that seed, the rest re-simulated.
    ``top``: the leaderboard's first policies, in order (at most 7; see
    :func:`draw_tracking_figure`).
    """
    out = Path(out)
    policy_styles(list(top))  # refuses too many or repeated names before anything is simulated
    plt = _pyplot()
    written, warnings = [], []
    trajectories = trajectories or {}
    for scenario in Suite.from_dict(document["suite"]).tracking_scenarios():
        seed = scenario.seeds[0]
        curves = {}
        for policy in top:
            recorded = trajectories.get((policy, scenario.name))
            if recorded is not None and recorded[0] == seed:
                curves[policy] = recorded[1]
                continue
            try:
                curves[policy] = record_trajectories(document["policies"][policy], scenario, (seed,))[0].trajectory
            except Exception as error:
                warnings.append(f"tracking plot: {policy} on {scenario.name}: {type(error).__name__}: {error}")
        if not curves:
            continue
        figure = draw_tracking_figure(scenario, seed, curves)
        path = out / f"tracking-{scenario.reference}.png"
        _save(figure, path)
        plt.close(figure)
        written.append(path)
    return written, warnings


def write_figures(
    document: Mapping[str, Any],
    out: str | os.PathLike,
    order: Sequence[str],
    top: int = 3,
    trajectories: Mapping[tuple[str, str], tuple[int, Trajectory]] | None = None,
) -> tuple[list[Path], list[str]]:
    """Every figure into ``out``; (paths written, warnings).

    Parameters
    ----------
    document
        A results document (``results.json``).
    out
        The folder to write into (made if missing).
    order
        The policies by leaderboard rank.
    top
        How many of the first policies the tracking figures show, 1 to 5; the
        delay figure highlights :data:`HIGHLIGHT` of them, so that each of
        these keeps its colour and marker from one figure to the other.
    trajectories
        (policy, scenario) -> (seed, trajectory) as the run recorded them;
        the tracking figures re-simulate what is missing.
    """
    if not 1 <= top <= HIGHLIGHT:
        raise ValueError(f"top must be in [1, {HIGHLIGHT}], got {top!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if delay_figure(document, out / "delay.png", order):
        written.append(out / "delay.png")
    from leaderboard.network_plot import FIGURE_NAME, network_figure

    if network_figure(document, out / FIGURE_NAME, order):
        written.append(out / FIGURE_NAME)
    paths, warnings = tracking_figures(document, out, list(order)[:top], trajectories)
    return written + paths, warnings
