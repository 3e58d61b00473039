"""Periodic scoring of the agent in training on a fixed validation set, with the paper's metrics.

Scoring runs the agent exactly as it will be shipped: an
:class:`agents.policy.AgentPolicy` around the current network and the current
normalization statistics, at every control period, through
:func:`sbw_gym.evaluation.evaluate`. The metrics go to SB3's logger
(TensorBoard, CSV) under ``validation/``; the best-scoring network is saved.
Validate on many episodes: a best checkpoint picked on a few episodes tends
to score worse on held-out ones than the final network.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

from agents.policy import AgentPolicy
from sbw_gym.evaluation import EpisodeResult, evaluate

__all__ = ["VALIDATION_SEEDS", "ValidationCallback", "summarize"]

VALIDATION_SEEDS = tuple(range(100_000, 100_050))
"""The fixed validation set: 50 episodes of the training env, seeds apart from the training ones."""


def summarize(results: Sequence[EpisodeResult]) -> dict[str, float]:
    """Mean over episodes of each paper metric, plus the worst max error."""
    names = ("max_abs_error", "mean_abs_error", "rms_error", "rms_current", "saturation_fraction")
    summary = {name: float(np.mean([getattr(r.metrics, name) for r in results])) for name in names}
    summary["worst_max_abs_error"] = float(max(r.metrics.max_abs_error for r in results))
    summary["terminated_fraction"] = float(np.mean([r.terminated for r in results]))
    return summary


class ValidationCallback(BaseCallback):
    """Every ``eval_freq`` timesteps, score the agent on ``seeds`` and keep the best network.

    Parameters
    ----------
    make_policy
        ``(network, normalize) -> AgentPolicy`` for the current network and statistics.
    env_kwargs
        Keyword arguments of the validation env (the training env's).
    eval_freq
        Timesteps (agent decisions, summed over sub-envs) between scorings.
    seeds
        The validation episodes.
    best_path
        Folder for the best network (``model.zip`` + ``vecnormalize.pkl``), or None.
    reference
        Mean absolute error of a reference controller on the same episodes, to log the ratio.
    """

    def __init__(
        self,
        make_policy: Callable[[object, tuple | None], AgentPolicy],
        env_kwargs: dict,
        eval_freq: int,
        seeds: Sequence[int] = VALIDATION_SEEDS,
        best_path: str | Path | None = None,
        reference: float | None = None,
    ) -> None:
        super().__init__()
        if eval_freq < 1:
            raise ValueError(f"eval_freq must be >= 1 timestep, got {eval_freq!r}")
        self.make_policy = make_policy
        self.env_kwargs = env_kwargs
        self.eval_freq = int(eval_freq)
        self.seeds = tuple(seeds)
        self.best_path = Path(best_path) if best_path is not None else None
        self.reference = reference
        self.best = np.inf
        self.history: list[tuple[int, dict[str, float]]] = []
        self._last = 0

    def _normalize(self) -> tuple | None:
        env = self.model.get_env()
        if isinstance(env, VecNormalize) and env.norm_obs:
            rms = env.obs_rms
            return (rms.mean.copy(), rms.var.copy(), float(env.clip_obs), float(env.epsilon))
        return None

    def score(self) -> dict[str, float]:
        """Score the current network on the validation set."""
        policy = self.make_policy(self.model.policy, self._normalize())
        summary = summarize(evaluate(policy, seeds=self.seeds, env_kwargs=self.env_kwargs))
        self.model.policy.set_training_mode(False)
        return summary

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last < self.eval_freq:
            return True
        self._last = self.num_timesteps
        summary = self.score()
        self.history.append((self.num_timesteps, summary))
        for name, value in summary.items():
            self.logger.record(f"validation/{name}", value)
        if self.reference:
            self.logger.record("validation/mean_error_vs_reference", summary["mean_abs_error"] / self.reference)
        self.logger.dump(self.num_timesteps)
        if summary["mean_abs_error"] < self.best:
            self.best = summary["mean_abs_error"]
            if self.best_path is not None:
                self.best_path.mkdir(parents=True, exist_ok=True)
                self.model.save(self.best_path / "model.zip")
                env = self.model.get_env()
                if isinstance(env, VecNormalize):
                    env.save(self.best_path / "vecnormalize.pkl")
        return True
