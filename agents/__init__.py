"""agents: Stable-Baselines3 agents for the delayed steer-by-wire plant.

>>> import agents
>>> isinstance(agents.available(), list)
True

``agents.load(name)`` returns a ``PolicyPredictor`` that
:func:`sbw_gym.evaluation.evaluate` scores like any controller;
``agents.factory(name)`` (or ``agents.make(env, name=...)``) is the
``env -> policy`` form the leaderboard uses.
"""

from __future__ import annotations

from agents.registry import (
    MODELS_DIR,
    ModelFileError,
    available,
    env_arguments,
    factory,
    load,
    make,
    read_metadata,
)

__all__ = ["MODELS_DIR", "ModelFileError", "available", "env_arguments", "factory", "load", "make", "read_metadata"]
