"""An ensemble agent: the mean of several networks' decisions, each network on its own normalization.

A model folder whose metadata's ``agent`` block names ``members``::

    "agent": {..., "members": ["s0", "s1"], "normalize_obs": false}

acts with the mean of its members' decisions. Each member is a subfolder that is
itself a model folder (``metadata.json``, ``model.zip``, ``vecnormalize.pkl``),
a network trained apart (another seed, its own normalization statistics) on
the ensemble's algorithm and observation design. What the ensemble's own
``agent`` block sets (the base controller, the correction's bound, the hold
supervisor, the correction filter) acts on the mean, as on one network's
decision. ``agent.plants`` (:mod:`agents.plants`) may name a subfolder that is an
ensemble too. ``research/agents_v3/README.md`` ("Two lineages averaged")
measures why: over the 15 pairs of six seeds of one PPO recipe and the seven
leaderboard groups, a pair's error is below its two members' mean in 99 of the
105 cases, and three pairs meet every target where three seeds rarely do.

Results that do not depend on the CPU: each member acts through its float64
copy (:func:`agents.policy.float64_copy`) and rounds its decisions to float32,
the same bits on every CPU; their mean is taken in float64 in the members'
order and rounded to float32, an exact computation of those bits.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.policy import deterministic_actions, float64_copy, normalized

__all__ = ["DecisionMean", "check_members"]


def check_members(members: object, source: str) -> list[str]:
    """``agent.members`` of the metadata at ``source``, checked: two or more distinct plain subfolder names."""
    if not isinstance(members, list) or len(members) < 2:
        raise ValueError(f"{source}: agent.members must list two or more member subfolders, got {members!r}")
    for folder in members:
        if not isinstance(folder, str) or not folder or folder in (".", "..") or "/" in folder or "\\" in folder:
            raise ValueError(f"{source}: agent.members must be subfolder names, got {folder!r}")
    if len(set(members)) != len(members):
        raise ValueError(f"{source}: agent.members must name each subfolder once, got {members!r}")
    return list(members)


class DecisionMean:
    """Networks that decide together: ``predict`` gives the mean of their deterministic decisions.

    Parameters
    ----------
    members
        ``(network, normalize)`` pairs: an SB3 feed-forward policy (``model.policy``)
        and its ``(mean, var, clip, epsilon)`` observation statistics, or None.
        Every network takes the same features and gives decisions of one shape.
    name
        The ensemble's name, for messages.
    """

    def __init__(self, members: Sequence[tuple[object, tuple | None]], name: str = "ensemble") -> None:
        from stable_baselines3.common.policies import BasePolicy

        if len(members) < 2:
            raise ValueError(f"members: {name!r} needs two or more networks, got {len(members)}")
        shapes = set()
        for network, _ in members:
            if not isinstance(network, BasePolicy) or hasattr(network, "lstm_hidden_state_shape"):
                raise ValueError(f"members: {name!r} averages SB3 feed-forward policies, got {type(network).__name__}")
            shapes.add((network.observation_space.shape, network.action_space.shape))
        if len(shapes) != 1:
            raise ValueError(f"members: {name!r}'s networks must take and give the same shapes, got {sorted(shapes)}")
        self.name = name
        self.networks = [network for network, _ in members]
        self._members = [(float64_copy(network), statistics) for network, statistics in members]

    def predict(
        self, features: np.ndarray, state: object = None, episode_start: object = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        """The members' mean decision for raw ``features`` (N, F): each member normalizes them its own way."""
        if not deterministic:
            raise ValueError(
                f"deterministic: {self.name!r} is an ensemble, whose decision is its members' mean; it decides "
                "deterministically only, got deterministic=False"
            )
        decisions = [deterministic_actions(exact, normalized(features, stats)) for exact, stats in self._members]
        return np.mean(np.stack(decisions).astype(np.float64), axis=0).astype(np.float32), None
