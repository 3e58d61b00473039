from __future__ import annotations

import math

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


def test_t_interval_matches_the_t_table():
    interval = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    # t(0.975, 4) = 2.776 (tables); s = sqrt(2.5)
    half = 2.7764451 * math.sqrt(2.5) / math.sqrt(5)
    assert interval.mean == 3.0 and interval.n == 5
    assert interval.low == pytest.approx(3.0 - half, rel=1e-7)
    assert interval.high == pytest.approx(3.0 + half, rel=1e-7)


def test_single_value_has_no_interval_and_identical_values_a_zero_one():
    one = mean_interval([0.2])
    assert one.mean == 0.2 and math.isnan(one.low) and math.isnan(one.high)
    same = mean_interval([0.2, 0.2, 0.2])
    assert same.low == pytest.approx(0.2) and same.high == pytest.approx(0.2)
    with pytest.raises(ValueError, match="values must be a non-empty"):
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
