"""``sbw-tune``: Optuna search over an algorithm's hyperparameters on a steer-by-wire env.

::

    sbw-tune --algo sac --trials 20 [--decisions 50000] [--storage sqlite:///runs/tune.db] [--study NAME]

Each trial trains from the YAML defaults with a sampled subset of settings
and scores the final network on the validation episodes (mean absolute
tracking error, the objective to minimize). The default storage is a local
SQLite file, so nothing has to be started; ``--storage URL`` takes any
database URL Optuna accepts, so many machines can run trials of one study
as Optuna workers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from agents.training.hyperparams import ALGOS
from sbw_gym.cli import HelpFormatter
from sbw_gym.features import DEFAULT_HISTORY

__all__ = ["DEFAULT_STORAGE", "main", "objective", "sample_params"]

DEFAULT_STORAGE = "sqlite:///runs/sbw-tune.db"


def sample_params(trial: Any, algo: str) -> dict[str, Any]:
    """Hyperparameters of one trial: the algorithm's keyword arguments (overriding the YAML's)."""
    params: dict[str, Any] = {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
    }
    if algo in ("sac", "td3", "tqc"):
        params["batch_size"] = trial.suggest_categorical("batch_size", [128, 256, 512])
        params["tau"] = trial.suggest_categorical("tau", [0.005, 0.01, 0.02])
        params["gradient_steps"] = trial.suggest_categorical("gradient_steps", [1, 2, 4])
    else:
        params["n_epochs"] = trial.suggest_categorical("n_epochs", [5, 10, 20])
        params["gae_lambda"] = trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98])
        params["clip_range"] = trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3])
    params["decision_period"] = trial.suggest_categorical("decision_period", [5, 10, 15])
    return params


def objective(trial: Any, algo: str, env_id: str, timesteps: int, eval_episodes: int, seed: int) -> float:
    """Train one trial's agent and return its validation mean absolute error (rad)."""
    import gymnasium as gym
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.algorithms import algorithm_class
    from agents.policy import AgentPolicy
    from agents.training.hyperparams import algorithm_kwargs, load_hyperparams
    from agents.training.train import build_env, seed_training_env
    from agents.training.validation import VALIDATION_SEEDS, summarize
    from sbw_gym.evaluation import evaluate
    from sbw_gym.features import HistoryFeatures

    torch.set_num_threads(1)
    hp = load_hyperparams(algo, env_id)
    params = sample_params(trial, algo)
    decision_period = params.pop("decision_period")
    history = int(hp.wrapper.get("history", DEFAULT_HISTORY))
    features = HistoryFeatures(history - history % decision_period, decision_period)
    env = build_env(env_id, hp.n_envs, features, hp.env_kwargs)
    if hp.normalize:
        env = VecNormalize(env, gamma=params["gamma"], **hp.normalize)
    kwargs = {**algorithm_kwargs(hp), **params}
    if "learning_starts" in kwargs:
        kwargs["learning_starts"] = min(int(kwargs["learning_starts"]), timesteps // 4)
    if "n_steps" in kwargs:
        kwargs["n_steps"] = min(int(kwargs["n_steps"]), max(timesteps // hp.n_envs, 8))
        kwargs["batch_size"] = min(int(kwargs.get("batch_size", 64)), kwargs["n_steps"] * hp.n_envs)
    model = algorithm_class(algo)(
        hp.policy, env, seed=seed, policy_kwargs=hp.policy_kwargs, verbose=0, device="cpu", **kwargs
    )
    seed_training_env(model, seed)
    model.learn(timesteps)
    normalize = None
    if isinstance(env, VecNormalize):
        normalize = (env.obs_rms.mean, env.obs_rms.var, float(env.clip_obs), float(env.epsilon))
    policy = AgentPolicy(model.policy, features, normalize)
    env_kwargs = {**gym.spec(env_id).kwargs, **hp.env_kwargs}
    results = evaluate(policy, seeds=VALIDATION_SEEDS[:eval_episodes], env_kwargs=env_kwargs)
    return summarize(results)["mean_abs_error"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbw-tune",
        description=__doc__.split("\n\n")[0].replace("``", ""),
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--algo", required=True, choices=ALGOS, help="the algorithm to tune")
    parser.add_argument("--env", default="sbw_gym/SteerByWireRandom-v1", help="the training env id")
    parser.add_argument("--trials", type=int, required=True, help="trials this worker runs")
    parser.add_argument(
        "--decisions",
        "--timesteps",
        dest="timesteps",
        type=int,
        default=50_000,
        metavar="N",
        help="training decisions per trial",
    )
    parser.add_argument("--eval-episodes", type=int, default=20, help="validation episodes that score a trial")
    parser.add_argument("--storage", default=DEFAULT_STORAGE, help="Optuna storage URL")
    parser.add_argument("--study", help="study name (default: sbw-<algo>)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampler and of each trial's training")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``sbw-tune``."""
    import optuna

    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    if args.trials < 1:
        raise ValueError(f"--trials must be >= 1, got {args.trials}")
    if args.storage.startswith("sqlite:///"):
        Path(args.storage.removeprefix("sqlite:///")).parent.mkdir(parents=True, exist_ok=True)
    study = optuna.create_study(
        study_name=args.study or f"sbw-{args.algo}",
        storage=args.storage,
        load_if_exists=True,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=args.seed),
    )
    study.optimize(
        lambda trial: objective(trial, args.algo, args.env, args.timesteps, args.eval_episodes, args.seed),
        n_trials=args.trials,
    )
    best = study.best_trial
    print(f"study {study.study_name}: {len(study.trials)} trials; best mean |e| {best.value:.5f} rad, {best.params}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
