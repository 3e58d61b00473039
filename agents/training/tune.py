"""``sbw-tune``: Optuna search over an algorithm's hyperparameters on a steer-by-wire env.

::

    sbw-tune --algo sac --trials 20 [--decisions 50000] [--storage sqlite:///runs/tune.db] [--study NAME]
    sbw-tune --algo ppo --trials 40 --workers 4 --storage postgresql://USER@HOST:5432/DB

Each trial trains from the YAML defaults with a sampled subset of settings
and scores the final network on the validation episodes (mean absolute
tracking error, the objective to minimize). The default storage is a local
SQLite file, so nothing has to be started; ``--storage URL`` takes any
database URL Optuna accepts (SQLAlchemy's form; PostgreSQL's through
psycopg2), so several workers share one study: ``--workers N`` starts N
processes here, and ``sbw-tune`` started on other machines with the same
``--storage`` and ``--study`` adds its own. Each worker asks the study for its
next trial's settings, so the sampler learns from every worker's results.
Each trial trains with one torch thread (as ``sbw-train --threads 1``).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import socket
import sys
from pathlib import Path
from typing import Any

from agents.training.hyperparams import ALGOS
from sbw_gym.cli import HelpFormatter
from sbw_gym.features import DEFAULT_HISTORY

__all__ = ["DEFAULT_STORAGE", "main", "objective", "sample_params", "shares"]

DEFAULT_STORAGE = "sqlite:///runs/sbw-tune.db"


def sample_params(trial: Any, algo: str) -> dict[str, Any]:
    """Hyperparameters of one trial: the algorithm's keyword arguments (overriding the YAML's)."""
    params: dict[str, Any] = {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
    }
    if algo in ("sac", "td3", "tqc", "crossq"):
        params["batch_size"] = trial.suggest_categorical("batch_size", [128, 256, 512])
        if algo != "crossq":  # CrossQ has no target networks (batch normalization instead)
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
    parser.add_argument(
        "--trials",
        type=int,
        required=True,
        help="trials this command adds to the study, split over its --workers (a study shared with other "
        "sbw-tune commands gets theirs too)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=1,
        help="processes that run the trials at once here, each with one torch thread and sharing the study "
        "through --storage",
    )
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
    parser.add_argument(
        "--storage",
        default=DEFAULT_STORAGE,
        help="Optuna storage URL, e.g. sqlite:///FILE or postgresql://USER:PASSWORD@HOST:PORT/DATABASE; every "
        "worker that names the same URL and --study works on the same study",
    )
    parser.add_argument("--study", help="study name (default: sbw-<algo>)")
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of each trial's training, and of the sampler (worker i of --workers samples with seed + i)",
    )
    return parser


def shares(trials: int, workers: int) -> list[int]:
    """The trials each of ``workers`` runs so that they add up to ``trials`` (the first ones take the remainder).

    >>> shares(5, 2)
    [3, 2]
    """
    return [trials // workers + (i < trials % workers) for i in range(workers)]


def _study(args: argparse.Namespace, sampler_seed: int) -> Any:
    """The study of ``args`` (created if it does not exist), sampling with ``sampler_seed``."""
    import optuna

    return optuna.create_study(
        study_name=args.study or f"sbw-{args.algo}",
        storage=args.storage,
        load_if_exists=True,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=sampler_seed),
    )


def _work(args: argparse.Namespace, trials: int, worker: int) -> None:
    """Worker ``worker``: run ``trials`` trials of the shared study."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = _study(args, args.seed + worker)
    name = f"{socket.gethostname()}:{os.getpid()}"

    def run(trial: Any) -> float:
        trial.set_user_attr("worker", name)  # which worker ran it (the shared study shows each one's share)
        return objective(trial, args.algo, args.env, args.timesteps, args.eval_episodes, args.seed)

    study.optimize(run, n_trials=trials)


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``sbw-tune``."""
    parser = _parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.trials < 1:
        parser.error(f"--trials must be a whole number >= 1, got {args.trials}")
    if not 1 <= args.workers <= args.trials:
        parser.error(f"--workers must be from 1 to --trials ({args.trials}), got {args.workers}")
    if args.timesteps < 1:
        parser.error(f"--decisions must be a whole number >= 1, got {args.timesteps}")
    if not 1 <= args.eval_episodes <= 50:
        parser.error(f"--eval-episodes must be from 1 to 50 (the validation set), got {args.eval_episodes}")
    try:
        from agents.training.hyperparams import load_hyperparams

        load_hyperparams(args.algo, args.env)
    except (ValueError, FileNotFoundError) as error:
        parser.error(str(error))
    created = None
    if args.storage.startswith("sqlite:///"):
        folder = Path(args.storage.removeprefix("sqlite:///")).parent
        if not folder.exists():
            created = folder
            folder.mkdir(parents=True)
    try:
        study = _study(args, args.seed)  # created once here, so the workers only load it
    except Exception as error:  # a URL that does not parse, a server that does not answer, a missing driver
        if created is not None:
            created.rmdir()
        lines = str(error).strip().splitlines() or [""]
        parser.error(f"--storage {args.storage!r}: cannot open the study: {type(error).__name__}: {lines[0]}")
    if args.workers == 1:
        _work(args, args.trials, 0)
    else:
        context = multiprocessing.get_context("spawn")
        workers = [
            context.Process(target=_work, args=(args, share, i), name=f"sbw-tune-{i}")
            for i, share in enumerate(shares(args.trials, args.workers))
        ]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
        failed = [w.name for w in workers if w.exitcode != 0]
        if failed:
            print(f"sbw-tune: workers {', '.join(failed)} failed (their errors are above)", file=sys.stderr)
            return 1
    best = study.best_trial
    print(f"study {study.study_name}: {len(study.trials)} trials; best mean |e| {best.value:.5f} rad, {best.params}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
