"""``network.png``: the mean tracking error against the packet loss rate, one panel per family.

From the network group's scenarios at one bus load (the loss sweep of
:data:`leaderboard.suite.NETWORK_CONDITIONS`: 0, 5, 10 and 20% of the
packets lost on both links, in bursts, at the network id's 40% load), each
policy's mean absolute error over the seeds with its 95% interval. One panel
per family (classical baselines, SB3 agents, other policies), the panels
sharing the error axis so that the families compare; the leaderboard's top
policies and the best of each family are highlighted in the colours and
markers they have in ``delay.png``, the rest are thin grey lines, and every
line is labelled at its end with its place in the leaderboard and its name.
Written atomically, as every figure (:func:`sbw_gym.files.atomic_path`).
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from leaderboard.aggregate import mean_interval
from leaderboard.plots import (
    _OTHERS_COLOR,
    FAMILIES,
    HIGHLIGHT,
    _error_bars,
    _log_error_axis,
    _place_end_labels,
    _pyplot,
    _save,
    highlighted_policies,
    policy_family,
    policy_styles,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FIGURE_NAME", "draw_network_figure", "loss_sweep", "network_figure"]

#: The figure's file name in the output folder.
FIGURE_NAME = "network.png"


def loss_sweep(scenarios: Sequence[Mapping[str, Any]]) -> tuple[dict[str, float], float | None]:
    """The network scenarios of the most common bus load, by name -> loss rate, and that load.

    A results file's scenario descriptions (``suite.scenarios``); only those
    with a loss rate (``packet_loss``, the networked ones) count. ({}, None)
    when no load has two loss rates.
    """
    by_load: dict[Any, dict[str, float]] = defaultdict(dict)
    for s in scenarios:
        if "packet_loss" in s:
            by_load[s.get("bus_load")][s["name"]] = float(s["packet_loss"])
    sweeps = {load: names for load, names in by_load.items() if len(set(names.values())) >= 2}
    if not sweeps:
        return {}, None
    load = max(sweeps, key=lambda key: len(set(sweeps[key].values())))
    return sweeps[load], load


def _seconds(delay: float | Sequence[float]) -> str:
    """A delay or a range of them (s) in ms: ``20-100 ms``."""
    if isinstance(delay, (list, tuple)):
        return f"{delay[0] * 1e3:g}-{delay[1] * 1e3:g} ms"
    return f"{delay * 1e3:g} ms"


def draw_network_figure(document: Mapping[str, Any], order: Sequence[str], highlight: int = HIGHLIGHT) -> Figure | None:
    """The network figure (see the module docstring); None if the suite has no loss sweep.

    Parameters
    ----------
    document
        A results document (``results.json``).
    order
        The policies to draw, by leaderboard rank; each is numbered by its place here.
    highlight
        How many of the top policies to highlight (:func:`leaderboard.plots.highlighted_policies`).
    """
    order = list(order)
    names, load = loss_sweep(document["suite"]["scenarios"])
    if not names:
        return None
    values: dict[tuple[str, float], list[float]] = defaultdict(list)
    for e in document["episodes"]:
        if e["scenario"] in names:
            values[(e["policy"], names[e["scenario"]])].append(e["metrics"]["mean_abs_error"])
    losses = sorted(set(names.values()))
    drawn = [p for p in order if any(values[(p, loss)] for loss in losses)]
    if not drawn:
        return None
    families = {p: policy_family(str(document["policies"].get(p, ""))) for p in order}
    styles = policy_styles(highlighted_policies(families, order, highlight))
    panels = [f for f in FAMILIES if any(families[p] == f for p in drawn)]
    plt = _pyplot()

    figure, axes = plt.subplots(
        1, len(panels), figsize=(6.2 * len(panels) + 0.4, 5.4), squeeze=False, sharey=True, layout="constrained"
    )
    labels: list[tuple[Any, float, float, str, str]] = []
    x_all = np.array(losses) * 100
    step = float(np.min(np.diff(x_all)))
    means_all: list[float] = []
    bars = []
    seeds = max(len(v) for v in values.values())
    for axis, family in zip(axes[0], panels, strict=True):
        members = [p for p in drawn if families[p] == family]
        bright = [p for p in members if p in styles]
        for policy in members:
            points = [(loss, mean_interval(values[(policy, loss)])) for loss in losses if values[(policy, loss)]]
            x = np.array([loss for loss, _ in points]) * 100
            mean = np.array([i.mean for _, i in points]) * 1e3
            means_all.extend(mean)
            label = f"{order.index(policy) + 1} {policy}"
            if policy not in styles:
                axis.plot(x, mean, "-", lw=0.9, color=_OTHERS_COLOR, zorder=1, gid=policy)
                labels.append((axis, x[-1], mean[-1], label, _OTHERS_COLOR))
                continue
            style = styles[policy]
            if seeds > 1:  # dodge the highlighted policies so that their interval bars do not hide each other
                x = x + 0.4 * step * (bright.index(policy) - (len(bright) - 1) / 2) / len(bright)
            axis.plot(x, mean, "-", lw=1.8, color=style.color, marker=style.marker, ms=5, zorder=3, gid=policy)
            low = np.array([i.low for _, i in points]) * 1e3
            high = np.array([i.high for _, i in points]) * 1e3
            if np.all(np.isfinite(low)):
                bars.append((axis, x, mean, low, high, style.color))
            labels.append((axis, x[-1], mean[-1], label, style.color))
        _log_error_axis(axis)
        axis.tick_params(labelleft=True)
        axis.set_xticks(x_all)
        span = x_all[-1] - x_all[0]
        axis.set_xlim(x_all[0] - 0.3 * step, x_all[-1] + 0.7 * span)
        axis.set_xlabel("packets lost on each link (%, in bursts)")
        axis.set_ylabel("mean |r − δ| (mrad)")
        interval = f"; mean and 95% interval over {seeds} seeds" if seeds > 1 else ""
        axis.set_title(f"{family}{interval}", fontsize=9, loc="left")
        axis.grid(True, which="major", alpha=0.3)
    _error_bars(axes[0][0], means_all, bars)
    bus = "no bus" if load is None else f"CAN bus {load:.0%} loaded"
    first = next(s for s in document["suite"]["scenarios"] if s["name"] in names)
    figure.suptitle(
        f"Mean tracking error against packet loss ({document['suite']['name']} v{document['suite']['version']}, "
        f"{bus}, command delay {_seconds(first['delay'])}, sensor link {_seconds(first.get('sensor_delay', 0))})",
        fontsize=10,
    )
    _place_end_labels(figure, labels)
    return figure


def network_figure(
    document: Mapping[str, Any], path: str | os.PathLike, order: Sequence[str], highlight: int = HIGHLIGHT
) -> bool:
    """Write :func:`draw_network_figure` to ``path``; False (nothing written) if the suite has no loss sweep."""
    figure = draw_network_figure(document, order, highlight)
    if figure is None:
        return False
    _save(figure, path)
    _pyplot().close(figure)
    return True
