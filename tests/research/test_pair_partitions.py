"""Ensembles of two seeds, three at a time, ``research.agents_v3.pair_partitions``, on results built by hand."""

from __future__ import annotations

import itertools
import json

import pytest

from research.agents_v3.pair_partitions import main, pair_draws, partitions

SEEDS = ["0", "1", "2", "6", "7", "8"]


def test_six_seeds_split_into_pairs_fifteen_ways_each_seed_once():
    splits = partitions(SEEDS)
    assert len(splits) == 15  # 5 * 3 * 1
    assert len({frozenset(split) for split in splits}) == 15
    for split in splits:
        assert sorted(seed for pair in split for seed in pair) == sorted(SEEDS)


def _results(ratio) -> dict:
    """Each pair ensemble's error is ``ratio(pair)`` times the LQR's on one jitter episode (target 0.8)."""
    names = {pair: f"ppo-pair-s{pair[0]}-s{pair[1]}" for pair in itertools.combinations(SEEDS, 2)}
    about = {name: {"kind": "agent", "privileged": False} for name in names.values()}
    about["lqr"] = {"kind": "baseline", "privileged": False}
    episodes = [
        {"policy": "lqr", "scenario": "jitter/x", "group": "jitter", "seed": 0, "metrics": {"mean_abs_error": 1e-3}}
    ]
    for pair, name in names.items():
        episodes.append(
            {
                "policy": name,
                "scenario": "jitter/x",
                "group": "jitter",
                "seed": 0,
                "metrics": {"mean_abs_error": ratio(pair) * 1e-3},
            }
        )
    return {"about": about, "episodes": episodes}, list(names.values())


def test_the_share_of_partitions_that_meet_the_target():
    # Every pair with seed 0 is at 1.1, every other at 0.7: a split's mean is (1.1 + 0.7 + 0.7) / 3 = 0.833 > 0.8.
    results, names = _results(lambda pair: 1.1 if "0" in pair else 0.7)
    rows, every, count = pair_draws(results, names)
    assert count == 15 and every == 0.0
    assert rows[0]["draws"] == pytest.approx((2.5 / 3, 2.5 / 3))
    # Only the pair (0, 1) is bad: the 3 splits holding it miss, the other 12 meet (0.8 each at most).
    results, names = _results(lambda pair: 1.3 if pair == ("0", "1") else 0.7)
    rows, every, _ = pair_draws(results, names)
    assert every == pytest.approx(12 / 15)
    assert rows[0]["draws"] == pytest.approx((0.7, 2.7 / 3))


def test_the_table_and_its_errors(tmp_path, capsys):
    results, names = _results(lambda pair: 0.7)
    path = tmp_path / "results.json"
    path.write_text(json.dumps(results))
    assert main([str(path), "--agents", *names]) == 0
    assert "over the 15 splits of the 6 seeds into 3 pairs" in capsys.readouterr().out
    for agents, message in (
        (names[:-1], "must name an ensemble of every pair of the seeds; missing [('7', '8')]"),
        ([*names[:3], "ppo-past-s1"], "must be ensembles named <prefix>-s<A>-s<B>, got 'ppo-past-s1'"),
        (["ppo-pair-s0-s1", "ppo-pair-s0-s2", "ppo-pair-s1-s2"], "must pair 6 seeds, got the seeds ['0', '1', '2']"),
    ):
        with pytest.raises(SystemExit):
            main([str(path), "--agents", *agents])
        assert message in capsys.readouterr().err
