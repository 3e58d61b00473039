"""The leaderboard's figures (PNG).

- ``delay.png``: mean absolute tracking error against the delay for every
  policy, on the paper's ramp (the paper's Fig. 4) and on the seeded random
  references (mean and 95% interval over seeds), from the fixed-delay
  scenarios on the simulation plant.
- ``tracking-<reference>.png``: the angle and the tracking error of the top
  policies on each named reference (:meth:`leaderboard.suite.Suite.tracking_scenarios`:
  the paper ramp on the sim plant at 90 ms, the bench references on the bench),
  first seed, as the run recorded it (re-simulated when resumed).
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from leaderboard.aggregate import mean_interval
from leaderboard.runner import record_trajectories
from leaderboard.suite import Suite
from sbw_gym.evaluation import Trajectory

__all__ = ["delay_figure", "tracking_figures", "write_figures"]

_SWEEP_REFERENCES = {"paper-ramp": "paper ramp (0.25 rad/s for 1 s)", "random": "seeded random references"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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


def delay_figure(document: Mapping[str, Any], path: str | os.PathLike, order: Sequence[str]) -> bool:
    """Mean error against delay for every policy in ``order``; False if the suite has no delay sweep."""
    scenarios = document["suite"]["scenarios"]
    panels = {r: _sweep_scenarios(scenarios, r) for r in _SWEEP_REFERENCES}
    panels = {r: names for r, names in panels.items() if len(set(names.values())) >= 2}
    if not panels:
        return False
    values: dict[tuple[str, str, float], list[float]] = defaultdict(list)
    for e in document["episodes"]:
        for reference, names in panels.items():
            if e["scenario"] in names:
                values[(reference, e["policy"], names[e["scenario"]])].append(e["metrics"]["mean_abs_error"])
    plt = _pyplot()
    figure, axes = plt.subplots(1, len(panels), figsize=(5.6 * len(panels) + 1.4, 4.6), squeeze=False)
    colors = plt.get_cmap("tab10")
    for axis, (reference, names) in zip(axes[0], panels.items(), strict=True):
        delays = sorted(set(names.values()))
        seeds = max(len(v) for (r, _, _), v in values.items() if r == reference)
        spread = 1.2 if seeds > 1 else 0.0
        for index, policy in enumerate(order):
            points = [
                (d, mean_interval(values[(reference, policy, d)])) for d in delays if values[(reference, policy, d)]
            ]
            if not points:
                continue
            # offset the policies a little in delay so that their interval bars do not hide each other
            x = np.array([d for d, _ in points]) * 1e3 + spread * (index - (len(order) - 1) / 2)
            mean = np.array([i.mean for _, i in points]) * 1e3
            color = colors(index % 10)
            style = "-" if index < 10 else "--"
            axis.plot(x, mean, style, marker="o", ms=4, color=color, label=policy)
            low = np.array([i.low for _, i in points]) * 1e3
            high = np.array([i.high for _, i in points]) * 1e3
            if np.all(np.isfinite(low)):
                below = mean - np.maximum(low, 1e-3)
                axis.errorbar(
                    x, mean, yerr=[below, high - mean], fmt="none", ecolor=color, elinewidth=0.8, capsize=2, alpha=0.7
                )
        axis.set_yscale("log")
        axis.set_xlabel("delay τ (ms)")
        axis.set_ylabel("mean |r − δ| (mrad)")
        interval = f", mean and 95% interval over {seeds} seeds" if seeds > 1 else ""
        axis.set_title(f"{_SWEEP_REFERENCES[reference]}{interval}", fontsize=10)
        axis.grid(True, which="major", alpha=0.3)
    axes[0][-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    figure.suptitle(
        f"Mean tracking error against delay ({document['suite']['name']} v{document['suite']['version']}, "
        "sim plant, controllers designed for the true delay)",
        fontsize=10,
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return True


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
    """
    out = Path(out)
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
        figure, (angle_axis, error_axis) = plt.subplots(
            2, 1, figsize=(8, 6), sharex=True, gridspec_kw={"height_ratios": [3, 2]}
        )
        first = next(iter(curves.values()))
        angle_axis.plot(first.time, first.reference, "k--", lw=1.2, label="reference r")
        for policy, trajectory in curves.items():
            angle_axis.plot(trajectory.time, trajectory.angle, lw=1.2, label=policy)
            error_axis.plot(trajectory.time, (trajectory.reference - trajectory.angle) * 1e3, lw=1.0, label=policy)
        angle_axis.set_ylabel("front-wheel angle δ (rad)")
        angle_axis.set_title(
            f"{scenario.reference}: top {len(curves)} policies, {scenario.plant} plant, "
            f"τ = {scenario.fixed_delay * 1e3:.0f} ms, seed {seed}",
            fontsize=10,
        )
        angle_axis.legend(fontsize=8)
        error_axis.set_ylabel("error r − δ (mrad)")
        error_axis.set_xlabel("time t (s)")
        for axis in (angle_axis, error_axis):
            axis.grid(True, alpha=0.3)
        figure.tight_layout()
        path = out / f"tracking-{scenario.reference}.png"
        figure.savefig(path, dpi=110)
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
    """Every figure into ``out``; (paths written, warnings). ``order``: policies by rank."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if delay_figure(document, out / "delay.png", order):
        written.append(out / "delay.png")
    paths, warnings = tracking_figures(document, out, list(order)[:top], trajectories)
    return written + paths, warnings
