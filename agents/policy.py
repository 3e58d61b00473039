"""A trained agent as a ``PolicyPredictor``: what :func:`agents.load` returns.

It takes a batch of the env's raw observations at every control period (1 ms)
and returns the commands, doing internally everything the agent was trained
with: its observation features, the saved observation normalization, the
action repeat (a clock per episode, restarted by ``episode_start``) and, for a
residual agent, the base controller it corrects.
"""

from __future__ import annotations

import numpy as np

from agents.agent_state import AgentState
from agents.observation import ObservationDesign

__all__ = ["AgentPolicy", "normalized"]


def normalized(features: np.ndarray, normalize: tuple[np.ndarray, np.ndarray, float, float] | None) -> np.ndarray:
    """``features`` as VecNormalize hands them to the network: ``(x - mean) / sqrt(var + eps)``, clipped.

    ``normalize`` is ``(mean, var, clip, epsilon)`` of the saved statistics; None leaves ``features`` as they are.
    """
    if normalize is None:
        return features
    mean, var, clip, epsilon = normalize
    return np.clip((features - mean) / np.sqrt(var + epsilon), -clip, clip).astype(np.float32)


class AgentPolicy:
    """A trained network with its features, normalization, action repeat and base controller.

    Parameters
    ----------
    network
        An SB3 policy (``model.policy``): ``predict(features, deterministic=True)``,
        or several with their own statistics (:class:`agents.ensemble.NetworkEnsemble`).
    design
        The observation design the network was trained with.
    normalize
        ``(mean, var, clip, epsilon)`` of VecNormalize's observation statistics, or None.
    base_factory
        Builds the base controller of a residual agent for a batch size (called
        once per batch size), or None for a plain agent.
    residual_scale
        Bound of the residual correction (fraction of the current limit).
    name
        The model's name, for messages.
    """

    def __init__(
        self,
        network: object,
        design: ObservationDesign,
        normalize: tuple[np.ndarray, np.ndarray, float, float] | None = None,
        base_factory: object | None = None,
        residual_scale: float = 0.0,
        name: str = "agent",
    ) -> None:
        self.network = network
        self.design = design
        self.normalize = normalize
        self.base_factory = base_factory
        self.residual_scale = residual_scale
        self.name = name
        self._state: AgentState | None = None
        # A recurrent network (RecurrentPPO) carries its LSTM state per row, restarted with the episode.
        self._recurrent = hasattr(network, "lstm_hidden_state_shape")
        self._lstm: tuple[np.ndarray, np.ndarray] | None = None
        self._first = np.zeros(0, dtype=bool)

    def __repr__(self) -> str:
        kind = "residual" if self.base_factory is not None else "plain"
        design = self.design
        return f"AgentPolicy({self.name!r}, {kind}, design={design.name!r}, every {design.action_repeat} steps)"

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """Commands for a batch (N, obs_dim) or a single observation (obs_dim,).

        The agent's own state (clock, command record, held decision) lives in
        this object and is restarted for the rows where ``episode_start`` is
        True; on the first call, or when the batch size changes, every row starts.
        """
        raw = np.asarray(observation, dtype=np.float64)
        single = raw.ndim == 1
        if single:
            raw = raw[None, :]
        if raw.ndim != 2:
            raise ValueError(f"observation must have shape (obs_dim,) or (N, obs_dim), got {np.shape(observation)}")
        n = raw.shape[0]
        starts = np.zeros(n, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(n)
        if self._state is None or self._state.num_envs != n:
            base = self.base_factory(n) if self.base_factory is not None else None
            self._state = AgentState(self.design, n, base=base, residual_scale=self.residual_scale)
            starts = np.ones(n, dtype=bool)
            if self._recurrent:
                layers, _, hidden = self.network.lstm_hidden_state_shape
                self._lstm = (np.zeros((layers, n, hidden), np.float32), np.zeros((layers, n, hidden), np.float32))
                self._first = np.ones(n, dtype=bool)
        agent = self._state
        agent.start(raw, starts)
        due = agent.due()
        if due.any():
            features = normalized(agent.features(raw)[due], self.normalize)
            if self._recurrent and self._lstm is not None:
                self._first |= starts
                lstm = tuple(s[:, due] for s in self._lstm)
                decisions, lstm = self.network.predict(
                    features, state=lstm, episode_start=self._first[due], deterministic=deterministic
                )
                for full, part in zip(self._lstm, lstm, strict=True):
                    full[:, due] = part
                self._first[due] = False
            else:
                decisions, _ = self.network.predict(features, deterministic=deterministic)
            agent.decide(raw, due, np.asarray(decisions).reshape(-1))
        actions = agent.command(raw)
        return (actions[0] if single else actions), None
