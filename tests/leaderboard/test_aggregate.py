from __future__ import annotations

import math

import numpy as np
import pytest

from leaderboard.aggregate import mean_interval, rank_policies, summarize

SCENARIOS = [
    {"name": "s1", "group": "g1", "seeds": [0, 1]},
    {"name": "s2", "group": "g2", "seeds": [0]},
]


def episode(policy, scenario, seed, mean, maximum, terminated=False):
    group = {"s1": "g1", "s2": "g2"}[scenario]
    metrics = {
        "max_abs_error": maximum,
        "mean_abs_error": mean,
        "rms_error": mean,
        "rms_current": 1.0,
        "saturation_fraction": 0.0,
        "steps": 10,
    }
    return {
        "policy": policy,
        "scenario": scenario,
        "group": group,
        "seed": seed,
        "terminated": terminated,
        "metrics": metrics,
    }


def hand_made():
    # g1: A mean 2 (max 10), B mean 2 (max 8), C mean 0.5 -> ranks C 1, B 2 (tie on mean, lower max), A 3
    # g2: B 4 -> 1, A 5 -> 2, C 6 -> 3.   Scores: A 2.5, B 1.5, C 2.0 -> B, C, A
    return [
        episode("A", "s1", 0, 1.0, 10.0),
        episode("A", "s1", 1, 3.0, 10.0),
        episode("A", "s2", 0, 5.0, 20.0),
        episode("B", "s1", 0, 2.0, 8.0),
        episode("B", "s1", 1, 2.0, 8.0),
        episode("B", "s2", 0, 4.0, 30.0),
        episode("C", "s1", 0, 0.5, 50.0),
        episode("C", "s1", 1, 0.5, 50.0),
        episode("C", "s2", 0, 6.0, 1.0),
    ]


def test_the_interval_of_one_stratum_is_the_plain_bootstrap_of_the_mean():
    values = np.random.default_rng(1).normal(3.0, 1.0, 64)
    interval = mean_interval(values)
    # the percentile bootstrap of a mean of 64 normal values: about mean +- 1.96 s / sqrt(n)
    half = 1.96 * values.std(ddof=0) / math.sqrt(64)
    assert interval.mean == pytest.approx(values.mean()) and interval.n == 64
    assert interval.half_width == pytest.approx(half, rel=0.1)


def test_too_few_values_have_no_interval_and_identical_values_a_zero_one():
    one = mean_interval([0.2])
    assert one.mean == 0.2 and math.isnan(one.low) and math.isnan(one.high)
    same = mean_interval([0.2] * 4)
    assert same.low == pytest.approx(0.2) and same.high == pytest.approx(0.2)
    with pytest.raises(ValueError, match="non-empty"):
        mean_interval([])
    with pytest.raises(ValueError, match="confidence must be in"):
        mean_interval([1.0, 2.0], confidence=1.5)


def test_group_summaries_average_each_episode_once():
    summaries = summarize([*hand_made(), episode("A", "s1", 2, 5.0, 1.0, terminated=True)])
    a = summaries[("A", "g1")]
    assert a.episodes == 3 and a.metrics["mean_abs_error"].mean == pytest.approx(3.0)
    assert a.terminated_fraction == pytest.approx(1 / 3)
    assert summaries[("B", "g2")].metrics["max_abs_error"].mean == 30.0
    by_scenario = summarize(hand_made(), by="scenario")
    assert by_scenario[("C", "s2")].metrics["mean_abs_error"].mean == 6.0


def test_ranking_on_hand_made_results():
    rows = rank_policies(hand_made(), [], SCENARIOS, ["A", "B", "C"])
    assert [(r.policy, r.rank, r.score) for r in rows] == [("B", 1, 1.5), ("C", 2, 2.0), ("A", 3, 2.5)]
    by_name = {r.policy: r for r in rows}
    assert by_name["A"].group_ranks == {"g1": 3, "g2": 2}
    assert by_name["B"].group_ranks == {"g1": 2, "g2": 1}
    assert by_name["C"].mean_abs_error == pytest.approx((0.5 + 6.0) / 2)


def test_equal_score_is_broken_by_max_error_and_full_ties_share_a_rank():
    # P and Q swap places between groups: same score 1.5; P's max errors are lower.
    eps = [
        episode("P", "s1", 0, 1.0, 1.0),
        episode("P", "s1", 1, 1.0, 1.0),
        episode("P", "s2", 0, 2.0, 1.0),
        episode("Q", "s1", 0, 2.0, 5.0),
        episode("Q", "s1", 1, 2.0, 5.0),
        episode("Q", "s2", 0, 1.0, 5.0),
    ]
    clone = [{**e, "policy": "R"} for e in eps if e["policy"] == "P"]
    rows = rank_policies(eps + clone, [], SCENARIOS, ["P", "Q", "R"])
    assert [(r.policy, r.rank) for r in rows] == [("P", 1), ("R", 1), ("Q", 3)]


def test_failed_and_incomplete_policies_are_listed_unranked_with_the_reason():
    extra = [episode("D", "s1", 0, 0.1, 0.1), episode("D", "s1", 1, 0.1, 0.1), episode("E", "s1", 0, 0.1, 0.1)]
    eps = [*hand_made(), *extra]
    failures = [
        {"policy": "D", "scenario": "s2", "error": "ValueError: boom"},
        {"policy": "F", "scenario": None, "error": "cannot import module 'f'"},
    ]
    rows = rank_policies(eps, failures, SCENARIOS, ["A", "B", "C", "D", "E", "F"])
    assert [r.policy for r in rows] == ["B", "C", "A", "D", "E", "F"]
    d, e, f = rows[3:]
    assert d.rank is None and d.reason == "failed on s2: ValueError: boom"
    assert e.rank is None and e.reason == "incomplete: 2 of 3 episodes missing"
    assert f.rank is None and f.reason == "failed: cannot import module 'f'" and f.groups == {}
    # the unranked do not change the ranks of the others
    assert [(r.policy, r.rank) for r in rows[:3]] == [("B", 1), ("C", 2), ("A", 3)]


def test_scores_equal_to_the_rank_digits_share_a_rank_listed_by_name():
    # Z and Y are one controller through two code paths (1e-9 apart, as the LQR and the delay oracle on the bench);
    # X is worse by one unit of the fourth significant digit: not tied.
    episodes = []
    for policy, scale in (("Z", 1.0), ("Y", 1 + 1e-9), ("X", 1.001)):
        episodes += [
            episode(policy, "s1", 0, 2.0 * scale, 9.0 * scale),
            episode(policy, "s1", 1, 2.0 * scale, 9.0 * scale),
            episode(policy, "s2", 0, 3.0 * scale, 9.0 * scale),
        ]
    standings = rank_policies(episodes, [], SCENARIOS, ["X", "Y", "Z"])
    assert [(s.policy, s.rank) for s in standings] == [("Y", 1), ("Z", 1), ("X", 3)]
    assert standings[0].group_ranks == standings[1].group_ranks == {"g1": 1, "g2": 1}
