"""N steer-by-wire plants stepped as arrays: the batched environment.

Reached with ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``.
It takes the single env's keyword arguments (:class:`sbw_gym.env.SteerByWireEnv`)
and steps the same compiled kernel (:mod:`sbw_gym.simulator`), so sub-env i
seeded with ``seed + i`` follows exactly the trajectory of a single env seeded
with ``seed + i``.

Autoreset follows Gymnasium 1.x's default, next-step mode: the step after a
sub-env terminates or truncates resets it, ignores its action and returns its
first observation with reward 0. Per-step ``infos`` hold arrays ``delay``,
``reference``, ``angle`` and ``current`` (each with its ``_``-prefixed mask);
sub-envs that end a step carry ``infos["episode_metrics"]`` (a dict of
arrays, masked by ``infos["_episode_metrics"]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from sbw_gym.config import EnvConfig
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.nominal import NominalModel
from sbw_gym.simulator import BASE_DELAY, Simulator

__all__ = ["SteerByWireVectorEnv"]


class SteerByWireVectorEnv(VectorEnv):
    """``num_envs`` independent steer-by-wire plants in one batch (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None, **kwargs: Any
    ) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError("the vector env does not render; render a single SteerByWireEnv instead")
        self.config = EnvConfig.from_kwargs(**kwargs)
        if max_episode_steps is not None and (not isinstance(max_episode_steps, int) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}")
        # The registered time limit, as gym.make's TimeLimit applies it to a single env.
        self.episode_steps = min(self.config.episode_steps, max_episode_steps or self.config.episode_steps)
        self.num_envs = num_envs
        self.render_mode = None
        self._sim = Simulator(self.config, num_envs)
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.single_observation_space = spaces.Box(*self.config.observation_bounds(), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (num_envs, 1), np.float32)
        low, high = self.config.observation_bounds()
        self.observation_space = spaces.Box(np.tile(low, (num_envs, 1)), np.tile(high, (num_envs, 1)), dtype=np.float32)
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._actions = np.zeros(num_envs)
        self._all = np.ones(num_envs, dtype=bool)

    @property
    def nominal_model(self) -> NominalModel:
        """The documented nominal model, for controller design."""
        return self.config.nominal_model()

    @property
    def base_delays(self) -> np.ndarray:
        """Each sub-env's base delay this episode (s, a view)."""
        return self._sim.x[:, BASE_DELAY]

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict | None = None
    ) -> tuple[np.ndarray, dict]:
        """Reset every sub-env; ``seed`` may be one int (sub-env i gets seed + i) or one per sub-env."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}")
        if self._rngs is None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            for i, s in enumerate(seeds):
                if s is not None:
                    self._rngs[i] = seeding.np_random(s)[0]
        for i in range(self.num_envs):
            self._sim.reset_row(i, self._rngs[i], options)
        self._autoreset[:] = False
        return self._sim.obs.copy(), self._infos()

    def step(self, actions: object) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-env; ``actions`` has shape (num_envs, 1) or (num_envs,)."""
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        actions = self._validated(actions)
        sim = self._sim
        restarting = self._autoreset.copy()
        np.copyto(self._actions, actions)
        sim.step(self._actions)
        rewards = sim.rewards.copy()
        terminated = np.abs(sim.angle) > self.config.max_angle
        truncated = sim.steps >= self.episode_steps
        if restarting.any():
            for i in np.flatnonzero(restarting):
                sim.reset_row(int(i), self._rngs[i])
            rewards[restarting] = 0.0
            terminated[restarting] = False
            truncated[restarting] = False
        done = terminated | truncated
        infos = self._infos()
        if done.any():
            infos["episode_metrics"] = self._metrics(done)
            infos["_episode_metrics"] = done
        self._autoreset = done
        return sim.obs.copy(), rewards, terminated, truncated, infos

    def _validated(self, actions: object) -> np.ndarray:
        array = np.asarray(actions, dtype=float)
        if array.shape not in ((self.num_envs, 1), (self.num_envs,)):
            raise ValueError(f"actions must have shape ({self.num_envs}, 1) or ({self.num_envs},), got {array.shape}")
        array = array.reshape(self.num_envs)
        bad = ~np.isfinite(array)
        if bad.any():
            raise ValueError(
                f"actions must be finite numbers in [-1, 1]; sub-env(s) {np.flatnonzero(bad).tolist()} got "
                f"{array[bad].tolist()}"
            )
        return array

    def _infos(self) -> dict:
        sim = self._sim
        infos = {
            "delay": sim.command_delay(),
            "reference": sim.reference_now(),
            "angle": sim.angle.copy(),
            "current": sim.applied_current.copy(),
        }
        for key in list(infos):
            infos["_" + key] = self._all
        return infos

    def _metrics(self, done: np.ndarray) -> dict[str, np.ndarray]:
        columns = {name: np.zeros(self.num_envs) for name in EpisodeMetrics._fields}
        columns["steps"] = np.zeros(self.num_envs, dtype=np.int64)
        for i in np.flatnonzero(done):
            for name, value in self._sim.metrics(int(i))._asdict().items():
                columns[name][i] = value
        return columns
