"""The Markdown report: the paper's numbers beside ours, and a computed verdict on each claim."""

from __future__ import annotations

from pathlib import Path

from baselines.reproduction.claims import REPRODUCES, ClaimVerdict, evaluate_claims
from baselines.reproduction.experiments import BENCH_INPUTS, Study
from baselines.reproduction.paper import BENCH_RESULTS, SIM_RESULTS

__all__ = ["claim_verdicts", "render_report"]

NAMES = {
    "imc-allpole": "IMC_d (all-pole)",
    "imc-nodelay": "IMC_nd",
    "pid": "PID",
    "imc-pade": "IMC Pade",
    "imc-taylor": "IMC Taylor",
    "smith-pid": "Smith-PID (ours)",
    "lqr": "predictor LQR (ours)",
}

# Why a claim can fail here though it held in the paper; printed only for claims that do not fully reproduce.
CAUSES = {
    "C1": "The paper's exact ramp is not given (ours is reconstructed: 0.25 rad/s for 1 s); "
    "the max error of any causal controller is bounded below by slope x delay = 0.0225 rad, so "
    "small differences in the friction model or the ramp decide the ranking near that bound.",
    "C2": "The delay sensitivity of IMC_d comes from its (tau_hat s + 1) lead, which extrapolates the ramp "
    "over the design delay; with a shorter plant delay it overshoots, with a longer one it lags. "
    "Coulomb friction adds an offset that Q_d removes on the lambda_d time scale regardless of delay, "
    "which flattens every curve.",
    "C3": "At 30 ms the all-pole lead designed for 90 ms overshoots the ramp by about slope x 60 ms, "
    "while IMC_nd only lags by slope x 30 ms: how close they are depends on the ramp and on friction.",
    "C4": "The ordering depends on the tunings' lambda_r (faster for Taylor) and on how each removes "
    "the friction offset (lambda_d); the paper's Simulink friction model is not given.",
    "C5": "Near the design delay the all-pole lead helps; far below it, it overshoots. Where the "
    "crossover falls depends on the reference slope and on friction.",
    "C6": "The bench references are reconstructed (the paper gives no amplitudes or frequencies), "
    "the bench noise level is assumed (1 mrad), and the bench delay is modelled as 45 ms transport "
    "plus a 35 ms first-order sensor filter, which the controllers see as an 80 ms delay.",
}


def _metrics(runs) -> dict[str, tuple[float, float]]:
    return {name: (run.max_error, run.mean_error) for name, run in runs.items()}


def claim_verdicts(study: Study, variant: str = "nominal", with_bench: bool = True) -> list[ClaimVerdict]:
    """The verdicts of C1-C6 on a simulation variant (C6 always from the bench runs)."""
    sweep = {name: [run.mean_error for run in runs] for name, runs in study.sweep[variant].items()}
    bench = {ref: _metrics(study.bench[ref]) for ref in BENCH_INPUTS} if with_bench and study.bench else None
    return evaluate_claims(_metrics(study.sim[variant]), study.delays, sweep, bench)


def _sim_table(study: Study) -> list[str]:
    lines = [
        "| controller | paper max | ours max | paper mean | ours mean | ours max, no friction "
        "| ours mean, no friction | peak current (A) | time saturated |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in study.controllers:
        run, lin = study.sim["nominal"][name], study.sim["no friction"][name]
        paper = SIM_RESULTS.get(name)
        pmax, pmean = (f"{paper[0]:.4g}", f"{paper[1]:.4g}") if paper else ("-", "-")
        lines.append(
            f"| {NAMES[name]} | {pmax} | {run.max_error:.4f} | {pmean} | {run.mean_error:.5f} | "
            f"{lin.max_error:.4f} | {lin.mean_error:.5f} | {run.peak_current:.1f} | {run.saturation_fraction:.1%} |"
        )
    return lines


def _bench_table(study: Study) -> list[str]:
    lines = [
        "| input | controller | paper max | ours max | paper mean | ours mean | peak current (A) |",
        "|---|---|---|---|---|---|---|",
    ]
    for ref in BENCH_INPUTS:
        for name in study.controllers:
            run = study.bench[ref][name]
            paper = BENCH_RESULTS[ref].get(name)
            pmax, pmean = (f"{paper[0]:.4g}", f"{paper[1]:.4g}") if paper else ("-", "-")
            lines.append(
                f"| {ref} | {NAMES[name]} | {pmax} | {run.max_error:.4f} | {pmean} | {run.mean_error:.5f} "
                f"| {run.peak_current:.1f} |"
            )
    return lines


def _current_note(study: Study, max_current: float) -> str:
    peaks = {
        name: max(
            run.peak_current for run in [study.sim["nominal"][name]] + [study.bench[r][name] for r in BENCH_INPUTS]
        )
        for name in study.controllers
    }
    worst = max(peaks, key=peaks.get)
    saturating = [NAMES[n] for n, p in peaks.items() if p >= max_current - 1e-9]
    text = (
        f"Largest commanded current on the paper's references: {peaks[worst]:.1f} A ({NAMES[worst]}), "
        f"against the env's limit of {max_current:g} A. "
    )
    if saturating:
        text += f"The limit is reached by: {', '.join(saturating)}."
    else:
        text += "No controller reaches the limit, so the limit does not shape these results."
    return text


def render_report(study: Study, figures: list[Path], command: str, seconds: float, max_current: float) -> str:
    """The report's Markdown text."""
    verdicts = claim_verdicts(study)
    frictionless = {v.claim: v for v in claim_verdicts(study, "no friction", with_bench=False)}
    lines = [
        "# Reproduction of Du, Chen, Liu, Chen (2021): 2DOF IMC for steer-by-wire with time delay",
        "",
        f"Generated by `{command}` in {seconds:.0f} s. Every number and verdict below is computed by the run; "
        "nothing is typed by hand.",
        "",
        "Setting: the paper's plant (Tables 1-2, Coulomb friction, tanh aligning torque) in `sbw_gym`, "
        "1 kHz control, commands held for a period and delayed by tau; the paper ramp is reconstructed as "
        "0.25 rad/s for 1 s, then held (the paper gives only a figure). Controllers come from "
        "`baselines.POLICIES` with the paper's tunings (Table 4, sections 4.1 and 5), designed for the "
        "env's nominal delay (90 ms in simulation, 80 ms on the bench). The 'no friction' columns rerun the "
        "same controllers with Coulomb friction off, to separate its effect. Metrics: max and mean "
        "|r - delta| over 0-5 s (rad).",
        "",
        "## Claims",
        "",
        "| claim | verdict | without friction |",
        "|---|---|---|",
    ]
    for v in verdicts:
        other = frictionless.get(v.claim)
        lines.append(f"| {v.claim} | **{v.verdict}** | {other.verdict if other else 'n/a (bench)'} |")
    lines.append("")
    for v in verdicts:
        lines += [f"### {v.claim}: {v.verdict}", "", f"> {v.text}", ""]
        for check in v.checks:
            lines.append(f"- [{'x' if check.passed else ' '}] {check.description} (margin {check.margin})")
        lines.append("")
        if v.verdict != REPRODUCES:
            other = frictionless.get(v.claim)
            if other is not None:
                if other.verdict == REPRODUCES:
                    lines.append("Without Coulomb friction this claim reproduces: friction is what breaks it here.")
                else:
                    lines.append(
                        f"Without Coulomb friction it is still '{other.verdict}': friction alone does not explain it."
                    )
            lines += ["", f"Why it may differ: {CAUSES[v.claim]}", ""]
    lines += ["## Simulation, tau = 90 ms, paper ramp", "", *_sim_table(study), ""]
    lines += [_current_note(study, max_current), ""]
    lines += ["## Bench preset (Tables 5 and 6 analogue)", ""]
    lines += [
        f"Bench env (`sbw_gym/SteerByWireBench-v0`: 45 ms transport delay, 35 ms sensor filter, 1 mrad noise), "
        f"mean over seeds {list(study.bench_seeds)}; the bench references are reconstructions.",
        "",
        *_bench_table(study),
        "",
    ]
    lines += ["## Figures", ""]
    for path in figures:
        lines += [f"![{path.stem}]({path.name})", ""]
    lines += [
        "## Delay sweep (mean error, rad)",
        "",
        "| controller | " + " | ".join(f"{d * 1e3:.0f} ms" for d in study.delays) + " |",
        "|---|" + "---|" * len(study.delays),
    ]
    for name in study.controllers:
        means = " | ".join(f"{run.mean_error:.5f}" for run in study.sweep["nominal"][name])
        lines.append(f"| {NAMES[name]} | {means} |")
    lines.append("")
    return "\n".join(lines)
