"""The delay sweep's per-delay table of ``research.agents_v3.sweep_delays``, on results built by hand."""

from __future__ import annotations

import json

import pytest

from research.agents_v3.sweep_delays import compare, main


def _episode(policy: str, group: str, delay: float, seed: int, error: float) -> dict:
    scenario = f"{group}/random/{1000 * delay:g}ms"
    return {
        "policy": policy, "scenario": scenario, "group": group, "delay": delay, "seed": seed,
        "metrics": {"mean_abs_error": error},
    }  # fmt: skip


def _results() -> dict:
    about = {
        "good": {"kind": "baseline", "privileged": False},
        "weak": {"kind": "baseline", "privileged": False},
        "oracle": {"kind": "baseline", "privileged": True},
        "a": {"kind": "agent", "privileged": False},
        "b": {"kind": "agent", "privileged": False},
    }
    episodes = []
    for delay, scale in ((0.03, 1.0), (0.15, 4.0)):
        for seed, draw in enumerate((1.0, 3.0)):
            error = scale * draw * 1e-3
            episodes += [
                _episode("good", "delay-sweep", delay, seed, error),
                _episode("weak", "delay-sweep", delay, seed, 2 * error),
                _episode("oracle", "delay-sweep", delay, seed, 0.1 * error),  # privileged: never the reference
                _episode("a", "delay-sweep", delay, seed, 0.5 * error if delay < 0.1 else 1.5 * error),
                _episode("b", "delay-sweep", delay, seed, 0.7 * error),
            ]
    # another group's episodes are not the sweep's, whatever their errors
    episodes.append(_episode("weak", "jitter", 0.09, 0, 1e-9))
    return {"about": about, "episodes": episodes}


def test_each_delay_against_the_groups_best_non_privileged_controller():
    best, rows = compare(_results(), ["a", "b"])
    assert best == "good"
    assert [row["delay"] for row in rows] == [0.03, 0.15]
    assert rows[0]["best_error"] == pytest.approx(2e-3)
    assert rows[1]["best_error"] == pytest.approx(8e-3)
    assert [r.mean for r in rows[0]["ratios"]] == pytest.approx([0.5, 0.7])
    assert [r.mean for r in rows[1]["ratios"]] == pytest.approx([1.5, 0.7])
    # the agents' mean, episode by episode: (0.5 + 0.7) / 2 and (1.5 + 0.7) / 2
    assert rows[0]["mean"].mean == pytest.approx(0.6)
    assert rows[1]["mean"].mean == pytest.approx(1.1)


def test_the_table_and_its_errors(tmp_path, capsys):
    path = tmp_path / "results.json"
    path.write_text(json.dumps(_results()))
    out = tmp_path / "sweep.md"
    assert main([str(path), "--agents", "a", "--out", str(out)]) == 0
    text = out.read_text()
    assert text == capsys.readouterr().out
    assert "| 30 | 2.00 | 0.500" in text
    assert "| 150 | 8.00 | 1.500" in text
    with pytest.raises(SystemExit):
        main([str(path), "--agents", "missing"])
    assert "agents ['missing'] have no delay-sweep episodes" in capsys.readouterr().err


def test_results_without_a_classical_controller_are_refused():
    results = _results()
    results["episodes"] = [e for e in results["episodes"] if e["policy"] in ("a", "oracle")]
    with pytest.raises(ValueError, match="no non-privileged classical controller on delay-sweep"):
        compare(results, ["a"])
