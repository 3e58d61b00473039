"""Warm starts: go on training from a trained model instead of a fresh network (``sbw-train --init DIR``).

What a trained model carries over is what its policy computes: the network's
weights and the observation normalization statistics. What it does not carry
over is how the run explores: the state-independent log standard deviation
of an on-policy Gaussian policy (PPO, RecurrentPPO) starts afresh at the
hyperparameters' ``log_std_init`` (the zoo's key in ``policy_kwargs``; kept
when they set none), so a policy trained with wide exploration noise can be
refined with little (exploration is a setting of the run, not of the policy).
The value function (or the critics) come with the weights; the optimizer
starts afresh, and an off-policy algorithm with an empty replay buffer.

The model must be one ``sbw-train`` wrote (a folder with ``model.zip``,
``metadata.json`` and, with normalization, ``vecnormalize.pkl``) for the same
algorithm, observation design and base controller as the new run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.registry import ModelFileError, acting_settings, load_network, read_metadata

__all__ = ["check_compatible", "load_normalization", "load_weights"]


def check_compatible(folder: Path, algo: str, agent: dict[str, Any]) -> dict[str, Any]:
    """The metadata of the model in ``folder``, after checking it matches the new run.

    Parameters
    ----------
    folder
        The trained model's folder.
    algo
        The new run's ``--algo``.
    agent
        The new run's ``agent`` block of the metadata (design, base, residual_scale, normalize_obs).

    Raises
    ------
    ValueError
        When the folder holds no model, an ensemble, or one of another algorithm, design, base, correction bound
        or observation normalization.
    ModelFileError
        When its ``metadata.json`` is corrupt.
    """
    if not Path(folder).is_dir() or not (Path(folder) / "metadata.json").is_file():
        raise ValueError(f"--init must be a folder with a model's metadata.json, got {str(folder)!r}")
    meta = read_metadata(str(folder))
    if "members" in meta:
        raise ValueError(f"--init must be a single model, but {str(folder)!r} is an ensemble of {len(meta['members'])}")
    theirs, ours = acting_settings(meta), acting_settings({"algo": algo, "agent": agent})
    for key, new in ours.items():
        if theirs[key] != new:
            raise ValueError(f"--init model {str(folder)!r} has {key} {theirs[key]!r}, but this run has {new!r}")
    return meta


def load_normalization(folder: Path, venv: Any) -> Any:
    """``venv`` behind the ``VecNormalize`` statistics saved in ``folder``, still updating them."""
    from stable_baselines3.common.vec_env import VecNormalize

    path = Path(folder) / "vecnormalize.pkl"
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    try:
        env = VecNormalize.load(str(path), venv)
    except Exception as error:
        raise ModelFileError(f"model file {path} is corrupt: {error}") from error
    env.training = True
    return env


def load_weights(model: Any, folder: Path, algo: str, log_std_init: float | None) -> None:
    """Copy the weights of the ``algo`` model in ``folder`` into ``model``; reset its log std to ``log_std_init``.

    ``log_std_init`` None keeps the trained model's log std as well.
    """
    import torch

    path = Path(folder) / "model.zip"
    weights = load_network(algo, path).state_dict()
    try:
        model.policy.load_state_dict(weights)
    except RuntimeError as error:
        raise ValueError(f"--init model {path} has another network shape than this run: {error}") from error
    log_std = getattr(model.policy, "log_std", None)
    if log_std_init is not None and isinstance(log_std, torch.nn.Parameter):
        with torch.no_grad():
            log_std.fill_(float(log_std_init))
