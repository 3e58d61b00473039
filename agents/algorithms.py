"""The algorithm classes behind ``--algo`` names (SB3 and sb3-contrib)."""

from __future__ import annotations

from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm

__all__ = ["algorithm_class"]


def algorithm_class(algo: str) -> type[BaseAlgorithm]:
    """The class of ``algo`` (one of ``agents.training.hyperparams.ALGOS``)."""
    if algo == "ppo":
        return PPO
    if algo == "sac":
        return SAC
    if algo == "td3":
        return TD3
    if algo in ("tqc", "crossq", "recurrentppo"):
        from sb3_contrib import TQC, CrossQ, RecurrentPPO

        return {"tqc": TQC, "crossq": CrossQ, "recurrentppo": RecurrentPPO}[algo]
    raise ValueError(f"algo must be one of ('ppo', 'sac', 'td3', 'tqc', 'crossq', 'recurrentppo'), got {algo!r}")
