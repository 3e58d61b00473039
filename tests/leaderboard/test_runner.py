from __future__ import annotations

import json

import pytest

from leaderboard.results import deterministic_content, read_results
from leaderboard.runner import PARTIAL_NAME, RESULTS_NAME, ResumeError, plan_jobs, run_suite
from tests.leaderboard.conftest import P, tiny_suite


def run(suite, policies, out, **kwargs):
    return run_suite(suite, policies, out, progress=False, **kwargs)


def test_runs_every_episode_and_matches_a_direct_evaluation(tmp_path, suite, good_policies):
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv
    from tests.leaderboard.policies import proportional

    summary = run(suite, good_policies, tmp_path)
    document = read_results(tmp_path / RESULTS_NAME)
    assert document == summary.document
    assert len(document["episodes"]) == 3 * suite.episodes
    scenario = suite.scenario("random-delay/random/20-150ms")
    env = SteerByWireVectorEnv(num_envs=3, **scenario.env_kwargs())
    direct = evaluate(proportional(env), env=env, seeds=(0, 1, 2))
    ours = [e for e in document["episodes"] if e["policy"] == "prop" and e["scenario"] == scenario.name]
    assert [e["metrics"]["mean_abs_error"] for e in ours] == [r.metrics.mean_abs_error for r in direct]
    assert [e["delay"] for e in ours] == [round(r.delay, 9) for r in direct]
    assert len({e["delay"] for e in ours}) == 3  # a delay drawn per episode
    assert not (tmp_path / PARTIAL_NAME).exists()


def test_same_command_twice_gives_identical_results_and_jobs_do_not_matter(tmp_path, suite, good_policies):
    first = run(suite, good_policies, tmp_path / "a").document
    second = run(suite, good_policies, tmp_path / "b").document
    parallel = run(suite, good_policies, tmp_path / "c", jobs=2).document
    assert deterministic_content(first) == deterministic_content(second) == deterministic_content(parallel)
    text = lambda d: json.dumps(deterministic_content(d))  # noqa: E731
    assert text(first) == text(parallel)
    assert parallel["run"]["jobs"] == 2 and first["run"]["episodes_run"] == 3 * suite.episodes


def test_bad_policies_are_reported_by_name_with_the_reason_and_the_others_still_run(tmp_path, suite):
    policies = {
        "good": f"{P}:proportional",
        "missing-module": "no_such_package.controllers:make",
        "missing-factory": f"{P}:no_such_factory",
        "not-callable": f"{P}:not_callable",
        "raises": f"{P}:raises",
        "wrong-shape": f"{P}:wrong_shape",
        "nan": f"{P}:nan_actions",
        "late-nan": f"{P}:late_nan",
    }
    document = run(suite, policies, tmp_path).document
    reasons = {(f["policy"], f["scenario"]): f["error"] for f in document["failures"]}
    assert reasons[("missing-module", None)] == (
        "cannot import module 'no_such_package.controllers': ModuleNotFoundError: No module named 'no_such_package'"
    )
    assert reasons[("missing-factory", None)] == f"module '{P}' has no attribute 'no_such_factory'"
    assert reasons[("not-callable", None)] == f"'{P}:not_callable' is a int, not a callable factory(env)"
    assert reasons[("raises", None)] == "factory raised RuntimeError: this factory always fails"
    assert reasons[("wrong-shape", None)] == "predict returned actions of shape (2, 2), expected (2, 1)"
    assert reasons[("nan", None)] == "predict returned non-finite actions [nan, nan]"
    # fails mid-episode (after 100 steps), in every scenario, not at the check
    late = {s: e for (p, s), e in reasons.items() if p == "late-nan"}
    assert set(late) == {s.name for s in suite.scenarios}
    assert all("non-finite actions" in e for e in late.values())
    assert {e["policy"] for e in document["episodes"]} == {"good"}
    assert len(document["episodes"]) == suite.episodes
    assert document["complete"] is True


def test_interrupted_run_leaves_the_previous_results_intact_and_resume_finishes_it(tmp_path, suite, good_policies):
    reference = run(suite, good_policies, tmp_path / "reference").document
    out = tmp_path / "run"
    run(suite, {"zero": f"{P}:zero"}, out)
    before = (out / RESULTS_NAME).read_bytes()
    seen = []

    def interrupt_after_two(outcome):
        seen.append(outcome)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(suite, good_policies, out, on_outcome=interrupt_after_two)
    assert (out / RESULTS_NAME).read_bytes() == before
    partial = read_results(out / PARTIAL_NAME)
    assert partial["complete"] is False
    assert len(partial["episodes"]) == sum(len(o.episodes) for o in seen)

    resumed = []
    run(suite, good_policies, out, resume=True, on_outcome=resumed.append)
    assert len(resumed) == 3 * len(suite.scenarios) - 2  # the two finished jobs are skipped
    final = read_results(out / RESULTS_NAME)
    assert not (out / PARTIAL_NAME).exists()
    assert deterministic_content(final) == deterministic_content(reference)


def test_crash_inside_the_runner_also_keeps_the_previous_file(tmp_path, suite, good_policies):
    out = tmp_path / "run"
    run(suite, good_policies, out)
    before = (out / RESULTS_NAME).read_bytes()

    def crash(outcome):
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        run(suite, good_policies, out, on_outcome=crash)
    assert (out / RESULTS_NAME).read_bytes() == before


def test_resume_skips_done_episodes_and_runs_only_new_seeds_and_policies(tmp_path, suite, good_policies):
    run(suite, {"zero": f"{P}:zero"}, tmp_path)
    calls = []
    run(suite, {"zero": f"{P}:zero"}, tmp_path, resume=True, on_outcome=calls.append)
    assert calls == []
    run(suite, {"zero": f"{P}:zero", "prop": f"{P}:proportional"}, tmp_path, resume=True, on_outcome=calls.append)
    assert {c.policy for c in calls} == {"prop"}
    document = read_results(tmp_path / RESULTS_NAME)
    assert {e["policy"] for e in document["episodes"]} == {"zero", "prop"}


def test_resume_retries_failures_and_refuses_another_suite(tmp_path, suite):
    run(suite, {"p": f"{P}:raises"}, tmp_path)
    assert read_results(tmp_path / RESULTS_NAME)["failures"]
    run(suite, {"p": f"{P}:raises"}, tmp_path, resume=True)
    assert len(read_results(tmp_path / RESULTS_NAME)["failures"]) == 1
    with pytest.raises(ResumeError, match="holds suite 'tiny' version t1"):
        run(tiny_suite(version="t2"), {"p": f"{P}:zero"}, tmp_path, resume=True)
    with pytest.raises(ResumeError, match="policy 'p' is"):
        run(suite, {"p": f"{P}:zero"}, tmp_path, resume=True)


def test_plan_batches_all_seeds_of_a_scenario_into_one_job(suite):
    jobs = plan_jobs(suite, {"a": "m:f"}, done={("a", "random-delay/random/20-150ms", 1)})
    assert [(j.scenario.name, j.seeds) for j in jobs] == [
        ("paper/paper-ramp/30ms", (0,)),
        ("paper/paper-ramp/90ms", (0,)),
        ("random-delay/random/20-150ms", (0, 2)),
    ]


def test_bad_arguments_are_refused(tmp_path, suite):
    with pytest.raises(ValueError, match="jobs must be an integer >= 1"):
        run(suite, {"z": f"{P}:zero"}, tmp_path, jobs=0)
    with pytest.raises(ValueError, match="policies must not be empty"):
        run(suite, {}, tmp_path)


def test_a_policy_without_batches_runs_one_episode_per_job(tmp_path, suite):
    outcomes = []
    summary = run(suite, {"single": f"{P}:single_only", "zero": f"{P}:zero"}, tmp_path, on_outcome=outcomes.append)
    document = summary.document
    assert document["failures"] == []
    single = [o for o in outcomes if o.policy == "single"]
    assert len(single) == suite.episodes and all(o.planned == 1 for o in single)
    mean = {(e["policy"], e["scenario"], e["seed"]): e["metrics"]["mean_abs_error"] for e in document["episodes"]}
    assert all(mean[("single", s, seed)] == mean[("zero", s, seed)] for _, s, seed in mean)
