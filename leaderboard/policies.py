"""Finding policies by name, building them for an env, and checking what they return.

A policy enters the leaderboard as a *name* and an *entry*, a string a worker
process can resolve on its own (the way ``gymnasium.register`` finds an env
from its ``entry_point``):

- ``"package.module:factory"``: ``factory(env)`` returns a fresh
  ``PolicyPredictor`` designed for ``env`` (reading only
  ``sbw_gym.nominal_model(env)``);
- ``"agent:<name>"``: the shipped SB3 model ``agents.load(<name>, env)``;
- ``"saved:<absolute path>"``: a user's saved model, ``agents.saved.load_saved(path, env)``
  (an SB3 ``.zip``, an ``sbw-train`` model folder or an rl-baselines3-zoo run folder).

:func:`registered_policies` lists the shipped ones: every entry of
``baselines.POLICIES`` and every model of ``agents.available()``, each under
its own name (the name ``agents.load`` takes). Users add theirs on the command
line (``--policy [NAME=]module:factory`` or ``--policy [NAME=]PATH``,
:func:`parse_policy_argument`).
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sbw_gym.entry_points import load
from sbw_gym.evaluation import PolicyPredictor, policy_actions

__all__ = [
    "AGENT_PREFIX",
    "RETIRED_PREFIX",
    "SAVED_PREFIX",
    "PolicyError",
    "build_policy",
    "check_policy",
    "checked_predict",
    "env_arguments",
    "is_privileged",
    "load_factory",
    "parse_policy_argument",
    "registered_policies",
    "scenario_env_kwargs",
    "unknown_policy_message",
]

AGENT_PREFIX = "agent:"
#: The entry prefix of a saved model file or run folder (``saved:<absolute path>``).
SAVED_PREFIX = "saved:"
RETIRED_PREFIX = "sb3-"
"""The prefix the shipped agents' leaderboard names once carried (``sb3-ppo-plain`` is ``ppo-plain``)."""
_ENTRY = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")
_NAME = re.compile(r"^[\w.+-]+$")


class PolicyError(Exception):
    """A policy could not be imported, built or run; the message says why."""


def registered_policies() -> dict[str, str]:
    """Name -> entry of every shipped baseline and SB3 model, in a stable order."""
    policies: dict[str, str] = {}
    try:
        baselines = importlib.import_module("baselines")
    except ImportError:
        baselines = None
    for name, entry in dict(getattr(baselines, "POLICIES", {}) or {}).items():
        policies[str(name)] = str(entry)
    try:
        agents = importlib.import_module("agents")
    except ImportError:
        agents = None
    available = getattr(agents, "available", None)
    if callable(available):
        for name in available():
            policies.setdefault(name, f"{AGENT_PREFIX}{name}")
    return policies


def unknown_policy_message(name: str, shipped: Sequence[str]) -> str:
    """Why ``name`` is not a shipped policy, with the name it may have meant (a retired ``sb3-`` name's new one).

    >>> unknown_policy_message("sb3-ppo-plain", ["lqr", "ppo-plain"])
    "unknown policy 'sb3-ppo-plain': the shipped agents go by their own names now, use 'ppo-plain'"
    >>> unknown_policy_message("lqq", ["lqr", "ppo-plain"])
    "unknown policy 'lqq' (did you mean 'lqr'?); shipped policies are ['lqr', 'ppo-plain']"
    """
    renamed = name.removeprefix(RETIRED_PREFIX)
    if name.startswith(RETIRED_PREFIX) and renamed in shipped:
        return f"unknown policy {name!r}: the shipped agents go by their own names now, use {renamed!r}"
    close = difflib.get_close_matches(name, list(shipped), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown policy {name!r}{hint}; shipped policies are {sorted(shipped)}"


def parse_policy_argument(text: str) -> tuple[str, str]:
    """``"[NAME=]module:factory"`` or ``"[NAME=]PATH"`` -> (name, entry).

    A ``module:factory`` entry is kept as it is, its name defaulting to the entry.
    Anything else is the path of a saved model (an SB3 ``.zip``, an ``sbw-train``
    model folder or a zoo run folder): it must exist, its entry is
    ``"saved:<absolute path>"`` and its name defaults to the file's stem.

    >>> parse_policy_argument("mine=my_pkg.controllers:make")
    ('mine', 'my_pkg.controllers:make')
    >>> parse_policy_argument("my_pkg.controllers:make")
    ('my_pkg.controllers:make', 'my_pkg.controllers:make')
    """
    name, sep, entry = text.partition("=")
    if not sep:
        name, entry = text, text
    if _ENTRY.match(entry) or entry.startswith((AGENT_PREFIX, SAVED_PREFIX)):
        if not _NAME.match(name.replace(":", "")):
            raise ValueError(f"--policy name must be letters, digits and . _ + - (or the entry itself), got {name!r}")
        return name, entry
    path = Path(entry).expanduser()
    if not entry or not path.exists():
        raise ValueError(
            f"--policy must look like [NAME=]package.module:factory, got {text!r}; nor is {entry!r} the path of a "
            "saved model ([NAME=]PATH: a .zip, an sbw-train folder or a zoo run folder): no such file or folder"
        )
    if not sep:
        name = path.resolve().stem
    if not _NAME.match(name):
        raise ValueError(f"--policy name must be letters, digits and . _ + -, got {name!r}; give one as NAME=PATH")
    return name, f"{SAVED_PREFIX}{path.resolve()}"


def _agent_factory(model: str) -> Callable[[object], PolicyPredictor]:
    try:
        agents = importlib.import_module("agents")
    except ImportError as error:
        raise PolicyError(f"cannot import the agents package: {error}") from error
    load = getattr(agents, "load", None)
    if not callable(load):
        raise PolicyError("the agents package has no load(name)")
    takes_env = "env" in inspect.signature(load).parameters

    def factory(env: object) -> PolicyPredictor:
        return load(model, env=env) if takes_env else load(model)

    # What the model needs of its env beyond the scenario (horizon packets, the packets' timestamps).
    arguments = getattr(agents, "env_arguments", None)
    factory.env_arguments = arguments(model) if callable(arguments) else {}
    return factory


def _saved_factory(path: str) -> Callable[[object], PolicyPredictor]:
    try:
        from agents.saved import load_saved
    except ImportError as error:
        raise PolicyError(f"cannot import the agents package for the saved model {path}: {error}") from error

    def factory(env: object) -> PolicyPredictor:
        return load_saved(path, env)

    return factory


def load_factory(entry: str) -> Callable[[object], PolicyPredictor]:
    """Import the factory an entry names; :class:`PolicyError` saying why if it cannot."""
    if entry.startswith(AGENT_PREFIX):
        return _agent_factory(entry[len(AGENT_PREFIX) :])
    if entry.startswith(SAVED_PREFIX):
        return _saved_factory(entry[len(SAVED_PREFIX) :])
    try:
        target = load(entry)
    except ValueError as error:
        raise PolicyError(str(error)) from error
    if not callable(target):
        raise PolicyError(f"{entry!r} is a {type(target).__name__}, not a callable factory(env)")
    return target


def env_arguments(entry: str) -> dict[str, Any]:
    """The env arguments the entry's policy needs beyond its scenario's (its factory's, {} for none).

    A factory states them as its attribute ``env_arguments`` (a dict, e.g.
    ``{"observe_network": True, "horizon": 32}``: the packets' timestamps in
    the observation, horizon packets in the action); ``observe_delay = True``
    (the privileged mark) adds ``{"observe_delay": True}``.
    """
    try:
        factory = load_factory(entry)
    except PolicyError:
        return {}
    arguments = dict(getattr(factory, "env_arguments", None) or {})
    if getattr(factory, "observe_delay", False):
        arguments["observe_delay"] = True
    return arguments


def is_privileged(entry: str) -> bool:
    """Whether the entry's policy reads privileged information: its factory's ``observe_delay`` is True.

    Such a policy (the delay oracle) is scored on envs that tell it each
    episode's true delay (``observe_delay=True``), and marked as such in the
    tables. A policy's other env arguments (:func:`env_arguments`: the
    packets' timestamps, horizon packets) are what a real controller has, and
    do not make it privileged.
    """
    try:
        return bool(getattr(load_factory(entry), "observe_delay", False))
    except PolicyError:
        return False


def scenario_env_kwargs(entry: str, scenario: object) -> dict[str, Any]:
    """The env arguments of ``scenario`` for the entry's policy, with those it needs (:func:`env_arguments`)."""
    return {**scenario.env_kwargs(), **env_arguments(entry)}


def build_policy(entry: str, env: object) -> PolicyPredictor:
    """``factory(env)`` for the entry, checked to have a ``predict`` method."""
    factory = load_factory(entry)
    try:
        policy = factory(env)
    except Exception as error:
        raise PolicyError(f"factory raised {type(error).__name__}: {error}") from error
    if not callable(getattr(policy, "predict", None)):
        raise PolicyError(f"factory returned a {type(policy).__name__} without a predict() method")
    return policy


def check_policy(policy: PolicyPredictor, observations: np.ndarray, horizon: int = 1) -> np.ndarray:
    """One ``predict`` on a batch of first observations; the actions, or :class:`PolicyError`."""
    return checked_predict(policy, observations, None, np.ones(len(observations), dtype=bool), horizon)[0]


def checked_predict(
    policy: PolicyPredictor, observations: np.ndarray, state: Any, episode_start: np.ndarray, horizon: int = 1
) -> tuple[np.ndarray, Any]:
    """``policy.predict`` on a batch, checked: the actions (float64, shape (N, horizon)) and the next state.

    Raises :class:`PolicyError` saying why when ``predict`` raises or returns
    anything but ``(actions, state)`` with one finite action (a horizon
    packet of ``horizon`` on an env that sends them) per observation.
    """
    n = len(observations)
    try:
        output = policy.predict(observations, state=state, episode_start=episode_start, deterministic=True)
    except Exception as error:
        raise PolicyError(f"predict raised {type(error).__name__}: {error}") from error
    if not isinstance(output, tuple) or len(output) != 2:
        raise PolicyError(f"predict must return (actions, state), got a {type(output).__name__}")
    try:
        return policy_actions(output[0], n, argument="predict", horizon=horizon), output[1]
    except ValueError as error:
        raise PolicyError(str(error)) from error
