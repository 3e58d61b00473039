"""Aggregates per policy and scenario group, and the overall rank.

Spread
    Per (policy, group) and per (policy, scenario), every metric is averaged
    over the episodes (seeds, and the group's scenarios, each episode weighing
    the same) with the 95% percentile interval of the stratified bootstrap
    (rliable's estimator, :mod:`leaderboard.intervals`: each scenario a
    stratum) and the number of episodes. A scenario with fewer than
    :data:`leaderboard.intervals.MIN_RUNS` episodes gives no interval (its
    bounds are NaN). The interval describes the spread over the episodes the
    suite draws, not a population: the deterministic scenarios contribute one
    episode each.

Rank
    In each group, the ranked policies are ordered by their mean of
    ``mean_abs_error`` (the paper's average tracking error), ties broken by
    their mean of ``max_abs_error``; tied on both they share the lower rank
    (competition ranking: 1, 2, 2, 4). Two means are tied when they are equal
    to :data:`leaderboard.precision.RANK_DIGITS` significant digits (the
    precision results carry across CPUs: float noise never orders policies).
    A policy's *score* is the mean of its group ranks, every group weighing
    the same. The overall order is by score, ties broken by the mean over
    groups of the group mean ``max_abs_error`` (to the same digits); policies
    tied on both share a rank, listed by name.

    A policy is ranked only if it has every episode of the suite and no
    failure; the others are listed after the ranked ones, without a rank.
    An episode ended early by ``|δ| > max_angle`` (terminated) counts with
    the metrics of the samples it ran (its maximum error is then at least
    ``max_angle`` minus the largest reference); the table shows the fraction
    of such episodes beside the rank.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from leaderboard.intervals import CONFIDENCE, Interval, stratified_interval
from leaderboard.precision import rank_key

__all__ = [
    "CONFIDENCE",
    "GroupSummary",
    "Interval",
    "Standing",
    "mean_interval",
    "rank_policies",
    "summarize",
]

_SUMMARY_METRICS = ("max_abs_error", "mean_abs_error", "rms_error", "rms_current", "saturation_fraction")


def mean_interval(values: Sequence[float], confidence: float = CONFIDENCE) -> Interval:
    """The mean of ``values`` (one stratum) and its interval (:func:`leaderboard.intervals.stratified_interval`).

    >>> interval = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    >>> interval.mean, interval.n, round(interval.low, 1), round(interval.high, 1)
    (3.0, 5, 1.8, 4.2)
    """
    return stratified_interval([values], confidence)


@dataclass(frozen=True)
class GroupSummary:
    """One policy's metrics over one group (or one scenario) of episodes."""

    policy: str
    group: str
    metrics: dict[str, Interval]
    terminated_fraction: float
    episodes: int


def summarize(episodes: Iterable[Mapping[str, Any]], by: str = "group") -> dict[tuple[str, str], GroupSummary]:
    """Summaries keyed by (policy, group) (``by="group"``) or (policy, scenario) (``by="scenario"``)."""
    if by not in ("group", "scenario"):
        raise ValueError(f"by must be 'group' or 'scenario', got {by!r}")
    buckets: dict[tuple[str, str], list[Mapping[str, Any]]] = defaultdict(list)
    for e in episodes:
        buckets[(e["policy"], e[by])].append(e)
    summaries = {}
    for key in sorted(buckets):
        rows = buckets[key]
        strata: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
        for r in rows:
            strata[r["scenario"]].append(r)
        summaries[key] = GroupSummary(
            policy=key[0],
            group=key[1],
            metrics={
                m: stratified_interval([[r["metrics"][m] for r in stratum] for stratum in strata.values()])
                for m in _SUMMARY_METRICS
            },
            terminated_fraction=sum(bool(r["terminated"]) for r in rows) / len(rows),
            episodes=len(rows),
        )
    return summaries


@dataclass(frozen=True)
class Standing:
    """A policy's place on the leaderboard.

    ``rank`` and ``score`` are None for an unranked policy (incomplete or
    failed); ``reason`` then says why.
    """

    policy: str
    rank: int | None
    score: float | None
    group_ranks: dict[str, int]
    groups: dict[str, GroupSummary]
    mean_abs_error: float
    max_abs_error: float
    reason: str | None = None


def _competition_ranks(keys: Sequence[tuple[float, ...]]) -> list[int]:
    ranks, order = [0] * len(keys), sorted(range(len(keys)), key=lambda i: keys[i])
    for position, i in enumerate(order):
        previous = order[position - 1] if position else None
        ranks[i] = ranks[previous] if previous is not None and keys[previous] == keys[i] else position + 1
    return ranks


def rank_policies(
    episodes: Sequence[Mapping[str, Any]],
    failures: Sequence[Mapping[str, Any]],
    scenarios: Sequence[Mapping[str, Any]],
    policies: Iterable[str],
) -> list[Standing]:
    """The leaderboard: ranked policies by rank, then the unranked by name (see the module docstring).

    Parameters
    ----------
    episodes, failures, scenarios
        As in a results document (``document["episodes"]``, ``["failures"]``,
        ``["suite"]["scenarios"]``).
    policies
        The policies to place.
    """
    policies = sorted(set(policies))
    groups = list(dict.fromkeys(s["group"] for s in scenarios))
    expected = {(s["name"], seed) for s in scenarios for seed in s["seeds"]}
    have: dict[str, set[tuple[str, int]]] = defaultdict(set)
    for e in episodes:
        have[e["policy"]].add((e["scenario"], e["seed"]))
    failed: dict[str, str] = {}
    for f in failures:
        where = f" on {f['scenario']}" if f["scenario"] else ""
        failed.setdefault(f["policy"], f"failed{where}: {f['error']}")
    summaries = summarize(episodes)

    def overall(policy: str, metric: str) -> float:
        values = [summaries[(policy, g)].metrics[metric].mean for g in groups if (policy, g) in summaries]
        return float(np.mean(values)) if values else math.nan

    ranked = []
    reasons: dict[str, str] = {}
    for p in policies:
        if p in failed:
            reasons[p] = failed[p]
        elif not expected <= have[p]:
            reasons[p] = f"incomplete: {len(expected - have[p])} of {len(expected)} episodes missing"
        else:
            ranked.append(p)
    group_ranks: dict[str, dict[str, int]] = {p: {} for p in policies}
    for g in groups:
        keys = [
            (
                rank_key(summaries[(p, g)].metrics["mean_abs_error"].mean),
                rank_key(summaries[(p, g)].metrics["max_abs_error"].mean),
            )
            for p in ranked
        ]
        for p, r in zip(ranked, _competition_ranks(keys), strict=True):
            group_ranks[p][g] = r
    scores = {p: float(np.mean(list(group_ranks[p].values()))) for p in ranked}
    keys = [(scores[p], rank_key(overall(p, "max_abs_error"))) for p in ranked]
    overall_ranks = dict(zip(ranked, _competition_ranks(keys), strict=True))
    standings = [
        Standing(
            policy=p,
            rank=overall_ranks.get(p),
            score=scores.get(p),
            group_ranks=group_ranks[p],
            groups={g: summaries[(p, g)] for g in groups if (p, g) in summaries},
            mean_abs_error=overall(p, "mean_abs_error"),
            max_abs_error=overall(p, "max_abs_error"),
            reason=reasons.get(p),
        )
        for p in policies
    ]
    return sorted(standings, key=lambda s: (s.rank is None, s.rank or 0, s.policy))
