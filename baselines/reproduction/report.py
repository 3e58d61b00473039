"""The Markdown report: the paper's numbers beside ours, a verdict on each claim, an account of each difference.

Everything is computed from the runs: which experiment moves which number, and how far.
"""

from __future__ import annotations

import math
from pathlib import Path

from baselines.reproduction.claims import REPRODUCES, ClaimVerdict, evaluate_claims
from baselines.reproduction.experiments import (
    BENCH_INPUTS,
    DEFAULT_LAW,
    NO_FRICTION,
    PAPER_CONTROLLERS,
    PAPER_LAW,
    SETTLED_WINDOW,
    Run,
    Study,
)
from baselines.reproduction.paper import BENCH_RESULTS, IMC_ND_SETTLED_ERROR, SIM_RESULTS
from baselines.reproduction.sensitivity import FIELDS, TOLERANCE, Fit, Reading, Sensitivity

__all__ = ["NAMES", "claim_verdicts", "describe_reading", "render_report"]

NAMES = {
    "imc-allpole": "IMC_d (all-pole)",
    "imc-nodelay": "IMC_nd",
    "pid": "PID",
    "imc-pade": "IMC Pade",
    "imc-taylor": "IMC Taylor",
    "imc-nodelay-filters": "IMC, delay-free filters, delayed model (ours)",
    "smith-pid": "Smith-PID (ours)",
    "lqr": "predictor LQR (ours)",
}

#: What each plant variant is, in a table header.
VARIANT_NAMES = {DEFAULT_LAW: "stick-slip", PAPER_LAW: "Coulomb, eq. 2", NO_FRICTION: "no friction"}

#: The two friction laws, defined (what each model does, not what it causes: that is measured below).
FRICTION_LAWS_TEXT = (
    "Friction laws. The paper's eq. (2) is Coulomb friction Fc = xi_f*sign(delta')/Ls with sign(0) = 0 "
    '(`friction="coulomb"`): a wheel at rest feels no friction. The env\'s default, `friction="stick-slip"`, '
    "keeps a wheel at rest while the drive |K0*Keq*i - K0*rho_f*tanh(delta)/Ls| is inside the friction band "
    "K0*xi_f/Ls (about 1.64 A of current); a moving wheel feels the full friction against its velocity under "
    'both. `friction="none"` removes it.'
)

#: The paper's words on IMC_nd (section 4.1), translated.
IMC_ND_TEXT = (
    "The paper's IMC_nd. Section 4.1 compares IMC_d with \"the 2DOF IMC whose nominal model does not "
    'contain the delay element", and defines it: "its tracking controller, compared with eq. (21), lacks '
    "the delay term tau s + 1; likewise its disturbance-rejection controller, compared with eq. (24), also "
    "lacks the delay term tau s + 1; the filter orders are m = 2, n = 2 [...]; the optimal filter parameters "
    'are lambda_r = 0.0005, lambda_d = 0.5". After Fig. 3 it reports: "the 2DOF IMC whose nominal model '
    "does not contain the delay shows a large steady-state error over 2-5 s, about -0.0070 rad; this is "
    "because the nominal model does not take the delay element into account and does not match the actual "
    'model". The nominal model of Fig. 2 is G_i_hat G_d_hat, so `imc-nodelay` here has the internal model '
    "G_i with no delay and filters designed on M_- = G_i. The earlier variant, the same filters around the "
    "exact delayed internal model, is a different controller (`imc-nodelay-filters`, ours)."
)


def _metrics(runs) -> dict[str, tuple[float, float]]:
    return {name: (run.max_error, run.mean_error) for name, run in runs.items()}


def claim_verdicts(study: Study, variant: str = DEFAULT_LAW, with_bench: bool = True) -> list[ClaimVerdict]:
    """The verdicts of C1-C6 on a simulation variant (C6 from the bench runs under the same law, if any)."""
    sweep = {name: [run.mean_error for run in runs] for name, runs in study.sweep[variant].items()}
    bench = None
    if with_bench and variant in study.bench:
        bench = {ref: _metrics(study.bench[variant][ref]) for ref in BENCH_INPUTS}
    return evaluate_claims(_metrics(study.sim[variant]), study.delays, sweep, bench)


def _percent(fraction: float) -> str:
    """A fraction as a percentage with two significant digits, so one saturated step in 25000 still shows."""
    return f"{100 * fraction:.2g}%"


def _deviation(ours: float, paper: float) -> str:
    return f"{ours / paper - 1:+.0%}"


def _sim_table(study: Study) -> list[str]:
    variants = study.variants
    header = "| controller | paper max | paper mean | " + " | ".join(
        f"max, {VARIANT_NAMES[v]} | mean, {VARIANT_NAMES[v]}" for v in variants
    )
    lines = [header + " | peak current (A) | time saturated |", "|---|" + "---|" * (2 + 2 * len(variants) + 2)]
    for name in study.controllers:
        paper = SIM_RESULTS.get(name)
        cells = [f"{paper[0]:.4g}", f"{paper[1]:.4g}"] if paper else ["-", "-"]
        for v in variants:
            run = study.sim[v][name]
            dev = f" ({_deviation(run.max_error, paper[0])})" if paper else ""
            dev_mean = f" ({_deviation(run.mean_error, paper[1])})" if paper else ""
            cells += [f"{run.max_error:.4f}{dev}", f"{run.mean_error:.5f}{dev_mean}"]
        run = study.sim[DEFAULT_LAW][name]
        cells += [f"{run.peak_current:.1f}", _percent(run.saturation_fraction)]
        lines.append(f"| {NAMES[name]} | " + " | ".join(cells) + " |")
    return lines


def _settled_note(study: Study) -> str:
    """IMC_nd's signed error over the paper's window, under each variant, beside the paper's."""
    lo, hi = SETTLED_WINDOW
    parts = []
    for name in ("imc-nodelay", "imc-nodelay-filters", "imc-allpole"):
        if name not in study.controllers:
            continue
        values = ", ".join(f"{VARIANT_NAMES[v]} {_signed(study.sim[v][name].settled_error)}" for v in study.variants)
        parts.append(f"{NAMES[name]}: {values}")
    return (
        f"Mean signed error r - delta over {lo:g}-{hi:g} s on the paper ramp at 90 ms (rad; experiment "
        f"'friction law'; the paper reports about {IMC_ND_SETTLED_ERROR:+.4f} for IMC_nd): " + "; ".join(parts) + "."
    )


def _signed(value: float) -> str:
    return "n/a (episode too short)" if math.isnan(value) else f"{value:+.4f}"


def _final_note(study: Study) -> str:
    finals = ", ".join(
        f"{NAMES[name]} " + " / ".join(f"{study.sim[v][name].final_error * 1e3:.2f}" for v in study.variants)
        for name in study.controllers
    )
    return (
        "|r - delta| at the episode's last sample on the paper ramp (held since the ramp's end), in mrad, "
        f"{' / '.join(VARIANT_NAMES[v] for v in study.variants)}: {finals}."
    )


def _saturated(runs) -> list[str]:
    return [
        f"{NAMES[name]} {_percent(run.saturation_fraction)}"
        for name, run in runs.items()
        if run.saturation_fraction > 0
    ]


def _current_note(study: Study, max_current: float) -> str:
    """Where the current limit binds: the simulation (90 ms and every delay of the sweep) and the bench."""
    sim = study.sim[DEFAULT_LAW]
    worst = max(study.controllers, key=lambda name: sim[name].peak_current)
    saturated = _saturated(sim)
    lines = [
        f"Current limit ({max_current:g} A). Paper ramp at 90 ms, stick-slip: the largest commanded current is "
        f"{sim[worst].peak_current:.1f} A ({NAMES[worst]}); "
        + (f"the limit binds for {', '.join(saturated)} of the steps." if saturated else "no controller reaches it.")
    ]
    for law in study.laws:
        sweep = {n: max(r.saturation_fraction for r in runs) for n, runs in study.sweep[law].items()}
        binding = [f"{NAMES[n]} {_percent(f)} (at worst)" for n, f in sweep.items() if f > 0]
        lines.append(
            f"Delay sweep, {VARIANT_NAMES[law]}: "
            + (f"time saturated {', '.join(binding)}." if binding else "no controller is ever at the limit.")
        )
    return " ".join(lines)


def _claims_table(study: Study, best_label: str | None, best_sweep: list[ClaimVerdict] | None) -> list[str]:
    verdicts = {v: {c.claim: c for c in claim_verdicts(study, v, with_bench=v != NO_FRICTION)} for v in study.variants}
    columns = [VARIANT_NAMES[v] for v in study.variants]
    best = {v.claim: v for v in best_sweep or []}
    if best:
        columns.append(f"best-supported reading: {best_label}")
    lines = ["| claim | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for claim in verdicts[DEFAULT_LAW]:
        cells = [f"**{verdicts[v][claim].verdict}**" if claim in verdicts[v] else "n/a (bench)" for v in study.variants]
        if best:
            cells.append(f"**{best[claim].verdict}**" if claim in best else "n/a (bench)")
        lines.append(f"| {claim} | " + " | ".join(cells) + " |")
    return lines


def _claim_details(study: Study, sensitivity: Sensitivity | None, best_sweep: list[ClaimVerdict] | None) -> list[str]:
    per_law = {law: {c.claim: c for c in claim_verdicts(study, law)} for law in study.laws}
    lines = []
    for claim, first in per_law[DEFAULT_LAW].items():
        lines += [f"### {claim}", "", f"> {first.text}", ""]
        for law in study.laws:
            v = per_law[law][claim]
            lines.append(f"{VARIANT_NAMES[law]}: **{v.verdict}**")
            lines.append("")
            lines += [f"- [{'x' if c.passed else ' '}] {c.description} (margin {c.margin})" for c in v.checks]
            lines.append("")
        if sensitivity is not None and claim in ("C1", "C4"):
            holds = [f for f in sensitivity.fits if _verdict_on(f, claim) == REPRODUCES]
            lines.append(
                f"Sensitivity study (experiment 'sensitivity', 90 ms numbers only): {claim} reproduces under "
                f"{len(holds)} of the {len(sensitivity.fits)} readings tried"
                + (f", among them {_describe(holds[0])}." if holds else ".")
            )
            lines.append("")
        best = {v.claim: v for v in best_sweep or []}
        if claim in best and sensitivity is not None:
            lines.append(f"Best-supported reading, {_describe(sensitivity.best)} (delay sweep rerun there): "
                         f"**{best[claim].verdict}**")  # fmt: skip
            lines.append("")
            lines += [f"- [{'x' if c.passed else ' '}] {c.description} (margin {c.margin})" for c in best[claim].checks]
            lines.append("")
    return lines


def _verdict_on(fit: Fit, claim: str) -> str | None:
    verdicts = {v.claim: v.verdict for v in evaluate_claims(fit.errors)}
    return verdicts.get(claim)


def _value(field: str, value) -> str:
    if field in ("control_period", "physics_step"):
        return f"{value * 1e3:g} ms"
    if field == "friction_scale":
        return f"x{value:g}"
    if field == "max_current":
        return f"{value:g} A"
    if field == "slope":
        return f"{value:g} rad/s"
    if field == "ramp_time":
        return f"{value:g} s"
    return str(value)


FIELD_NAMES = {
    "law": "friction law",
    "slope": "ramp slope",
    "ramp_time": "ramp duration",
    "friction_scale": "friction magnitude",
    "control_period": "control period",
    "physics_step": "solver step",
    "max_current": "current limit",
}


def _describe(fit: Fit, base: Reading | None = None) -> str:
    base = base or Reading.default(fit.reading.law)
    changes = fit.reading.changes(base)
    text = ", ".join(f"{FIELD_NAMES[k]} {_value(k, v)}" for k, v in changes.items()) or "the default reading"
    return f"{text} ({VARIANT_NAMES[fit.reading.law]})"


def describe_reading(fit: Fit) -> str:
    """What a fit's reading changes from its law's default, and the law (e.g. "ramp slope 0.2 rad/s (stick-slip)")."""
    return _describe(fit)


def _reading_text(reading: Reading) -> str:
    return ", ".join(f"{FIELD_NAMES[k]} {_value(k, getattr(reading, k))}" for k in FIELDS if k != "law")


def _summary(study: Study, sensitivity: Sensitivity | None) -> list[str]:
    """The best-supported reading and its numbers, first thing in the report."""
    if sensitivity is None:
        return []
    best = sensitivity.best
    default = sensitivity.default(DEFAULT_LAW)
    numbers = ", ".join(
        f"{_short(n)} {best.errors[n][0]:.4f} / {best.errors[n][1]:.5f} (paper {SIM_RESULTS[n][0]:.4g} / "
        f"{SIM_RESULTS[n][1]:.4g})"
        for n in SIM_RESULTS
    )
    settled = best.runs["imc-nodelay"].settled_error if "imc-nodelay" in best.runs else float("nan")
    return [
        "## Summary",
        "",
        "Best-supported reading (experiment 'sensitivity'; the most of the paper's numbers within "
        f"{TOLERANCE:.0%}, then the fewest changes from the default, then the smallest worst deviation): "
        f"{_describe(best)}. It puts {best.within} of the "
        f"paper's {len(best.deviations)} numbers at 90 ms within {TOLERANCE:.0%} (worst {best.worst:.0%}; the "
        f"default reading {default.within}, worst {default.worst:.0%}): max / mean error {numbers}; IMC_nd's "
        f"mean signed error over {SETTLED_WINDOW[0]:g}-{SETTLED_WINDOW[1]:g} s there is {_signed(settled)} rad "
        f"(paper about {IMC_ND_SETTLED_ERROR:+.4f}).",
        "",
        *_law_sentence(sensitivity),
    ]


def _law_sentence(sensitivity: Sensitivity) -> list[str]:
    """How many of the paper's numbers each friction law puts within tolerance at the default and the best ramp."""
    best = sensitivity.best
    same = [f for f in sensitivity.fits if f.reading.changes(best.reading).keys() <= {"law"}]
    parts = []
    for label, fits in (
        ("the default reading", [sensitivity.default(law) for law in sensitivity.laws]),
        ("the best-supported one", same),
    ):
        counts = ", ".join(f"{VARIANT_NAMES[f.reading.law]} {f.within}" for f in fits)
        parts.append(f"at {label}: {counts}")
    return [
        f"Friction law (experiment 'sensitivity', both laws at every reading): numbers within {TOLERANCE:.0%} "
        + "; ".join(parts)
        + ".",
        "",
    ]


def _sensitivity_section(sensitivity: Sensitivity) -> list[str]:
    default = Reading.default(DEFAULT_LAW)
    lines = [
        "## What the paper leaves open: one factor at a time (experiment 'sensitivity')",
        "",
        f"Default reading: {_reading_text(default)}. Each factor is moved alone, under each friction law "
        f"(the paper's controllers, the paper ramp as each reading has it, 90 ms). 'Within' counts the paper's "
        f"ten 90 ms numbers (max and mean of five controllers) that lie within {TOLERANCE:.0%} of ours; 'worst' "
        "is the largest |ours / paper - 1|. What the paper says of each factor:",
        "",
    ]
    lines += [f"- {f.name} ({_levels(f)}): {f.paper}." for f in sensitivity.factors]
    lines += ["", "| reading | " + " | ".join(_short(n) for n in SIM_RESULTS) + " | within | worst |"]
    lines.append("|---|" + "---|" * (len(SIM_RESULTS) + 2))
    paper_cells = " | ".join(f"{SIM_RESULTS[n][0]:.4g} / {SIM_RESULTS[n][1]:.4g}" for n in SIM_RESULTS)
    lines.append(f"| the paper | {paper_cells} | | |")
    second = sensitivity.around()
    for fit in sensitivity.fits:
        cells = " | ".join(f"{fit.errors[n][0]:.4f} / {fit.errors[n][1]:.5f}" for n in SIM_RESULTS)
        label = _describe(fit) + (" [second round]" if fit in second else "")
        lines.append(f"| {label} | {cells} | {fit.within}/{len(fit.deviations)} | {fit.worst:.0%} |")
    lines.append("")
    best = sensitivity.best
    any_all = [f for f in sensitivity.fits if f.all_within]
    lines.append(
        f"Best-supported reading: {_describe(best)}, {best.within} of {len(best.deviations)} of the paper's "
        f"numbers within {TOLERANCE:.0%}, worst {best.worst:.0%} ("
        + ", ".join(
            f"{NAMES[n]} {best.errors[n][0]:.4f} / {best.errors[n][1]:.5f} vs {SIM_RESULTS[n][0]:.4g} / "
            f"{SIM_RESULTS[n][1]:.4g}"
            for n in SIM_RESULTS
        )
        + "). "
        + (
            f"{len(any_all)} reading(s) put all ten numbers within {TOLERANCE:.0%}: "
            + "; ".join(_describe(f) for f in any_all)
            + "."
            if any_all
            else f"No reading tried puts all ten of the paper's numbers within {TOLERANCE:.0%}."
        )
    )
    lines.append("")
    return lines


def _levels(factor) -> str:
    default = getattr(Reading.default(DEFAULT_LAW), factor.field)
    values = sorted({default, *factor.levels})
    return ", ".join(_value(factor.field, v) + (" (default)" if v == default else "") for v in values)


def _short(name: str) -> str:
    return NAMES[name].split(" (")[0]


def _differences_section(study: Study, sensitivity: Sensitivity | None) -> list[str]:
    """For each of the paper's 90 ms numbers: how far each experiment moves ours, and which comes closest."""
    lines = [
        "## Every difference at 90 ms, and what moves it",
        "",
        "For each of the paper's ten 90 ms numbers: ours under the default reading (stick-slip), then what each "
        "experiment gives: 'friction law' (the paper's eq. 2), 'no friction', and each factor of 'sensitivity' "
        "(the range over its levels, stick-slip and Coulomb). The last column names the single change that "
        "brings our number closest to the paper's.",
        "",
        "| number | paper | ours | Coulomb, eq. 2 | no friction | "
        + (" | ".join(f.name for f in sensitivity.factors) + " | " if sensitivity else "")
        + "closest single change |",
        "|---|---|---|---|---|" + ("---|" * len(sensitivity.factors) if sensitivity else "") + "---|",
    ]
    for name in PAPER_CONTROLLERS:
        for index, metric in ((0, "max"), (1, "mean")):
            paper = SIM_RESULTS[name][index]

            def pick(run: Run, index=index) -> float:
                return (run.max_error, run.mean_error)[index]

            ours = pick(study.sim[DEFAULT_LAW][name])
            cells = [f"{paper:.4g}", f"{ours:.4g} ({_deviation(ours, paper)})"]
            candidates = []
            for variant, label in ((PAPER_LAW, "friction law: Coulomb"), (NO_FRICTION, "no friction")):
                if variant in study.sim:
                    value = pick(study.sim[variant][name])
                    cells.append(f"{value:.4g} ({_deviation(value, paper)})")
                    candidates.append((abs(value / paper - 1), f"{label} ({value:.4g})"))
                else:
                    cells.append("-")
            if sensitivity is not None:
                for factor in sensitivity.factors:
                    values = [
                        (pick(f.runs[name]), f)
                        for law in sensitivity.laws
                        for f in sensitivity.of_factor(factor.name, law)
                    ]
                    low, high = min(v for v, _ in values), max(v for v, _ in values)
                    cells.append(f"{low:.4g} - {high:.4g}")
                    candidates += [(abs(v / paper - 1), f"{_describe(f)} ({v:.4g})") for v, f in values]
            gap, best = min(candidates)
            cells.append(f"{best}, {gap:.0%} off" if gap > TOLERANCE else f"{best}, within {TOLERANCE:.0%}")
            lines.append(f"| {_short(name)} {metric} | " + " | ".join(cells) + " |")
    lines.append("")
    default = study.sim[DEFAULT_LAW]
    paper_law = study.sim.get(PAPER_LAW)
    if paper_law is not None:
        shifts = [
            abs((paper_law[n].mean_error - default[n].mean_error) / default[n].mean_error) for n in PAPER_CONTROLLERS
        ]
        lines.append(
            "Stiction (experiment 'friction law'): replacing stick-slip by the paper's sign(0) = 0 law changes "
            f"the five mean errors by at most {max(shifts):.0%} and the max errors by at most "
            + f"{max(abs(paper_law[n].max_error / default[n].max_error - 1) for n in PAPER_CONTROLLERS):.0%}; "
            + "the mean errors without friction are "
            + ", ".join(f"{_short(n)} {study.sim[NO_FRICTION][n].mean_error:.4g}" for n in PAPER_CONTROLLERS)
            + " (experiment 'no friction')."
        )
        lines.append("")
    return lines


def _bench_table(study: Study) -> list[str]:
    laws = [law for law in study.laws if law in study.bench]
    lines = [
        "| input | controller | paper max | paper mean | "
        + " | ".join(f"max, {VARIANT_NAMES[law]} | mean, {VARIANT_NAMES[law]}" for law in laws)
        + " | peak current (A) | time saturated |",
        "|---|---|---|---|" + "---|" * (2 * len(laws) + 2),
    ]
    for ref in BENCH_INPUTS:
        for name in study.controllers:
            paper = BENCH_RESULTS[ref].get(name)
            cells = [f"{paper[0]:.4g}", f"{paper[1]:.4g}"] if paper else ["-", "-"]
            for law in laws:
                run = study.bench[law][ref][name]
                cells += [f"{run.max_error:.4f}", f"{run.mean_error:.5f}"]
            run = study.bench[laws[0]][ref][name]
            cells += [f"{run.peak_current:.1f}", _percent(run.saturation_fraction)]
            lines.append(f"| {ref} | {NAMES[name]} | " + " | ".join(cells) + " |")
    return lines


def render_report(
    study: Study,
    figures: list[Path],
    command: str,
    max_current: float,
    sensitivity: Sensitivity | None = None,
    best_sweep: list[ClaimVerdict] | None = None,
) -> str:
    """The report's Markdown text.

    ``best_sweep`` holds the verdicts of C1-C5 under the best-supported reading (its delay sweep rerun), when
    that is not the default reading.
    """
    default = Reading.default(DEFAULT_LAW)
    lines = [
        "# Reproduction of Du, Chen, Liu, Chen (2021): 2DOF IMC for steer-by-wire with time delay",
        "",
        f"Generated by `{command}` (the run prints its wall time; the report keeps none, so a rerun that "
        "reproduces it leaves the file unchanged). Every number and verdict below is computed by the run; "
        "nothing is typed by hand. Experiments: 'friction law' (every paper case under the env's stick-slip and "
        "the paper's eq. 2), 'no friction', 'delay sweep' (plant delay 30-150 ms, controllers designed for 90 ms), "
        "'sensitivity' (what the paper leaves open, one factor at a time) and 'bench'.",
        "",
        "Setting: the paper's plant (Tables 1-2, Coulomb friction, tanh aligning torque) in `sbw_gym`, commands "
        f"held for a control period and delayed by tau; default reading: {_reading_text(default)} (the paper "
        "gives the ramp only as a figure). Controllers come from `baselines.POLICIES` with the paper's tunings "
        "(Table 4, sections 4.1 and 5), designed for the env's nominal delay (90 ms in simulation, 80 ms on the "
        "bench); the extra baselines (ours) are tuned by `python -m baselines.tuning` on held-out random "
        "references, never on these references. Metrics: max and mean |r - delta| over 0-5 s (rad).",
        "",
        *_summary(study, sensitivity),
        IMC_ND_TEXT,
        "",
        _settled_note(study),
        "",
        FRICTION_LAWS_TEXT,
        "",
        _final_note(study),
        "",
        "## Claims",
        "",
        "C1-C5 from the simulation under each plant variant (and under the best-supported reading, its delay sweep "
        "rerun); C6 from the bench under the same friction law.",
        "",
        *_claims_table(study, _describe(sensitivity.best) if sensitivity else None, best_sweep),
        "",
        *_claim_details(study, sensitivity, best_sweep),
        "## Simulation, tau = 90 ms, paper ramp",
        "",
        "Ours beside the paper's, with ours / paper - 1 in brackets.",
        "",
        *_sim_table(study),
        "",
        _current_note(study, max_current),
        "",
        *_differences_section(study, sensitivity),
    ]
    if sensitivity is not None:
        lines += _sensitivity_section(sensitivity)
    lines += [
        "## Bench preset (Tables 5 and 6 analogue)",
        "",
        "Bench env (`sbw_gym/SteerByWireBench-v1`: 45 ms transport delay, 35 ms sensor filter, 1 mrad noise), "
        f"mean over seeds {list(study.bench_seeds)}; the bench references are reconstructions (the paper gives no "
        "amplitudes or frequencies).",
        "",
        *_bench_table(study),
        "",
        "## Figures",
        "",
    ]
    for path in figures:
        lines += [f"![{path.stem}]({path.name})", ""]
    for variant in study.variants:
        lines += [
            f"## Delay sweep, {VARIANT_NAMES[variant]} (mean error, rad)",
            "",
            "| controller | " + " | ".join(f"{d * 1e3:.0f} ms" for d in study.delays) + " |",
            "|---|" + "---|" * len(study.delays),
        ]
        for name, runs in study.sweep[variant].items():
            lines.append(f"| {NAMES[name]} | " + " | ".join(f"{run.mean_error:.5f}" for run in runs) + " |")
        lines.append("")
    return "\n".join(lines)
