"""What a policy does, as a fingerprint: its actions on fixed probe observations of every scenario family.

The cache (:mod:`leaderboard.cache`) keys a policy's results on this
fingerprint beside the files the policy is known to load. Whatever changes
what the policy does (a retrained model file, a data file it reads, an
environment variable, a module it imports from anywhere) changes its actions
here, and the policy is scored again; a policy that cannot be built or that
fails the probe has no fingerprint, and so no cached score either.

The probe, for each group of the suite (a *family* of scenarios: plant,
reference and delay alike), on the group's first scenario:

1. its env at seeds 0 and 1 runs
   :data:`PROBE_STEPS` control steps open loop under a fixed excitation (a
   current sweeping through a few frequencies), recording the observations.
   These depend on the env alone, never on the policy, so a probe cannot
   drift with the policy it probes;
2. the policy, built for that env as a job builds it (given a fresh env,
   never reset), is fed those observations one control step at a time, as
   :func:`sbw_gym.evaluation.evaluate` would (``episode_start`` at the
   first), and its actions are kept.

A process records each family's observations once and gives every policy
it probes a copy of them and an env of its own, so no policy sees what
another did to either.

The fingerprint is a hash of every family's actions, each rounded to
:data:`ACTION_DECIMALS` decimals of the action (1e-6 of the current limit,
60 uA at the default 60 A). So what it cannot see is a change that moves no
action of these probes by half of that, within their first
:data:`PROBE_STEPS` control steps (0.1 s); an edit of the policy's own
package or model folder is seen by the file fingerprint all the same.
A policy that takes one observation at a time is probed with a batch of one.
"""

from __future__ import annotations

import hashlib

import numpy as np

from leaderboard.jobs import describe, policy_for
from leaderboard.policies import checked_predict, scenario_env_kwargs
from leaderboard.suite import Scenario, Suite
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = ["ACTION_DECIMALS", "PROBE_STEPS", "behaviour_fingerprint", "probe_observations"]

#: Control steps of each family's probe (ten decisions of an agent that decides every 10 ms).
PROBE_STEPS = 100
#: Decimals of the action (a fraction of the current limit) kept in the fingerprint.
ACTION_DECIMALS = 6
#: The excitation's frequencies (Hz) and amplitude (fraction of the current limit): enough to move the wheel
#: through friction and its delay without reaching the angle limit.
_FREQUENCIES = (2.0, 7.0, 19.0)
_AMPLITUDE = 0.15


def probe_scenarios(suite: Suite) -> list[Scenario]:
    """The first scenario of each group of ``suite``: the families the probe runs."""
    first: dict[str, Scenario] = {}
    for scenario in suite.scenarios:
        first.setdefault(scenario.group, scenario)
    return list(first.values())


def probe_observations(env: SteerByWireVectorEnv, seeds: tuple[int, ...]) -> np.ndarray:
    """The observations of ``env`` under the fixed excitation from reset, shape (steps, N, obs_dim).

    ``steps`` is :data:`PROBE_STEPS`, or the episode's length if shorter.
    """
    observation, _ = env.reset(seed=list(seeds))
    period = env.config.control_period
    steps = min(PROBE_STEPS, env.config.episode_steps)
    recorded = np.empty((steps, *observation.shape), dtype=observation.dtype)
    for k in range(steps):
        recorded[k] = observation
        t = k * period
        action = _AMPLITUDE * sum(np.sin(2 * np.pi * f * t) for f in _FREQUENCIES) / len(_FREQUENCIES)
        observation, *_ = env.step(np.full((env.num_envs, env.horizon), action, dtype=np.float32))
    return recorded


#: (env arguments, seeds) -> the probe observations (read-only): they depend on the env alone, so a process
#: records them once for every policy it probes.
_OBSERVATIONS: dict[str, np.ndarray] = {}


def _probe_inputs(kwargs: dict, seeds: tuple[int, ...]) -> tuple[SteerByWireVectorEnv, np.ndarray]:
    """A fresh env of ``kwargs`` for ``seeds`` (never reset, as a job builds it) and a copy of its observations."""
    env = SteerByWireVectorEnv(num_envs=len(seeds), **kwargs)
    key = repr((sorted(kwargs.items()), seeds))
    observations = _OBSERVATIONS.get(key)
    if observations is None:
        observations = probe_observations(SteerByWireVectorEnv(num_envs=len(seeds), **kwargs), seeds)
        observations.setflags(write=False)
        if " at 0x" not in key:  # an argument known by its address alone could be another one next time
            _OBSERVATIONS[key] = observations
    return env, observations.copy()


def _family_actions(entry: str, scenario: Scenario, batch: int) -> np.ndarray:
    seeds = tuple(range(batch))
    env, observations = _probe_inputs(scenario_env_kwargs(entry, scenario), seeds)
    policy = policy_for(entry, env)
    reset = getattr(policy, "reset", None)
    if callable(reset):
        reset()
    actions = np.empty((*observations.shape[:2], env.horizon))  # (steps, N, horizon)
    state = None
    start = np.ones(len(seeds), dtype=bool)
    for k in range(len(observations)):
        decided, state = checked_predict(policy, observations[k], state, start, env.horizon)
        actions[k] = decided
        start = np.zeros(len(seeds), dtype=bool)
    return actions


def behaviour_fingerprint(entry: str, suite: Suite, batch: int = 2) -> str:
    """The fingerprint of what ``entry``'s policy does on ``suite``'s families (see the module docstring).

    Parameters
    ----------
    entry
        The policy's entry (``"module:factory"``, ``"agent:<name>"``, ...).
    suite
        The suite whose families it is probed on.
    batch
        Episodes per probe: 2, or 1 for a policy that takes one observation at a time.

    Raises
    ------
    Exception
        Whatever building or running the policy raises: such a policy has no fingerprint.
    """
    digest = hashlib.sha256()
    for scenario in probe_scenarios(suite):
        actions = _family_actions(entry, scenario, batch)
        quantized = np.rint(actions * 10.0**ACTION_DECIMALS).astype(np.int64)
        digest.update(scenario.name.encode() + b"\0" + quantized.tobytes())
    return digest.hexdigest()[:16]


def assess_entry(entry: str, suite: Suite) -> tuple[str | None, bool, str | None]:
    """A task of the run: (fingerprint, batched, reason) of ``entry`` on ``suite``.

    Probed on a batch of two, else of one (a policy that takes one observation
    at a time: ``batched`` False); ``reason`` says why a policy that fails both
    has no fingerprint (then None).
    """
    reason = None
    for batch in (2, 1):
        try:
            return behaviour_fingerprint(entry, suite, batch), batch == 2, None
        except (Exception, SystemExit) as error:
            reason = reason or describe(error)
    return None, False, reason
