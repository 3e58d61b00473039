"""A residual policy: a bounded correction added to a base controller's command.

The base is any ``PolicyPredictor`` (for instance a baseline designed for the
env, ``"baselines.factories:lqr"``); the learned decision ``a`` in [-1, 1]
moves its command by at most ``scale`` (a fraction of the current limit)::

    command = clip(base(obs) + scale * a, -1, 1)

The single-env wrapper (:class:`sbw_gym.wrappers.ResidualAction`), the batched
policy adapter (:class:`sbw_gym.wrapped_policy.WrappedPolicy`) and the agents'
training env compose the two with :func:`residual_command`; the batched two
step the base through :class:`ResidualBase`, one per batch of episodes.
"""

from __future__ import annotations

import numpy as np

from sbw_gym.entry_points import load

__all__ = ["ResidualBase", "check_scale", "make_base", "residual_command"]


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
    """``clip(base_action + scale * clip(decision, -1, 1), -1, 1)``, in float64.

    ``base_action`` has shape (N,); ``decision`` (N,), or (N, K) for a horizon
    packet of K corrections, each added to the row's one base command.
    """
    correction = scale * np.clip(np.asarray(decision, dtype=np.float64), -1.0, 1.0)
    base = np.asarray(base_action, dtype=np.float64)
    if correction.ndim == 2:
        base = base.reshape(-1, 1)
    return np.clip(base + correction, -1.0, 1.0)


class ResidualBase:
    """A base controller stepped for a batch of ``num_envs`` episodes: its state and the rows that begin anew.

    Each control step is :meth:`command` (the base's ``predict``, then
    :func:`residual_command`); a hold of several steps is the env running the
    base's own law (:meth:`feedback_loop`). Either way the rows that began an
    episode since the base last acted are told so (its ``episode_start``).
    """

    def __init__(self, base: object, scale: float, num_envs: int) -> None:
        self.base = base
        self.scale = scale
        self.state = None
        self.fresh = np.ones(num_envs, dtype=bool)

    def start(self, mask: np.ndarray) -> None:
        """The rows of ``mask`` begin new episodes: the base's next step starts them afresh."""
        self.fresh |= mask

    def command(self, observation: np.ndarray, decision: np.ndarray) -> np.ndarray:
        """Every row's command, the base's on ``observation`` (N, obs_dim) moved by ``decision`` (N,).

        With ``decision`` of shape (N, K) (a horizon packet of corrections), every row's packet (N, K):
        the base's command of this step moved by each correction.
        """
        base, self.state = self.base.predict(
            observation, state=self.state, episode_start=self.fresh.copy(), deterministic=True
        )
        command = residual_command(np.asarray(base).reshape(-1), decision, self.scale)
        self.fresh[:] = False
        return command

    def feedback_loop(self) -> object | None:
        """The base's law for the env to run over a hold, or None where it hands none (step :meth:`command`)."""
        make_loop = getattr(self.base, "feedback_loop", None)
        loop = make_loop(len(self.fresh), self.fresh.copy()) if make_loop is not None else None
        if loop is not None:
            self.fresh[:] = False
        return loop
