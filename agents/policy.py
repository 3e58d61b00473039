"""A trained agent as a ``PolicyPredictor``: what :func:`agents.load` returns.

It is :class:`sbw_gym.wrapped_policy.WrappedPolicy`, the wrappers the agent
was trained with (decision period, history features, residual base) done in a
batch on the env's raw observations, plus what SB3 adds: the saved observation
normalization (``VecNormalize``) and, for a recurrent network, its memory per
row, restarted with the episode.
"""

from __future__ import annotations

import numpy as np

from sbw_gym.features import HistoryFeatures
from sbw_gym.wrapped_policy import WrappedPolicy

__all__ = ["AgentPolicy", "normalized"]


def normalized(features: np.ndarray, normalize: tuple[np.ndarray, np.ndarray, float, float] | None) -> np.ndarray:
    """``features`` as VecNormalize hands them to the network: ``(x - mean) / sqrt(var + eps)``, clipped.

    ``normalize`` is ``(mean, var, clip, epsilon)`` of the saved statistics; None leaves ``features`` as they are.
    """
    if normalize is None:
        return features
    mean, var, clip, epsilon = normalize
    return np.clip((features - mean) / np.sqrt(var + epsilon), -clip, clip).astype(np.float32)


class AgentPolicy(WrappedPolicy):
    """A trained network with its features, normalization, decision period and base controller.

    Parameters
    ----------
    network
        An SB3 policy (``model.policy``): ``predict(features, deterministic=True)``.
    features
        The history features the network was trained on (they fix the decision period).
    normalize
        ``(mean, var, clip, epsilon)`` of VecNormalize's observation statistics, or None.
    env
        The env it acts in (a residual agent's base controller is designed for it).
    base
        The base controller of a residual agent (a ``PolicyPredictor``, a factory
        ``env -> policy`` or a ``"module:factory"``), or None for a plain agent.
    residual_scale
        Bound of the residual correction (fraction of the current limit).
    name
        The model's name, for messages.
    """

    def __init__(
        self,
        network: object,
        features: HistoryFeatures,
        normalize: tuple[np.ndarray, np.ndarray, float, float] | None = None,
        env: object | None = None,
        base: object | None = None,
        residual_scale: float = 0.2,
        name: str = "agent",
    ) -> None:
        super().__init__(
            network,
            env=env,
            decision_period=features.decision_period,
            history=features.history,
            residual=base,
            residual_scale=residual_scale,
            normalize=(lambda x: normalized(x, normalize)) if normalize is not None else None,
            name=name,
        )
        self.network = network
        self.statistics = normalize
        # A recurrent network (RecurrentPPO) carries its LSTM state per row, restarted with the episode.
        self._recurrent = hasattr(network, "lstm_hidden_state_shape")
        self._lstm: tuple[np.ndarray, np.ndarray] | None = None
        self._first = np.zeros(0, dtype=bool)

    def _started(self, num_envs: int) -> None:
        if self._recurrent:
            layers, _, hidden = self.network.lstm_hidden_state_shape
            shape = (layers, num_envs, hidden)
            self._lstm = (np.zeros(shape, np.float32), np.zeros(shape, np.float32))
            self._first = np.ones(num_envs, dtype=bool)

    def _network(self, features: np.ndarray, due: np.ndarray, starts: np.ndarray, deterministic: bool) -> np.ndarray:
        if not self._recurrent or self._lstm is None:
            return super()._network(features, due, starts, deterministic)
        self._first |= starts
        lstm = tuple(s[:, due] for s in self._lstm)
        decisions, lstm = self.network.predict(
            features, state=lstm, episode_start=self._first[due], deterministic=deterministic
        )
        for full, part in zip(self._lstm, lstm, strict=True):
            full[:, due] = part
        self._first[due] = False
        return np.asarray(decisions)
