"""Train an SB3 agent on a steer-by-wire env and save it as a shippable model: :func:`train`.

::

    from agents.training import TrainConfig, train
    result = train(TrainConfig(algo="ppo", env_id="sbw_gym/SteerByWireRandomPlant-v1", base="lqr", seed=0))

The hyperparameters come from ``agents/training/hyperparams/<algo>.yml``
(rl-baselines3-zoo's format; the zoo trains from the same file); the config's
fields override them. The agent sees the env through the wrappers the YAML's
``env_wrapper`` names (:func:`sbw_gym.wrappers.wrap`: decision period, history
features, residual base), applied here to a batched env
(:class:`agents.training.vec_env.SB3VecEnv`). ``decisions`` counts the agent's
decisions summed over sub-envs, as the zoo's ``n_timesteps`` counts steps of the
wrapped env. The run's logs (TensorBoard, CSV), checkpoints and best network go
to ``log_dir`` (default ``runs/<name>``); the output folder gets what is shipped:
``model.zip`` (the final network, or the best with ``keep="best"``),
``vecnormalize.pkl`` and ``metadata.json`` (command, seed, decisions, wall time,
package versions, validation metrics and the metrics of the check episode that
the tests replay). ``sbw-train`` (:mod:`agents.training.cli`) is its command line.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecNormalize

from agents.algorithms import algorithm_class
from agents.policy import AgentPolicy
from agents.registry import load
from agents.residual import DEFAULT_BASE, base_controller, design_env
from agents.smoothing import CorrectionFilter
from agents.training.hyperparams import algorithm_kwargs, load_hyperparams
from agents.training.mixture import MixtureVecEnv
from agents.training.validation import VALIDATION_SEEDS, ValidationCallback, summarize
from agents.training.vec_env import SB3VecEnv
from sbw_gym.evaluation import evaluate
from sbw_gym.features import HistoryFeatures
from sbw_gym.files import atomic_path, write_text_atomic
from sbw_gym.plans import HorizonPlan
from sbw_gym.wrappers import horizon_plan

__all__ = [
    "CHECK_SEED",
    "TRAINING_SEEDS",
    "TrainConfig",
    "TrainResult",
    "build_env",
    "package_versions",
    "record_shipped",
    "run_name",
    "seed_training_env",
    "start_from",
    "train",
]

CHECK_SEED = 7
"""The fixed seed whose episode metrics the metadata records and the tests replay."""

TRAINING_SEEDS = 1_000_000
"""Sub-env i of a training run with ``--seed S`` starts from env seed TRAINING_SEEDS + 1000 S + i:
away from the leaderboard's seeds (0, 1, ...), the validation and the comparison seeds."""

_PACKAGES = ("sbw-gym", "torch", "stable-baselines3", "sb3-contrib", "gymnasium", "numpy", "numba", "control")


def package_versions() -> dict[str, str]:
    """Versions of the packages a model depends on, plus Python's."""
    versions = {"python": sys.version.split()[0]}
    for package in _PACKAGES:
        try:
            versions[package] = importlib_metadata.version(package)
        except importlib_metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


def build_env(
    env_id: str,
    n_envs: int,
    features: HistoryFeatures,
    env_kwargs: dict[str, Any],
    residual_scale: float = 0.0,
    base: str | None = None,
    seed: int | None = None,
    action_rate_weight: float = 0.0,
    plan: HorizonPlan | None = None,
    correction_filter: CorrectionFilter | None = None,
) -> Any:
    """The training env: the project's vector env behind the SB3 adapter (``plan`` for horizon packets)."""
    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    controller = base_controller(venv, base) if base else None
    env = SB3VecEnv(
        venv, features, base=controller, residual_scale=residual_scale, action_rate_weight=action_rate_weight,
        plan=plan, correction_filter=correction_filter,
    )  # fmt: skip
    if seed is not None:
        env.seed(seed)
    return env


def seed_training_env(model: Any, seed: int) -> None:
    """Seed ``model``'s env with the training seeds of run ``seed`` (:data:`TRAINING_SEEDS`).

    Called after the model is built, since SB3's set-up seeds the env with the model's own seed.
    """
    model.get_env().seed(TRAINING_SEEDS + 1000 * seed)


@dataclass(frozen=True)
class TrainConfig:
    """One training run (what ``sbw-train``'s options give; see ``sbw-train --help``).

    ``None`` means "the YAML's value" for ``decisions``, ``decision_period``,
    ``n_envs``, ``base`` and ``residual_scale``; ``base`` names a residual agent's
    base controller (a ``baselines.POLICIES`` name or a ``"module:factory"``).
    """

    algo: str
    env_id: str = "sbw_gym/SteerByWireRandom-v1"
    decisions: int | None = None
    seed: int = 0
    out: Path | None = None
    name: str | None = None
    log_dir: Path | None = None
    hyperparams: Path | None = None
    decision_period: int | None = None
    n_envs: int | None = None
    base: str | None = None
    residual_scale: float | None = None
    action_rate_weight: float = 0.0
    eval_freq: int = 20_000
    eval_episodes: int = 50
    checkpoint_freq: int = 50_000
    keep: str = "final"
    time_limit_minutes: float | None = None
    progress_bar: bool = True
    device: str = "cpu"
    threads: int = 1
    """torch's intra-op threads (``torch.set_num_threads``): one measured fastest on a 2-core machine."""
    command: str = ""
    """The command line recorded in the metadata (how to make the model again)."""
    init: Path | None = None
    """A model folder (``model.zip``, ``vecnormalize.pkl``) whose network and statistics training starts from."""


@dataclass(frozen=True)
class TrainResult:
    """What a run wrote: the shipped model's folder and its metadata."""

    out: Path
    metadata: dict[str, Any]


def train(config: TrainConfig) -> TrainResult:
    """Train, save the model folder and record its check episode; see the module docstring."""
    torch.set_num_threads(config.threads)
    hp = load_hyperparams(config.algo, config.env_id, config.hyperparams)
    wrapper = hp.wrapper
    features = hp.features(config.decision_period)
    plan = training_plan(config.env_id, hp.env_kwargs, features, wrapper)
    base = _base_name(config.base or wrapper.get("residual"))
    scale = config.residual_scale if config.residual_scale is not None else wrapper.get("residual_scale", 0.2)
    residual_scale = float(scale) if base else 0.0
    n_envs = config.n_envs or hp.n_envs
    if hp.mixture and n_envs != hp.n_envs:
        raise ValueError(f"n_envs must be the env_mixture's rows, {hp.n_envs}, for this entry; got {n_envs}")
    decisions = config.decisions or hp.n_timesteps
    rollout = int(hp.algo_kwargs.get("n_steps", 1)) * n_envs if config.algo in ("ppo", "recurrentppo") else 1
    decisions = -(-decisions // rollout) * rollout  # whole rollouts: the progress bar ends at its total
    name = run_name(config, hp)
    log_dir = config.log_dir or Path("runs") / name
    out = config.out or log_dir / "model"

    agent = {
        "design": _design_block(features),
        "base": base,
        "residual_scale": residual_scale,
        "action_rate_weight": config.action_rate_weight,
        "normalize_obs": bool(hp.normalize and hp.normalize.get("norm_obs", True)),
    }
    if plan is not None:
        agent["plan"] = plan.as_dict()
    smoothing = CorrectionFilter(hp.correction_filter) if hp.correction_filter is not None else None
    if smoothing is not None:
        agent["correction_filter"] = smoothing.to_dict()
    parts = [(c.env_id, c.n_envs, c.env_kwargs) for c in hp.mixture] or [(config.env_id, n_envs, hp.env_kwargs)]
    envs = [
        build_env(
            env_id,
            rows,
            features,
            kwargs,
            residual_scale,
            base,
            action_rate_weight=config.action_rate_weight,
            plan=plan,
            correction_filter=smoothing,
        )
        for env_id, rows, kwargs in parts
    ]
    env = envs[0] if len(envs) == 1 else MixtureVecEnv(envs)
    if hp.normalize:
        env = VecNormalize(env, gamma=float(hp.algo_kwargs.get("gamma", 0.99)), **hp.normalize)
    model = algorithm_class(config.algo)(
        hp.policy,
        env,
        seed=config.seed,
        device=config.device,
        policy_kwargs=hp.policy_kwargs,
        verbose=0,
        **algorithm_kwargs(hp),
    )
    seed_training_env(model, config.seed)
    if config.init is not None:
        start_from(model, config.init)
    log_dir.mkdir(parents=True, exist_ok=True)  # only once the model is built: a bad setting leaves no folder
    model.set_logger(configure(str(log_dir), ["csv", "tensorboard", "log"]))

    env_kwargs = {**gym.spec(config.env_id).kwargs, **hp.env_kwargs}
    design = design_env(config.env_id, hp.env_kwargs)

    def make_policy(network: object, normalize: tuple | None) -> AgentPolicy:
        controller = base_controller(design, base) if base else None
        return AgentPolicy(
            network, features, normalize, design, controller, residual_scale, name, plan=plan,
            correction_filter=smoothing,
        )  # fmt: skip

    seeds = VALIDATION_SEEDS[: config.eval_episodes]
    reference = None
    try:
        imc = base_controller(design, DEFAULT_BASE)
        reference = summarize(evaluate(imc, seeds=seeds, env_kwargs=env_kwargs))["mean_abs_error"]
    except (ImportError, ValueError):
        pass
    validation = ValidationCallback(
        make_policy, env_kwargs, eval_freq=config.eval_freq, seeds=seeds, best_path=log_dir / "best",
        reference=reference,
    )  # fmt: skip
    checkpoints = CheckpointCallback(
        max(config.checkpoint_freq // n_envs, 1),
        str(log_dir / "checkpoints"),
        name_prefix="model",
        save_vecnormalize=True,
    )
    callbacks = [validation, checkpoints]
    if config.time_limit_minutes:
        callbacks.append(_wall_clock_limit(60.0 * config.time_limit_minutes))
    started, cpu_started = time.time(), time.process_time()
    model.learn(decisions, callback=CallbackList(callbacks), progress_bar=config.progress_bar)
    wall_time, cpu_time = time.time() - started, time.process_time() - cpu_started

    final = validation.score()
    validation.history.append((model.num_timesteps, final))
    out.mkdir(parents=True, exist_ok=True)
    if config.keep == "best" and (log_dir / "best" / "model.zip").is_file():
        with atomic_path(out / "model.zip") as tmp:
            shutil.copy(log_dir / "best" / "model.zip", tmp)
        if (log_dir / "best" / "vecnormalize.pkl").is_file():
            with atomic_path(out / "vecnormalize.pkl") as tmp:
                shutil.copy(log_dir / "best" / "vecnormalize.pkl", tmp)
    else:
        with atomic_path(out / "model.zip") as tmp:
            model.save(tmp)
        if isinstance(env, VecNormalize):
            with atomic_path(out / "vecnormalize.pkl") as tmp:
                env.save(tmp)
    meta: dict[str, Any] = {
        "name": out.name,
        "algo": config.algo,
        "env_id": config.env_id,
        "env_kwargs": hp.env_kwargs,
        "agent": agent,
        "command": config.command,
        "seed": config.seed,
        "timesteps": int(model.num_timesteps),
        "timesteps_requested": int(decisions),
        "n_envs": n_envs,
        "wall_time_s": round(wall_time, 1),
        "cpu_time_s": round(cpu_time, 1),
        "threads": config.threads,
        "kept": config.keep,
        "versions": package_versions(),
        "hyperparams": {
            "policy": hp.policy,
            "policy_kwargs": hp.policy_kwargs,
            "normalize": hp.normalize,
            **{k: v for k, v in hp.algo_kwargs.items()},
        },
        **({"env_mixture": [vars(c) for c in hp.mixture]} if hp.mixture else {}),
        **({"initialized_from": _initial(config.init)} if config.init is not None else {}),
        "validation": {
            "seeds": [seeds[0], seeds[-1]],
            "imc_mean_abs_error": reference,
            "history": [{"timesteps": t, **s} for t, s in validation.history],
        },
    }
    write_text_atomic(out / "metadata.json", json.dumps(meta, indent=2) + "\n")
    record_shipped(out, meta, env_kwargs, seeds)
    return TrainResult(out, meta)


def start_from(model: Any, folder: Path) -> None:
    """Give ``model`` the network of the model folder ``folder`` and its env the folder's normalization statistics.

    Raises ``ValueError`` naming ``folder`` if it holds no ``model.zip`` or one whose network has other shapes.
    """
    folder = Path(folder)
    network = folder / "model.zip"
    if not network.is_file():
        raise ValueError(f"init must be a model folder with model.zip, got {str(folder)!r}")
    try:
        model.set_parameters(str(network), exact_match=True, device=model.device)
    except (RuntimeError, ValueError, KeyError) as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(f"init {str(network)!r} does not fit this run's network: {first}") from None
    env = model.get_env()
    statistics = folder / "vecnormalize.pkl"
    if isinstance(env, VecNormalize) and statistics.is_file():
        saved = VecNormalize.load(str(statistics), env.venv)
        if saved.obs_rms.mean.shape != env.obs_rms.mean.shape:
            raise ValueError(f"init {str(statistics)!r} normalizes {saved.obs_rms.mean.shape} observations, this run's "
                             f"are {env.obs_rms.mean.shape}")  # fmt: skip
        env.obs_rms, env.ret_rms = saved.obs_rms, saved.ret_rms


def _initial(folder: Path) -> dict[str, Any]:
    """The metadata's record of the model folder a run started from."""
    recorded = {"path": str(folder)}
    try:
        meta = json.loads((Path(folder) / "metadata.json").read_text())
        recorded.update({k: meta[k] for k in ("name", "command", "seed", "timesteps") if k in meta})
    except (OSError, ValueError):
        pass
    return recorded


def record_shipped(out: Path, meta: dict[str, Any], env_kwargs: dict, seeds: tuple[int, ...]) -> None:
    """Score the model in ``out`` as shipped and write ``meta`` with it to ``out/metadata.json``.

    Adds the check episode (seed :data:`CHECK_SEED` of the training env, which the tests replay) and the
    validation summary on ``seeds``. ``out`` must hold ``model.zip`` and a ``metadata.json`` that loads.
    """
    shipped = load(str(out), env=design_env(meta["env_id"], meta.get("env_kwargs")))
    result = evaluate(shipped, seeds=(CHECK_SEED,), env_kwargs=env_kwargs)[0]
    meta["check"] = {"seed": CHECK_SEED, "env_id": meta["env_id"], "metrics": result.metrics._asdict()}
    meta["validation"]["shipped"] = summarize(evaluate(shipped, seeds=seeds, env_kwargs=env_kwargs))
    write_text_atomic(out / "metadata.json", json.dumps(meta, indent=2) + "\n")


def training_plan(
    env_id: str, env_kwargs: dict[str, Any], features: HistoryFeatures, wrapper: dict[str, Any]
) -> HorizonPlan | None:
    """The plan an agent decides on ``env_id`` made with ``env_kwargs`` (None unless its ``horizon`` exceeds 1).

    ``wrapper`` holds the plan's arguments of :func:`sbw_gym.wrappers.wrap` (``plan_step``, ``plan_length``,
    ``plan_align``).
    """
    horizon = int({**gym.spec(env_id).kwargs, **env_kwargs}.get("horizon", 1))
    length = wrapper.get("plan_length")
    return horizon_plan(
        horizon, features.decision_period, int(wrapper.get("plan_step", 1)), None if length is None else int(length),
        bool(wrapper.get("plan_align", False)),
    )  # fmt: skip


def run_name(config: TrainConfig, hp: Any | None = None) -> str:
    """The run's name: ``config.name``, the ``out`` folder's name, or ``<algo>-<plain|residual>-s<seed>``.

    ``hp`` is the run's :class:`~agents.training.hyperparams.Hyperparams` (read here if not given):
    its ``env_wrapper`` may name a residual base.
    """
    if config.name or config.out:
        return config.name or config.out.name
    hp = hp or load_hyperparams(config.algo, config.env_id, config.hyperparams)
    kind = "residual" if config.base or hp.wrapper.get("residual") else "plain"
    return f"{config.algo}-{kind}-s{config.seed}"


def _base_name(base: str | None) -> str | None:
    """A residual base as the baselines' policy name where it is one (``"lqr"`` for ``"baselines.factories:lqr"``)."""
    if base is None:
        return None
    from baselines import POLICIES

    names = {entry: name for name, entry in POLICIES.items()}
    return names.get(base, base)


def _design_block(features: HistoryFeatures) -> dict[str, Any]:
    """The metadata's ``agent.design`` block (the form :func:`agents.registry.design_features` reads)."""
    design = {
        "name": "subsampled",
        "history": features.history,
        "action_repeat": features.decision_period,
        "control_period": features.control_period,
    }
    if features.network:
        design["network"] = True
    if features.past:
        design["past"] = features.past
    return design


class _WallClockLimit(BaseCallback):
    """Stops training once ``seconds`` of wall time have passed since training started."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds
        self.started = time.time()

    def _on_training_start(self) -> None:
        self.started = time.time()

    def _on_step(self) -> bool:
        return time.time() - self.started < self.seconds


def _wall_clock_limit(seconds: float) -> BaseCallback:
    """A callback that stops training after ``seconds``."""
    return _WallClockLimit(seconds)
