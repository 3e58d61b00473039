"""Shipped models: list them, load them as ``PolicyPredictor``s, hand them to the leaderboard.

A model lives in ``agents/models/<name>/``:

``model.zip``
    the SB3 model (policy weights; no replay buffer),
``vecnormalize.pkl``
    SB3's ``VecNormalize`` statistics, when the agent was trained with them,
``metadata.json``
    how it was made and what it scored (see :func:`agents.training.train.main`), including
    the ``agent`` block that :func:`load` needs: algorithm, observation design,
    action repeat, residual mode.


The leaderboard finds policies by "module:factory" strings; for the agents
that is ``agents:make`` with the model's name, ``make(env, name=...)``, or
``factory(name)``, which returns ``env -> policy``.
"""

from __future__ import annotations

import functools
import json
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from agents.ensemble import DecisionMean, check_members
from agents.plants import plant_network
from agents.policy import AgentPolicy
from agents.smoothing import CorrectionFilter
from agents.supervisor import HoldSupervisor
from sbw_gym.config import DEFAULT_CONTROL_PERIOD
from sbw_gym.features import DEFAULT_HISTORY, HistoryFeatures
from sbw_gym.plans import HorizonPlan

__all__ = [
    "INTERFACE",
    "MODELS_DIR",
    "ModelFileError",
    "acting_model",
    "acting_settings",
    "agent_policy",
    "available",
    "design_features",
    "env_arguments",
    "factory",
    "load",
    "load_network",
    "load_own",
    "make",
    "read_metadata",
]

MODELS_DIR = Path(__file__).with_name("models")


class ModelFileError(RuntimeError):
    """A model file is missing or unreadable; the message names the file."""


def available(models_dir: str | Path | None = None) -> list[str]:
    """Names of the shipped models (visible folders with a ``metadata.json``), sorted."""
    root = Path(models_dir) if models_dir is not None else MODELS_DIR
    if not root.is_dir():
        return []
    # Hidden folders are ones being written.
    return sorted(p.name for p in root.iterdir() if not p.name.startswith(".") and (p / "metadata.json").is_file())


def _model_dir(name: str, models_dir: str | Path | None) -> Path:
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a model name string, got {name!r}")
    root = Path(models_dir) if models_dir is not None else MODELS_DIR
    path = Path(name) if Path(name).is_dir() and models_dir is None and "/" in name else root / name
    if not path.is_dir():
        raise ValueError(f"name must be one of the shipped models {available(models_dir)}, got {name!r}")
    return path


def read_metadata(name: str, models_dir: str | Path | None = None) -> dict[str, Any]:
    """The ``metadata.json`` of model ``name`` (a name in :func:`available` or a model folder path)."""
    path = _model_dir(name, models_dir) / "metadata.json"
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ModelFileError(f"model file {path} is corrupt: {error}") from error


def acting_settings(meta: dict[str, Any]) -> dict[str, Any]:
    """What of a model's metadata decides how its network is used when it acts.

    The algorithm and the ``agent`` block's observation design, base controller,
    correction bound and normalization: two models alike in these take the same
    features and turn a decision into a command the same way (training-only
    settings, such as a reward shaping, do not count).
    """
    agent = meta.get("agent", {})
    return {
        "algo": meta.get("algo"),
        "design": agent.get("design"),
        "base": agent.get("base"),
        "residual_scale": float(agent.get("residual_scale") or 0.0),
        "normalize_obs": bool(agent.get("normalize_obs")),
        "plan": agent.get("plan"),
        "supervisor": agent.get("supervisor"),
        "correction_filter": agent.get("correction_filter"),
    }


# The one observation design of the shipped models, under the name their metadata gives it.
_DESIGN = "subsampled"


def design_features(design: dict[str, Any]) -> HistoryFeatures:
    """The history features a model's ``agent.design`` block describes (``ValueError`` for a retired design)."""
    if design.get("name", _DESIGN) != _DESIGN:
        raise ValueError(
            f"design {design.get('name')!r} is retired; the agents decide on the history features ({_DESIGN!r})"
        )
    return HistoryFeatures(
        history=int(design.get("history", DEFAULT_HISTORY)),
        decision_period=int(design["action_repeat"]),
        control_period=float(design.get("control_period", DEFAULT_CONTROL_PERIOD)),
        network=bool(design.get("network", False)),
        past=design.get("past", 0),
    )


def _normalization(path: Path) -> tuple[np.ndarray, np.ndarray, float, float]:
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    try:
        with path.open("rb") as handle:
            stats = pickle.load(handle)
        rms = stats.obs_rms
        return (
            np.asarray(rms.mean, np.float64),
            np.asarray(rms.var, np.float64),
            float(stats.clip_obs),
            float(stats.epsilon),
        )
    except Exception as error:  # an empty file (EOFError), garbage (UnpicklingError), another object
        raise ModelFileError(f"model file {path} is corrupt: {type(error).__name__}: {error}") from error


def load_network(algo: str, path: Path) -> Any:
    """The policy (network) of the ``algo`` model saved at ``path``; a ``ModelFileError`` names a bad file.

    Loaded once per process and file version (path, size, modification time):
    the leaderboard builds a model's policy for every scenario, and a network
    that only acts (its weights never change) can serve them all.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    stat = path.stat()
    return _load_network(algo, path.resolve(), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=32)
def _load_network(algo: str, path: Path, size: int, mtime_ns: int) -> Any:
    try:
        return _acting_network(path)
    except Exception:  # anything unusual: SB3's own loader decides, and names what is wrong
        pass
    from agents.algorithms import algorithm_class

    try:
        model = algorithm_class(algo).load(path, device="cpu")
    except Exception as error:  # a truncated file fails SB3's own checks (AssertionError "No data found", ...)
        raise ModelFileError(f"model file {path} is corrupt: {type(error).__name__}: {error}") from error
    return model.policy


class _NoOptimizer:
    """Stands in for the optimizer of a network that only acts (its weights never change)."""

    def __init__(self, params: object, **kwargs: object) -> None:
        self.param_groups: list = []


def _acting_network(path: Path) -> Any:
    """The saved policy alone, its weights loaded strictly: what ``algorithm.load(path).policy`` acts with.

    SB3's loader also builds the algorithm and the network's optimizer; the
    first optimizer a process builds imports torch's compiler (about 1.5 s).
    A network that only acts needs neither. Raises on anything unexpected
    (the caller then takes SB3's loader); ``tests/agents/test_registry.py``
    holds it to SB3's loader's actions bit for bit.
    """
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.save_util import load_from_zip_file

    data, params, _ = load_from_zip_file(path, device="cpu", print_system_info=False)
    kwargs = {**data["policy_kwargs"], "optimizer_class": _NoOptimizer}
    policy_class = data["policy_class"]
    if issubclass(policy_class, ActorCriticPolicy):  # on-policy algorithms pass use_sde apart from the kwargs
        kwargs.setdefault("use_sde", data["use_sde"])
    policy = policy_class(data["observation_space"], data["action_space"], lambda _: 0.0, **kwargs)
    policy.load_state_dict(params["policy"], strict=True)
    return policy.to("cpu")


def load(name: str, env: object | None = None, models_dir: str | Path | None = None) -> AgentPolicy:
    """Model ``name`` as a ``PolicyPredictor`` on the env's raw observations, batched or single.

    Parameters
    ----------
    name
        A name from :func:`available` (or the path of a model folder).
    env
        The env it will act in. Required for a residual agent, whose base
        controller is designed from this env's nominal model: a base designed
        for another env (the one it was trained on, say) corrects the wrong
        plant and scores worse without a sign of it (``ppo-residual-all`` on
        ``SteerByWireBench-v1``: 11.1 mrad with the training env's base, 3.1
        with the bench's). A policy sees only observations, so it cannot find
        its env by itself; the caller, who makes the env, passes it. A plain
        agent does not need it.
    models_dir
        Where to look for ``name`` (default: the shipped models).

    Raises
    ------
    ModelFileError
        When a model file is missing or corrupt (the message names the file).
    ValueError
        When ``name`` is a residual agent and ``env`` is None.
    """
    folder = _model_dir(name, models_dir)
    acting, meta = acting_model(folder, read_metadata(name, models_dir), env)
    return agent_policy(meta, acting / "model.zip", acting / "vecnormalize.pkl", env, folder.name)


def load_own(
    name: str, env: object | None = None, models_dir: str | Path | None = None, **settings: Any
) -> AgentPolicy:
    """Model ``name``'s own network (on every plant: no ``agent.plants``) with ``settings`` in its ``agent`` block.

    What a study of its acting settings needs: ``load_own(name, env, supervisor=None)`` is the network without its
    hold supervisor, ``correction_filter={"time_constant": 0.05}`` with a correction filter. See :func:`load`.
    """
    folder = _model_dir(name, models_dir)
    meta = read_metadata(name, models_dir)
    meta = {**meta, "agent": {**meta["agent"], **settings}}
    return agent_policy(meta, folder / "model.zip", folder / "vecnormalize.pkl", env, folder.name)


def acting_model(folder: Path, meta: dict[str, Any], env: object | None) -> tuple[Path, dict[str, Any]]:
    """The folder and metadata of the network of model ``folder`` (metadata ``meta``) that acts on ``env``.

    The model's own, or the network it ships for the env's plant (``agent.plants``, :mod:`agents.plants`).
    """
    sub = plant_network(meta, env, str(folder / "metadata.json"))
    if sub is None:
        return folder, meta
    path = folder / sub
    if not (path / "metadata.json").is_file():
        raise ModelFileError(f"model file {path / 'metadata.json'} is missing")
    return path, read_metadata(str(path))


def agent_policy(
    meta: dict[str, Any], model: Path, normalization: Path | None, env: object | None, name: str
) -> AgentPolicy:
    """The policy that metadata ``meta`` (its ``algo`` and ``agent`` block) describes, for ``env``.

    ``model`` is the network's ``.zip``; ``normalization`` the ``vecnormalize.pkl``
    read when ``agent.normalize_obs`` is set. An ensemble (``agent.members``,
    :mod:`agents.ensemble`) reads its members from ``model``'s folder instead.
    See :func:`load` for ``env``.
    """
    agent = meta["agent"]
    features = design_features(agent["design"])
    base = None
    if agent.get("base"):
        if env is None:
            raise ValueError(
                f"env: {name!r} is a residual agent on {agent['base']!r}, a base controller designed for the env "
                f"it acts on; pass that env (agents.load({name!r}, env)), got env=None"
            )
        from agents.residual import base_controller

        base = base_controller(env, agent["base"])
    normalize = None
    if agent.get("members") is not None:
        network = DecisionMean(_members(meta, model.parent), name)
    else:
        network = load_network(meta["algo"], model)
        if agent.get("normalize_obs"):
            if normalization is None:
                raise ModelFileError(f"model file {model} was trained on normalized observations: no vecnormalize.pkl")
            normalize = _normalization(normalization)
    scale = float(agent.get("residual_scale") or 0.0)
    plan = HorizonPlan(**agent["plan"]) if agent.get("plan") else None
    try:
        supervisor = HoldSupervisor.from_dict(agent["supervisor"]) if agent.get("supervisor") is not None else None
        smoothing = agent.get("correction_filter")
        smoothing = CorrectionFilter.from_dict(smoothing) if smoothing is not None else None
    except ValueError as error:  # the acting settings' own message, with the file they are in
        raise ValueError(f"{model.parent / 'metadata.json'}: {error}") from None
    return AgentPolicy(
        network, features, normalize, env, base, scale, name, plan=plan, supervisor=supervisor,
        correction_filter=smoothing,
    )  # fmt: skip


def _members(meta: dict[str, Any], folder: Path) -> list[tuple[Any, tuple | None]]:
    """Each member network of the ensemble in ``folder`` (``meta``), with its statistics (:mod:`agents.ensemble`).

    A member must share the ensemble's algorithm and observation design: the features it is handed are the ensemble's.
    """
    source = str(folder / "metadata.json")
    members = []
    for sub in check_members(meta["agent"]["members"], source):
        path = folder / sub
        if not (path / "metadata.json").is_file():
            raise ModelFileError(f"model file {path / 'metadata.json'} is missing")
        member = read_metadata(str(path))
        for key, theirs, ours in (
            ("algo", member.get("algo"), meta.get("algo")),
            ("agent.design", (member.get("agent") or {}).get("design"), meta["agent"].get("design")),
        ):
            if theirs != ours:
                raise ValueError(
                    f"{path / 'metadata.json'}: a member's {key} must be the ensemble's {ours!r}, got {theirs!r}"
                )
        statistics = _normalization(path / "vecnormalize.pkl") if member["agent"].get("normalize_obs") else None
        members.append((load_network(member["algo"], path / "model.zip"), statistics))
    return members


def make(env: object, name: str) -> AgentPolicy:
    """Leaderboard factory: model ``name`` for ``env`` (``"agents:make"`` with ``name=...``)."""
    return load(name, env=env)


#: The env arguments a model's metadata ``env_kwargs`` may name that set what the agent sends and sees.
INTERFACE = ("horizon", "observe_network")


def env_arguments(name: str, models_dir: str | Path | None = None) -> dict[str, Any]:
    """The env arguments model ``name`` needs on top of a scenario's (``{}`` for one command per step, no timestamps).

    An agent that sends horizon packets acts only on an env made with its
    ``horizon`` (and its ``observe_network`` if it reads the packets'
    timestamps): ``{"horizon": 120, "observe_network": True}``. Neither draws
    anything, so the scenario's episodes stay the same.
    """
    kwargs = read_metadata(name, models_dir).get("env_kwargs") or {}
    return {key: kwargs[key] for key in INTERFACE if key in kwargs}


def factory(name: str) -> Callable[[object], AgentPolicy]:
    """``env -> load(name, env)``: the factory form of a shipped model.

    Its ``env_arguments`` attribute is :func:`env_arguments` of the model: what to add to a scenario's env arguments.
    """
    if name not in available():
        raise ValueError(f"name must be one of the shipped models {available()}, got {name!r}")

    def build(env: object) -> AgentPolicy:
        return load(name, env=env)

    build.env_arguments = env_arguments(name)
    return build
