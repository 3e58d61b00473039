"""N steer-by-wire plants stepped as arrays: the batched environment.

Reached with ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``.
It takes the single env's keyword arguments (:class:`sbw_gym.env.SteerByWireEnv`),
validated by the same code (a misspelt one raises
:class:`sbw_gym.config.UnknownArgumentError` with the closest accepted name),
and steps the same compiled kernel (:mod:`sbw_gym.kernels`), so sub-env i
seeded with ``seed + i`` follows exactly the trajectory of a single env seeded
with ``seed + i``.

Autoreset follows Gymnasium 1.x's default, next-step mode: the step after a
sub-env terminates or truncates resets it, ignores its action and returns its
first observation with reward 0. Per-step ``infos`` hold arrays ``delay``,
``reference``, ``angle`` and ``current`` (each with its ``_``-prefixed mask);
sub-envs that end a step carry ``infos["episode_metrics"]`` (a dict of
arrays, masked by ``infos["_episode_metrics"]``).

Beyond Gymnasium's interface, :meth:`SteerByWireVectorEnv.step_held` holds
the actions for several steps in one compiled call (action repeat), also
added to a linear base controller's commands (:mod:`sbw_gym.feedback`), and
:attr:`~SteerByWireVectorEnv.base_delays` and
:attr:`~SteerByWireVectorEnv.plant_params` tell each sub-env's draws.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from sbw_gym.config import EnvConfig, check_argument_names
from sbw_gym.feedback import CompiledLoop, FeedbackLoop
from sbw_gym.metrics import EpisodeMetrics
from sbw_gym.nominal import NominalModel
from sbw_gym.simulator import Simulator
from sbw_gym.state import AGE, APPLIED, BASE_DELAY, COMMAND_DELAY, DELTA, OUTCOME, REFERENCE, REWARD

# The action dtypes taken in by the compiled copy; others are converted by numpy first.
_TAKEN = (np.dtype(np.float32), np.dtype(np.float64))

__all__ = ["SteerByWireVectorEnv"]


class SteerByWireVectorEnv(VectorEnv):
    """``num_envs`` independent steer-by-wire plants in one batch (see the module docstring)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None, **kwargs: Any
    ) -> None:
        if not isinstance(num_envs, numbers.Integral) or isinstance(num_envs, (bool, np.bool_)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        num_envs = int(num_envs)
        if render_mode is not None:
            raise ValueError("the vector env does not render; render a single SteerByWireEnv instead")
        check_argument_names(kwargs, also=("num_envs", "max_episode_steps", "render_mode"))
        self.config = EnvConfig.from_kwargs(**kwargs)
        if max_episode_steps is not None:
            if (
                not isinstance(max_episode_steps, numbers.Integral)
                or isinstance(max_episode_steps, (bool, np.bool_))
                or max_episode_steps < 1
            ):
                raise ValueError(f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}")
            max_episode_steps = int(max_episode_steps)
        # The registered time limit, as gym.make's TimeLimit applies it to a single env.
        self.episode_steps = min(self.config.episode_steps, max_episode_steps or self.config.episode_steps)
        self.num_envs = num_envs
        self.render_mode = None
        self._sim = Simulator(self.config, num_envs)
        self.horizon = self.config.network.horizon
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.horizon,), np.float32)
        self.single_observation_space = spaces.Box(*self.config.observation_bounds(), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (num_envs, self.horizon), np.float32)
        low, high = self.config.observation_bounds()
        self.observation_space = spaces.Box(np.tile(low, (num_envs, 1)), np.tile(high, (num_envs, 1)), dtype=np.float32)
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(num_envs, dtype=bool)
        self._all = np.ones(num_envs, dtype=bool)
        self._none = np.zeros(num_envs, dtype=bool)  # never written: the autoreset mask of a step no sub-env ended

    @property
    def nominal_model(self) -> NominalModel:
        """The documented nominal model, for controller design."""
        return self.config.nominal_model()

    @property
    def base_delays(self) -> np.ndarray:
        """Each sub-env's base delay this episode (s, a view)."""
        return self._sim.x[:, BASE_DELAY]

    @property
    def plant_params(self) -> list:
        """Each sub-env's plant this episode (``SteerByWireParams``; drawn per episode with ``randomize_params``)."""
        return list(self._sim.row_params)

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
        sim = self._sim
        sim.renew_observations()
        for i in range(self.num_envs):
            sim.reset_row(i, self._rngs[i], options)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        return sim.obs, self._infos(sim.outcomes())

    def step(self, actions: object) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-env; ``actions`` has shape (num_envs, 1) or (num_envs,)."""
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        sim = self._sim
        self._write_actions(actions)
        restarting = self._autoreset
        # The kernel writes the observations into a fresh array, which is
        # returned as is: no copy, and nothing handed out is written again.
        sim.renew_observations()
        sim.step(sim.actions)
        if restarting.any():
            # Sub-envs that ended last step start over: their step above is
            # discarded, and they report reward 0, not done, and the reset's info.
            for i in np.flatnonzero(restarting):
                sim.reset_row(int(i), self._rngs[i])
        outcomes, terminated, truncated, infos = self._conclude()
        return sim.obs, outcomes[REWARD], terminated, truncated, infos

    def step_held(
        self,
        actions: object,
        repeats: int,
        feedback: FeedbackLoop | CompiledLoop | None = None,
        sent: np.ndarray | None = None,
        trace: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict, int]:
        """Hold ``actions`` for up to ``repeats`` steps in one compiled call (action repeat, frame skip).

        The same as calling :meth:`step` with ``actions`` ``repeats`` times,
        stopping at the first step in which a sub-env ends, at a fraction of
        the per-step cost. Returns that last step's observations, terminated,
        truncated and infos, each sub-env's rewards summed over the steps, and
        the number of steps taken.

        With ``feedback`` (a :class:`~sbw_gym.feedback.FeedbackLoop` or a
        :class:`~sbw_gym.feedback.CompiledLoop`: a controller, or the base of a
        residual policy), each step's action is instead the loop's command
        (as a fraction of its limit) plus ``actions``, clipped to [-1, 1]: the
        same as stepping with the controller's own ``predict`` at every step.
        The loop's state moves on in place, and the actions taken go to
        ``sent[:steps]`` (float64, shape (repeats, num_envs)). No sub-env may
        be waiting for its autoreset (step once after an episode ends).

        With ``trace`` (float64, C-contiguous, shape (repeats, 6, num_envs)),
        each step's outcome goes to ``trace[:steps]``: the rows
        :data:`~sbw_gym.state.OUTCOME_FIELDS` (the angle, the applied current,
        the command delay and the reference as in that step's infos, then its
        reward and the steps elapsed), a recording at the hold's speed.
        """
        if not isinstance(repeats, (int, np.integer)) or isinstance(repeats, bool) or repeats < 1:
            raise ValueError(f"repeats must be an integer >= 1, got {repeats!r}")
        if self._rngs is None:
            raise RuntimeError("call reset() before step_held()")
        if trace is not None:
            shape = (int(repeats), OUTCOME, self.num_envs)
            if not isinstance(trace, np.ndarray) or trace.dtype != np.float64 or trace.shape != shape:
                got = f"{trace.dtype} of shape {trace.shape}" if isinstance(trace, np.ndarray) else type(trace).__name__
                raise ValueError(f"trace must be a float64 array of shape {shape}, got {got}")
            if not trace.flags.c_contiguous:
                raise ValueError("trace must be C-contiguous")
        if feedback is not None:
            if self.horizon > 1:
                raise ValueError(
                    f"feedback holds send one command per packet; this env sends horizon packets of {self.horizon}: "
                    "step it with the policy's own actions"
                )
            return self._step_feedback(actions, int(repeats), feedback, sent, trace)
        return self._step_plain(actions, int(repeats), trace)

    def _step_plain(
        self, actions: object, repeats: int, trace: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict, int]:
        sim = self._sim
        steps = 0
        rewards = np.zeros(self.num_envs)
        if self._autoreset.any():
            # The first step as usual: it restarts the sub-envs that ended last step.
            obs, first, terminated, truncated, infos = self.step(actions)
            if trace is not None:
                trace[0] = sim.outcome
            if repeats == 1 or (terminated | truncated).any():
                return obs, first, terminated, truncated, infos, 1
            rewards += first
            steps = 1
        else:
            self._write_actions(actions)
        sim.renew_observations()
        rest = None if trace is None else trace[steps:]
        steps += sim.step_held(repeats - steps, self.config.max_angle, self.episode_steps, rewards, rest)
        _, terminated, truncated, infos = self._conclude()
        return sim.obs, rewards, terminated, truncated, infos, steps

    def _step_feedback(
        self,
        actions: object,
        repeats: int,
        loop: FeedbackLoop | CompiledLoop,
        sent: np.ndarray | None,
        trace: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict, int]:
        if self._autoreset.any():
            raise RuntimeError(
                f"sub-env(s) {np.flatnonzero(self._autoreset).tolist()} wait for their autoreset: "
                "step() once before a hold with feedback"
            )
        n = self.num_envs
        if not isinstance(loop, (FeedbackLoop, CompiledLoop)):
            raise ValueError(f"feedback must be a FeedbackLoop or a CompiledLoop, got {type(loop).__name__}")
        if isinstance(loop, FeedbackLoop) and loop.z.shape[0] != n:
            raise ValueError(f"feedback must hold {n} rows (one per sub-env), got {loop.z.shape[0]}")
        if sent is None or sent.dtype != np.float64 or not sent.flags.c_contiguous or sent.shape != (repeats, n):
            raise ValueError(f"sent must be a C-contiguous float64 array of shape ({repeats}, {n})")
        sim = self._sim
        self._write_actions(actions)
        offsets = sim.actions.copy()
        rewards = np.zeros(n)
        # The law reads each step's observation, the first one the last step's: carried into the fresh array.
        current = sim.obs
        sim.renew_observations()
        sim.obs[...] = current
        step = sim.step_feedback if isinstance(loop, FeedbackLoop) else sim.step_compiled
        steps = step(repeats, self.config.max_angle, self.episode_steps, rewards, offsets, loop, sent, trace)
        _, terminated, truncated, infos = self._conclude()
        return sim.obs, rewards, terminated, truncated, infos, steps

    def _conclude(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """After a step: the outcomes, which sub-envs ended and how, the infos; marks the ended for autoreset."""
        outcomes, terminated, truncated, done = self._sim.conclude(self.config.max_angle, self.episode_steps)
        infos = self._infos(outcomes)
        if done is None:
            self._autoreset = self._none
        else:
            infos["episode_metrics"] = self._metrics(done)
            infos["_episode_metrics"] = done
            self._autoreset = done
        return outcomes, terminated, truncated, infos

    def _write_actions(self, actions: object) -> None:
        """Validate ``actions`` into the simulator's action buffer (float64, shape (num_envs,) or (num_envs, K))."""
        n, k = self.num_envs, self.horizon
        target = self._sim.actions
        shapes = ((n, 1), (n,)) if k == 1 else ((n, k),)
        if type(actions) is np.ndarray and actions.dtype in _TAKEN and actions.shape in shapes:
            if self._sim.take_actions(actions.reshape(n * k)):
                return
        else:
            array = np.asarray(actions, dtype=float)
            if array.shape not in shapes:
                accepted = f"({n}, 1) or ({n},)" if k == 1 else f"({n}, {k})"
                raise ValueError(f"actions must have shape {accepted}, got {array.shape}")
            np.copyto(target, array.reshape(target.shape))
            if np.isfinite(target).all():
                return
        rows = target.reshape(n, k)
        bad = ~np.isfinite(rows).all(axis=1)
        got = rows[bad, 0] if k == 1 else rows[bad]
        raise ValueError(
            f"actions must be finite numbers in [-1, 1]; sub-env(s) {np.flatnonzero(bad).tolist()} got {got.tolist()}"
        )

    def _infos(self, outcomes: np.ndarray) -> dict:
        infos = {
            "delay": outcomes[COMMAND_DELAY],
            "reference": outcomes[REFERENCE],
            "angle": outcomes[DELTA],
            "current": outcomes[APPLIED],
            "measurement_age": outcomes[AGE],
        }
        for key in list(infos):
            infos["_" + key] = self._all
        return infos

    def _metrics(self, done: np.ndarray) -> dict[str, np.ndarray]:
        columns = {name: np.zeros(self.num_envs) for name in EpisodeMetrics._fields}
        for name in ("steps", "packets_sent", "packets_lost", "packets_stale"):
            columns[name] = np.zeros(self.num_envs, dtype=np.int64)
        for i in np.flatnonzero(done):
            for name, value in self._sim.metrics(int(i))._asdict().items():
                columns[name][i] = value
        return columns
