r"""``sbw-train``: the command line of :func:`agents.training.train.train`.

::

    sbw-train --algo ppo --env sbw_gym/SteerByWireRandomPlant-v1 --base lqr --decisions 4000000 --seed 0 \\
        --out agents/models/ppo-residual-lqr
    sbw-train --algo ppo --seeds 0-5 [--ray-address HOST:6379]

It parses its options into a :class:`~agents.training.train.TrainConfig` and
checks them (the hyperparameter file included) before anything is built: a
mistake is one line and exit status 2, and leaves no folder behind. With
``--seeds`` it trains one run per seed as Ray tasks
(:func:`agents.training.seeds.train_runs`).
"""

from __future__ import annotations

import argparse
import difflib
import shlex
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from agents.residual import DEFAULT_BASE
from agents.training.hyperparams import ALGOS
from sbw_gym.cli import HelpFormatter

__all__ = ["THREADS_NOTE", "check", "config_from", "main"]

THREADS_NOTE = (
    "measured fastest on a 2-core machine, where a 16000-decision PPO run of the shipped ppo.yml trained at "
    "503 decisions/s with 1 thread against 53 at torch's default of 2 threads (2353 against 182 per CPU-second)"
)
"""What ``--threads``' help says of its default (docs/scaling-out.md gives the commands)."""

_MAX_EVAL_EPISODES = 50  # agents.training.validation.VALIDATION_SEEDS


def _whole(minimum: int) -> Any:
    """An argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {value}")
        return value

    return parse


def _positive(text: str) -> float:
    """An argparse type: a number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbw-train",
        description="Train an SB3 agent on a steer-by-wire env and save it as a shippable model.",
        epilog="The hyperparameters come from agents/training/hyperparams/<algo>.yml (rl-baselines3-zoo's format); "
        "these options override them. With --seeds, each seed's run trains as a Ray task and its folder "
        "runs/<name>-s<seed> is gathered here, as a single run leaves it.",
        formatter_class=HelpFormatter,
        allow_abbrev=False,  # --seed and --seeds are different options
    )
    parser.add_argument("--algo", required=True, choices=ALGOS, help="the SB3 (or sb3-contrib) algorithm")
    parser.add_argument("--env", default="sbw_gym/SteerByWireRandom-v1", help="the training env id")
    parser.add_argument(
        "--decisions",
        "--timesteps",
        dest="timesteps",
        type=_whole(1),
        metavar="N",
        help="agent decisions to train for, summed over sub-envs (one decision holds decision-period control "
        "steps; the zoo's n_timesteps counts the same); on-policy algorithms round it up to whole rollouts "
        "(default: the YAML's n_timesteps)",
    )
    parser.add_argument("--seed", type=_whole(0), default=0, help="seed of the networks and of the training episodes")
    parser.add_argument(
        "--seeds",
        metavar="SEEDS",
        help="train one run per seed, a range 0-5 or a list 0,2,7, as Ray tasks; each leaves runs/<name>-s<seed> "
        "(instead of --seed, --out and --log-dir)",
    )
    parser.add_argument(
        "--ray-address",
        metavar="ADDRESS",
        help="with --seeds: the Ray cluster to run on, HOST:PORT of `ray start --head` (default: $RAY_ADDRESS, "
        "else a local Ray instance started for the command)",
    )
    parser.add_argument("--out", type=Path, help="folder of the shipped model (default: runs/<name>/model)")
    parser.add_argument(
        "--name", help="model name (default: <algo>-<plain|residual>-s<seed>; with --seeds, <name>-s<seed>)"
    )
    parser.add_argument("--log-dir", type=Path, help="logs, checkpoints, best network (default: runs/<name>)")
    parser.add_argument("--hyperparams", type=Path, help="YAML file (default: agents/training/hyperparams/<algo>.yml)")
    parser.add_argument(
        "--decision-period",
        type=_whole(1),
        help="control periods per decision (default: the YAML's env_wrapper, or 10)",
    )
    parser.add_argument(
        "--n-envs", type=_whole(1), help="sub-envs of the batched training env (default: the YAML's n_envs)"
    )
    parser.add_argument(
        "--residual",
        action="store_true",
        help=f"train a residual agent: its action is a bounded correction (--residual-scale) added to a base "
        f"controller's command; the base is the paper's all-pole IMC ({DEFAULT_BASE}), also over a base the "
        f"YAML names, unless --base names another (--base alone implies --residual; without either, the "
        f"agent is residual only if the YAML's env_wrapper names a residual base)",
    )
    parser.add_argument(
        "--base",
        help="the base controller of a residual agent: a baselines policy name (lqr, imc-allpole, ...) or "
        "module:factory (implies --residual; default: the YAML's env_wrapper residual, if any)",
    )
    parser.add_argument(
        "--residual-scale",
        type=_positive,
        help="bound of the correction, rad (default: the YAML's env_wrapper, or 0.2)",
    )
    parser.add_argument(
        "--action-rate-weight", type=float, help="reward penalty on changes of the decision (training only; default 0)"
    )
    parser.add_argument(
        "--init",
        type=Path,
        metavar="MODEL_DIR",
        help="start from the network (and normalization statistics) of this model folder, e.g. "
        "agents/models/ppo-residual-all: fine-tuning (default: fresh networks); its features (the YAML's history, "
        "past and network) must be this run's",
    )
    parser.add_argument("--eval-freq", type=_whole(1), default=20_000, help="decisions between validations")
    parser.add_argument(
        "--eval-episodes",
        type=_whole(1),
        default=50,
        help=f"validation episodes (1-{_MAX_EVAL_EPISODES}, the fixed validation set)",
    )
    parser.add_argument("--checkpoint-freq", type=_whole(1), default=50_000, help="decisions between checkpoints")
    parser.add_argument(
        "--keep", choices=("final", "best"), default="final", help="network to ship: the last one or the best validated"
    )
    parser.add_argument(
        "--time-limit", type=_positive, help="stop training after this many minutes (then save as usual)"
    )
    parser.add_argument("--no-progress-bar", action="store_true", help="no progress bar")
    parser.add_argument(
        "--threads",
        type=_whole(1),
        default=1,
        help="torch threads of the training process; with --seeds, the CPUs each seed's Ray task reserves (its "
        "torch threads are the CPUs Ray assigns it). Default 1: " + THREADS_NOTE,
    )
    parser.add_argument(
        "--device",
        default="cpu",
        help="torch device: cpu, or cuda / cuda:N if your torch is a CUDA build (the project pins torch's CPU build)",
    )
    return parser


def _config(args: argparse.Namespace, argv: list[str]) -> Any:
    """The :class:`~agents.training.train.TrainConfig` of parsed options ``args`` (``argv`` as recorded)."""
    from agents.training.train import TrainConfig  # SB3 and torch load only once the options parse

    return TrainConfig(
        algo=args.algo,
        env_id=args.env,
        decisions=args.timesteps,
        seed=args.seed,
        out=args.out,
        name=args.name,
        log_dir=args.log_dir,
        hyperparams=args.hyperparams,
        decision_period=args.decision_period,
        n_envs=args.n_envs,
        base=args.base or (DEFAULT_BASE if args.residual else None),
        residual_scale=args.residual_scale,
        action_rate_weight=args.action_rate_weight or 0.0,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        keep=args.keep,
        time_limit_minutes=args.time_limit,
        progress_bar=not args.no_progress_bar,
        device=args.device,
        threads=args.threads,
        init=args.init,
        command=" ".join(["sbw-train", *(shlex.quote(a) for a in argv)]),
    )


def config_from(argv: list[str]) -> object:
    """The :class:`~agents.training.train.TrainConfig` that ``sbw-train argv`` describes."""
    return _config(_parser().parse_args(argv), argv)


def check(config: Any) -> None:
    """Raise ``ValueError`` (or ``FileNotFoundError``) naming what ``config`` gets wrong, before anything is built.

    The env id must be registered, the hyperparameter file must exist and check
    (:func:`~agents.training.hyperparams.load_hyperparams`), its wrapper's feature settings must
    make features, and a residual base must be a baselines policy name or a ``module:factory``.
    """
    import gymnasium as gym

    import sbw_gym  # noqa: F401  (registers the env ids)
    from agents.training.hyperparams import algorithm_kwargs, load_hyperparams

    if config.env_id not in gym.registry:
        ids = [i for i in gym.registry if i.startswith("sbw_gym/")]
        close = difflib.get_close_matches(config.env_id, ids, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; the project's are {', '.join(sorted(ids))}"
        raise ValueError(f"--env {config.env_id!r} is not a registered env id{hint}")
    hp = load_hyperparams(config.algo, config.env_id, config.hyperparams)
    algorithm_kwargs(hp)
    try:  # the features train() will build
        features = hp.features(config.decision_period)
    except ValueError as error:
        raise ValueError(f"{config.hyperparams or config.algo}: env_wrapper: {error}") from None
    base = config.base or hp.wrapper.get("residual")
    if base:
        from baselines import POLICIES

        if base not in POLICIES and ":" not in str(base):
            close = difflib.get_close_matches(str(base), list(POLICIES), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else f"; it takes {', '.join(sorted(POLICIES))}"
            raise ValueError(f"--base must be a baselines policy name or a module:factory, got {base!r}{hint}")
    if hp.correction_filter is not None and not base:
        raise ValueError(
            f"{config.hyperparams or config.algo}: correction_filter filters a residual agent's decisions; "
            "give a residual (env_wrapper's residual or --base)"
        )
    if hp.mixture and config.n_envs is not None and config.n_envs != hp.n_envs:
        raise ValueError(f"--n-envs must be the env_mixture's rows summed, {hp.n_envs}, got {config.n_envs}")
    if config.init is not None and not (Path(config.init) / "model.zip").is_file():
        raise ValueError(f"--init must be a model folder with model.zip, got {str(config.init)!r}")
    if config.init is not None:
        _check_init_features(Path(config.init), features, config.hyperparams or config.algo)


def _check_init_features(init: Path, features: Any, source: object) -> None:
    """A ``ValueError`` where the network of ``init`` sees other features than ``features``, this run's."""
    from agents.registry import ModelFileError, design_features, read_metadata

    try:
        design = read_metadata(str(init)).get("agent", {}).get("design")
    except ModelFileError:
        return  # a folder without readable metadata: the network's own shapes decide, in train()
    if not isinstance(design, dict):
        return
    theirs = design_features(design)
    if theirs.size != features.size:
        raise ValueError(
            f"--init {str(init)!r} sees {theirs.size} features (history {theirs.history}, past {theirs.past}, "
            f"network {theirs.network}), this run's env_wrapper in {source} makes {features.size} (history "
            f"{features.history}, past {features.past}, network {features.network}): give it the same settings"
        )


def _without(argv: list[str], options: tuple[str, ...]) -> list[str]:
    """``argv`` without ``options`` and their values (``--opt value`` and ``--opt=value``)."""
    kept, skip = [], False
    for token in argv:
        if skip:
            skip = False
        elif token in options:
            skip = True
        elif not token.startswith(tuple(f"{o}=" for o in options)):
            kept.append(token)
    return kept


def _seed_configs(args: argparse.Namespace, argv: list[str]) -> list[Any]:
    """One config per seed of ``--seeds``, each recording the single ``sbw-train`` command that makes its run."""
    import importlib.util

    from agents.training.seeds import parse_seeds
    from agents.training.train import run_name

    if importlib.util.find_spec("ray") is None:
        raise ValueError("--seeds runs its seeds through Ray, which is not installed: pip install 'sbw-gym[ray]'")
    if args.out or args.log_dir:
        raise ValueError("--out and --log-dir name one run's folders; with --seeds each run is runs/<name>-s<seed>")
    base_argv = _without(argv, ("--seeds", "--ray-address", "--seed", "--name", "--out", "--log-dir"))
    configs = []
    for seed in parse_seeds(args.seeds):
        seed_argv = [*base_argv, "--seed", str(seed)]
        config = _config(_replace_args(args, seed=seed, name=None), seed_argv)
        name = f"{args.name}-s{seed}" if args.name else run_name(config)
        if args.name:
            seed_argv += ["--name", name]
        configs.append(replace(_config(_replace_args(args, seed=seed, name=name), seed_argv), progress_bar=False))
    return configs


def _replace_args(args: argparse.Namespace, **changes: Any) -> argparse.Namespace:
    """A copy of ``args`` with ``changes``."""
    return argparse.Namespace(**{**vars(args), **changes})


def _train_seeds(args: argparse.Namespace, configs: list[Any]) -> int:
    """Train ``configs`` through Ray; print each run's line and the commands that take the set. 1 if any failed."""
    from agents.training.seeds import train_runs

    outcomes = train_runs(configs, address=args.ray_address, threads=args.threads)
    done = [o for o in outcomes if o.error is None]
    failed = [o for o in outcomes if o.error is not None]
    names = ", ".join(o.name for o in failed)
    print(f"{len(done)} of {len(outcomes)} runs done" + (f"; failed: {names}" if failed else ""))
    if done:
        folders = " ".join(str(o.run_dir) for o in done)
        models = ",".join(str(o.run_dir / "model") for o in done)
        group = args.name or done[0].name.rsplit("-s", 1)[0]
        print(f"select their networks: python -m agents.training.selection {folders}")
        print(f"score them as one group: python -m research.per_scenario --seeds {group}={models}")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``sbw-train``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.seeds is None and args.ray_address:
            raise ValueError("--ray-address runs the seeds of --seeds on a Ray cluster; name them with --seeds")
        if args.eval_episodes > _MAX_EVAL_EPISODES:
            raise ValueError(f"--eval-episodes must be from 1 to {_MAX_EVAL_EPISODES}, got {args.eval_episodes}")
        configs = _seed_configs(args, argv) if args.seeds is not None else [_config(args, argv)]
        check(configs[0])
    except (ValueError, FileNotFoundError) as error:
        parser.error(str(error))
    if args.seeds is not None:
        try:
            return _train_seeds(args, configs)
        except ValueError as error:  # a run folder already there, or --threads more than a node has
            parser.error(str(error))
    from agents.training.train import train

    result = train(configs[0])
    meta = result.metadata
    shipped = meta["validation"]["shipped"]
    print(
        f"saved {meta['name']} to {result.out}: {meta['timesteps']} decisions in {meta['wall_time_s']:.0f} s "
        f"on {meta['threads']} torch thread(s) (--threads); "
        f"validation mean |e| {shipped['mean_abs_error']:.5f} rad"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
