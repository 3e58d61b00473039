r"""``sbw-train``: train an SB3 agent on a steer-by-wire env and save it as a shippable model.

::

    sbw-train --algo sac --env sbw_gym/SteerByWireRandom-v1 --timesteps 120000 --seed 0 \\
        --out agents/models/sac-plain [--residual | --base lqr] [--decision-period 10] [--init DIR]

The hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-baselines3-zoo
format, the zoo trains from the same file); command-line flags override them. The
agent sees the env through the wrappers the YAML's ``env_wrapper`` names
(:func:`sbw_gym.wrappers.wrap`: decision period, history features, residual base),
applied here to a batched env (:class:`agents.vec_env.SB3VecEnv`). ``--timesteps``
counts the agent's decisions summed over sub-envs, as the zoo's ``n_timesteps``
counts steps of the wrapped env. The run's logs (TensorBoard, CSV),
checkpoints and best network go to ``--log-dir`` (default ``runs/<name>``); the
output folder gets what is shipped: ``model.zip`` (the final network, or the best
with ``--keep best``), ``vecnormalize.pkl`` and ``metadata.json`` (command, seed,
timesteps, wall time, package versions, validation metrics and the metrics of
the check episode that the tests replay).
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import sys
import time
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import numpy as np

from agents.hyperparams import ALGOS, Hyperparams, load_hyperparams
from sbw_gym.cli import HelpFormatter
from sbw_gym.features import HistoryFeatures
from sbw_gym.files import atomic_path, write_text_atomic

__all__ = ["CHECK_SEED", "TRAINING_SEEDS", "build_env", "main", "package_versions", "seed_training_env", "train"]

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
) -> Any:
    """The training env: the project's vector env behind the SB3 adapter."""
    import gymnasium as gym

    from agents.residual import base_controller
    from agents.vec_env import SB3VecEnv

    venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    controller = base_controller(venv, base) if base else None
    env = SB3VecEnv(
        venv, features, base=controller, residual_scale=residual_scale or 0.2, action_rate_weight=action_rate_weight
    )
    if seed is not None:
        env.seed(seed)
    return env


def seed_training_env(model: Any, seed: int) -> None:
    """Seed ``model``'s env with the training seeds of run ``seed`` (:data:`TRAINING_SEEDS`).

    Called after the model is built, since SB3's set-up seeds the env with the model's own seed.
    """
    model.get_env().seed(TRAINING_SEEDS + 1000 * seed)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbw-train",
        description=__doc__.split("\n\n")[0].replace("``", ""),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--algo", required=True, choices=ALGOS, help="the SB3 (or sb3-contrib) algorithm")
    parser.add_argument("--env", default="sbw_gym/SteerByWireRandom-v1", help="the training env id")
    parser.add_argument(
        "--decisions",
        "--timesteps",
        dest="timesteps",
        type=int,
        metavar="N",
        help="agent decisions to train for, summed over sub-envs (one decision holds decision-period control "
        "steps; the zoo's n_timesteps counts the same); on-policy algorithms round it up to whole rollouts "
        "(default: the YAML's n_timesteps)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the networks and of the training episodes")
    parser.add_argument("--out", type=Path, help="folder of the shipped model (default: runs/<name>/model)")
    parser.add_argument("--name", help="model name (default: <algo>-<plain|residual>-s<seed>)")
    parser.add_argument("--log-dir", type=Path, help="logs, checkpoints, best network (default: runs/<name>)")
    parser.add_argument("--hyperparams", type=Path, help="YAML file (default: agents/hyperparams/<algo>.yml)")
    parser.add_argument(
        "--decision-period", type=int, help="control periods per decision (default: the YAML's env_wrapper, or 10)"
    )
    parser.add_argument("--n-envs", type=int, help="sub-envs of the batched training env (default: the YAML's)")
    parser.add_argument("--residual", action="store_true", help="correct the paper's IMC (all-pole)")
    parser.add_argument(
        "--base",
        help="baselines policy name or module:factory a residual agent corrects (implies --residual; "
        "default: the YAML's env_wrapper residual, if any)",
    )
    parser.add_argument(
        "--residual-scale", type=float, help="bound of the correction (default: the YAML's env_wrapper, or 0.2)"
    )
    parser.add_argument(
        "--action-rate-weight", type=float, help="reward penalty on changes of the decision (training only; default 0)"
    )
    parser.add_argument(
        "--init",
        type=Path,
        help="go on from this trained model's network and normalization (its exploration std starts afresh "
        "at the YAML's log_std_init); same algorithm, design, base, correction bound and normalization",
    )
    parser.add_argument("--eval-freq", type=int, default=20_000, help="decisions between validations")
    parser.add_argument("--eval-episodes", type=int, default=50, help="validation episodes")
    parser.add_argument("--checkpoint-freq", type=int, default=50_000, help="decisions between checkpoints")
    parser.add_argument(
        "--keep", choices=("final", "best"), default="final", help="network to ship: the last one or the best validated"
    )
    parser.add_argument("--time-limit", type=float, help="stop training after this many minutes (then save as usual)")
    parser.add_argument("--no-progress-bar", action="store_true", help="no progress bar")
    parser.add_argument("--device", default="cpu", help="torch device (the project's machines have CPUs only)")
    return parser


def linear_schedule(initial: float) -> Any:
    """The zoo's ``lin_<value>``: ``value`` at the start of training, falling linearly to 0 at the end."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def _schedule(key: str, value: str) -> Any:
    """The linear schedule that a zoo string ``lin_<number>`` names, or a ``ValueError`` naming ``key``."""
    try:
        if value.startswith("lin_"):
            return linear_schedule(float(value[len("lin_") :]))
    except ValueError:
        pass
    raise ValueError(f"{key} must be a number or 'lin_<number>' (the zoo's linear schedule), got {value!r}")


def _algo_kwargs(hp: Hyperparams, n_actions: int = 1) -> dict[str, Any]:
    kwargs = dict(hp.algo_kwargs)
    for key in ("learning_rate", "clip_range"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = _schedule(key, kwargs[key])
    noise_type = kwargs.pop("noise_type", None)
    noise_std = float(kwargs.pop("noise_std", 0.1))
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        noise = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}[noise_type]
        kwargs["action_noise"] = noise(mean=np.zeros(n_actions), sigma=noise_std * np.ones(n_actions))
    return kwargs


def train(args: argparse.Namespace, argv: list[str]) -> dict[str, Any]:
    """Run one training as described by the parsed command line; returns the metadata written."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize

    from agents import warm_start
    from agents.algorithms import algorithm_class
    from agents.policy import AgentPolicy
    from agents.residual import DEFAULT_BASE, base_controller, design_env
    from agents.validation import VALIDATION_SEEDS, ValidationCallback, summarize
    from sbw_gym.evaluation import evaluate

    torch.set_num_threads(1)
    hp = load_hyperparams(args.algo, args.env, args.hyperparams)
    wrapper = hp.wrapper
    features = HistoryFeatures(
        history=int(wrapper.get("history", 150)),
        decision_period=args.decision_period or int(wrapper.get("decision_period", 10)),
    )
    base = _base_name(args.base or (DEFAULT_BASE if args.residual else None) or wrapper.get("residual"))
    scale = args.residual_scale if args.residual_scale is not None else wrapper.get("residual_scale", 0.2)
    residual_scale = float(scale) if base else 0.0
    action_rate_weight = args.action_rate_weight or 0.0
    n_envs = args.n_envs or hp.n_envs
    timesteps = args.timesteps or hp.n_timesteps
    rollout = int(hp.algo_kwargs.get("n_steps", 1)) * n_envs if args.algo in ("ppo", "recurrentppo") else 1
    timesteps = -(-timesteps // rollout) * rollout  # whole rollouts: the progress bar ends at its total
    kind = "residual" if base else "plain"
    name = args.name or (args.out.name if args.out else f"{args.algo}-{kind}-s{args.seed}")
    log_dir = args.log_dir or Path("runs") / name
    out = args.out or log_dir / "model"
    log_dir.mkdir(parents=True, exist_ok=True)

    agent = {
        "design": _design_block(features),
        "base": base,
        "residual_scale": residual_scale,
        "action_rate_weight": action_rate_weight,
        "normalize_obs": bool(hp.normalize and hp.normalize.get("norm_obs", True)),
    }
    init_meta = warm_start.check_compatible(args.init, args.algo, agent) if args.init else None
    env = build_env(
        args.env, n_envs, features, hp.env_kwargs, residual_scale, base, action_rate_weight=action_rate_weight
    )
    if hp.normalize and args.init:
        env = warm_start.load_normalization(args.init, env)
    elif hp.normalize:
        env = VecNormalize(env, gamma=float(hp.algo_kwargs.get("gamma", 0.99)), **hp.normalize)
    algo_class = algorithm_class(args.algo)
    model = algo_class(
        hp.policy,
        env,
        seed=args.seed,
        device=args.device,
        policy_kwargs=hp.policy_kwargs,
        verbose=0,
        **_algo_kwargs(hp),
    )
    if args.init:
        warm_start.load_weights(model, args.init, args.algo, hp.policy_kwargs.get("log_std_init"))
    seed_training_env(model, args.seed)
    model.set_logger(configure(str(log_dir), ["csv", "tensorboard", "log"]))

    import gymnasium as gym

    env_kwargs = {**gym.spec(args.env).kwargs, **hp.env_kwargs}

    def make_policy(network: object, normalize: tuple | None) -> AgentPolicy:
        design = design_env(args.env, hp.env_kwargs)
        controller = base_controller(design, base) if base else None
        return AgentPolicy(network, features, normalize, design, controller, residual_scale or 0.2, name)

    seeds = VALIDATION_SEEDS[: args.eval_episodes]
    reference = None
    try:
        imc = base_controller(design_env(args.env, hp.env_kwargs), DEFAULT_BASE)
        reference = summarize(evaluate(imc, seeds=seeds, env_kwargs=env_kwargs))["mean_abs_error"]
    except (ImportError, ValueError):
        pass
    validation = ValidationCallback(
        make_policy, env_kwargs, eval_freq=args.eval_freq, seeds=seeds, best_path=log_dir / "best", reference=reference
    )
    checkpoints = CheckpointCallback(
        max(args.checkpoint_freq // n_envs, 1),
        str(log_dir / "checkpoints"),
        name_prefix="model",
        save_vecnormalize=True,
    )
    callbacks = [validation, checkpoints]
    if args.time_limit:
        callbacks.append(_wall_clock_limit(60.0 * args.time_limit))
    started = time.time()
    model.learn(timesteps, callback=CallbackList(callbacks), progress_bar=not args.no_progress_bar)
    wall_time = time.time() - started

    final = validation.score()
    validation.history.append((model.num_timesteps, final))
    out.mkdir(parents=True, exist_ok=True)
    if args.keep == "best" and (log_dir / "best" / "model.zip").is_file():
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
        "algo": args.algo,
        "env_id": args.env,
        "env_kwargs": hp.env_kwargs,
        "agent": agent,
        "command": " ".join(["sbw-train", *(shlex.quote(a) for a in argv)]),
        "seed": args.seed,
        "timesteps": int(model.num_timesteps),
        "timesteps_requested": int(timesteps),
        "n_envs": n_envs,
        "wall_time_s": round(wall_time, 1),
        "kept": args.keep,
        **({"init": {"from": str(args.init), "timesteps": init_meta.get("timesteps")}} if init_meta else {}),
        "versions": package_versions(),
        "hyperparams": {
            "policy": hp.policy,
            "policy_kwargs": hp.policy_kwargs,
            "normalize": hp.normalize,
            **{k: v for k, v in hp.algo_kwargs.items()},
        },
        "validation": {
            "seeds": [seeds[0], seeds[-1]],
            "imc_mean_abs_error": reference,
            "history": [{"timesteps": t, **s} for t, s in validation.history],
        },
    }
    write_text_atomic(out / "metadata.json", json.dumps(meta, indent=2) + "\n")

    from agents.registry import load

    shipped = load(str(out), env=None)
    result = evaluate(shipped, seeds=(CHECK_SEED,), env_kwargs=env_kwargs)[0]
    meta["check"] = {"seed": CHECK_SEED, "env_id": args.env, "metrics": result.metrics._asdict()}
    meta["validation"]["shipped"] = summarize(evaluate(shipped, seeds=seeds, env_kwargs=env_kwargs))
    write_text_atomic(out / "metadata.json", json.dumps(meta, indent=2) + "\n")
    return meta


def _base_name(base: str | None) -> str | None:
    """A residual base as the baselines' policy name where it is one (``"lqr"`` for ``"baselines.factories:lqr"``)."""
    if base is None:
        return None
    from baselines import POLICIES

    names = {entry: name for name, entry in POLICIES.items()}
    return names.get(base, base)


def _design_block(features: HistoryFeatures) -> dict[str, Any]:
    """The metadata's ``agent.design`` block (the form :func:`agents.registry.design_features` reads)."""
    return {
        "name": "subsampled",
        "history": features.history,
        "action_repeat": features.decision_period,
        "control_period": features.control_period,
    }


def _wall_clock_limit_class() -> type:
    from stable_baselines3.common.callbacks import BaseCallback

    class WallClockLimit(BaseCallback):
        """Stops training once ``seconds`` of wall time have passed since training started."""

        def __init__(self, seconds: float) -> None:
            super().__init__()
            self.seconds = seconds
            self.started = time.time()

        def _on_training_start(self) -> None:
            self.started = time.time()

        def _on_step(self) -> bool:
            return time.time() - self.started < self.seconds

    return WallClockLimit


def _wall_clock_limit(seconds: float) -> object:
    """A callback that stops training after ``seconds`` (its class is made lazily, keeping SB3 out of import time)."""
    return _wall_clock_limit_class()(seconds)


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``sbw-train``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    meta = train(args, argv)
    shipped = meta["validation"]["shipped"]
    print(
        f"saved {meta['name']}: {meta['timesteps']} timesteps in {meta['wall_time_s']:.0f} s; validation mean "
        f"|e| {shipped['mean_abs_error']:.5f} rad, max |e| {shipped['max_abs_error']:.5f} rad"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
