"""A model's networks per plant: which of them acts on an env.

A model folder may ship, beside its own network, networks trained on further
for one plant preset (a name of :data:`sbw_gym.params.PRESETS`). Its metadata's
``agent.plants`` maps the preset to the subfolder, itself a model folder
(``metadata.json``, ``model.zip``, ``vecnormalize.pkl``), that acts on an env
whose nominal model has that preset's parameters::

    "agent": {..., "plants": {"bench": "bench"}}

The choice reads the env's nominal model only (:func:`sbw_gym.nominal_model`),
the datasheet a classical controller is designed from (``baselines`` designs
the bench's LQR for its sensor filter the same way), so it sees nothing a
controller may not: not the scenario, its reference or its seed. A plant the
mapping does not name gets the model's own network.
"""

from __future__ import annotations

from typing import Any

from sbw_gym.nominal import nominal_model
from sbw_gym.params import PRESETS

__all__ = ["check_plants", "plant_network"]


def check_plants(plants: object, source: str) -> dict[str, str]:
    """``agent.plants`` of the metadata at ``source``, checked: preset names to plain subfolder names."""
    if not isinstance(plants, dict):
        raise ValueError(f"{source}: agent.plants must map a plant preset to a subfolder, got {plants!r}")
    for preset, folder in plants.items():
        if preset not in PRESETS:
            raise ValueError(f"{source}: agent.plants keys must be plant presets {sorted(PRESETS)}, got {preset!r}")
        if not isinstance(folder, str) or not folder or folder in (".", "..") or "/" in folder or "\\" in folder:
            raise ValueError(f"{source}: agent.plants[{preset!r}] must be a subfolder name, got {folder!r}")
    return dict(plants)


def plant_network(meta: dict[str, Any], env: object | None, source: str) -> str | None:
    """The subfolder whose network acts on ``env``, or None for the model's own network.

    ``meta`` is the model's metadata, ``source`` names its file in errors.
    Without an env (a plain agent acting on observations alone) the model's
    own network acts.
    """
    plants = (meta.get("agent") or {}).get("plants")
    if plants is None or env is None:
        return None
    params = nominal_model(env).params
    for preset, folder in check_plants(plants, source).items():
        if PRESETS[preset] == params:
            return folder
    return None
