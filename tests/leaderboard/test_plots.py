from __future__ import annotations

import pytest

from leaderboard.plots import (
    delay_figure,
    draw_delay_figure,
    draw_tracking_figure,
    highlighted_policies,
    policy_family,
    policy_styles,
    tracking_figures,
    write_figures,
)
from leaderboard.runner import run_suite
from leaderboard.suite import Scenario, Suite
from leaderboard.trajectories import tracking_trajectories
from tests.leaderboard.conftest import P, tiny_suite

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plots")
    policies = {"prop": f"{P}:proportional", "zero": f"{P}:zero"}
    document = run_suite(tiny_suite(), policies, out, progress=False).document
    return document, tracking_trajectories(document, ["prop", "zero"])


def test_figures_are_pngs_and_the_tracking_one_uses_the_recorded_run(run, tmp_path):
    document, trajectories = run
    assert set(trajectories) == {("prop", "paper/paper-ramp/90ms"), ("zero", "paper/paper-ramp/90ms")}
    # an entry that cannot be imported: any re-simulation would warn, the recorded curves need none
    document = {**document, "policies": {"prop": "nowhere:x", "zero": "nowhere:x"}}
    paths, warnings = write_figures(document, tmp_path, ["prop", "zero"], trajectories=trajectories)
    assert warnings == []
    assert sorted(p.name for p in paths) == ["delay.png", "tracking-paper-ramp.png"]
    assert all(p.read_bytes().startswith(PNG) and p.stat().st_size > 10_000 for p in paths)


def test_without_recorded_curves_the_policies_are_re_simulated_and_failures_warn(run, tmp_path):
    document, _ = run
    paths, warnings = tracking_figures(document, tmp_path, ["prop"])
    assert [p.name for p in paths] == ["tracking-paper-ramp.png"] and warnings == []
    document = {**document, "policies": {**document["policies"], "prop": "nowhere:x"}}
    paths, warnings = tracking_figures(document, tmp_path / "b", ["prop"])
    assert paths == []
    assert warnings == [
        "tracking plot: prop on paper/paper-ramp/90ms: PolicyError: cannot import module 'nowhere': "
        "ModuleNotFoundError: No module named 'nowhere'"
    ]


def test_no_delay_figure_without_two_fixed_delays(run, tmp_path):
    document, _ = run
    one = Suite("one", "1", (Scenario("paper/paper-ramp/90ms", "paper", "sim", "paper-ramp", 0.09),))
    document = {**document, "suite": one.to_dict()}
    assert delay_figure(document, tmp_path / "delay.png", ["prop"]) is False
    assert not (tmp_path / "delay.png").exists()


# A crowd of policies: two fixed-delay sweeps (one seed on the paper ramp, two on the random references),
# 12 classical baselines and 12 SB3 agents made by copying one run policy with its errors scaled.
SWEEP = Suite(
    "sweep",
    "t1",
    tuple(
        Scenario(f"{group}/{reference}/{ms}ms", group, "sim", reference, ms / 1e3, seeds=seeds, episode_duration=0.2)
        for group, reference, seeds in (("paper", "paper-ramp", (0,)), ("delay-sweep", "random", (0, 1, 2, 3)))
        for ms in (30, 90)
    ),
)
CLASSICAL = [f"imc-{k}" for k in range(12)]
AGENTS = [f"ppo-{k}" for k in range(12)]
# the agents hold the first six places, so the best classical baseline (7th) is highlighted as its family's best
ORDER = [*AGENTS[:6], *(p for pair in zip(CLASSICAL[:6], AGENTS[6:], strict=True) for p in pair), *CLASSICAL[6:]]
HIGHLIGHTED = [*ORDER[:5], CLASSICAL[0]]


@pytest.fixture(scope="module")
def crowd(tmp_path_factory):
    document = run_suite(
        SWEEP, {"prop": f"{P}:proportional"}, tmp_path_factory.mktemp("crowd"), progress=False
    ).document
    policies = {p: f"baselines.factories:{p.replace('-', '_')}" for p in CLASSICAL}
    policies |= {p: f"agent:{p}" for p in AGENTS}
    episodes = []
    for place, policy in enumerate(ORDER):
        for e in document["episodes"]:
            scaled = {k: v * 1.1**place if k.endswith("error") else v for k, v in e["metrics"].items()}
            episodes.append({**e, "policy": policy, "metrics": scaled})
    (((_, scenario), recorded),) = tracking_trajectories(document, ["prop"]).items()
    crowd = {**document, "policies": policies, "episodes": episodes}
    return crowd, {(p, scenario): recorded for p in ORDER}


def _drawn_styles(figure) -> dict[str, set[tuple[str, str]]]:
    """Policy -> the (colour, marker) pairs of its data lines in every panel (the lines carry the policy as gid)."""
    from matplotlib.colors import to_hex

    styles: dict[str, set[tuple[str, str]]] = {}
    for axis in figure.axes:
        for line in axis.get_lines():
            if line.get_gid():
                styles.setdefault(line.get_gid(), set()).add((to_hex(line.get_color()), str(line.get_marker())))
    return styles


def test_every_figure_is_written_for_24_policies(crowd, tmp_path):
    document, trajectories = crowd
    assert len(document["policies"]) == 24 and sorted(ORDER) == sorted(document["policies"])
    paths, warnings = write_figures(document, tmp_path, ORDER, trajectories=trajectories)
    assert warnings == []
    assert sorted(p.name for p in paths) == ["delay.png", "tracking-paper-ramp.png"]
    assert all(p.read_bytes().startswith(PNG) and p.stat().st_size > 10_000 for p in paths)


def test_the_highlighted_policies_each_have_their_own_colour_and_marker_and_the_legend_lists_them(crowd):
    from matplotlib.colors import to_hex

    document, _ = crowd
    figure = draw_delay_figure(document, ORDER)
    drawn = _drawn_styles(figure)
    assert set(drawn) == set(ORDER)
    # one pair per highlighted policy across all its panels, and no two alike
    assert all(len(drawn[p]) == 1 for p in HIGHLIGHTED)
    pairs = [next(iter(drawn[p])) for p in HIGHLIGHTED]
    # a colour and a marker of its own each, not only a pair of its own
    assert len({color for color, _ in pairs}) == len({marker for _, marker in pairs}) == len(HIGHLIGHTED)
    assert "None" not in {marker for _, marker in pairs}
    # the rest one grey, without markers, no colour of the highlighted ones
    others = set().union(*(drawn[p] for p in ORDER if p not in HIGHLIGHTED))
    assert len(others) == 1 and next(iter(others))[1] == "None" and others.isdisjoint(pairs)
    (legend,) = figure.legends
    texts = [t.get_text() for t in legend.get_texts()]
    assert texts[:-1] == [f"{ORDER.index(p) + 1}  {p}" for p in HIGHLIGHTED] and texts[-1].startswith("others")
    handles = [(to_hex(h.get_color()), str(h.get_marker())) for h in legend.legend_handles]
    assert handles[:-1] == pairs and handles[-1] in others
    figure.clear()


def test_each_family_has_a_row_and_every_line_a_label_at_its_end_that_overlaps_no_other(crowd):
    document, _ = crowd
    figure = draw_delay_figure(document, ORDER)
    assert len(figure.axes) == 4  # two families x two references
    figure.canvas.draw()
    for axis in figure.axes:
        family = "classical baselines" if axis.get_title(loc="left").startswith("classical baselines") else "SB3 agents"
        assert axis.get_title(loc="left").startswith(family)
        assert axis.get_xlabel() == "delay τ (ms)" and axis.get_ylabel() == "mean |r − δ| (mrad)"
        members = CLASSICAL if family == "classical baselines" else AGENTS
        assert {line.get_gid() for line in axis.get_lines() if line.get_gid()} == set(members)
        texts = [t for t in axis.texts if t.get_text().strip()]
        assert sorted(t.get_text().strip() for t in texts) == sorted(f"{ORDER.index(p) + 1} {p}" for p in members)
        boxes = [t.get_window_extent() for t in texts]
        assert all(boxes[i].y1 <= boxes[j].y0 or boxes[j].y1 <= boxes[i].y0 for i in range(12) for j in range(i))
        assert all(axis.get_window_extent().y0 <= (b.y0 + b.y1) / 2 <= axis.get_window_extent().y1 for b in boxes)
    figure.clear()


def test_the_tracking_figure_draws_the_top_policies_as_the_delay_figure_does(crowd):
    document, trajectories = crowd
    ((_, name), (seed, trajectory)) = next(iter(trajectories.items()))
    curves = {p: trajectory for p in ORDER[:3]}
    tracking = draw_tracking_figure(SWEEP.scenario(name), seed, curves)
    delay = draw_delay_figure(document, ORDER)
    drawn, expected = _drawn_styles(tracking), _drawn_styles(delay)
    assert drawn == {p: expected[p] for p in ORDER[:3]}
    legend = tracking.axes[0].get_legend()
    # the three curves are one: the second and third say so, and are drawn in dashes that interleave
    assert [t.get_text() for t in legend.get_texts()] == ["reference r", f"1  {ORDER[0]}"] + [
        f"{i}  {p} (= {ORDER[0]})" for i, p in enumerate(ORDER[1:3], 2)
    ]
    lines = {line.get_gid(): line for line in tracking.axes[0].get_lines() if line.get_gid()}
    assert lines[ORDER[0]].get_linestyle() == "-"
    offsets = [lines[p]._unscaled_dash_pattern for p in ORDER[1:3]]
    assert offsets[0][1] == offsets[1][1] == (4.0, 8.0) and offsets[0][0] != offsets[1][0]
    # the reference is drawn on top of every curve
    reference = next(line for line in tracking.axes[0].get_lines() if line.get_label() == "reference r")
    assert reference.get_zorder() > max(line.get_zorder() for line in lines.values())
    tracking.clear()
    delay.clear()


def test_identical_curves_are_matched_to_the_first_within_the_tolerance():
    import numpy as np

    from leaderboard.plots import IDENTICAL_RTOL, identical_curves

    base = np.array([0.0, 1.0, -2.0])
    near, far = base + 0.5 * IDENTICAL_RTOL * 2.0, base + 2.0 * IDENTICAL_RTOL * 2.0
    assert identical_curves({"a": base, "b": near, "c": far, "d": base.copy()}) == {"b": "a", "d": "a"}
    # a copy of a copy names the first; other shapes and NaNs in other places never match
    assert identical_curves({"a": base, "b": base, "c": base}) == {"b": "a", "c": "a"}
    assert identical_curves({"a": base, "b": base[:2], "c": np.array([np.nan, 1.0, -2.0])}) == {}
    assert identical_curves({"a": np.array([np.nan, 1.0]), "b": np.array([np.nan, 1.0])}) == {"b": "a"}


def test_a_policy_identical_to_an_earlier_one_is_labelled_and_dashed_in_the_delay_figure(run):
    document, _ = run
    copy = [{**e, "policy": "copy"} for e in document["episodes"] if e["policy"] == "prop"]
    document = {**document, "episodes": document["episodes"] + copy,
                "policies": {**document["policies"], "copy": document["policies"]["prop"]}}  # fmt: skip
    figure = draw_delay_figure(document, ["prop", "zero", "copy"])
    texts = {t.get_text().strip() for axis in figure.axes for t in axis.texts}
    assert {"1 prop", "2 zero", "3 copy (= prop)"} <= texts
    lines = {line.get_gid(): line for axis in figure.axes for line in axis.get_lines() if line.get_gid()}
    assert lines["prop"].get_linestyle() == "-" and lines["copy"].get_linestyle() == "--"
    figure.clear()


def test_every_interval_bar_lies_inside_the_log_axis(crowd):
    """Every bar stays inside the log axis; one whose lower end would fall below the floor is cut and marked there."""
    import numpy as np

    document, _ = crowd
    figure = draw_delay_figure(document, ORDER)
    bars = 0
    for axis in figure.axes:
        bottom, top = axis.get_ylim()
        for collection in axis.collections:
            for segment in collection.get_segments():
                y = np.asarray(segment)[:, 1]
                assert np.all((y >= bottom * (1 - 1e-9)) & (y <= top * (1 + 1e-9))), (axis.get_title(), y)
                bars += 1
    assert bars > 0
    # a bootstrap interval of positive errors never reaches zero, so whether any end is cut depends on the data;
    # each one cut is marked at the floor
    for axis in figure.axes:
        bottom = axis.get_ylim()[0]
        marks = [line for line in axis.get_lines() if line.get_marker() == "v" and not line.get_gid()]
        lows = [np.asarray(seg)[:, 1].min() for c in axis.collections for seg in c.get_segments()]
        assert bool(marks) == any(low <= bottom * (1 + 1e-9) for low in lows), axis.get_title()
    figure.clear()


def test_an_interrupted_figure_write_leaves_the_previous_file_whole(run, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    document, trajectories = run
    write_figures(document, tmp_path, ["prop", "zero"], trajectories=trajectories)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert set(before) == {"delay.png", "tracking-paper-ramp.png"}

    def interrupted(self, path, **kwargs):
        with open(path, "wb") as handle:
            handle.write(PNG)  # a start, then the write dies
        raise KeyboardInterrupt

    monkeypatch.setattr(Figure, "savefig", interrupted)
    for draw in (lambda: delay_figure(document, tmp_path / "delay.png", ["prop", "zero"]),
                 lambda: tracking_figures(document, tmp_path, ["prop"], trajectories)):  # fmt: skip
        with pytest.raises(KeyboardInterrupt):
            draw()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before  # whole, and no temporary left


def test_the_families_and_the_highlights():
    assert [policy_family(e) for e in ("baselines.factories:lqr", "baselines:x", "agent:ppo-plain")] == [
        "classical baselines",
        "classical baselines",
        "SB3 agents",
    ]
    assert [policy_family(e) for e in ("baselines_extra.mod:f", "my.baselines:f", "tests.policies:zero")] == [
        "other policies"
    ] * 3
    families = {
        "a": "SB3 agents",
        "b": "SB3 agents",
        "c": "classical baselines",
        "d": "other policies",
        "e": "SB3 agents",
    }
    assert highlighted_policies(families, ["a", "b", "e", "c", "d"], 2) == ["a", "b", "c", "d"]
    assert highlighted_policies(families, ["c", "a", "d", "b"], 3) == ["c", "a", "d"]
    # a policy the mapping does not know counts as "other": the known "other" after it is no family best
    assert highlighted_policies(families, ["a", "x", "d"], 1) == ["a", "x"]


@pytest.mark.parametrize("highlight", [0, 6])
def test_a_highlight_out_of_range_is_refused(highlight):
    with pytest.raises(ValueError, match=rf"highlight must be in \[1, 5\], got {highlight}"):
        highlighted_policies({}, ["a"], highlight)


@pytest.mark.parametrize("top", [0, 6])
def test_a_top_out_of_range_is_refused(run, tmp_path, top):
    document, _ = run
    with pytest.raises(ValueError, match=rf"top must be in \[1, 5\], got {top}"):
        write_figures(document, tmp_path, ["prop", "zero"], top=top)
    assert not any(tmp_path.iterdir())


def test_policy_styles_refuse_more_names_than_pairs_and_repeated_names():
    styles = policy_styles([str(i) for i in range(7)]).values()
    assert len({s.color for s in styles}) == len({s.marker for s in styles}) == 7
    with pytest.raises(ValueError, match="at most 7 names"):
        policy_styles([str(i) for i in range(8)])
    with pytest.raises(ValueError, match="must not repeat a name"):
        policy_styles(["a", "a"])
