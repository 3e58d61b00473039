"""A user's saved model as a policy on the raw env: a ``.zip``, an ``sbw-train`` folder or a zoo run.

``sbw-leaderboard --policy mine=PATH`` scores what :func:`load_saved` makes of ``PATH``:

- an ``sbw-train`` model folder (``model.zip``, ``metadata.json``, perhaps
  ``vecnormalize.pkl``), or its ``model.zip``: the agent the metadata's
  ``agent`` block describes, as :func:`agents.load` builds a shipped one;
- an rl-baselines3-zoo run folder, ``logs/<algo>/<env>_<n>/`` (the zoo writes
  ``<env>.zip``, and ``<env>/config.yml``, ``<env>/args.yml`` and, with
  normalization, ``<env>/vecnormalize.pkl`` beside it, where ``<env>`` is the
  env id with ``/`` as ``-``), or a ``.zip`` in one (``best_model.zip``): the
  final model unless the path names another, behind the wrappers the saved
  ``config.yml``'s ``env_wrapper`` names (:func:`sbw_gym.wrappers.wrap`) and its
  ``normalize`` statistics, as the zoo's ``enjoy`` reloads it;
- any other SB3 or sb3-contrib ``.zip``: with a wrapper record written into
  it by :func:`record_wrappers` (``examples/mine.py`` does), behind those
  wrappers; without one, a policy on the raw env as ``gym.make`` gave it to
  the algorithm, its observation space checked against the env's.

The wrappers (decision period, history features, residual base and bound,
normalization) become a :class:`agents.policy.AgentPolicy`, the class of the
shipped agents; a residual base is designed for the env the policy acts on.
A missing, empty, truncated or foreign file is a :class:`ModelFileError`
naming it.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from agents.registry import ModelFileError, acting_model, agent_policy, load_network, read_metadata
from sbw_gym.config import DEFAULT_CONTROL_PERIOD
from sbw_gym.features import DEFAULT_DECISION_PERIOD, DEFAULT_HISTORY
from sbw_gym.files import atomic_path

__all__ = ["RECORD", "RawPolicy", "load_saved", "read_record", "record_wrappers"]

RECORD = "sbw_gym_wrappers.json"
"""The entry of an SB3 ``.zip`` that records the wrappers its model was trained behind (SB3's loader ignores it)."""

_WRAP = "sbw_gym.wrappers.wrap"
_ZOO_ALGOS = {"ppo_lstm": "recurrentppo"}


def record_wrappers(
    path: str | Path,
    algo: str,
    decision_period: int = DEFAULT_DECISION_PERIOD,
    history: int = DEFAULT_HISTORY,
    residual: str | None = None,
    residual_scale: float = 0.2,
    vecnormalize: str | None = None,
) -> None:
    """Write into the SB3 model ``path`` the wrappers it was trained behind (the arguments of ``wrap``).

    ``algo`` is the algorithm's name (``"ppo"``, ``"sac"``, ...); ``residual`` a
    ``"module:factory"`` (not an object: the record is text); ``vecnormalize``
    the file name, beside ``path``, of ``VecNormalize`` statistics saved with
    ``VecNormalize.save``, or None. The file is rewritten atomically.
    """
    path = Path(path)
    if residual is not None and not isinstance(residual, str):
        raise ValueError(f"residual must be a 'module:factory' string to be recorded, got {residual!r}")
    record = {
        "algo": algo,
        "agent": {
            "design": {
                "name": "subsampled",
                "history": int(history),
                "action_repeat": int(decision_period),
                "control_period": DEFAULT_CONTROL_PERIOD,
            },
            "base": residual,
            "residual_scale": float(residual_scale) if residual else 0.0,
            "normalize_obs": vecnormalize is not None,
        },
        "vecnormalize": vecnormalize,
    }
    _check_zip(path)
    with atomic_path(path) as tmp, zipfile.ZipFile(path) as source, zipfile.ZipFile(tmp, "w") as target:
        for item in source.infolist():
            if item.filename != RECORD:
                target.writestr(item, source.read(item.filename))
        target.writestr(RECORD, json.dumps(record, indent=2) + "\n")


def read_record(path: str | Path) -> dict[str, Any] | None:
    """The wrapper record :func:`record_wrappers` wrote into the ``.zip`` at ``path``, or None without one."""
    path = Path(path)
    _check_zip(path)
    with zipfile.ZipFile(path) as archive:
        if RECORD not in archive.namelist():
            return None
        try:
            return json.loads(archive.read(RECORD))
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise ModelFileError(f"model file {path} has a corrupt {RECORD}: {error}") from error


def load_saved(path: str | Path, env: object) -> object:
    """The model saved at ``path`` as a ``PolicyPredictor`` on ``env``'s raw observations (see the module docstring).

    Raises
    ------
    ModelFileError
        When ``path`` or a file it needs is missing, unreadable, or not what it
        should be (the message names the file).
    ValueError
        When the model's observation or action space is not the env's.
    """
    path = Path(path)
    if path.is_dir():
        if (path / "metadata.json").is_file():
            return _trained(path, env)
        zoo = _zoo_run(path)
        if zoo is not None:
            return _zoo_policy(path, zoo, path / f"{zoo}.zip", env)
        raise ModelFileError(
            f"model folder {path} holds neither an sbw-train model (metadata.json) nor a zoo run (<env>.zip and "
            "<env>/config.yml)"
        )
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    if path.suffix != ".zip":
        raise ModelFileError(f"model file {path} is not an SB3 model: a .zip, an sbw-train folder or a zoo run folder")
    _check_zip(path)
    if path.name == "model.zip" and (path.parent / "metadata.json").is_file():
        return _trained(path.parent, env)
    zoo = _zoo_run(path.parent)
    if zoo is not None:
        return _zoo_policy(path.parent, zoo, path, env)
    record = read_record(path)
    if record is not None:
        vecnormalize = record.get("vecnormalize")
        statistics = path.parent / vecnormalize if vecnormalize else None
        return _checked(agent_policy(record, path, statistics, env, path.stem), env, path)
    return _checked(RawPolicy(load_network(_algorithm(path), path), name=path.stem), env, path)


def _trained(folder: Path, env: object) -> object:
    """An ``sbw-train`` model folder, as :func:`agents.load` builds it."""
    meta = read_metadata(str(folder.resolve()))
    if "agent" not in meta:
        raise ModelFileError(f"model file {folder / 'metadata.json'} has no 'agent' block (not an sbw-train model)")
    acting, meta = acting_model(folder, meta, env)
    policy = agent_policy(meta, acting / "model.zip", acting / "vecnormalize.pkl", env, folder.name)
    return _checked(policy, env, acting / "model.zip")


def _check_zip(path: Path) -> None:
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    if not zipfile.is_zipfile(path):
        raise ModelFileError(f"model file {path} is corrupt: not a zip archive (empty, truncated or another format)")


def _algorithm(path: Path) -> str:
    """The algorithm of the SB3 ``.zip`` at ``path``, from the module of its saved policy class (PPO by default)."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
        module = str(data["policy_class"]["__module__"])
    except Exception as error:  # no data, not JSON, another layout
        raise ModelFileError(f"model file {path} is corrupt: no SB3 model data ({type(error).__name__})") from error
    for algo in ("sac", "td3", "tqc", "crossq"):
        if f".{algo}." in module:
            return algo
    return "recurrentppo" if "recurrent" in module else "ppo"


def _zoo_run(folder: Path) -> str | None:
    """The env name of the zoo run in ``folder`` (its ``<env>/config.yml`` with ``<env>.zip`` beside), or None."""
    if not folder.is_dir():
        return None
    names = [p.parent.name for p in folder.glob("*/config.yml") if (folder / f"{p.parent.name}.zip").is_file()]
    if not names:
        names = [p.parent.name for p in folder.glob("*/config.yml") if (p.parent / "args.yml").is_file()]
    return names[0] if len(names) == 1 else None


def _read_yaml(path: Path) -> dict[str, Any]:
    """A YAML file the zoo wrote (``yaml.dump`` of an ``OrderedDict``), read without running arbitrary code."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def ordered(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
        (pairs,) = loader.construct_sequence(node, deep=True)
        return dict(pairs)

    Loader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered)
    if not path.is_file():
        raise ModelFileError(f"model file {path} is missing")
    try:
        loaded = yaml.load(path.read_text(), Loader=Loader)  # a SafeLoader with one constructor added
    except (yaml.YAMLError, UnicodeDecodeError, ValueError) as error:
        raise ModelFileError(f"model file {path} is corrupt: {error}") from error
    if not isinstance(loaded, dict):
        raise ModelFileError(f"model file {path} is corrupt: not a mapping")
    return loaded


def _zoo_policy(folder: Path, env_name: str, model: Path, env: object) -> object:
    """The zoo run ``folder``'s model ``model`` behind the wrappers and normalization of its saved config."""
    params = folder / env_name
    config = _read_yaml(params / "config.yml")
    args = _read_yaml(params / "args.yml")
    algo = _ZOO_ALGOS.get(str(args.get("algo")), str(args.get("algo")))
    normalize = _zoo_normalize(config.get("normalize", False), params / "config.yml")
    for key in ("frame_stack", "vec_env_wrapper"):
        if config.get(key):
            raise ValueError(f"zoo run {folder}: {key} {config[key]!r} is not supported (only {_WRAP} and normalize)")
    wrappers = config.get("env_wrapper")
    if wrappers is None:
        wrappers = []
    if not isinstance(wrappers, list):
        wrappers = [wrappers]
    if not wrappers:
        network = load_network(algo, model)
        statistics = _normalization(params / "vecnormalize.pkl") if normalize else None
        return _checked(RawPolicy(network, statistics, name=folder.name), env, model)
    (wrapper,) = wrappers if len(wrappers) == 1 else (None,)
    if wrapper == _WRAP:
        wrapper = {_WRAP: {}}
    if not isinstance(wrapper, dict) or list(wrapper) != [_WRAP]:
        raise ValueError(f"zoo run {folder}: env_wrapper {wrappers!r} is not supported (only one {_WRAP})")
    kwargs = dict(wrapper[_WRAP] or {})
    meta = {
        "algo": algo,
        "agent": {
            "design": {
                "name": "subsampled",
                "history": int(kwargs.get("history", DEFAULT_HISTORY)),
                "action_repeat": int(kwargs.get("decision_period", DEFAULT_DECISION_PERIOD)),
                "control_period": DEFAULT_CONTROL_PERIOD,
                **({"past": kwargs["past"]} if kwargs.get("past") else {}),
            },
            "base": kwargs.get("residual"),
            "residual_scale": float(kwargs.get("residual_scale", 0.2)) if kwargs.get("residual") else 0.0,
            "normalize_obs": normalize,
        },
    }
    return _checked(agent_policy(meta, model, params / "vecnormalize.pkl", env, folder.name), env, model)


def _zoo_normalize(value: object, path: Path) -> bool:
    """Whether the zoo's ``normalize`` setting (a bool, a dict or its string form) normalizes observations."""
    if isinstance(value, str):
        import ast

        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError) as error:
            raise ModelFileError(f"model file {path}: normalize {value!r} is not a dict or a bool") from error
    if isinstance(value, dict):
        return bool(value.get("norm_obs", True))
    return bool(value)


def _normalization(path: Path) -> tuple[np.ndarray, np.ndarray, float, float]:
    from agents.registry import _normalization as read

    return read(path)


def _checked(policy: object, env: object, model: Path) -> object:
    """``policy``, once its network's observation and action spaces are shown to fit ``env``'s."""
    network = getattr(policy, "network", None)
    space = getattr(network, "observation_space", None)
    if space is None:
        return policy
    features = getattr(policy, "features", None)
    if env is None and isinstance(policy, RawPolicy):
        return policy  # nothing to check against: the caller's env decides
    if isinstance(policy, RawPolicy):
        expected = _env_space(env, "observation").shape
        what = "the env's raw observations"
        hint = (
            "; it was trained behind wrappers: record them in the file (agents.saved.record_wrappers) "
            "or score it through a module:factory"
        )
    else:
        expected = (features.size,)
        what = "the history features its recorded wrappers give"
        hint = ""
    if tuple(space.shape) != tuple(expected):
        raise ValueError(
            f"model file {model} takes observations of shape {tuple(space.shape)}, but {what} have shape "
            f"{tuple(expected)}{hint}"
        )
    action = getattr(network, "action_space", None)
    if env is None:
        return policy
    env_action = _env_space(env, "action")
    if action is None or tuple(getattr(action, "shape", ())) != tuple(env_action.shape):
        raise ValueError(
            f"model file {model} has action space {action}, but the env's commands have shape {env_action.shape}"
        )
    return policy


def _env_space(env: object, kind: str) -> Any:
    single = getattr(env, f"single_{kind}_space", None)
    return single if single is not None else getattr(env, f"{kind}_space")


class RawPolicy:
    """An SB3 network that decides every control period on the env's raw observations (no wrappers).

    Parameters
    ----------
    network
        An SB3 policy (``model.policy``); a recurrent one carries its state through ``predict``'s ``state``.
    normalize
        ``(mean, var, clip, epsilon)`` of ``VecNormalize``'s observation statistics, or None.
    name
        For messages.
    """

    def __init__(
        self,
        network: object,
        normalize: tuple[np.ndarray, np.ndarray, float, float] | None = None,
        name: str = "policy",
    ) -> None:
        self.network = network
        self.statistics = normalize
        self.name = name
        network.set_training_mode(False)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, on the raw observations)"

    def reset(self) -> None:
        """Nothing to forget: the only state is the one ``predict`` hands back."""

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """The network's commands for a batch (N, obs_dim) or a single observation (obs_dim,)."""
        from agents.policy import deterministic_actions, normalized

        raw = np.asarray(observation, dtype=np.float32)
        features = normalized(raw, self.statistics).astype(np.float32)
        if deterministic and not hasattr(self.network, "lstm_hidden_state_shape"):
            batch = features if features.ndim == 2 else features[None, :]
            actions = deterministic_actions(self.network, batch)
            return (actions[0] if features.ndim == 1 else actions), None
        return self.network.predict(features, state=state, episode_start=episode_start, deterministic=deterministic)
