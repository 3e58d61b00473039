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
    DESIGNS,
    FIXED,
    MATCHED,
    NO_FRICTION,
    PAPER_CONTROLLERS,
    PAPER_LAW,
    SETTLED_WINDOW,
    Run,
    Study,
)
from baselines.reproduction.paper import BENCH_RESULTS, IMC_ND_SETTLED_ERROR, SIM_RESULTS
from baselines.reproduction.readings import Candidate
from baselines.reproduction.sensitivity import FIELDS, TOLERANCE, Fit, Reading, Sensitivity

__all__ = ["NAMES", "PAPER_ID", "bench_metrics", "claim_verdicts", "describe_reading", "render_report"]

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

#: The registered id of the paper's simulation at the reading this study supports (kept beside SteerByWire-v1).
PAPER_ID = "sbw_gym/SteerByWire-v2"

#: What each sweep design is, in a table header.
DESIGN_NAMES = {FIXED: "all designed for 90 ms", MATCHED: "model delay = plant's, 90 ms tunings"}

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


#: The paper's words on what was tuned at 90 ms, in the Chinese original, with our translation.
CONTROL_PARAMETERS_TEXT = (
    "The sweep's design (experiment 'sweep design'). After Fig. 4 (section 4.1) the paper writes "
    '"随着延迟量增大,由于三个控制方法的控制参数均是在延迟时间为 90 ms 下调校的,因此名义模型含延迟的 2DOF IMC '
    '的平均跟踪误差先减小后增大,但是增大幅度很小,对延迟量的变化不敏感" ("as the delay grows, because the control '
    "parameters of all three control methods were tuned at a delay of 90 ms, the mean tracking error of the 2DOF "
    "IMC whose nominal model contains the delay first falls, then rises, but rises very little: it is insensitive "
    'to the change of the delay"), and after Fig. 6 (section 4.2) "由于控制器参数均是在时间延迟为 90 ms时调校,'
    '因此越接近 90 ms,跟踪误差越小,反之,越大" ("because the controller parameters were all tuned at a time delay '
    'of 90 ms, the closer [the delay] is to 90 ms the smaller the tracking error, and the farther the larger"). '
    'Elsewhere the paper uses the same words for the tuned constants and for nothing else: "经典 PID 控制器参数的'
    '最优取值如下:比例增益系数为 42.48、积分增益系数为 507.4" ("the optimal values of the classical PID '
    "controller's parameters are: proportional gain 42.48, integral gain 507.4\"), Table 4's \"调试得到的滤波器参数"
    '最优取值" ("the optimal filter parameters obtained by tuning", the lambdas), and for IMC_nd on the bench '
    '"控制器参数取值为 lambda_r = 0.01, lambda_d = 0.6" ("the controller parameters are lambda_r = 0.01, '
    'lambda_d = 0.6"); the delay is a quantity of the nominal model ("名义模型含延迟", "the nominal model contains '
    'the delay"), identified on the bench, not tuned. And of the "three control methods" only IMC_d has a delay '
    'in its model at all: for PID and IMC_nd what was "tuned at 90 ms" can only be the gains and the lambdas. So '
    '"control parameters" covers the lambdas and the PID gains, and the text leaves the nominal model\'s delay '
    "open; the study runs the sweep both ways: 'all designed for 90 ms' (every controller, its internal model "
    "included, designed for 90 ms at every plant delay) and 'model delay = plant's, 90 ms tunings' (at each plant "
    "delay the nominal model has that delay; lambda_r, lambda_d and the PID gains keep their 90 ms values). PID and "
    "IMC_nd have no delay in their design, so the two designs give them the same runs. The text leans to the "
    "second: it explains IMC_d's curve by the tuning alone, where it explains IMC_nd's error by a nominal model "
    'that "does not match the actual model", and it advises a design per delay (at 30 ms "此时可以采用不含延迟的名义'
    '模型设计 2DOF IMC 控制器", "here one can design the 2DOF IMC with a nominal model without the delay"; below '
    '50 ms "可以采用 Taylor 近似求解 2DOF IMC 的控制器", "one can solve for the 2DOF IMC controller with the Taylor '
    'approximation"), which presumes the delay known at each point. The measurements below decide.'
)


def _metrics(runs) -> dict[str, tuple[float, float]]:
    return {name: (run.max_error, run.mean_error) for name, run in runs.items()}


def bench_metrics(study: Study, law: str) -> dict[str, dict[str, tuple[float, float]]] | None:
    """Bench input -> controller -> (max, mean) error under ``law``, or None if the bench did not run under it."""
    if law not in study.bench:
        return None
    return {ref: _metrics(study.bench[law][ref]) for ref in BENCH_INPUTS}


def claim_verdicts(
    study: Study, variant: str = DEFAULT_LAW, with_bench: bool = True, design: str = FIXED
) -> list[ClaimVerdict]:
    """The verdicts of C1-C6 on a simulation variant and sweep design (C6 from the bench under the same law)."""
    sweep = {name: [run.mean_error for run in runs] for name, runs in study.sweep[design][variant].items()}
    bench = bench_metrics(study, variant) if with_bench else None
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
    for design in DESIGNS:
        for law in study.laws:
            sweep = {n: max(r.saturation_fraction for r in runs) for n, runs in study.sweep[design][law].items()}
            binding = [f"{NAMES[n]} {_percent(f)} (at worst)" for n, f in sweep.items() if f > 0]
            lines.append(
                f"Delay sweep, {VARIANT_NAMES[law]}, {DESIGN_NAMES[design]}: "
                + (f"time saturated {', '.join(binding)}." if binding else "no controller is ever at the limit.")
            )
    return " ".join(lines)


def _candidate_label(c: Candidate) -> str:
    return f"{_describe(c.fit)}, {DESIGN_NAMES[c.design]}"


def _claims_table(study: Study, chosen: Candidate | None) -> list[str]:
    """Claim rows; a column per plant variant and sweep design at the default reading, and the chosen reading."""
    columns = [(v, d) for v in study.variants for d in DESIGNS]
    verdicts = {
        (v, d): {c.claim: c for c in claim_verdicts(study, v, with_bench=v != NO_FRICTION, design=d)}
        for v, d in columns
    }
    headers = [f"{VARIANT_NAMES[v]}, {DESIGN_NAMES[d]}" for v, d in columns]
    if chosen is not None:
        headers.append(f"the whole paper's reading: {_candidate_label(chosen)}")
    lines = ["| claim | " + " | ".join(headers) + " |", "|---|" + "---|" * len(headers)]
    for claim in verdicts[(DEFAULT_LAW, FIXED)]:
        cells = [f"**{verdicts[k][claim].verdict}**" if claim in verdicts[k] else "n/a (bench)" for k in columns]
        if chosen is not None:
            cells.append(f"**{chosen.verdicts[claim]}**" if claim in chosen.verdicts else "n/a (bench)")
        lines.append(f"| {claim} | " + " | ".join(cells) + " |")
    return lines


def _candidates_table(candidates: list[Candidate], chosen: Candidate) -> list[str]:
    """One row per reading of the whole paper: its findings reproduced, the chosen one marked."""
    claims = [c.claim for c in candidates[0].claims]
    lines = [
        "| reading (90 ms simulation) | sweep design | numbers within | IMC_nd settled (paper "
        f"{IMC_ND_SETTLED_ERROR:+.4f}) | " + " | ".join(claims) + " | findings reproduced |",
        "|---|---|---|---|" + "---|" * len(claims) + "---|",
    ]
    for c in candidates:
        mark = " **(chosen)**" if c is chosen else ""
        settled = c.fit.runs["imc-nodelay"].settled_error
        cells = [
            f"{_describe(c.fit)}{mark}",
            DESIGN_NAMES[c.design],
            f"{c.fit.within}/{len(c.fit.deviations)} (worst {c.fit.worst:.0%})",
            f"{_signed(settled)}" + ("" if math.isnan(settled) else f" ({c.settled_deviation:+.0%})"),
            *(c.verdicts[claim] for claim in claims),
            f"{c.agreements}/{c.findings}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _claim_details(sensitivity: Sensitivity | None, candidates: list[Candidate]) -> list[str]:
    lines = []
    for claim in [c.claim for c in candidates[0].claims]:
        first = next(c for c in candidates[0].claims if c.claim == claim)
        lines += [f"### {claim}", "", f"> {first.text}", ""]
        for candidate in candidates:
            verdict = next((v for v in candidate.claims if v.claim == claim), None)
            if verdict is None:
                continue
            lines.append(f"{_candidate_label(candidate)}: **{verdict.verdict}**")
            lines.append("")
            lines += [f"- [{'x' if c.passed else ' '}] {c.description} (margin {c.margin})" for c in verdict.checks]
            lines.append("")
        if sensitivity is not None and claim in ("C1", "C4"):
            holds = [f for f in sensitivity.fits if _verdict_on(f, claim) == REPRODUCES]
            lines.append(
                f"Sensitivity study (experiment 'sensitivity', 90 ms numbers only): {claim} reproduces under "
                f"{len(holds)} of the {len(sensitivity.fits)} readings tried"
                + (f", among them {_describe(holds[0])}." if holds else ".")
            )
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


def _numbers_text(fit: Fit) -> str:
    return ", ".join(
        f"{_short(n)} {fit.errors[n][0]:.4f} / {fit.errors[n][1]:.5f} (paper {SIM_RESULTS[n][0]:.4g} / "
        f"{SIM_RESULTS[n][1]:.4g})"
        for n in SIM_RESULTS
    )


def _summary(
    sensitivity: Sensitivity | None, candidates: list[Candidate] | None, chosen: Candidate | None
) -> list[str]:
    """The whole paper's best-supported reading, its evidence and what the other readings give, first in the report."""
    if sensitivity is None or chosen is None or not candidates:
        return []
    best = sensitivity.best
    default = sensitivity.default(DEFAULT_LAW)
    settled = chosen.fit.runs["imc-nodelay"].settled_error
    claims = ", ".join(f"{c.claim} {c.verdict}" for c in chosen.claims)
    lines = [
        "## Summary",
        "",
        f"Best-supported reading of the whole paper (experiments 'sensitivity', 'friction law' and 'sweep design'; "
        f"the most of the paper's {chosen.findings} findings reproduced: its ten 90 ms numbers and IMC_nd's settled "
        f"error within {TOLERANCE:.0%}, and its claims C1-C6; then the fewest changes from the default reading, then "
        f"the smallest worst deviation): **{_candidate_label(chosen)}**. It reproduces {chosen.agreements} of the "
        f"{chosen.findings}: {chosen.fit.within} of the ten 90 ms numbers within {TOLERANCE:.0%} (worst "
        f"{chosen.fit.worst:.0%}; max / mean error {_numbers_text(chosen.fit)}); IMC_nd's mean signed error over "
        f"{SETTLED_WINDOW[0]:g}-{SETTLED_WINDOW[1]:g} s {_signed(settled)} rad (paper about "
        f"{IMC_ND_SETTLED_ERROR:+.4f}); claims: {claims} (C6 from the bench under the same friction law).",
        "",
    ]
    others = [c for c in candidates if c.fit is chosen.fit and c is not chosen]
    for other in others:
        changed = [
            f"{c.claim} {c.verdict}" for c in other.claims if c.verdict != chosen.verdicts.get(c.claim, c.verdict)
        ]
        lines += [
            f"The same reading under the other sweep design ({DESIGN_NAMES[other.design]}): "
            + (f"{', '.join(changed)}; " if changed else "every claim as above; ")
            + f"{other.agreements} of {other.findings} findings. The design moves only the sweep's claims (C2, C3, "
            "C5): at 90 ms the two designs are the same controllers.",
            "",
        ]
    every = [c for c in candidates if c.reproduced == len(c.claims)]
    if every:
        lines.append(
            f"{len(every)} of the {len(candidates)} readings judged reproduce every claim: "
            + "; ".join(_candidate_label(c) for c in every)
            + "."
        )
    else:
        lines.append(_conflict(candidates))
    lines.append("")
    registered = Reading.registered(PAPER_ID)
    gap = registered.changes(chosen.reading)
    lines += [
        f"Preset: `{PAPER_ID}` registers "
        + (
            "this reading's simulation at 90 ms (its friction law, ramp, friction magnitude, control period, solver "
            "step and current limit); its fixed delay is the nominal model's, so a controller designed from it for "
            "another delay is the sweep's second design."
            if not gap
            else "a different reading: " + ", ".join(f"{FIELD_NAMES[k]} {_value(k, v)}" for k, v in gap.items()) + "."
        )
        + " `sbw_gym/SteerByWire-v1` stays the default reading, for comparison.",
        "",
        f"90 ms numbers alone (experiment 'sensitivity'): the best-supported reading is {_describe(best)}, "
        f"{best.within} of 10 within {TOLERANCE:.0%} (worst {best.worst:.0%}; the default reading {default.within}, "
        f"worst {default.worst:.0%}).",
        "",
        *_law_sentence(sensitivity),
    ]
    return lines


def _conflict(candidates: list[Candidate]) -> str:
    """Which claims no reading judged reproduces together, measured: for each claim, the readings it holds under."""
    parts = []
    for claim in [c.claim for c in candidates[0].claims]:
        holds = [c for c in candidates if c.verdicts.get(claim) == REPRODUCES]
        parts.append(f"{claim} under {len(holds)}")
    return (
        f"No reading judged reproduces every claim: the claims conflict. Readings (of {len(candidates)}) a claim "
        "reproduces under: " + ", ".join(parts) + "."
    )


def _remaining_section(sensitivity: Sensitivity, chosen: Candidate) -> list[str]:
    """Every difference left at the chosen reading, and the one further change that moves it most."""
    near = [f for f in sensitivity.fits if len(f.reading.changes(chosen.reading)) == 1]
    lines = [
        "## What remains different at the whole paper's reading, and what moves it",
        "",
        f"At {_candidate_label(chosen)}: each of the paper's numbers, ours, and the single further change "
        f"(experiment 'sensitivity', the readings one factor away from this one: {len(near)} tried) that brings "
        "ours closest to the paper's, with how many of the ten numbers that reading keeps within "
        f"{TOLERANCE:.0%}.",
        "",
        "| number | paper | ours | closest one change away | there | numbers within there |",
        "|---|---|---|---|---|---|",
    ]

    def row(label: str, paper: float, value_of) -> str:
        ours = value_of(chosen.fit)
        if math.isnan(ours):
            return f"| {label} | {paper:.4g} | n/a (episode too short) | - | - | - |"
        cells = [f"{paper:.4g}", f"{ours:.4g} ({_deviation(ours, paper)})"]
        scored = [(abs(value_of(f) / paper - 1), f) for f in near if not math.isnan(value_of(f))]
        if scored:
            fit = min(scored, key=lambda item: item[0])[1]
            moved = fit.reading.changes(chosen.reading)
            change = ", ".join(f"{FIELD_NAMES[k]} {_value(k, v)}" for k, v in moved.items())
            cells += [change, f"{value_of(fit):.4g} ({_deviation(value_of(fit), paper)})", f"{fit.within}/10"]
        else:
            cells += ["-", "-", "-"]
        return f"| {label} | " + " | ".join(cells) + " |"

    for name in PAPER_CONTROLLERS:
        for index, metric in ((0, "max"), (1, "mean")):
            lines.append(row(f"{_short(name)} {metric}", SIM_RESULTS[name][index],
                             lambda f, name=name, index=index: f.errors[name][index]))  # fmt: skip
    lines.append(row("IMC_nd settled error", IMC_ND_SETTLED_ERROR, lambda f: f.runs["imc-nodelay"].settled_error))
    lines.append("")
    failing = [(v.claim, c) for v in chosen.claims for c in v.checks if not c.passed]
    lines.append(
        "Claims at this reading: "
        + (
            "every check passes."
            if not failing
            else "the checks that fail: " + "; ".join(f"{claim}: {c.description} ({c.margin})" for claim, c in failing)
        )
        + " The bench's own numbers (Tables 5-6) rest on reconstructed references (the paper gives no amplitudes or "
        "frequencies): C6 compares the controllers' order there, and the bench table below gives each number."
    )
    lines.append("")
    return lines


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


def _sweep_tables(title: str, delays, sweeps: dict[str, dict]) -> list[str]:
    lines = []
    for label, sweep in sweeps.items():
        lines += [
            f"## {title}, {label} (mean error, rad)",
            "",
            "| controller | " + " | ".join(f"{d * 1e3:.0f} ms" for d in delays) + " |",
            "|---|" + "---|" * len(delays),
        ]
        for name, runs in sweep.items():
            lines.append(f"| {NAMES[name]} | " + " | ".join(f"{run.mean_error:.5f}" for run in runs) + " |")
        lines.append("")
    return lines


def render_report(
    study: Study,
    figures: list[Path],
    command: str,
    max_current: float,
    sensitivity: Sensitivity | None = None,
    candidates: list[Candidate] | None = None,
    chosen: Candidate | None = None,
) -> str:
    """The report's Markdown text.

    ``candidates`` are the readings of the whole paper judged (each with its delay sweep and verdicts), and
    ``chosen`` the best supported of them.
    """
    default = Reading.default(DEFAULT_LAW)
    lines = [
        "# Reproduction of Du, Chen, Liu, Chen (2021): 2DOF IMC for steer-by-wire with time delay",
        "",
        f"Generated by `{command}` (the run prints its wall time; the report keeps none, so a rerun that "
        "reproduces it leaves the file unchanged). Every number and verdict below is computed by the run; "
        "nothing is typed by hand. Experiments: 'friction law' (every paper case under the env's stick-slip and "
        "the paper's eq. 2), 'no friction', 'delay sweep' (plant delay 30-150 ms), 'sweep design' (the sweep with "
        "every controller designed for 90 ms, and with the nominal model's delay equal to the plant's, the 90 ms "
        "tunings kept), 'sensitivity' (what the paper leaves open, one factor at a time) and 'bench'.",
        "",
        "Setting: the paper's plant (Tables 1-2, Coulomb friction, tanh aligning torque) in `sbw_gym`, commands "
        f"held for a control period and delayed by tau; default reading: {_reading_text(default)} (the paper "
        "gives the ramp only as a figure). Controllers come from `baselines.POLICIES` with the paper's tunings "
        "(Table 4, sections 4.1 and 5), designed for the env's nominal delay (90 ms in simulation, 80 ms on the "
        "bench); the extra baselines (ours) are tuned by `python -m baselines.tuning` on held-out random "
        "references, never on these references. Metrics: max and mean |r - delta| over 0-5 s (rad).",
        "",
        *_summary(sensitivity, candidates, chosen),
    ]
    if candidates and chosen is not None:
        lines += [
            "Every reading of the whole paper judged (C1-C5 from its own delay sweep under the design named, C6 from "
            "the bench under its friction law):",
            "",
            *_candidates_table(candidates, chosen),
            "",
        ]
    lines += [
        CONTROL_PARAMETERS_TEXT,
        "",
        IMC_ND_TEXT,
        "",
        _settled_note(study),
        "",
        FRICTION_LAWS_TEXT,
        "",
        _final_note(study),
        "",
    ]
    if sensitivity is not None and chosen is not None:
        lines += _remaining_section(sensitivity, chosen)
    lines += [
        "## Claims",
        "",
        "C1-C5 from the simulation under each plant variant and sweep design at the default reading, and under the "
        "whole paper's reading; C6 from the bench under the same friction law.",
        "",
        *_claims_table(study, chosen),
        "",
    ]
    if candidates:
        lines += _claim_details(sensitivity, candidates)
    lines += [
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
    for design in DESIGNS:
        sweeps = {VARIANT_NAMES[v]: study.sweep[design][v] for v in study.variants}
        lines += _sweep_tables(f"Delay sweep, default reading, {DESIGN_NAMES[design]}", study.delays, sweeps)
    default_fits = {id(sensitivity.default(law)) for law in study.laws} if sensitivity else set()
    for c in candidates or []:
        if id(c.fit) not in default_fits:
            lines += _sweep_tables("Delay sweep", c.delays, {_candidate_label(c): c.sweep})
    return "\n".join(lines)
