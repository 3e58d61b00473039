from __future__ import annotations

import pytest

from leaderboard.suite import Scenario, Suite

P = "tests.leaderboard.policies"


def tiny_suite(version: str = "t1") -> Suite:
    """Three short scenarios in two groups: runs in well under a second per policy."""
    short = {"episode_duration": 0.2}
    return Suite(
        "tiny",
        version,
        (
            Scenario("paper/paper-ramp/30ms", "paper", "sim", "paper-ramp", 0.03, **short),
            Scenario("paper/paper-ramp/90ms", "paper", "sim", "paper-ramp", 0.09, **short),
            Scenario(
                "random-delay/random/20-150ms", "random-delay", "sim", "random", (0.02, 0.15), seeds=(0, 1, 2), **short
            ),
        ),
    )


@pytest.fixture
def suite() -> Suite:
    return tiny_suite()


@pytest.fixture
def good_policies() -> dict[str, str]:
    return {"prop": f"{P}:proportional", "soft": f"{P}:soft_proportional", "zero": f"{P}:zero"}
