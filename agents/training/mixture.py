"""Several training envs as one SB3 ``VecEnv``: :class:`MixtureVecEnv`, and the YAML's ``env_mixture``.

An agent meant for every condition of the leaderboard meets conditions that
no one env id draws: the bench's sensor (a 35 ms low-pass and noise), the
network's links, the randomized plant. A mixture trains one network on rows
of several batched envs at once, each made from its own id and arguments,
each with its own residual base designed on its own nominal model (as the
leaderboard builds an agent's base on each scenario's env). The rows are
the components' rows in order: with ``--seed S``, row ``j`` of the mixture
starts from env seed ``TRAINING_SEEDS + 1000 S + j``, as in a single env.

In a hyperparameter YAML (``sbw-train``'s own key: rl-baselines3-zoo has no
mixtures, so such an entry lives in its own file)::

    env_mixture:
      - {env: sbw_gym/SteerByWireRandomAll-v1, n_envs: 8}
      - {env: sbw_gym/SteerByWireBenchRandom-v1, n_envs: 4}
      - {env: sbw_gym/SteerByWireNetwork-v1, n_envs: 4, env_kwargs: {}}

The entry's ``n_envs`` must then be the components' sum (or be left out);
:func:`agents.training.hyperparams.load_hyperparams` checks the list
(:class:`~agents.training.hyperparams.Component`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

__all__ = ["MixtureVecEnv"]


class MixtureVecEnv(VecEnv):
    """The rows of several SB3 ``VecEnv`` s (same observation and action spaces) side by side.

    Parameters
    ----------
    parts
        The component envs, e.g. :class:`~agents.training.vec_env.SB3VecEnv` s; their rows in order.
    """

    def __init__(self, parts: Sequence[VecEnv]) -> None:
        if not parts:
            raise ValueError("parts must hold at least one VecEnv")
        first = parts[0]
        for i, part in enumerate(parts[1:], start=1):
            if part.observation_space != first.observation_space or part.action_space != first.action_space:
                raise ValueError(
                    f"parts[{i}] has spaces {part.observation_space}, {part.action_space}; parts[0] has "
                    f"{first.observation_space}, {first.action_space}: a mixture's envs must share them"
                )
        self.parts = list(parts)
        self._bounds = np.cumsum([0] + [part.num_envs for part in parts])
        super().__init__(int(self._bounds[-1]), first.observation_space, first.action_space)

    def _rows(self) -> list[slice]:
        return [slice(a, b) for a, b in zip(self._bounds[:-1], self._bounds[1:], strict=True)]

    def reset(self) -> np.ndarray:
        return np.concatenate([part.reset() for part in self.parts])

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        for part, rows in zip(self.parts, self._rows(), strict=True):
            part.step_async(actions[rows])

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        out = [part.step_wait() for part in self.parts]
        infos = [info for _, _, _, part_infos in out for info in part_infos]
        return (
            np.concatenate([o[0] for o in out]),
            np.concatenate([o[1] for o in out]),
            np.concatenate([o[2] for o in out]),
            infos,
        )

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        if seed is None:
            seed = int(np.random.default_rng().integers(2**31 - 1))
        return [s for part, start in zip(self.parts, self._bounds, strict=False) for s in part.seed(seed + int(start))]

    def close(self) -> None:
        for part in self.parts:
            part.close()

    def _parts_of(self, indices: Any) -> list[tuple[VecEnv, int]]:
        """(part, row within it) of each row of ``indices``."""
        located = []
        for i in self._get_indices(indices):
            k = int(np.searchsorted(self._bounds, i, side="right")) - 1
            located.append((self.parts[k], i - int(self._bounds[k])))
        return located

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [part.get_attr(attr_name, [row])[0] for part, row in self._parts_of(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for part, row in self._parts_of(indices):
            part.set_attr(attr_name, value, [row])

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
        return [
            part.env_method(method_name, *method_args, indices=[row], **method_kwargs)[0]
            for part, row in self._parts_of(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None) -> list[bool]:
        return [part.env_is_wrapped(wrapper_class, [row])[0] for part, row in self._parts_of(indices)]
