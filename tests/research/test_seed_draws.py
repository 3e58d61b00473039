"""Every draw of three seeds, ``research.agents_v3.seed_draws``, on results built by hand."""

from __future__ import annotations

import json

import pytest

from research.agents_v3.seed_draws import draws, main

# Each seed's ratio to the classical controller, per group: on the paper's group only the draw without d meets
# its target (0.9), on the jitter's (0.8) only the draw without a; so no draw meets both.
RATIOS = {
    "paper": {"a": 0.8, "b": 0.8, "c": 0.8, "d": 1.2},
    "jitter": {"a": 1.1, "b": 0.7, "c": 0.7, "d": 0.7},
}


def _episode(policy: str, group: str, seed: int, error: float) -> dict:
    return {
        "policy": policy, "scenario": f"{group}/x", "group": group, "seed": seed,
        "metrics": {"mean_abs_error": error},
    }  # fmt: skip


def _results() -> dict:
    about = {name: {"kind": "agent", "privileged": False} for name in "abcd"}
    about["lqr"] = {"kind": "baseline", "privileged": False}
    episodes = []
    for group, ratios in RATIOS.items():
        for seed, error in enumerate((1e-3, 3e-3)):
            episodes.append(_episode("lqr", group, seed, error))
            episodes += [_episode(name, group, seed, ratio * error) for name, ratio in ratios.items()]
    return {"about": about, "episodes": episodes}


def test_the_shares_of_draws_per_group_and_at_once():
    rows, every = draws(_results(), list("abcd"))
    by_group = {row["group"]: row for row in rows}
    paper, jitter = by_group["paper"], by_group["jitter"]
    assert list(paper["ratios"]) == pytest.approx([0.8, 0.8, 0.8, 1.2])
    assert paper["mean"] == pytest.approx(0.9)
    assert paper["std"] == pytest.approx(0.2)  # sample deviation of 0.8, 0.8, 0.8, 1.2
    assert paper["draws"] == pytest.approx((0.8, 2.8 / 3))
    assert (paper["target"], jitter["target"]) == (0.9, 0.8)
    # one of the four draws meets each group's target, a different one each: none meets both
    assert paper["met"] == jitter["met"] == 0.25
    assert every == 0.0


def test_the_table_and_its_errors(tmp_path, capsys):
    path = tmp_path / "results.json"
    path.write_text(json.dumps(_results()))
    out = tmp_path / "draws.md"
    assert main([str(path), "--agents", *"abcd", "--out", str(out)]) == 0
    text = out.read_text()
    assert text == capsys.readouterr().out
    assert "| paper (2) | `lqr` | 0.800 | 0.800 | 0.800 | 1.200 | 0.900 | 0.200 | 0.800-0.933 | 0.9 | 25% |" in text
    assert "meets every group's target at once: 0%." in text
    for agents in (["a", "b", "c"], ["a", "a", "b", "c"]):
        with pytest.raises(SystemExit):
            main([str(path), "--agents", *agents])
        assert "--agents must name more than 3 distinct seeds" in capsys.readouterr().err
