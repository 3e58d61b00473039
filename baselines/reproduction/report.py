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

#: The one modelling difference that matters most, stated once in the report's setting.
FRICTION_MODEL = (
    "Friction: the paper's eq. (2) models Coulomb friction as Fc = xi_f*sign(delta')/Ls with sign(0) = 0, "
    "so there is no stiction: a wheel at rest feels zero friction, and any drive, however small, moves it. "
    "`sbw_gym` models stick-slip instead: a wheel at rest stays at rest while the drive "
    "(|K0*Keq*i - K0*rho_f*tanh(delta)/Ls|) is inside the friction band K0*xi_f/Ls (about 1.64 A of "
    "current), and a moving wheel feels the full friction opposing its velocity. So a controller that "
    "brings the wheel to rest slightly off the reference can stay stuck there until its integral action "
    "(lambda_d for IMC, I for PID, the disturbance observer for the LQR) has wound the current through "
    "the band, where in the paper's model the residual error alone would keep moving it. The "
    "'without friction' columns and verdicts bound the effect: friction off, both models agree."
)

# Why a claim can fail here though it held in the paper; printed only for claims that do not fully reproduce.
CAUSES = {
    "C1": "The paper's exact ramp is not given (ours is reconstructed: 0.25 rad/s for 1 s); "
    "the max error of any causal controller is bounded below by slope x delay = 0.0225 rad, so "
    "small differences in the friction model (stick-slip here, sign(0) = 0 in the paper; see Friction "
    "above) or the ramp decide the ranking near that bound.",
    "C2": "The delay sensitivity of IMC_d comes from its (tau_hat s + 1) lead, which extrapolates the ramp "
    "over the design delay; with a shorter plant delay it overshoots, with a longer one it lags. "
    "Coulomb friction adds an offset that Q_d removes on the lambda_d time scale regardless of delay, "
    "which flattens every curve; with stick-slip (see Friction above) the wheel can also stop off the "
    "reference after the ramp and stay there until the integral action breaks it free, an error the "
    "paper's sign(0) = 0 friction does not produce.",
    "C3": "At 30 ms the all-pole lead designed for 90 ms overshoots the ramp by about slope x 60 ms, "
    "while IMC_nd only lags by slope x 30 ms: how close they are depends on the ramp and on friction "
    "(the overshooting controller stops past the held reference, and under stick-slip it stays stuck "
    "there until its integral action breaks it free).",
    "C4": "The ordering depends on the tunings' lambda_r (faster for Taylor) and on how each removes "
    "the friction offset (lambda_d). The paper's friction (eq. 2, sign(0) = 0) has no stiction, ours "
    "sticks (see Friction above): where each controller brings the wheel to rest after the ramp, and how "
    "long it stays stuck there, enters every mean error, and the gaps between these are a few percent.",
    "C5": "Near the design delay the all-pole lead helps; far below it, it overshoots. Where the "
    "crossover falls depends on the reference slope and on friction: an overshooting controller that stops "
    "past the held reference stays stuck there under our stick-slip model (see Friction above), not "
    "under the paper's sign(0) = 0 friction.",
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
            f"{lin.max_error:.4f} | {lin.mean_error:.5f} | {run.peak_current:.1f} | "
            f"{_percent(run.saturation_fraction)} |"
        )
    return lines


def _bench_table(study: Study) -> list[str]:
    lines = [
        "| input | controller | paper max | ours max | paper mean | ours mean | peak current (A) | time saturated |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for ref in BENCH_INPUTS:
        for name in study.controllers:
            run = study.bench[ref][name]
            paper = BENCH_RESULTS[ref].get(name)
            pmax, pmean = (f"{paper[0]:.4g}", f"{paper[1]:.4g}") if paper else ("-", "-")
            lines.append(
                f"| {ref} | {NAMES[name]} | {pmax} | {run.max_error:.4f} | {pmean} | {run.mean_error:.5f} "
                f"| {run.peak_current:.1f} | {_percent(run.saturation_fraction)} |"
            )
    return lines


def _friction_note(study: Study) -> str:
    """The measured residue of stick-slip: each controller's error at the end of the paper ramp."""
    finals = ", ".join(
        f"{NAMES[name]} {study.sim['nominal'][name].final_error * 1e3:.2f} "
        f"({study.sim['no friction'][name].final_error * 1e3:.2f})"
        for name in study.controllers
    )
    return (
        "Measured |r - delta| at the end of the episode on the paper ramp (held since t = 1 s), in mrad, "
        f"with friction (without): {finals}."
    )


def _saturated(runs) -> list[str]:
    return [
        f"{NAMES[name]} {_percent(run.saturation_fraction)}"
        for name, run in runs.items()
        if run.saturation_fraction > 0
    ]


def _percent(fraction: float) -> str:
    """A fraction as a percentage with two significant digits, so one saturated step in 25000 still shows."""
    return f"{100 * fraction:.2g}%"


def _current_note(study: Study, max_current: float) -> str:
    """Where the current limit binds: the simulation (90 ms and every delay of the sweep) and the bench."""
    sim = study.sim["nominal"]
    worst = max(study.controllers, key=lambda name: sim[name].peak_current)
    sweep = {name: max(run.saturation_fraction for run in study.sweep["nominal"][name]) for name in study.controllers}
    lines = [
        f"Current limit ({max_current:g} A). Simulation, paper ramp at 90 ms: the largest commanded current is "
        f"{sim[worst].peak_current:.1f} A ({NAMES[worst]}); "
        + (
            f"the limit binds for {', '.join(_saturated(sim))} of the steps."
            if _saturated(sim)
            else "no controller reaches the limit."
        ),
    ]
    binding = [f"{NAMES[n]} {_percent(f)} (at worst)" for n, f in sweep.items() if f > 0]
    lines.append(
        f"Delay sweep {study.delays[0] * 1e3:.0f}-{study.delays[-1] * 1e3:.0f} ms: "
        + (f"time saturated {', '.join(binding)}." if binding else "no controller is ever at the limit.")
    )
    for reference in BENCH_INPUTS:
        saturated = _saturated(study.bench[reference])
        lines.append(
            f"Bench, {reference}: "
            + (f"time saturated {', '.join(saturated)}." if saturated else "no controller reaches the limit.")
        )
    return " ".join(lines)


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
        "env's nominal delay (90 ms in simulation, 80 ms on the bench); the two extra baselines (ours) are "
        "tuned by `python -m baselines.tuning` on held-out random references (sim: delays 20-150 ms; bench: "
        "the bench plant), never on these references. The 'no friction' columns rerun the "
        "same controllers with Coulomb friction off, to separate its effect. Metrics: max and mean "
        "|r - delta| over 0-5 s (rad).",
        "",
        FRICTION_MODEL,
        "",
        _friction_note(study),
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
        f"Bench env (`sbw_gym/SteerByWireBench-v1`: 45 ms transport delay, 35 ms sensor filter, 1 mrad noise), "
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
