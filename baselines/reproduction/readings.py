"""Readings of the whole paper: a reading of its simulation, a design of its delay sweep, and every claim there.

A :class:`Candidate` joins one reading of the Fig. 3 simulation (a
:class:`~baselines.reproduction.sensitivity.Fit`: its ten 90 ms numbers and
IMC_nd's settled error), one design of the delay sweep
(:data:`~baselines.reproduction.experiments.DESIGNS`) with the sweep run
under both, and the bench under the reading's friction law; its verdicts on
C1-C6 are computed by :func:`~baselines.reproduction.claims.evaluate_claims`.
:func:`best_candidate` picks the reading best supported by the whole paper:
the most of its findings (ten numbers, one settled error, six claims)
reproduced.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from baselines.reproduction.claims import REPRODUCES, ClaimVerdict, evaluate_claims
from baselines.reproduction.experiments import DESIGNS, Run
from baselines.reproduction.paper import IMC_ND_SETTLED_ERROR
from baselines.reproduction.sensitivity import TOLERANCE, Fit, Reading

__all__ = ["Candidate", "best_candidate", "candidate"]


@dataclass(frozen=True)
class Candidate:
    """A reading of the whole paper and its verdicts.

    Attributes
    ----------
    fit
        The reading's 90 ms runs (the ten numbers, IMC_nd's settled error).
    design
        The delay sweep's design, one of :data:`~baselines.reproduction.experiments.DESIGNS`.
    delays, sweep
        The sweep's plant delays (s) and each controller's runs at them.
    claims
        The verdicts on C1-C5 (and C6, from the bench under the reading's friction law, when it ran).
    """

    fit: Fit
    design: str
    delays: np.ndarray
    sweep: Mapping[str, Sequence[Run]]
    claims: tuple[ClaimVerdict, ...]

    @property
    def reading(self) -> Reading:
        """The reading of the simulation."""
        return self.fit.reading

    @property
    def verdicts(self) -> dict[str, str]:
        """Claim -> verdict."""
        return {c.claim: c.verdict for c in self.claims}

    @property
    def reproduced(self) -> int:
        """How many claims reproduce."""
        return sum(v == REPRODUCES for v in self.verdicts.values())

    @property
    def settled_deviation(self) -> float:
        """IMC_nd's mean signed error over the settled window, ours / paper - 1 (NaN if the episode is too short)."""
        return self.fit.runs["imc-nodelay"].settled_error / IMC_ND_SETTLED_ERROR - 1

    @property
    def agreements(self) -> int:
        """The paper's findings this reading reproduces.

        The ten numbers and the settled error within :data:`~baselines.reproduction.sensitivity.TOLERANCE`,
        and the claims that reproduce.
        """
        return self.fit.within + int(abs(self.settled_deviation) <= TOLERANCE) + self.reproduced

    @property
    def findings(self) -> int:
        """How many findings :attr:`agreements` counts from."""
        return len(self.fit.deviations) + 1 + len(self.claims)


def candidate(
    fit: Fit,
    design: str,
    delays: np.ndarray,
    sweep: Mapping[str, Sequence[Run]],
    bench: Mapping[str, Mapping[str, tuple[float, float]]] | None = None,
) -> Candidate:
    """The candidate of ``fit``'s reading with the sweep ``sweep`` run under ``design``, its claims judged."""
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(map(repr, DESIGNS))}, got {design!r}")
    means = {name: [run.mean_error for run in runs] for name, runs in sweep.items()}
    claims = evaluate_claims(fit.errors, delays, means, bench)
    return Candidate(fit, design, np.asarray(delays, dtype=float), dict(sweep), tuple(claims))


def _score(c: Candidate) -> tuple[int, int, float, int]:
    """Smaller is better supported: the most findings reproduced, the fewest changes, the smallest worst deviation.

    The findings are the ten 90 ms numbers, IMC_nd's settled error and the
    claims (:attr:`Candidate.agreements`); the changes are counted from the
    default reading of the candidate's friction law; the worst deviation is
    that of the ten numbers. Last comes the order of ``DESIGNS`` (the two
    designs share the 90 ms numbers).
    """
    changes = len(c.reading.changes(Reading.default(c.reading.law)))
    return (-c.agreements, changes, c.fit.worst, DESIGNS.index(c.design))


def best_candidate(candidates: Sequence[Candidate]) -> Candidate:
    """The candidate best supported by the whole paper (see :func:`_score`)."""
    if not candidates:
        raise ValueError("candidates must hold at least one candidate")
    return min(candidates, key=_score)
