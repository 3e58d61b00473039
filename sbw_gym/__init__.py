"""sbw-gym: a Gymnasium benchmark for delayed steer-by-wire control.

Importing the package registers its environments::

    import gymnasium as gym
    env = gym.make("sbw_gym:SteerByWire-v1")
"""

from __future__ import annotations

from sbw_gym.env import SteerByWireEnv
from sbw_gym.metrics import EpisodeMetrics, tracking_metrics
from sbw_gym.network import CanBus, LossChannel
from sbw_gym.nominal import NominalModel, nominal_model
from sbw_gym.observation import ObservationLayout
from sbw_gym.params import PRESETS, SteerByWireParams
from sbw_gym.registration import ENV_IDS, register_envs
from sbw_gym.vector_env import SteerByWireVectorEnv

__version__ = "0.1.0"

__all__ = [
    "ENV_IDS",
    "PRESETS",
    "CanBus",
    "EpisodeMetrics",
    "LossChannel",
    "NominalModel",
    "ObservationLayout",
    "SteerByWireEnv",
    "SteerByWireParams",
    "SteerByWireVectorEnv",
    "nominal_model",
    "tracking_metrics",
]

register_envs()
