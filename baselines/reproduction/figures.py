"""The figures of the study (matplotlib, Agg backend), each written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.reproduction.experiments import BENCH_INPUTS, Study
from baselines.reproduction.paper import BENCH_RESULTS, SIM_RESULTS
from sbw_gym.files import atomic_path

__all__ = ["LABELS", "make_figures"]

LABELS = {
    "imc-allpole": "IMC$_d$ (all-pole)",
    "imc-nodelay": "IMC$_{nd}$",
    "pid": "PID",
    "imc-pade": "IMC Pade",
    "imc-taylor": "IMC Taylor",
    "smith-pid": "Smith-PID",
    "lqr": "predictor LQR",
}
COLORS = {
    "imc-allpole": "tab:blue",
    "imc-nodelay": "tab:orange",
    "pid": "tab:green",
    "imc-pade": "tab:red",
    "imc-taylor": "tab:purple",
    "smith-pid": "tab:brown",
    "lqr": "tab:gray",
}


def _save(fig, path: Path) -> None:
    with atomic_path(path) as temporary:
        fig.savefig(temporary, dpi=110, bbox_inches="tight", format="png")


def _tracking(study: Study, names, title: str, path: Path) -> None:
    import matplotlib.pyplot as plt

    runs = study.sim["nominal"]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    first = runs[names[0]].trajectory
    top.plot(first.time, first.reference, "k--", lw=1.5, label="reference")
    for name in names:
        tr = runs[name].trajectory
        top.plot(tr.time, tr.angle, color=COLORS[name], label=LABELS[name])
        bottom.plot(tr.time, tr.reference - tr.angle, color=COLORS[name], label=f"{LABELS[name]} (ours)")
        paper_max = SIM_RESULTS[name][0]
        bottom.axhline(paper_max, color=COLORS[name], ls=":", lw=1.2, label=f"{LABELS[name]}: paper's max |e|")
    top.set_ylabel("front-wheel angle (rad)")
    top.set_title(title)
    top.legend(loc="lower right")
    top.grid(alpha=0.3)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("tracking error r - $\\delta$ (rad)")
    bottom.legend(fontsize=8, ncol=2, loc="upper right")
    bottom.grid(alpha=0.3)
    _save(fig, path)
    plt.close(fig)


def _sweep(study: Study, names, title: str, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    delays_ms = study.delays * 1e3
    for name in names:
        for variant, style in (("nominal", "-o"), ("no friction", ":")):
            means = [run.mean_error for run in study.sweep[variant][name]]
            label = f"{LABELS[name]}" + ("" if variant == "nominal" else " (no friction)")
            ax.plot(delays_ms, means, style, color=COLORS[name], label=label, ms=4, lw=1.5 if style != ":" else 1)
        ax.plot(
            90, SIM_RESULTS[name][1], "*", color=COLORS[name], ms=14, mec="k", label=f"{LABELS[name]}: paper, 90 ms"
        )
    ax.axvline(90, color="k", lw=0.8, ls="--")
    ax.set_xlabel("plant delay $\\tau$ (ms); controllers designed for 90 ms")
    ax.set_ylabel("mean tracking error (rad)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    _save(fig, path)
    plt.close(fig)


def _bench(study: Study, path: Path) -> None:
    import matplotlib.pyplot as plt

    names = ("imc-allpole", "imc-nodelay", "pid")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    x = np.arange(len(BENCH_INPUTS))
    width = 0.26
    for index, (ax, metric) in enumerate(zip(axes, ("maximum", "mean"), strict=True)):
        for j, name in enumerate(names):
            ours = [
                (study.bench[ref][name].max_error, study.bench[ref][name].mean_error)[index] for ref in BENCH_INPUTS
            ]
            paper = [BENCH_RESULTS[ref][name][index] for ref in BENCH_INPUTS]
            offset = (j - 1) * width
            ax.bar(x + offset, ours, width, color=COLORS[name], label=f"{LABELS[name]} (ours)")
            ax.plot(x + offset, paper, "k_", ms=18, mew=2.5, label="paper (Tables 5-6)" if j == 0 else None)
        ax.set_xticks(x, [ref.replace("bench-", "") for ref in BENCH_INPUTS])
        ax.set_xlabel("bench input")
        ax.set_ylabel(f"{metric} tracking error (rad)")
        ax.set_title(f"Bench preset: {metric} error")
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=8)
    _save(fig, path)
    plt.close(fig)


def make_figures(study: Study, out: Path) -> list[Path]:
    """Write every figure into ``out``; returns their paths."""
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
    _tracking(study, three, "Fig. 3 analogue: paper ramp, $\\tau$ = 90 ms", paths["fig3"])
    _sweep(study, three, "Fig. 4 analogue: mean error against the plant delay", paths["fig4"])
    _tracking(study, approx, "Fig. 5 analogue: delay approximations, $\\tau$ = 90 ms", paths["fig5"])
    _sweep(study, approx, "Fig. 6 analogue: delay approximations against the plant delay", paths["fig6"])
    _bench(study, paths["bench"])
    return list(paths.values())
