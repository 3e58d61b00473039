"""A trained agent as a ``PolicyPredictor``: what :func:`agents.load` returns.

It is :class:`sbw_gym.wrapped_policy.WrappedPolicy`, the wrappers the agent
was trained with (decision period, history features, residual base) done in a
batch on the env's raw observations, plus what SB3 adds: the saved observation
normalization (``VecNormalize``) and, for a recurrent network, its memory per
row, restarted with the episode.

Deterministic decisions skip what SB3's ``policy.predict`` does on every call
for any caller (switching the modules to evaluation mode, building a
distribution object to take its mode): :func:`deterministic_actions` computes
the same numbers, bit for bit, with the network already in evaluation mode,
at about a third of the cost per call, and :func:`recurrent_actions` the same for a
recurrent network (``tests/agents/test_policy.py``).

Results that do not depend on the CPU: a float32 matrix product sums in an
order its library picks for the CPU's instruction set (torch's kernels for
AVX2 and AVX-512 differ), so the same float32 network gives actions that
differ in their last bits from one machine to another, and a closed loop of
5000 steps over stick-slip friction grows that into a different score (5e-5
relative, measured). An agent therefore acts through a float64 copy of its
network (:func:`float64_copy`): every product of float32 weights and inputs is
exact in float64, the sums' rounding errors (about 1e-16) stay far below
float32's resolution (6e-8), and the actions, rounded to float32 at the end,
are the same bits on every CPU but for a chance of about 1e-8 per action
(``research/cpu/README.md`` measures it).
"""

from __future__ import annotations

import numpy as np

from agents.smoothing import CorrectionFilter, FilterState
from agents.supervisor import HoldSupervisor, SupervisorState
from sbw_gym.features import LEADING, HistoryFeatures
from sbw_gym.plans import HorizonPlan
from sbw_gym.wrapped_policy import WrappedPolicy

__all__ = ["AgentPolicy", "deterministic_actions", "float64_copy", "normalized", "recurrent_actions"]


def float64_copy(network: object) -> object:
    """A copy of an SB3 network in float64, in evaluation mode: what an agent acts with (module docstring).

    SB3's preprocessing of a Box observation only casts it to float32; the
    copy's actors (SAC's, TD3's) skip it, so that their features stay float64.
    """
    import copy
    import types

    import torch
    from gymnasium import spaces
    from stable_baselines3.common.policies import ActorCriticPolicy, BaseModel

    if not isinstance(network.observation_space, spaces.Box):
        raise ValueError(f"a float64 copy needs a Box observation space, got {network.observation_space}")
    # A network that has run keeps its last action distribution, whose tensors (results of a forward pass) cannot
    # be deep-copied; it is set aside for the copy.
    dist = getattr(network, "action_dist", None)
    last = getattr(dist, "distribution", None)
    if last is not None:
        dist.distribution = None
    try:
        exact = copy.deepcopy(network).to(torch.float64)
    finally:
        if last is not None:
            dist.distribution = last
    exact.set_training_mode(False)
    for module in exact.modules():
        if isinstance(module, BaseModel) and not isinstance(module, ActorCriticPolicy):
            module.extract_features = types.MethodType(lambda self, obs, extractor: extractor(obs), module)
    return exact


def _extract(network: object, obs: object, extractor: object) -> object:
    """SB3's ``BaseModel.extract_features`` (preprocess, then ``extractor``), the preprocessing skipped in float64."""
    import torch
    from stable_baselines3.common.policies import BaseModel

    if _dtype(network) == torch.float64:
        return extractor(obs)
    return BaseModel.extract_features(network, obs, extractor)


def _dtype(network: object) -> object:
    return next(network.parameters()).dtype


def normalized(features: np.ndarray, normalize: tuple[np.ndarray, np.ndarray, float, float] | None) -> np.ndarray:
    """``features`` as VecNormalize hands them to the network: ``(x - mean) / sqrt(var + eps)``, clipped.

    ``normalize`` is ``(mean, var, clip, epsilon)`` of the saved statistics; None leaves ``features`` as they are.
    """
    if normalize is None:
        return features
    mean, var, clip, epsilon = normalize
    return np.clip((features - mean) / np.sqrt(var + epsilon), -clip, clip).astype(np.float32)


def deterministic_actions(network: object, features: np.ndarray) -> np.ndarray:
    """What ``network.predict(features, deterministic=True)[0]`` returns, for a network in evaluation mode.

    An actor-critic network with a Gaussian action distribution (PPO's) gives
    the mean of its action head, the distribution's mode; any other
    (SAC's squashed Gaussian, TD3's deterministic actor) its own ``_predict``.
    Then, as SB3 does, a squashing network's actions are mapped to the action
    space and any other's are clipped to it. A float64 network
    (:func:`float64_copy`) computes in float64 and rounds its actions to float32.
    """
    import torch
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    with torch.no_grad():
        obs = torch.as_tensor(features, dtype=_dtype(network), device=network.device)
        if isinstance(network, ActorCriticPolicy) and isinstance(network.action_dist, DiagGaussianDistribution):
            # ActorCriticPolicy.get_distribution's features and latent, then its action head (the mode).
            latent = network.mlp_extractor.forward_actor(_extract(network, obs, network.pi_features_extractor))
            actions = network.action_net(latent)
        else:
            actions = network._predict(obs, deterministic=True)
    actions = actions.to(torch.float32).cpu().numpy().reshape((-1, *network.action_space.shape))
    if network.squash_output:
        return network.unscale_action(actions)
    return np.clip(actions, network.action_space.low, network.action_space.high)


def recurrent_actions(
    network: object, features: np.ndarray, lstm: tuple[np.ndarray, np.ndarray], starts: np.ndarray
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """What a recurrent network's ``predict(features, lstm, starts, deterministic=True)`` returns.

    For sb3-contrib's ``RecurrentActorCriticPolicy`` in evaluation mode: the
    actions and the LSTM's next states, by the same steps as its ``predict``
    (the actor's features, the LSTM step with the states of the rows of
    ``starts`` zeroed, the actor's latent, the distribution's mode), without
    switching the modules' mode and building a distribution object on every call.
    A float64 network (:func:`float64_copy`) computes in float64 and rounds its
    actions and states to float32.
    """
    import torch
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy

    dtype = _dtype(network)
    with torch.no_grad():
        obs = torch.as_tensor(features, dtype=dtype, device=network.device)
        states = tuple(torch.tensor(s, dtype=dtype, device=network.device) for s in lstm)
        episode_starts = torch.tensor(starts, dtype=dtype, device=network.device)
        extracted = _extract(network, obs, network.pi_features_extractor)
        latent, states = network._process_sequence(extracted, states, episode_starts, network.lstm_actor)
        latent = network.mlp_extractor.forward_actor(latent)
        if isinstance(network.action_dist, DiagGaussianDistribution):
            actions = network.action_net(latent)
        else:
            actions = ActorCriticPolicy._get_action_dist_from_latent(network, latent).get_actions(deterministic=True)
        states = tuple(s.to(torch.float32).cpu().numpy() for s in states)
    actions = actions.to(torch.float32).cpu().numpy().reshape((-1, *network.action_space.shape))
    if network.squash_output:
        return network.unscale_action(actions), states
    return np.clip(actions, network.action_space.low, network.action_space.high), states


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
    plan
        For an agent that sends horizon packets, how its decision becomes them (see
        :class:`~sbw_gym.wrapped_policy.WrappedPolicy`); None for one command per step.
    supervisor
        For a residual agent, when to freeze its correction on a held reference
        (:class:`agents.supervisor.HoldSupervisor`); None never freezes it.
    correction_filter
        For a residual agent, the low-pass its decisions pass after the supervisor
        (:class:`agents.smoothing.CorrectionFilter`); None passes them as decided.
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
        plan: HorizonPlan | None = None,
        supervisor: HoldSupervisor | None = None,
        correction_filter: CorrectionFilter | None = None,
    ) -> None:
        for argument, value, kind in (
            ("supervisor", supervisor, HoldSupervisor),
            ("correction_filter", correction_filter, CorrectionFilter),
        ):
            if value is None:
                continue
            if not isinstance(value, kind):
                raise ValueError(f"{argument} must be a {kind.__name__} or None, got {value!r}")
            if base is None or plan is not None:
                raise ValueError(
                    f"{argument}: {name!r} must be a residual agent that sends one command per step to have one "
                    "(a base controller, no plan)"
                )
        super().__init__(
            network,
            env=env,
            decision_period=features.decision_period,
            history=features.history,
            residual=base,
            residual_scale=residual_scale,
            normalize=(lambda x: normalized(x, normalize)) if normalize is not None else None,
            name=name,
            plan=plan,
            network=features.network,
            past=features.past,
        )
        self.network = network
        self.statistics = normalize
        from stable_baselines3.common.policies import BasePolicy

        # An SB3 network acts deterministically through deterministic_actions on its float64 copy, in
        # evaluation mode set once here (SB3's predict sets it on every call); any other network (a stand-in)
        # through its predict.
        self._sb3 = isinstance(network, BasePolicy)
        if self._sb3:
            network.set_training_mode(False)
            self._exact = float64_copy(network)
        # A recurrent network (RecurrentPPO) carries its LSTM state per row, restarted with the episode.
        self._recurrent = hasattr(network, "lstm_hidden_state_shape")
        self._lstm: tuple[np.ndarray, np.ndarray] | None = None
        self._first = np.zeros(0, dtype=bool)
        self.supervisor = supervisor
        self.supervision: SupervisorState | None = None
        self.correction_filter = correction_filter
        self.smoothing: FilterState | None = None

    def _started(self, num_envs: int) -> None:
        decision_time = self.features.decision_period * self.features.control_period
        if self.supervisor is not None:
            self.supervision = self.supervisor.state(num_envs, decision_time)
        if self.correction_filter is not None:
            self.smoothing = self.correction_filter.state(num_envs, decision_time)
        if self._recurrent:
            layers, _, hidden = self.network.lstm_hidden_state_shape
            shape = (layers, num_envs, hidden)
            self._lstm = (np.zeros(shape, np.float32), np.zeros(shape, np.float32))
            self._first = np.ones(num_envs, dtype=bool)

    def _decide(self, raw: np.ndarray, due: np.ndarray, starts: np.ndarray, deterministic: bool) -> None:
        super()._decide(raw, due, starts, deterministic)
        if self.supervision is not None:
            self.supervision.start(starts)
            self.supervision.supervise(raw[:, LEADING[0]].astype(np.float64), due, self._state.held)
        if self.smoothing is not None:
            self.smoothing.start(starts)
            self.smoothing.smooth(due, self._state.held)

    def _network(self, features: np.ndarray, due: np.ndarray, starts: np.ndarray, deterministic: bool) -> np.ndarray:
        if not self._recurrent:
            if deterministic and self._sb3:
                return deterministic_actions(self._exact, features)
            return super()._network(features, due, starts, deterministic)
        if self._lstm is None:
            return super()._network(features, due, starts, deterministic)
        self._first |= starts
        lstm = tuple(s[:, due] for s in self._lstm)
        if deterministic and self._sb3:
            decisions, lstm = recurrent_actions(self._exact, features, lstm, self._first[due])
        else:
            decisions, lstm = self.network.predict(
                features, state=lstm, episode_start=self._first[due], deterministic=deterministic
            )
        for full, part in zip(self._lstm, lstm, strict=True):
            full[:, due] = part
        self._first[due] = False
        return np.asarray(decisions)
