"""The base controller a residual agent corrects: the paper's IMC (all-pole approximation).

The controller comes from the baselines package by its policy name, built
from the env's documented nominal model, so a residual agent scored on a
mismatched plant corrects the same IMC the leaderboard scores on its own.
"""

from __future__ import annotations

from typing import Any

from sbw_gym.residual import make_base

__all__ = ["DEFAULT_BASE", "base_controller", "design_env"]

DEFAULT_BASE = "imc-allpole"


def base_controller(env: object, name: str = DEFAULT_BASE) -> object:
    """The baselines policy ``name`` built for ``env`` (a batched ``PolicyPredictor`` with ``reset``).

    ``name`` is a key of ``baselines.POLICIES``, which gives its ``"module:factory"``,
    or such a string itself; :func:`sbw_gym.residual.make_base` builds it, as for
    the residual wrappers.

    Raises
    ------
    ImportError
        When the baselines package or its ``POLICIES`` table is missing.
    ValueError
        When ``name`` is neither one of the baselines' policy names nor a ``"module:factory"``.
    """
    try:
        from baselines import POLICIES
    except ImportError as error:
        raise ImportError(
            f"a residual agent needs the baselines package's POLICIES table for its base controller {name!r}"
        ) from error
    if name not in POLICIES and ":" not in str(name):
        raise ValueError(
            f"base must be one of the baselines policies {sorted(POLICIES)} or a 'module:factory', got {name!r}"
        )
    return make_base(POLICIES.get(name, name), env, "base")


def design_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> object:
    """A one-row batched env of ``env_id`` (with ``env_kwargs``), whose nominal model a base controller is built on."""
    import gymnasium as gym

    return gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", **(env_kwargs or {}))
