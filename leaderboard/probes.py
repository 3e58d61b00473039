"""Timing probes: whether a policy works, whether it takes a batch, and what its jobs will cost.

Before the jobs, :func:`probe_policies` checks each policy to score with
:func:`probe_entry`: import, build, one ``predict`` on a batch of two, then a
few timed control steps (:data:`PROBE_STEPS`). A policy that fails is recorded
as a failure with the reason and skipped, unless it passes on a batch of one:
then its episodes run one per job. The timing is the progress estimate's
expected cost (:mod:`leaderboard.progress`).

On a first run (an empty numba cache, or one made for another CPU or
before an edit of the simulator) numba compiles the kernels the probes call;
:func:`compile_notice` says so beforehand, with about how long it takes, so
that the minutes it can take are not silent.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numba.core.dispatcher import Dispatcher

from leaderboard.jobs import describe, episode_steps, policy_for
from leaderboard.policies import check_policy, load_factory, scenario_env_kwargs
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import evaluate
from sbw_gym.kernels import uncached
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "COMPILE_SECONDS",
    "PROBE_STEPS",
    "PROBE_WARM_UP_STEPS",
    "Probe",
    "compile_notice",
    "probe_entry",
    "probe_policies",
    "probe_scenario",
    "uncompiled",
]

#: Control steps of a policy's short and long timed probes, and of the untimed run before them.
PROBE_STEPS = (25, 125)
PROBE_WARM_UP_STEPS = 10
#: CPU seconds numba takes to compile one kernel, on average: 86 s for the 16 of the shipped policies on one core
#: of a 2-core x86-64 machine (LLVM's znver3; a cold quick suite, one process compiling while the others wait).
COMPILE_SECONDS = 5.4
#: The packages whose compiled functions a run calls (with the modules of the policies' factories).
_COMPILED_PACKAGES = ("sbw_gym", "baselines", "agents")


@dataclass(frozen=True)
class Probe:
    """A policy's check: the reason it fails (None if it works), whether it takes a batch, what a job costs.

    A job of ``steps`` control steps is expected to take
    ``seconds_per_job + seconds_per_step * steps`` (s).
    """

    reason: str | None
    batched: bool = True
    seconds_per_step: float = 0.0
    seconds_per_job: float = 0.0

    def expected(self, steps: int) -> float:
        """The expected seconds of a job of ``steps`` control steps."""
        return self.seconds_per_job + self.seconds_per_step * steps


def probe_policies(
    suite: Suite, policies: Mapping[str, str], notify: Callable[[str], None] | None = None
) -> dict[str, Probe]:
    """Each policy's :func:`probe_entry`, after one warm-up run so that no probe pays the kernels' loading.

    ``notify`` (default: a line on stderr) gets the :func:`compile_notice`, if any.
    """
    if not policies:
        return {}
    notice = compile_notice(policies)
    if notice is not None:
        (notify or _to_stderr)(notice)
    scenario = probe_scenario(suite)
    env = SteerByWireVectorEnv(num_envs=1, max_episode_steps=PROBE_STEPS[0], **scenario.env_kwargs())
    evaluate(_Zero(), env=env, seeds=(0,))
    return {name: probe_entry(entry, scenario) for name, entry in policies.items()}


def compile_notice(policies: Mapping[str, str], missing: Sequence[str] | None = None) -> str | None:
    """What a first run compiles and about how long it takes, or None if numba's cache holds it all.

    ``missing`` is :func:`uncompiled` of ``policies`` where the caller has it already.
    """
    missing = uncompiled(policies) if missing is None else missing
    if not missing:
        return None
    seconds = COMPILE_SECONDS * len(missing)
    return (
        f"compiling {len(missing)} kernels (numba, first run only: later runs load them from its cache); "
        f"about {_duration(seconds)} on an idle core, longer on a busy machine"
    )


def uncompiled(policies: Mapping[str, str]) -> tuple[str, ...]:
    """The kernels a run of ``policies`` would compile: none once numba's cache holds them all.

    Counts the compiled functions of the simulator, the baselines, the agents
    and the policies' own modules that are neither compiled in this process
    nor in numba's on-disk cache (:func:`sbw_gym.kernels.cached`); helpers
    that are only ever inlined are left out (they compile as part of others),
    and so are the multithreaded kernels, which only batches of
    :data:`sbw_gym.simulator.PARALLEL_ROWS` rows or more call (a job's batch
    is a scenario's seeds).
    A policy whose factory cannot be imported is left to its probe to report.
    """
    modules = set()
    for entry in policies.values():
        try:
            modules.add(load_factory(entry).__module__)
        except Exception:
            continue
    functions = []
    for name, module in list(sys.modules.items()):
        if name.split(".")[0] not in _COMPILED_PACKAGES and name not in modules:
            continue
        for value in list(vars(module).values()):
            if (
                isinstance(value, Dispatcher)
                and value.py_func.__module__ == name
                and value.targetoptions.get("inline", "never") == "never"
                and not value.targetoptions.get("parallel")
            ):
                functions.append(value)
    return uncached(dict.fromkeys(functions))


def _duration(seconds: float) -> str:
    return f"{seconds / 60:.0f} min" if seconds >= 90 else f"{seconds:.0f} s"


def _to_stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


class _Zero:
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 1)), None


def probe_scenario(suite: Suite) -> Scenario:
    """The scenario the probes run on: the first whose batch is nearest the suite's mean batch.

    A stepped policy's cost per step grows with its batch; probed on a
    typical one, the estimate fits the run as a whole.
    """
    mean = suite.episodes / len(suite.scenarios)
    return min(suite.scenarios, key=lambda s: abs(len(s.seeds) - mean))


def _timed_run(entry: str, scenario: Scenario, seeds: Sequence[int], steps: int) -> float:
    """Seconds to score ``seeds`` of ``scenario`` cut at ``steps`` control steps (the env built beforehand)."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), max_episode_steps=steps, **scenario_env_kwargs(entry, scenario))
    start = time.perf_counter()
    evaluate(policy_for(entry, env), env=env, seeds=seeds)
    return time.perf_counter() - start


def probe_entry(entry: str, scenario: Scenario) -> Probe:
    """Check ``entry`` and time it on ``scenario`` (see the module docstring).

    The check builds the policy and runs one ``predict`` on a batch of two,
    else of one (a policy that takes one observation at a time). Then it
    scores ``scenario``'s seeds as its jobs would (all in one batch, or one
    at a time) three times, cut at :data:`PROBE_WARM_UP_STEPS` and
    :data:`PROBE_STEPS` control steps: once untimed, paying the one-off costs (a network's first calls, compiled
    code's first dispatch), then short and long, whose difference gives the
    cost per control step and the rest the cost per job (reset, design). A
    failure within these runs is left to the jobs to report.
    """
    reason = None
    for batch in (2, 1):
        try:
            env = SteerByWireVectorEnv(num_envs=batch, **scenario_env_kwargs(entry, scenario))
            observations, _ = env.reset(seed=list(range(batch)))
            check_policy(policy_for(entry, env), observations, env.horizon)
        except Exception as exception:
            reason = reason or describe(exception)
            continue
        seeds = scenario.seeds if batch == 2 else scenario.seeds[:1]
        calls = 1 if batch == 2 else len(scenario.seeds)
        long = min(PROBE_STEPS[1], episode_steps(scenario))
        short = max(1, min(PROBE_STEPS[0], long // 2))
        try:
            _timed_run(entry, scenario, seeds, min(short, PROBE_WARM_UP_STEPS))
            short_seconds = _timed_run(entry, scenario, seeds, short)
            long_seconds = _timed_run(entry, scenario, seeds, long)
        except Exception:
            return Probe(None, batch == 2)
        per_step = (long_seconds - short_seconds) / (long - short) if long > short else 0.0
        if per_step <= 0:  # timing noise on a busy machine: no split, all of it per step
            per_step = long_seconds / long
        per_job = max(0.0, short_seconds - per_step * short)
        return Probe(None, batch == 2, per_step * calls, per_job * calls)
    return Probe(reason)
