"""Verdicts on the paper's claims C1-C6, computed from the measured numbers.

Each claim is split into checks, each a comparison of measured numbers with
its margin. A claim *reproduces* when every check passes, *partly* when some
do, and *does not* when none does. The same checks on the frictionless plant
tell whether friction is what breaks a claim, and the same checks under
each friction law and each reading of the sensitivity study tell which
readings a claim holds under.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from baselines.reproduction.paper import CLAIMS

__all__ = ["Check", "ClaimVerdict", "evaluate_claims", "verdict"]

REPRODUCES, PARTLY, DOES_NOT = "reproduces", "partly", "does not reproduce"

#: C3: "about equal" means mean errors within this relative difference.
ABOUT_EQUAL = 0.2
#: C2: "grows markedly" means the mean error at the longest delay is at least this multiple of the shortest's.
MARKEDLY = 1.5
#: C5: the delay (s) the paper names as the crossover.
CROSSOVER = 0.05


@dataclass(frozen=True)
class Check:
    """One measured comparison."""

    description: str
    passed: bool
    margin: str


@dataclass(frozen=True)
class ClaimVerdict:
    """A claim, its checks, and the verdict they give."""

    claim: str
    text: str
    checks: tuple[Check, ...]

    @property
    def verdict(self) -> str:
        """``reproduces``, ``partly`` or ``does not reproduce``."""
        return verdict([c.passed for c in self.checks])


def verdict(passed: Sequence[bool]) -> str:
    """All checks pass: reproduces; some: partly; none: does not reproduce.

    >>> verdict([True, True]), verdict([True, False]), verdict([False])
    ('reproduces', 'partly', 'does not reproduce')
    """
    if not passed:
        raise ValueError("a claim needs at least one check")
    if all(passed):
        return REPRODUCES
    return PARTLY if any(passed) else DOES_NOT


def _smallest(values: Mapping[str, float], name: str, metric: str, unit: str = "rad") -> Check:
    others = {k: v for k, v in values.items() if k != name}
    rival = min(others, key=others.get)
    gap = others[rival] - values[name]
    return Check(
        f"{name} has the smallest {metric} ({values[name]:.4g} {unit}; next {rival} {others[rival]:.4g})",
        gap > 0,
        f"{gap / others[rival]:+.0%} relative to {rival}",
    )


def _less(a: str, va: float, b: str, vb: float, metric: str) -> Check:
    return Check(f"{a} {metric} {va:.4g} < {b} {vb:.4g} rad", va < vb, f"{(vb - va) / vb:+.0%} of {b}")


Metrics = Mapping[str, tuple[float, float]]  # controller -> (max, mean)
Sweep = Mapping[str, Sequence[float]]  # controller -> mean error per delay


def claim_checks(
    sim: Metrics,
    delays: np.ndarray | None = None,
    sweep: Sweep | None = None,
    bench: Mapping[str, Metrics] | None = None,
) -> dict[str, tuple[Check, ...]]:
    """The checks of every claim the numbers given can judge.

    C1 and C4 need only the 90 ms numbers ``sim``; C2, C3 and C5 the delay
    sweep (``delays`` and ``sweep``); C6 the bench results.
    """
    paper3 = ("imc-allpole", "imc-nodelay", "pid")
    five = ("imc-allpole", "imc-nodelay", "pid", "imc-pade", "imc-taylor")
    checks: dict[str, tuple[Check, ...]] = {}
    checks["C1"] = (
        _smallest({k: sim[k][0] for k in five}, "imc-allpole", "max error"),
        _smallest({k: sim[k][1] for k in five}, "imc-allpole", "mean error"),
    )
    c4 = []
    for index, metric in ((0, "max"), (1, "mean")):
        c4.append(_less("all-pole", sim["imc-allpole"][index], "Pade", sim["imc-pade"][index], metric))
        c4.append(_less("Pade", sim["imc-pade"][index], "Taylor", sim["imc-taylor"][index], metric))
    checks["C4"] = tuple(c4)
    if delays is not None and sweep is not None:
        checks.update(_sweep_checks(np.asarray(delays, dtype=float), sweep))
    if bench is not None:
        c6 = []
        for reference, values in bench.items():
            for index, metric in ((0, "max error"), (1, "mean error")):
                check = _smallest({k: values[k][index] for k in paper3}, "imc-allpole", f"{reference} {metric}")
                c6.append(check)
        checks["C6"] = tuple(c6)
    return dict(sorted(checks.items()))


def _sweep_checks(delays: np.ndarray, sweep: Sweep) -> dict[str, tuple[Check, ...]]:
    """C2, C3 and C5, from the mean error of each controller at each delay."""
    paper3 = ("imc-allpole", "imc-nodelay", "pid")
    checks: dict[str, tuple[Check, ...]] = {}
    ms = {k: np.asarray(sweep[k], dtype=float) for k in paper3}
    spread = {k: float(v.max() / v.min() - 1) for k, v in ms.items()}
    growth = {k: float(v[-1] / v[0]) for k, v in ms.items()}
    inner = int(np.argmin(ms["imc-allpole"]))
    checks["C2"] = (
        Check(
            f"IMC_d's mean error varies least over {delays[0] * 1e3:.0f}-{delays[-1] * 1e3:.0f} ms "
            f"(max/min - 1: IMC_d {spread['imc-allpole']:.0%}, IMC_nd {spread['imc-nodelay']:.0%}, "
            f"PID {spread['pid']:.0%})",
            spread["imc-allpole"] < min(spread["imc-nodelay"], spread["pid"]),
            f"{min(spread['imc-nodelay'], spread['pid']) - spread['imc-allpole']:+.0%} points",
        ),
        Check(
            f"IMC_d's mean error first falls, then rises: its minimum lies strictly inside the range "
            f"(measured at {delays[inner] * 1e3:.0f} ms)",
            0 < inner < len(delays) - 1,
            f"minimum at {delays[inner] * 1e3:.0f} ms",
        ),
        Check(
            f"IMC_nd's mean error grows markedly: x{growth['imc-nodelay']:.2f} from "
            f"{delays[0] * 1e3:.0f} to {delays[-1] * 1e3:.0f} ms (markedly: >= x{MARKEDLY})",
            growth["imc-nodelay"] >= MARKEDLY,
            f"x{growth['imc-nodelay']:.2f} vs x{MARKEDLY}",
        ),
        Check(
            f"PID's grows, less than IMC_nd's: x{growth['pid']:.2f}",
            1 < growth["pid"] < growth["imc-nodelay"],
            f"x{growth['pid']:.2f} vs x{growth['imc-nodelay']:.2f}",
        ),
    )
    first = {k: float(ms[k][0]) for k in ("imc-allpole", "imc-nodelay")}
    rel = abs(first["imc-allpole"] - first["imc-nodelay"]) / max(first.values())
    checks["C3"] = (
        Check(
            f"at {delays[0] * 1e3:.0f} ms IMC_d {first['imc-allpole']:.4g} and IMC_nd {first['imc-nodelay']:.4g} rad "
            f"mean error within {ABOUT_EQUAL:.0%}",
            rel <= ABOUT_EQUAL,
            f"{rel:.0%} apart",
        ),
    )
    approx = {k: np.asarray(sweep[k], dtype=float) for k in ("imc-allpole", "imc-pade", "imc-taylor")}
    c5 = []
    for j, d in enumerate(delays):
        best_other = min(approx["imc-pade"][j], approx["imc-taylor"][j])
        ap = approx["imc-allpole"][j]
        if d < CROSSOVER:
            c5.append(
                Check(
                    f"{d * 1e3:.0f} ms: all-pole {ap:.4g} worse than the better of Pade/Taylor {best_other:.4g}",
                    ap > best_other,
                    f"{(ap - best_other) / best_other:+.0%}",
                )
            )
        elif d > CROSSOVER:
            worst_other = max(approx["imc-pade"][j], approx["imc-taylor"][j])
            c5.append(
                Check(
                    f"{d * 1e3:.0f} ms: all-pole {ap:.4g} better than both Pade and Taylor (best {best_other:.4g})",
                    ap < best_other,
                    f"{(best_other - ap) / best_other:+.0%} (worst {worst_other:.4g})",
                )
            )
    checks["C5"] = tuple(c5)
    return checks


def evaluate_claims(
    sim: Metrics,
    delays: np.ndarray | None = None,
    sweep: Sweep | None = None,
    bench: Mapping[str, Metrics] | None = None,
) -> list[ClaimVerdict]:
    """The verdict on each claim the numbers given can judge (see :func:`claim_checks`)."""
    return [ClaimVerdict(c, CLAIMS[c], tuple(checks)) for c, checks in claim_checks(sim, delays, sweep, bench).items()]
