"""The figures of the study (matplotlib, Agg backend), each written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.reproduction.experiments import (
    BENCH_INPUTS,
    DEFAULT_LAW,
    DESIGNS,
    FIXED,
    MATCHED,
    NO_FRICTION,
    PAPER_LAW,
    Study,
)
from baselines.reproduction.paper import BENCH_RESULTS, IMC_ND_SETTLED_ERROR, SIM_RESULTS
from baselines.reproduction.readings import Candidate
from baselines.reproduction.sensitivity import Reading, Sensitivity
from sbw_gym.files import atomic_path

__all__ = ["LABELS", "make_figures"]

LABELS = {
    "imc-allpole": "IMC$_d$ (all-pole)",
    "imc-nodelay": "IMC$_{nd}$",
    "pid": "PID",
    "imc-pade": "IMC Pade",
    "imc-taylor": "IMC Taylor",
    "imc-nodelay-filters": "IMC, delay-free filters (ours)",
    "smith-pid": "Smith-PID",
    "lqr": "predictor LQR",
}
COLORS = {
    "imc-allpole": "tab:blue",
    "imc-nodelay": "tab:orange",
    "pid": "tab:green",
    "imc-pade": "tab:red",
    "imc-taylor": "tab:purple",
    "imc-nodelay-filters": "tab:olive",
    "smith-pid": "tab:brown",
    "lqr": "tab:gray",
}
LAW_LABELS = {DEFAULT_LAW: "stick-slip", PAPER_LAW: "Coulomb, eq. 2 (the paper's)", NO_FRICTION: "no friction"}
LAW_STYLES = {DEFAULT_LAW: "-", PAPER_LAW: "--", NO_FRICTION: ":"}


def _save(fig, path: Path) -> None:
    with atomic_path(path) as temporary:
        fig.savefig(temporary, dpi=110, bbox_inches="tight", format="png")


def _tracking(panels: dict[str, dict], names, title: str, path: Path) -> None:
    """The angle in the first panel's runs, and the error in each (the paper's max error of each marked).

    ``panels`` maps a friction law to its runs (controller -> recorded Run).
    """
    import matplotlib.pyplot as plt

    laws = list(panels)
    fig, axes = plt.subplots(1 + len(laws), 1, figsize=(10, 3.2 * (1 + len(laws))), sharex=True)
    top = axes[0]
    runs = panels[laws[0]]
    first = runs[names[0]].trajectory
    top.plot(first.time, first.reference, "k--", lw=1.5, label="reference")
    for name in names:
        tr = runs[name].trajectory
        top.plot(tr.time, tr.angle, color=COLORS[name], label=LABELS[name])
    top.set_ylabel("front-wheel angle (rad)")
    top.set_title(f"{title}\nangle, {LAW_LABELS[laws[0]]} friction")
    top.legend(loc="lower right")
    top.grid(alpha=0.3)
    for ax, law in zip(axes[1:], laws, strict=True):
        for name in names:
            tr = panels[law][name].trajectory
            ax.plot(tr.time, tr.reference - tr.angle, color=COLORS[name], label=LABELS[name])
            ax.axhline(SIM_RESULTS[name][0], color=COLORS[name], ls=":", lw=1.2)
        if "imc-nodelay" in names:
            ax.hlines(IMC_ND_SETTLED_ERROR, 2.0, 5.0, color=COLORS["imc-nodelay"], ls="-.", lw=1.5,
                      label="paper: IMC$_{nd}$ error over 2-5 s")  # fmt: skip
        ax.set_ylabel("error r - $\\delta$ (rad)")
        ax.set_title(f"tracking error, {LAW_LABELS[law]} friction (dotted: the paper's max |e| of each)")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _sweep(panels: dict[str, dict[str, dict]], delays, names, title: str, path: Path) -> None:
    """Mean error against the plant delay, one panel per sweep design.

    ``panels`` maps a panel title to {line label: (line style, controller -> runs per delay)}.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=(8 * len(panels), 6), sharey=True, squeeze=False)
    delays_ms = np.asarray(delays) * 1e3
    for ax, (panel, lines) in zip(axes[0], panels.items(), strict=True):
        for name in names:
            for label, (style, sweep) in lines.items():
                means = [run.mean_error for run in sweep[name]]
                ax.plot(delays_ms, means, style, marker="o" if style == "-" else None, color=COLORS[name], ms=4,
                        lw=1.1 if style == ":" else 1.6, label=f"{LABELS[name]}, {label}")  # fmt: skip
            ax.plot(90, SIM_RESULTS[name][1], "*", color=COLORS[name], ms=15, mec="k", label=f"{LABELS[name]}: paper")
        ax.axvline(90, color="k", lw=0.8, ls="--")
        ax.set_xlabel("plant delay $\\tau$ (ms)")
        ax.set_title(panel, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("mean tracking error (rad)")
    axes[0, -1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _bench(study: Study, path: Path) -> None:
    import matplotlib.pyplot as plt

    names = ("imc-allpole", "imc-nodelay", "pid")
    laws = [law for law in study.laws if law in study.bench]
    fig, axes = plt.subplots(len(laws), 2, figsize=(12, 4.2 * len(laws)), squeeze=False)
    x = np.arange(len(BENCH_INPUTS))
    width = 0.26
    for row, law in zip(axes, laws, strict=True):
        for index, (ax, metric) in enumerate(zip(row, ("maximum", "mean"), strict=True)):
            for j, name in enumerate(names):
                runs = study.bench[law]
                ours = [(runs[ref][name].max_error, runs[ref][name].mean_error)[index] for ref in BENCH_INPUTS]
                paper = [BENCH_RESULTS[ref][name][index] for ref in BENCH_INPUTS]
                offset = (j - 1) * width
                ax.bar(x + offset, ours, width, color=COLORS[name], label=f"{LABELS[name]} (ours)")
                ax.plot(x + offset, paper, "k_", ms=18, mew=2.5, label="paper (Tables 5-6)" if j == 0 else None)
            ax.set_xticks(x, [ref.replace("bench-", "") for ref in BENCH_INPUTS])
            ax.set_ylabel(f"{metric} tracking error (rad)")
            ax.set_title(f"Bench preset, {LAW_LABELS[law]} friction: {metric} error")
            ax.grid(alpha=0.3, axis="y")
            ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _sensitivity(sensitivity: Sensitivity, path: Path) -> None:
    """Each factor's levels against each controller's max and mean error, the paper's as dotted lines."""
    import matplotlib.pyplot as plt

    factors = sensitivity.factors
    fig, axes = plt.subplots(len(factors), 2, figsize=(11, 2.9 * len(factors)), squeeze=False)
    for row, factor in zip(axes, factors, strict=True):
        for index, (ax, metric) in enumerate(zip(row, ("max", "mean"), strict=True)):
            for law in sensitivity.laws:
                fits = [sensitivity.default(law), *sensitivity.of_factor(factor.name, law)]
                fits.sort(key=lambda f: getattr(f.reading, factor.field))
                levels = [getattr(f.reading, factor.field) for f in fits]
                for name in SIM_RESULTS:
                    values = [f.errors[name][index] for f in fits]
                    ax.plot(levels, values, LAW_STYLES[law], marker="o", ms=3.5, color=COLORS[name],
                            label=f"{LABELS[name]}, {LAW_LABELS[law]}")  # fmt: skip
            for name in SIM_RESULTS:
                ax.axhline(SIM_RESULTS[name][index], color=COLORS[name], ls=":", lw=1.0)
            ax.axvline(getattr(Reading.default(DEFAULT_LAW), factor.field), color="0.5", lw=7, alpha=0.3)
            if factor.field in ("physics_step", "max_current"):
                ax.set_xscale("log")
            ax.set_xlabel(f"{factor.name} ({factor.unit}); grey band: the default reading")
            ax.set_ylabel(f"{metric} error (rad)")
            ax.grid(alpha=0.3)
    axes[0, 0].set_title("maximum error at 90 ms (dotted: the paper's)")
    axes[0, 1].set_title("mean error at 90 ms (dotted: the paper's)")
    fig.suptitle("Sensitivity: one factor at a time (solid: stick-slip, dashed: Coulomb, eq. 2)", y=1.005)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, bbox_to_anchor=(0.5, -0.06))
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


#: The sweep designs' panel titles.
DESIGN_TITLES = {
    FIXED: "every controller designed for 90 ms at every plant delay",
    MATCHED: "nominal model's delay = the plant's, the 90 ms tunings (lambda, PID gains)",
}


def make_figures(
    study: Study,
    out: Path,
    sensitivity: Sensitivity | None = None,
    best: tuple[str, str, dict] | None = None,
    candidates: list[Candidate] | None = None,
    chosen: Candidate | None = None,
) -> list[Path]:
    """Write every figure into ``out``; returns their paths.

    ``best`` is (a label of the whole paper's best-supported reading, its friction law, its recorded runs), for
    the Fig. 3 analogue under that reading; ``candidates`` the readings judged, whose sweeps at ``chosen``'s
    reading (under each law and design) give the Figs. 4 and 6 analogues there.
    """
    import matplotlib

    matplotlib.use("Agg")
    paths = {
        "fig3": out / "fig3_tracking_90ms.png",
        "fig4": out / "fig4_mean_error_vs_delay.png",
        "fig5": out / "fig5_approximations_90ms.png",
        "fig6": out / "fig6_approximations_vs_delay.png",
        "bench": out / "tables5_6_bench.png",
    }
    three = ("imc-allpole", "imc-nodelay", "pid")
    approx = ("imc-allpole", "imc-pade", "imc-taylor")
    sim = {law: study.sim[law] for law in study.laws}
    default_panels = {
        DESIGN_TITLES[d]: {LAW_LABELS[v]: (LAW_STYLES[v], study.sweep[d][v]) for v in study.variants} for d in DESIGNS
    }
    _tracking(sim, three, "Fig. 3 analogue: paper ramp, $\\tau$ = 90 ms", paths["fig3"])
    _sweep(default_panels, study.delays, three, "Fig. 4 analogue, default reading: mean error against the plant "
           "delay", paths["fig4"])  # fmt: skip
    _tracking(sim, approx, "Fig. 5 analogue: delay approximations, $\\tau$ = 90 ms", paths["fig5"])
    _sweep(default_panels, study.delays, approx, "Fig. 6 analogue, default reading: delay approximations against "
           "the plant delay", paths["fig6"])  # fmt: skip
    _bench(study, paths["bench"])
    if sensitivity is not None:
        paths["sensitivity"] = out / "sensitivity_90ms.png"
        _sensitivity(sensitivity, paths["sensitivity"])
    if best is not None:
        label, law, runs = best
        paths["best"] = out / "fig3_best_reading.png"
        title = f"Fig. 3 analogue under the whole paper's best-supported reading: {label}, $\\tau$ = 90 ms"
        _tracking({law: runs}, three, title, paths["best"])
    if chosen is not None and candidates:
        moved = chosen.reading.changes(Reading.default(chosen.reading.law))
        moved.pop("law", None)
        same = [c for c in candidates if c.reading.changes(chosen.reading).keys() <= {"law"}]
        panels = {
            DESIGN_TITLES[d]: {
                LAW_LABELS[c.reading.law]: (LAW_STYLES[c.reading.law], c.sweep) for c in same if c.design == d
            }
            for d in DESIGNS
        }
        where = ", ".join(f"{k.replace('_', ' ')} {v:g}" for k, v in moved.items()) or "the default reading"
        paths["fig4_best"] = out / "fig4_best_reading.png"
        _sweep(panels, chosen.delays, three, f"Fig. 4 analogue at the whole paper's reading ({where})",
               paths["fig4_best"])  # fmt: skip
        paths["fig6_best"] = out / "fig6_best_reading.png"
        _sweep(panels, chosen.delays, approx, f"Fig. 6 analogue at the whole paper's reading ({where})",
               paths["fig6_best"])  # fmt: skip
    return list(paths.values())
