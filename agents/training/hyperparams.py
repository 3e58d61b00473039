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
them to its batched training env.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

__all__ = [
    "ALGOS",
    "HYPERPARAMS_DIR",
    "WRAPPER",
    "Hyperparams",
    "algorithm_kwargs",
    "linear_schedule",
    "load_hyperparams",
    "parse_expression",
    "wrapper_arguments",
]

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")
ALGOS = ("ppo", "sac", "td3", "tqc", "recurrentppo")
WRAPPER = "sbw_gym.wrappers.wrap"
"""The one ``env_wrapper`` entry a YAML may name: the agents' wrapper stack."""
_WRAPPER_KEYS = ("decision_period", "history", "residual", "residual_scale")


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


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> Hyperparams:
    """Read ``env_id``'s entry from ``path`` (default ``agents/training/hyperparams/<algo>.yml``)."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file {path}")
    table = yaml.safe_load(path.read_text()) or {}
    if env_id not in table:
        raise ValueError(f"env_id {env_id!r} has no entry in {path}; it has {sorted(table)}")
    entry = dict(table[env_id])
    if "agent_kwargs" in entry:
        raise ValueError(
            f"{path}: agent_kwargs is not a zoo key; give the decision period, history and residual base "
            f"as env_wrapper: [{{{WRAPPER}: {{decision_period: 10, history: 150}}}}]"
        )
    normalize = parse_expression(entry.pop("normalize", False), "normalize")
    if normalize is True:
        normalize = {"norm_obs": True, "norm_reward": True}
    elif normalize is False:
        normalize = None
    return Hyperparams(
        algo=algo,
        env_id=env_id,
        n_timesteps=int(float(entry.pop("n_timesteps"))),
        policy=str(entry.pop("policy", "MlpPolicy")),
        n_envs=int(entry.pop("n_envs", 1)),
        normalize=normalize,
        policy_kwargs=parse_expression(entry.pop("policy_kwargs", {}), "policy_kwargs") or {},
        env_kwargs=dict(entry.pop("env_kwargs", None) or {}),
        wrapper=wrapper_arguments(entry.pop("env_wrapper", WRAPPER), f"{path}: env_wrapper"),
        algo_kwargs=entry,
    )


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
