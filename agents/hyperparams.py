"""Hyperparameters in rl-baselines3-zoo's YAML format.

``agents/hyperparams/<algo>.yml`` maps env ids to settings: ``n_timesteps``,
``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` (a dict or a Python
expression string, as in the zoo), ``env_kwargs`` and the algorithm's own
keyword arguments. This project adds one key the zoo does not have,
``agent_kwargs`` (observation design, action repeat, residual mode).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = ["ALGOS", "HYPERPARAMS_DIR", "Hyperparams", "load_hyperparams", "parse_expression"]

HYPERPARAMS_DIR = Path(__file__).with_name("hyperparams")
ALGOS = ("ppo", "sac", "td3", "tqc", "recurrentppo")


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
    agent_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> Hyperparams:
    """Read ``env_id``'s entry from ``path`` (default ``agents/hyperparams/<algo>.yml``)."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no hyperparameter file {path}")
    table = yaml.safe_load(path.read_text()) or {}
    if env_id not in table:
        raise ValueError(f"env_id {env_id!r} has no entry in {path}; it has {sorted(table)}")
    entry = dict(table[env_id])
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
        agent_kwargs=dict(entry.pop("agent_kwargs", None) or {}),
        algo_kwargs=entry,
    )
