"""The registered environment ids.

Each id is registered twice: under the ``sbw_gym/`` namespace (the canonical
name) and without it, so that ``gym.make("sbw_gym:SteerByWire-v1")`` imports
the package and finds the id in one string.
"""

from __future__ import annotations

import copy

import gymnasium as gym

from sbw_gym.config import DEFAULT_EPISODE_STEPS
from sbw_gym.references import Ramp

__all__ = ["ENV_IDS", "ENV_KWARGS", "NETWORK", "PLANT_RANDOMIZATION", "register_envs"]

# The plant drawn per episode (domain randomization): mass and damping +-25% (load and temperature
# of the rack), aligning coefficient and friction +-30% (road grip, speed, wear), motor current gain
# +-10%; the nominal model stays the paper's, so controllers are designed on it as on a real car.
PLANT_RANDOMIZATION: dict[str, tuple[float, float]] = {
    "mass": (0.75, 1.25),
    "damping": (0.75, 1.25),
    "aligning_coefficient": (0.7, 1.3),
    "friction_torque": (0.7, 1.3),
    "current_gain": (0.9, 1.1),
}

#: The network of ``SteerByWireNetwork-v1``, on the paper's plant under random references.
NETWORK: dict = {
    "params": "sim",
    "delay": (0.02, 0.10),
    "sensor_delay": (0.005, 0.02),
    "reference": "random",
    "bus_load": 0.4,
    "bus_priority": 0.25,
    "bus_bitrate": 1e6,
    "packet_loss": {"loss": 0.05, "burst": 4.0},
    "sensor_packet_loss": {"loss": 0.05, "burst": 4.0},
}

ENV_KWARGS: dict[str, dict] = {
    # The paper's simulation study (section 4.1): Table 1-2 plant, 90 ms delay, the ramp of Fig. 3.
    "SteerByWire-v1": {"params": "sim", "delay": 0.09, "reference": "paper-ramp"},
    # The paper's simulation study at the reading its whole text supports best (results/reproduction/REPORT.md:
    # the ten 90 ms numbers within 7%, C1-C6 reproduced): the paper's eq. (2) Coulomb friction with sign(0) = 0,
    # and the Fig. 3 ramp at 0.175 rad/s for 1 s. v1 (stick-slip friction, 0.25 rad/s) stays for comparison.
    "SteerByWire-v2": {
        "params": "sim",
        "delay": 0.09,
        "reference": Ramp(slope=0.175, ramp_time=1.0),
        "friction": "coulomb",
    },
    # Training: any delay from 20 to 150 ms (the range of Fig. 4), random references.
    "SteerByWireRandom-v1": {"params": "sim", "delay": (0.02, 0.15), "reference": "random"},
    # Training for robustness: as SteerByWireRandom-v1 with the plant drawn per episode (PLANT_RANDOMIZATION).
    "SteerByWireRandomPlant-v1": {
        "params": "sim",
        "delay": (0.02, 0.15),
        "reference": "random",
        "randomize_params": PLANT_RANDOMIZATION,
    },
    # Every randomized condition at once, for agents that must hold up under all of them: the base
    # delay drawn per episode (20-150 ms), the plant drawn per episode (as SteerByWireRandomPlant-v1)
    # and each command's delay jittered by up to +-30 ms (as SteerByWireJitter-v1).
    "SteerByWireRandomAll-v1": {
        "params": "sim",
        "delay": (0.02, 0.15),
        "delay_jitter": 0.03,
        "reference": "random",
        "randomize_params": PLANT_RANDOMIZATION,
    },
    # The bench (section 5): 45 ms transport delay, a noisy sensor behind a 35 ms low-pass.
    "SteerByWireBench-v1": {"params": "bench", "delay": 0.045, "reference": "bench-sine"},
    # Training on the bench's plant and sensor (section 5's parameters, a noisy sensor behind a 35 ms low-pass) with
    # the random references and a delay drawn per episode (20-100 ms): the bench's own references stay held out.
    "SteerByWireBenchRandom-v1": {"params": "bench", "delay": (0.02, 0.10), "reference": "random"},
    # Network-like time-varying delay: 90 ms +- 30 ms per command.
    "SteerByWireJitter-v1": {"params": "sim", "delay": 0.09, "delay_jitter": 0.03, "reference": "random"},
    # Networked steer-by-wire (sbw_gym/links.py, docs/network.md): both links on one CAN bus at 1 Mbit/s,
    # 40% loaded by other ECUs (a quarter of that traffic above ours), losses in bursts on both links
    # (5% of packets, 4 in a row on average), the actuator ECU's own latency drawn per episode
    # (20-100 ms) and the sensor ECU's (5-20 ms).
    "SteerByWireNetwork-v1": NETWORK,
}

ENV_IDS: tuple[str, ...] = tuple(f"sbw_gym/{name}" for name in ENV_KWARGS)


def register_envs() -> None:
    """Register every id (idempotent)."""
    for name, kwargs in ENV_KWARGS.items():
        for env_id in (f"sbw_gym/{name}", name):
            if env_id in gym.registry:
                continue
            gym.register(
                id=env_id,
                entry_point="sbw_gym.env:SteerByWireEnv",
                vector_entry_point="sbw_gym.vector_env:SteerByWireVectorEnv",
                max_episode_steps=DEFAULT_EPISODE_STEPS,
                kwargs=copy.deepcopy(kwargs),
            )
