"""A policy that reads privileged information (the delay oracle) is scored on envs that tell it, and marked."""

from __future__ import annotations

from leaderboard.policies import is_privileged, scenario_env_kwargs
from leaderboard.runner import run_suite
from leaderboard.table import leaderboard_markdown
from tests.leaderboard.conftest import P, tiny_suite

ORACLE = "baselines.factories:lqr_delay_oracle"


def test_the_oracle_is_told_the_delay_and_marked_in_the_table(tmp_path):
    suite = tiny_suite()
    assert is_privileged(ORACLE) and not is_privileged("baselines.factories:lqr")
    assert scenario_env_kwargs(ORACLE, suite.scenarios[0])["observe_delay"] is True
    assert "observe_delay" not in scenario_env_kwargs(f"{P}:zero", suite.scenarios[0])
    policies = {"lqr": "baselines.factories:lqr", "lqr-delay-oracle": ORACLE}
    document = run_suite(suite, policies, tmp_path, progress=False, use_cache=False).document
    assert not document["failures"]
    assert {e["policy"] for e in document["episodes"]} == set(policies)
    table = leaderboard_markdown(document)
    assert "`lqr-delay-oracle` †" in table and "`lqr` †" not in table
    assert "†: uses privileged information" in table
