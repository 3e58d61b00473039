"""The base controller a residual agent corrects: the paper's IMC (all-pole approximation).

The controller comes from the baselines package by its policy name, built
from the env's documented nominal model, so a residual agent scored on a
mismatched plant corrects the same IMC the leaderboard scores on its own.
"""

from __future__ import annotations

from typing import Any

__all__ = ["DEFAULT_BASE", "base_controller", "design_env"]

DEFAULT_BASE = "imc-allpole"


def base_controller(env: object, name: str = DEFAULT_BASE) -> object:
    """The baselines policy ``name`` built for ``env`` (a batched ``PolicyPredictor`` with ``reset``).

    ``name`` is a key of ``baselines.POLICIES`` or a ``"module:factory"`` string.

    Raises
    ------
    ImportError
        When the baselines package or its ``POLICIES`` table is missing.
    ValueError
        When ``name`` is not one of the baselines' policy names.
    """
    try:
        from baselines import POLICIES, make_policy
    except ImportError as error:
        raise ImportError(
            f"a residual agent needs the baselines package's POLICIES table for its base controller {name!r}"
        ) from error
    if name not in POLICIES and ":" in str(name):
        from sbw_gym.residual import make_base

        return make_base(name, env)
    if name not in POLICIES:
        raise ValueError(f"base must be one of the baselines policies {sorted(POLICIES)}, got {name!r}")
    return make_policy(name, env)


def design_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> object:
    """A one-row batched env of ``env_id`` (with ``env_kwargs``), whose nominal model a base controller is built on."""
    import gymnasium as gym

    return gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
