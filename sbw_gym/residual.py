"""A residual policy: a bounded correction added to a base controller's command.

The base is any ``PolicyPredictor`` (for instance a baseline designed for the
env, ``"baselines.factories:lqr"``); the learned decision ``a`` in [-1, 1]
moves its command by at most ``scale`` (a fraction of the current limit)::

    command = clip(base(obs) + scale * a, -1, 1)

The single-env wrapper (:class:`sbw_gym.wrappers.ResidualAction`), the batched
policy adapter (:class:`sbw_gym.wrapped_policy.WrappedPolicy`) and the agents'
training env compose the two with :func:`residual_command`.
"""

from __future__ import annotations

import numpy as np

from sbw_gym.entry_points import load

__all__ = ["check_scale", "make_base", "residual_command"]


def check_scale(value: object) -> float:
    """``value`` as a correction bound, or a ``ValueError`` unless it is a number in (0, 1]."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"residual_scale must be a number in (0, 1], got {value!r}")
    if not 0 < float(value) <= 1:
        raise ValueError(f"residual_scale must be a number in (0, 1], got {value!r}")
    return float(value)


def make_base(base: object, env: object | None, argument: str = "residual") -> object:
    """The base controller ``base`` names, built for ``env``.

    ``base`` is a ``PolicyPredictor`` (used as it is), a factory ``env -> PolicyPredictor``,
    or a ``"module:factory"`` string naming one (``"baselines.factories:lqr"``).
    ``argument`` is the name the error messages give ``base``.
    """
    if isinstance(base, str):
        base = load(base, argument)
    if hasattr(base, "predict"):
        return base
    if not callable(base):
        raise ValueError(
            f"{argument} must be a PolicyPredictor, a factory env -> policy or a 'module:factory', got {base!r}"
        )
    if env is None:
        raise ValueError(f"{argument}: a factory base controller needs the env it is designed for (pass env=...)")
    built = base(env)
    if not hasattr(built, "predict"):
        raise ValueError(f"{argument}: the factory {base!r} returned {built!r}, which has no predict()")
    return built


def residual_command(base_action: np.ndarray, decision: np.ndarray, scale: float) -> np.ndarray:
    """``clip(base_action + scale * clip(decision, -1, 1), -1, 1)``, in float64 (both of shape (N,))."""
    correction = scale * np.clip(np.asarray(decision, dtype=np.float64), -1.0, 1.0)
    return np.clip(np.asarray(base_action, dtype=np.float64) + correction, -1.0, 1.0)
