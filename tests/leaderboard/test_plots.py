from __future__ import annotations

import pytest

from leaderboard.plots import delay_figure, tracking_figures, write_figures
from leaderboard.runner import run_suite, tracking_trajectories
from leaderboard.suite import Scenario, Suite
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
