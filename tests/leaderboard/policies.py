"""Policies for the leaderboard tests: two that work and several that fail in known ways."""

from __future__ import annotations

import numpy as np

from sbw_gym import nominal_model


class Proportional:
    """current = gain * error (A/rad), the action clipped to [-1, 1]."""

    def __init__(self, env, gain: float = 300.0) -> None:
        model = nominal_model(env)
        self._error = model.layout.index("error")
        self._scale = gain / model.max_current

    def reset(self) -> None:
        pass

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.atleast_2d(observation)
        return np.clip(obs[:, self._error : self._error + 1] * self._scale, -1.0, 1.0), state


class Zero:
    """Always 0 A."""

    def reset(self) -> None:
        pass

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(np.atleast_2d(observation)), 1)), state


class WrongShape(Zero):
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 2)), state


class NaNActions(Zero):
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.full((len(observation), 1), np.nan), state


class LateNaN(Zero):
    """Fine for its first 100 calls, then NaN: fails mid-episode, not at the check."""

    def __init__(self) -> None:
        self.calls = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        value = np.nan if self.calls > 100 else 0.0
        return np.full((len(observation), 1), value), state


class Scribbles(Proportional):
    """Proportional, then overwrites the observations it was given (a policy may; no other policy may notice)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        actions, state = super().predict(observation, state, episode_start, deterministic)
        observation[...] = 1.0e3
        return actions, state


def proportional(env):
    return Proportional(env)


def scribbles(env):
    return Scribbles(env)


def soft_proportional(env):
    return Proportional(env, gain=100.0)


def zero(env):
    return Zero()


def wrong_shape(env):
    return WrongShape()


def nan_actions(env):
    return NaNActions()


def late_nan(env):
    return LateNaN()


def raises(env):
    raise RuntimeError("this factory always fails")


not_callable = 42


class SingleOnly(Zero):
    """Takes one observation at a time, as a plain (non-vectorized) controller would."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if np.asarray(observation).ndim == 2 and len(observation) != 1:
            raise ValueError("one observation at a time")
        return np.zeros(1), state


def single_only(env):
    return SingleOnly()


def trained_agent(env):
    """The model folder named by ``SBW_TEST_MODEL``, loaded for ``env`` (a user's trained agent)."""
    import os

    import agents

    return agents.load(os.environ["SBW_TEST_MODEL"], env=env)


def gain_from_file(env):
    """A proportional gain read from the JSON file named by ``SBW_TEST_GAIN_FILE`` (a data file of a user's policy)."""
    import json
    import os

    with open(os.environ["SBW_TEST_GAIN_FILE"]) as file:
        return Proportional(env, gain=json.load(file)["gain"])


def gain_from_environment(env):
    """A proportional gain from the environment variable ``SBW_TEST_GAIN``."""
    import os

    return Proportional(env, gain=float(os.environ["SBW_TEST_GAIN"]))


class Sleeps(Zero):
    """Hangs in its first ``predict`` (a policy waiting on something that never comes)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import time

        time.sleep(3600)
        return super().predict(observation, state, episode_start, deterministic)


def sleeps(env):
    return Sleeps()


class SleepsOnThree(Zero):
    """Hangs on a batch of three (the tiny suite's random-delay job), not in its probes (batches of one and two)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if len(observation) == 3:
            import time

            time.sleep(3600)
        return super().predict(observation, state, episode_start, deterministic)


def sleeps_on_three(env):
    return SleepsOnThree()


class EndsProcess(Zero):
    """Ends its process from inside ``predict``, as a crash in compiled code would."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import os

        os._exit(3)


def ends_process(env):
    return EndsProcess()


class CallsExit(Zero):
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import sys

        sys.exit(4)


def calls_exit(env):
    return CallsExit()
