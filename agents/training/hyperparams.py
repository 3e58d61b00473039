"""Hyperparameters in rl-baselines3-zoo's YAML format.

``agents/training/hyperparams/<algo>.yml`` maps env ids to settings: ``n_timesteps``,
``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` (a dict or a Python
expression string, as in the zoo), ``env_kwargs``, ``env_wrapper`` and the
algorithm's own keyword arguments: only keys the zoo understands, so
``python -m rl_zoo3.train --gym-packages sbw_gym -conf agents/training/hyperparams/ppo.yml``
trains from the same file as ``sbw-train``.

The agents' decision period, history features and residual base are the
arguments of one wrapper, :func:`sbw_gym.wrappers.wrap`, in the zoo's
``env_wrapper`` key::

    env_wrapper:
      - sbw_gym.wrappers.wrap: {decision_period: 10, history: 150}

``sbw-train`` reads the same arguments (:attr:`Hyperparams.wrapper`) and applies
them to its batched training env. Two keys are ``sbw-train``'s own, which the zoo
does not read: ``env_mixture``, the envs of a mixture
(:mod:`agents.training.mixture`), and ``correction_filter``, the time constant (s)
of the low-pass a residual agent's decisions pass (:mod:`agents.smoothing`), in
training and, recorded in the model's metadata, when it acts; an entry with
either lives in its own file.

:func:`load_hyperparams` checks the whole entry before anything is built: a
YAML syntax error names the file and line, a key the algorithm does not take
names the closest one it does, and a value of the wrong kind names the key and
what it takes (:class:`HyperparamsError`, a ``ValueError``).
"""

from __future__ import annotations

import ast
import difflib
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.smoothing import CorrectionFilter
from sbw_gym.features import DEFAULT_DECISION_PERIOD, DEFAULT_HISTORY, HistoryFeatures

__all__ = [
    "ALGOS",
    "HYPERPARAMS_DIR",
    "WRAPPER",
    "Component",
    "Hyperparams",
    "HyperparamsError",
    "accepted_keys",
    "algorithm_kwargs",
    "check_algorithm_kwargs",
    "linear_schedule",
    "load_hyperparams",
    "parse_expression",
    "wrapper_arguments",
]

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")
ALGOS = ("ppo", "sac", "td3", "tqc", "crossq", "recurrentppo")
WRAPPER = "sbw_gym.wrappers.wrap"
"""The one ``env_wrapper`` entry a YAML may name: the agents' wrapper stack."""
_WRAPPER_KEYS = (
    "decision_period",
    "history",
    "residual",
    "residual_scale",
    "plan_step",
    "plan_length",
    "plan_align",
    "network",
    "past",
)
_ENTRY_KEYS = ("n_timesteps", "policy", "n_envs", "normalize", "policy_kwargs", "env_kwargs", "env_wrapper")
"""The zoo's keys of an entry that are not the algorithm's keyword arguments."""
_NOT_HYPERPARAMS = ("self", "policy", "env", "policy_kwargs", "verbose", "seed", "device", "tensorboard_log")
_NOISE_KEYS = ("noise_type", "noise_std")
"""The zoo's action-noise keys (off-policy algorithms), made an ``action_noise`` by :func:`algorithm_kwargs`."""
_NOISE_TYPES = ("normal", "ornstein-uhlenbeck")
_SCHEDULED = ("learning_rate", "clip_range")


class HyperparamsError(ValueError):
    """A hyperparameter file that cannot be used, with the file, the key and what is accepted."""


def wrapper_arguments(value: object, argument: str = "env_wrapper") -> dict[str, Any]:
    """The keyword arguments of :func:`sbw_gym.wrappers.wrap` that a zoo ``env_wrapper`` value gives.

    Accepted: ``"sbw_gym.wrappers.wrap"``, ``{"sbw_gym.wrappers.wrap": {...}}`` or a
    list of exactly one of those (the zoo's forms). Anything else is a ``ValueError``:
    the batched training env implements exactly this wrapper.
    """
    entries = value if isinstance(value, list) else [value]
    if len(entries) != 1:
        raise ValueError(f"{argument} must name the one wrapper {WRAPPER!r}, got {value!r}")
    entry = entries[0]
    if entry == WRAPPER:
        return {}
    if not (isinstance(entry, dict) and list(entry) == [WRAPPER]):
        raise ValueError(f"{argument} must name the one wrapper {WRAPPER!r}, got {value!r}")
    kwargs = dict(entry[WRAPPER] or {})
    unknown = sorted(set(kwargs) - set(_WRAPPER_KEYS))
    if unknown:
        raise ValueError(f"{argument}: {WRAPPER} takes {', '.join(_WRAPPER_KEYS)}; got unknown {unknown}")
    return kwargs


def parse_expression(text: object, argument: str) -> Any:
    """A zoo-style setting: dicts and lists as written, or a string such as ``"dict(net_arch=[64, 64])"``."""
    if not isinstance(text, str):
        return text
    tree = ast.parse(text, mode="eval")

    def value(node: ast.AST) -> Any:
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
            return {kw.arg: value(kw.value) for kw in node.keywords}
        if isinstance(node, ast.Dict):
            return {value(k): value(v) for k, v in zip(node.keys, node.values, strict=True)}
        if isinstance(node, (ast.List, ast.Tuple)):
            return [value(e) for e in node.elts]
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -value(node.operand)
        raise ValueError(f"{argument} must be a literal or dict(...) expression, got {text!r}")

    return value(tree.body)


@dataclass(frozen=True)
class Hyperparams:
    """One env id's entry of an algorithm's YAML file, split into its parts."""

    algo: str
    env_id: str
    n_timesteps: int
    policy: str
    n_envs: int
    normalize: dict[str, Any] | None
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    wrapper: dict[str, Any] = field(default_factory=dict)
    """Keyword arguments of :func:`sbw_gym.wrappers.wrap` (decision period, history, residual)."""
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    mixture: tuple[Component, ...] = ()
    """The envs of an ``env_mixture`` entry (sbw-train's own key; empty for a single env)."""
    correction_filter: float | None = None
    """The ``correction_filter`` time constant (s; sbw-train's own key), or None for none."""

    def features(self, decision_period: int | None = None) -> HistoryFeatures:
        """The history features the ``env_wrapper`` block describes (``decision_period`` overrides its own).

        A ``ValueError`` names the setting that makes no features.
        """
        w = self.wrapper
        return HistoryFeatures(
            history=w.get("history", DEFAULT_HISTORY),
            decision_period=decision_period or w.get("decision_period", DEFAULT_DECISION_PERIOD),
            network=w.get("network", False),
            past=w.get("past", 0),
        )


@dataclass(frozen=True)
class Component:
    """One env of a mixture: its registered id, its rows and the arguments on top of the id's."""

    env_id: str
    n_envs: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)


def _mixture(value: object, where: str) -> tuple[Component, ...]:
    """The components of a YAML ``env_mixture`` list, or a ``ValueError`` naming ``where`` and what is accepted."""
    import gymnasium as gym

    import sbw_gym  # noqa: F401  (registers the ids)

    accepted = "a list of {env: REGISTERED_ID, n_envs: N >= 1, env_kwargs: {...}} mappings"
    if not isinstance(value, list) or not value:
        raise HyperparamsError(f"{where}: env_mixture must be {accepted}, got {value!r}")
    components = []
    for i, item in enumerate(value):
        if not isinstance(item, dict) or set(item) - {"env", "n_envs", "env_kwargs"} or "env" not in item:
            raise HyperparamsError(f"{where}: env_mixture[{i}] must be one of {accepted}, got {item!r}")
        env_id, n_envs, kwargs = item["env"], item.get("n_envs", 1), item.get("env_kwargs") or {}
        if not isinstance(env_id, str) or env_id not in gym.registry:
            raise HyperparamsError(f"{where}: env_mixture[{i}].env must be a registered env id, got {env_id!r}")
        if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
            raise HyperparamsError(f"{where}: env_mixture[{i}].n_envs must be a whole number >= 1, got {n_envs!r}")
        if not isinstance(kwargs, dict):
            raise HyperparamsError(f"{where}: env_mixture[{i}].env_kwargs must be a mapping, got {kwargs!r}")
        components.append(Component(env_id, n_envs, dict(kwargs)))
    return tuple(components)


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> Hyperparams:
    """Read and check ``env_id``'s entry from ``path`` (default ``agents/training/hyperparams/<algo>.yml``).

    Raises
    ------
    FileNotFoundError
        If there is no file ``path``.
    HyperparamsError
        If the file is not YAML (with its line), has no entry ``env_id``, or the entry has a key
        ``algo`` does not take (with the closest one it does) or a value of the wrong kind.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file {path}")
    table = _read_yaml(path)
    if env_id not in table:
        raise HyperparamsError(f"env_id {env_id!r} has no entry in {path}; it has {sorted(table)}")
    if not isinstance(table[env_id], dict):
        raise HyperparamsError(f"{path}: the entry {env_id!r} must be a mapping of settings, got {table[env_id]!r}")
    entry = dict(table[env_id])
    where = f"{path}: {env_id}"
    if "agent_kwargs" in entry:
        raise HyperparamsError(
            f"{path}: agent_kwargs is not a zoo key; give the decision period, history and residual base "
            f"as env_wrapper: [{{{WRAPPER}: {{decision_period: 10, history: 150}}}}]"
        )
    normalize = _parsed(entry.pop("normalize", False), f"{where}: normalize")
    if normalize is True:
        normalize = {"norm_obs": True, "norm_reward": True}
    elif normalize is False:
        normalize = None
    elif not isinstance(normalize, dict):
        raise HyperparamsError(f"{where}: normalize must be true, false or a dict of VecNormalize's, got {normalize!r}")
    policy_kwargs = _parsed(entry.pop("policy_kwargs", {}), f"{where}: policy_kwargs") or {}
    if not isinstance(policy_kwargs, dict):
        raise HyperparamsError(f"{where}: policy_kwargs must be a dict, got {policy_kwargs!r}")
    env_kwargs = entry.pop("env_kwargs", None) or {}
    if not isinstance(env_kwargs, dict):
        raise HyperparamsError(f"{where}: env_kwargs must be a mapping of the env's arguments, got {env_kwargs!r}")
    try:
        wrapper = wrapper_arguments(entry.pop("env_wrapper", WRAPPER), f"{path}: env_wrapper")
    except ValueError as error:
        raise HyperparamsError(str(error)) from None
    n_timesteps = _whole(entry.pop("n_timesteps", None), f"{where}: n_timesteps", required=True)
    mixture = _mixture(entry.pop("env_mixture"), where) if "env_mixture" in entry else ()
    rows = sum(component.n_envs for component in mixture)
    n_envs = _whole(entry.pop("n_envs", rows or 1), f"{where}: n_envs")
    if mixture and n_envs != rows:
        raise HyperparamsError(f"{where}: n_envs must be the env_mixture's rows summed, {rows}, got {n_envs}")
    if mixture and env_kwargs:
        raise HyperparamsError(f"{where}: give env_kwargs per env_mixture component, not beside env_mixture")
    correction_filter = entry.pop("correction_filter", None)
    if correction_filter is not None:
        try:
            CorrectionFilter(correction_filter)
        except ValueError as error:
            raise HyperparamsError(f"{where}: {error}") from None
    policy = entry.pop("policy", "MlpPolicy")
    if not isinstance(policy, str):
        raise HyperparamsError(f"{where}: policy must be an SB3 policy name such as 'MlpPolicy', got {policy!r}")
    check_algorithm_kwargs(algo, entry, where)
    return Hyperparams(
        algo=algo,
        env_id=env_id,
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        normalize=normalize,
        policy_kwargs=policy_kwargs,
        env_kwargs=dict(env_kwargs),
        wrapper=wrapper,
        algo_kwargs=entry,
        mixture=mixture,
        correction_filter=None if correction_filter is None else float(correction_filter),
    )


def _read_yaml(path: Path) -> dict:
    """The mapping in the YAML file ``path``; a syntax error names the file and its line."""
    try:
        with path.open() as stream:  # a stream, so that YAML's marks name the file
            table = yaml.safe_load(stream)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        line = f", line {mark.line + 1} column {mark.column + 1}" if mark is not None else ""
        raise HyperparamsError(f"{path}{line}: not valid YAML: {problem}") from None
    if table is None:
        return {}
    if not isinstance(table, dict):
        raise HyperparamsError(f"{path}: must map env ids to settings, got {type(table).__name__}")
    return table


def _parsed(text: object, argument: str) -> Any:
    """:func:`parse_expression` with its errors (and Python syntax errors) as :class:`HyperparamsError`."""
    try:
        return parse_expression(text, argument)
    except SyntaxError:
        raise HyperparamsError(f"{argument} must be a literal or dict(...) expression, got {text!r}") from None
    except ValueError as error:
        raise HyperparamsError(str(error)) from None


def _whole(value: object, argument: str, required: bool = False) -> int:
    """A positive whole number as the zoo writes one (``!!float 6e5`` included)."""
    if value is None and required:
        raise HyperparamsError(f"{argument} is required (the training length in decisions)")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value) or value < 1:
        raise HyperparamsError(f"{argument} must be a positive whole number, got {value!r}{_float_hint(value)}")
    return int(value)


def _float_hint(value: object) -> str:
    """A hint for numbers YAML reads as strings (``3e-4`` without a dot)."""
    try:
        float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return ""
    return f" (a string to YAML; write !!float {value})" if isinstance(value, str) else ""


def accepted_keys(algo: str) -> dict[str, Any]:
    """The hyperparameters ``algo`` takes in a YAML entry, each with its default (the zoo's noise keys included)."""
    from agents.algorithms import algorithm_class

    parameters = inspect.signature(algorithm_class(algo).__init__).parameters
    keys = {k: p.default for k, p in parameters.items() if k not in _NOT_HYPERPARAMS and not k.startswith("_")}
    if "action_noise" in keys:
        keys.update({"noise_type": None, "noise_std": 0.1})
    return keys


def check_algorithm_kwargs(algo: str, kwargs: dict[str, Any], where: str) -> None:
    """Raise :class:`HyperparamsError` for a key ``algo`` does not take, or a value not of its default's kind.

    A number's default takes a number (a whole one for a whole default), a flag's a boolean,
    ``learning_rate`` and ``clip_range`` also the zoo's ``lin_<number>``; a key whose default is
    ``None`` or an object is passed on unchecked.
    """
    accepted = accepted_keys(algo)
    for key, value in kwargs.items():
        if key not in accepted:
            close = difflib.get_close_matches(str(key), [*accepted, *_ENTRY_KEYS], n=1)
            hint = f"; did you mean {close[0]!r}?" if close else f"; it takes {', '.join(sorted(accepted))}"
            raise HyperparamsError(f"{where}: {algo} takes no hyperparameter {key!r}{hint}")
        default = accepted[key]
        if key == "noise_type":
            if value not in _NOISE_TYPES:
                raise HyperparamsError(f"{where}: noise_type must be one of {_NOISE_TYPES}, got {value!r}")
            continue
        if key in _SCHEDULED and isinstance(value, str):
            _schedule(f"{where}: {key}", value)
            continue
        if isinstance(default, bool):
            ok, kind = isinstance(value, bool), "true or false"
        elif isinstance(default, int):
            ok, kind = isinstance(value, int) and not isinstance(value, bool), "a whole number"
            if key == "train_freq" and isinstance(value, (list, tuple)):
                ok = len(value) == 2 and isinstance(value[0], int) and value[1] in ("step", "episode")
                kind = "a whole number or [n, 'step' | 'episode']"
        elif isinstance(default, float):
            ok, kind = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
        elif isinstance(default, str):  # SAC's and TQC's ent_coef and target_entropy: "auto", "auto_0.1" or a number
            ok = isinstance(value, str) or (isinstance(value, (int, float)) and not isinstance(value, bool))
            kind = f"a number or a string such as {default!r}"
        else:
            continue
        if not ok:
            raise HyperparamsError(f"{where}: {key} must be {kind}, got {value!r}{_float_hint(value)}")


def linear_schedule(initial: float) -> Any:
    """The zoo's ``lin_<value>``: ``value`` at the start of training, falling linearly to 0 at the end."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def _schedule(key: str, value: str) -> Any:
    """The linear schedule that a zoo string ``lin_<number>`` names, or a ``ValueError`` naming ``key``."""
    try:
        if value.startswith("lin_"):
            return linear_schedule(float(value[len("lin_") :]))
    except ValueError:
        pass
    raise ValueError(f"{key} must be a number or 'lin_<number>' (the zoo's linear schedule), got {value!r}")


def algorithm_kwargs(hp: Hyperparams, n_actions: int = 1) -> dict[str, Any]:
    """The algorithm's keyword arguments of ``hp``: zoo schedules and action-noise settings made objects."""
    kwargs = dict(hp.algo_kwargs)
    for key in ("learning_rate", "clip_range"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = _schedule(key, kwargs[key])
    noise_type = kwargs.pop("noise_type", None)
    noise_std = float(kwargs.pop("noise_std", 0.1))
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        noise = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[noise_type]
        kwargs["action_noise"] = noise(mean=np.zeros(n_actions), sigma=noise_std * np.ones(n_actions))
    return kwargs
