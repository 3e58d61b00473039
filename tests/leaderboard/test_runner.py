from __future__ import annotations

import json
import sys

import pytest

from leaderboard import cache
from leaderboard.precision import stored
from leaderboard.results import METRICS, deterministic_content, read_results
from leaderboard.runner import PHASES, RESULTS_NAME, run_suite
from leaderboard.suite import Scenario, Suite
from tests.leaderboard.conftest import P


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
    assert [e["metrics"]["mean_abs_error"] for e in ours] == [stored(r.metrics.mean_abs_error) for r in direct]
    assert [e["delay"] for e in ours] == [round(r.delay, 9) for r in direct]
    assert len({e["delay"] for e in ours}) == 3  # a delay drawn per episode


def test_same_command_twice_gives_identical_results_and_jobs_do_not_matter(tmp_path, suite, good_policies):
    first = run(suite, good_policies, tmp_path / "a").document
    second = run(suite, good_policies, tmp_path / "b").document
    parallel = run(suite, good_policies, tmp_path / "c", jobs=2).document
    assert first == second == parallel
    assert deterministic_content(first) == deterministic_content(second) == deterministic_content(parallel)
    text = lambda d: json.dumps(deterministic_content(d))  # noqa: E731
    assert text(first) == text(parallel)
    assert text(first) == text(parallel)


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


def test_interrupted_run_leaves_the_previous_results_intact_and_a_rerun_scores_only_the_rest(
    tmp_path, suite, good_policies
):
    reference = run(suite, good_policies, tmp_path / "reference", cache=tmp_path / "reference-cache").document
    out = tmp_path / "run"
    run(suite, {"zero": f"{P}:zero"}, out)
    before = (out / RESULTS_NAME).read_bytes()
    seen = []

    def interrupt_in_the_second_policy(outcome):
        seen.append(outcome)
        if len(seen) == len(suite.scenarios) + 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(suite, good_policies, out, on_outcome=interrupt_in_the_second_policy)
    assert (out / RESULTS_NAME).read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]

    rerun = []
    run(suite, good_policies, out, on_outcome=rerun.append)
    # the finished policy came from the cache (and zero, cached by the first run); soft is scored whole
    assert {o.policy for o in rerun} == {"soft"} and len(rerun) == len(suite.scenarios)
    assert deterministic_content(read_results(out / RESULTS_NAME)) == deterministic_content(reference)


def test_crash_inside_the_runner_also_keeps_the_previous_file(tmp_path, suite, good_policies):
    out = tmp_path / "run"
    run(suite, good_policies, out)
    before = (out / RESULTS_NAME).read_bytes()

    def crash(outcome):
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        run(suite, good_policies, out, on_outcome=crash, use_cache=False)
    assert (out / RESULTS_NAME).read_bytes() == before


def test_a_second_run_takes_everything_from_the_cache_and_rewrites_the_same_bytes(tmp_path, suite, good_policies):
    first = run(suite, good_policies, tmp_path)
    before = (tmp_path / RESULTS_NAME).read_bytes()
    calls = []
    second = run(suite, good_policies, tmp_path, on_outcome=calls.append)
    assert calls == [] and second.episodes_run == 0 and second.episodes_cached == 3 * suite.episodes
    assert set(second.cached) == set(good_policies) and second.scored == ()
    assert second.document == first.document
    assert (tmp_path / RESULTS_NAME).read_bytes() == before
    # the cache ignores itself in git, and the run's times are beside it, not in results.json
    folder = cache.default_folder()
    assert (folder / ".gitignore").read_text().splitlines()[-1] == "*"
    assert json.loads((folder / "last-run.json").read_text())["episodes_cached"] == 3 * suite.episodes
    assert "run" not in first.document


def test_no_cache_scores_everything_again_with_the_same_results(tmp_path, suite, good_policies):
    first = run(suite, good_policies, tmp_path).document
    calls = []
    again = run(suite, good_policies, tmp_path, on_outcome=calls.append, use_cache=False)
    assert len(calls) == 3 * len(suite.scenarios) and again.episodes_run == 3 * suite.episodes
    assert again.document == first


def test_a_changed_suite_is_scored_again(tmp_path, suite, good_policies):
    run(suite, good_policies, tmp_path)
    longer = Suite(suite.name, suite.version, (Scenario(**{**suite.scenarios[0].__dict__, "seeds": (0, 1)}),))
    calls = []
    document = run(longer, good_policies, tmp_path, on_outcome=calls.append).document
    assert len(calls) == 3 and {e["seed"] for e in document["episodes"]} == {0, 1}
    # and back: the first suite is still cached
    run(suite, good_policies, tmp_path, on_outcome=calls.append)
    assert len(calls) == 3


def _write_policy_module(folder, gain):
    (folder / "fake_policy_module.py").write_text(
        "from tests.leaderboard.policies import Proportional\n\n\n"
        f"def make(env):\n    return Proportional(env, gain={gain})\n"
    )


def test_a_changed_policy_module_is_scored_again_and_a_renamed_one_is_not(tmp_path, suite, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    _write_policy_module(tmp_path, 200.0)
    policies = {"mine": "fake_policy_module:make"}
    out = tmp_path / "out"
    first = run(suite, policies, out).document
    calls = []
    run(suite, {"renamed": "fake_policy_module:make"}, out, on_outcome=calls.append)
    assert calls == []
    _write_policy_module(tmp_path, 20.0)
    sys.modules.pop("fake_policy_module", None)
    second = run(suite, policies, out, on_outcome=calls.append).document
    assert len(calls) == len(suite.scenarios)
    error = lambda d: [e["metrics"]["mean_abs_error"] for e in d["episodes"]]  # noqa: E731
    assert error(first) != error(second)


def test_an_agent_fingerprint_follows_every_file_of_its_model_folder(tmp_path):
    model = tmp_path / "my-agent"
    (model / "sub").mkdir(parents=True)
    (model / "model.zip").write_bytes(b"weights")
    (model / "sub" / "stats.json").write_text("{}")
    first = cache.policy_fingerprint("agent:my-agent", models_dir=tmp_path)
    assert first is not None and first == cache.policy_fingerprint("agent:my-agent", models_dir=tmp_path)
    (model / "sub" / "stats.json").write_text('{"mean": 1}')
    second = cache.policy_fingerprint("agent:my-agent", models_dir=tmp_path)
    (model / "extra.txt").write_text("")
    third = cache.policy_fingerprint("agent:my-agent", models_dir=tmp_path)
    assert len({first, second, third}) == 3
    assert cache.policy_fingerprint("agent:absent", models_dir=tmp_path) is None
    assert cache.policy_fingerprint("no_such_package_anywhere:make") is None


def test_failed_policies_are_not_cached_and_are_tried_again(tmp_path, suite):
    calls = []
    run(suite, {"late": f"{P}:late_nan"}, tmp_path)
    document = run(suite, {"late": f"{P}:late_nan"}, tmp_path, on_outcome=calls.append).document
    assert len(calls) == len(suite.scenarios) and len(document["failures"]) == len(suite.scenarios)


def test_held_and_stepped_scoring_give_the_same_episodes(tmp_path):
    """IMC runs held in the simulator by the runner; one episode at a time through predict is the answer."""
    from baselines import make_policy
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    scenario = Scenario("sweep/random/60ms", "sweep", "sim", "random", 0.06, seeds=(0, 1, 2), episode_duration=0.5)
    suite = Suite("one", "1", (scenario,))
    document = run(suite, {"imc": "baselines.factories:imc_allpole"}, tmp_path).document

    class Stepped:
        def __init__(self, env):
            self.policy = make_policy("imc-allpole", env)

        def predict(self, *args, **kwargs):
            return self.policy.predict(*args, **kwargs)

    for seed, episode in zip(scenario.seeds, document["episodes"], strict=True):
        env = SteerByWireVectorEnv(num_envs=1, **scenario.env_kwargs())
        alone = evaluate(Stepped(env), env=env, seeds=(seed,))[0]
        metrics = alone.metrics._asdict()
        assert episode["seed"] == seed and episode["metrics"] == {
            k: (int(metrics[k]) if k == "steps" else stored(metrics[k])) for k in METRICS
        }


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


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_summary_says_where_the_time_went_step_by_step_and_task_by_task(tmp_path, suite, good_policies, jobs):
    summary = run(suite, good_policies, tmp_path, jobs=jobs, use_cache=False)
    assert [name for name, _ in summary.phases] == list(PHASES)
    assert all(seconds >= 0 for _, seconds in summary.phases)
    assert sum(seconds for _, seconds in summary.phases) == pytest.approx(summary.wall_time, abs=1e-9)
    assert (summary.pool_ready is None) == (jobs == 1)
    tasks = {}
    for task in summary.task_times:
        tasks.setdefault(task.function, []).append(task.label)
        assert task.wall_time >= 0 and task.cpu_time >= 0 and task.process > 0 and task.started > 0
    # in workers, with nothing cached, each policy's behaviour and timing probes are one task
    assert sorted(tasks.pop("assess_and_probe" if jobs > 1 else "assess_entry")) == sorted(good_policies)
    assert "probe_entry" not in tasks  # timed in this process without workers, not as tasks
    jobs_run = [f"{p} {s.name}" for p in good_policies for s in suite.scenarios]
    assert sorted(tasks.pop("run_job")) == sorted(jobs_run)
    assert tasks == {}


def test_the_costliest_policies_jobs_go_first_each_policys_together_and_in_order(suite):
    from leaderboard.jobs import plan_jobs
    from leaderboard.runner import costliest_first

    jobs = plan_jobs(suite, {"cheap": "m:a", "dear": "m:b", "middling": "m:c", "also-cheap": "m:d"})
    each = {"cheap": 1.0, "dear": 5.0, "middling": 2.0, "also-cheap": 1.0}
    expected = {(j.policy, j.index): each[j.policy] * (j.index + 1) for j in jobs}
    ordered = costliest_first(jobs, expected)
    assert sorted(ordered, key=jobs.index) == jobs  # the same jobs
    policies = [j.policy for j in ordered]
    n = len(suite.scenarios)
    assert policies == ["dear"] * n + ["middling"] * n + ["cheap"] * n + ["also-cheap"] * n
    assert [j.index for j in ordered] == list(range(n)) * 4
