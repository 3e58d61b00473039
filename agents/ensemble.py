"""Several trained networks acting as one: the mean of their decisions.

Independently trained seeds of one configuration differ from one another by
more than any setting tried on them changed (``agents/experiments/README.md``),
and not in the same episodes; averaging the decisions of such seeds is the
plain way to spend that spread (a policy ensemble, as in bagging). Every
member sees the same features, each normalized with its own saved statistics,
and the ensemble's decision, the mean of the members' deterministic
decisions, stays in [-1, 1]. Used as the ``network`` of an
:class:`agents.policy.AgentPolicy`, the members share one feature record and
one base controller, so each member's features describe the commands that were
really sent, the ensemble's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.policy import normalized

__all__ = ["NetworkEnsemble"]


class NetworkEnsemble:
    """Feed-forward SB3 policies with their observation statistics, predicting the mean decision.

    Parameters
    ----------
    members
        ``(network, normalize)`` pairs: an SB3 policy (``predict(features,
        deterministic=True)``) and its VecNormalize statistics ``(mean, var,
        clip, epsilon)``, or None for a member trained without them.
    """

    def __init__(self, members: Sequence[tuple[object, tuple | None]]) -> None:
        members = list(members)
        if not members:
            raise ValueError("members must hold at least one (network, normalize) pair, got none")
        for network, _ in members:
            if hasattr(network, "lstm_hidden_state_shape"):
                raise ValueError("members must be feed-forward networks; a recurrent one carries state of its own")
        self.members = members

    def __len__(self) -> int:
        return len(self.members)

    def predict(self, features: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """The mean of the members' deterministic decisions for ``features`` (N, size), shape (N, 1)."""
        decisions = [
            np.asarray(network.predict(normalized(features, normalize), deterministic=True)[0], np.float64).reshape(-1)
            for network, normalize in self.members
        ]
        return np.mean(decisions, axis=0).reshape(-1, 1), None
