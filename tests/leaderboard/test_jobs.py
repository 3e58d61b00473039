"""The jobs a run is cut into (``leaderboard.jobs``)."""

from __future__ import annotations

from leaderboard.jobs import plan_jobs


def test_plan_batches_all_seeds_of_a_scenario_into_one_job_policy_by_policy(suite):
    jobs = plan_jobs(suite, {"a": "m:f", "b": "m:g"}, unbatched=frozenset({"b"}))
    assert [(j.policy, j.scenario.name, j.seeds, j.index) for j in jobs] == [
        ("a", "paper/paper-ramp/30ms", (0,), 0),
        ("a", "paper/paper-ramp/90ms", (0,), 1),
        ("a", "random-delay/random/20-150ms", (0, 1, 2), 2),
        ("b", "paper/paper-ramp/30ms", (0,), 0),
        ("b", "paper/paper-ramp/90ms", (0,), 1),
        ("b", "random-delay/random/20-150ms", (0,), 2),
        ("b", "random-delay/random/20-150ms", (1,), 3),
        ("b", "random-delay/random/20-150ms", (2,), 4),
    ]
