r"""``sbw-train``: the command line of :func:`agents.training.train.train`.

::

    sbw-train --algo ppo --env sbw_gym/SteerByWireRandomPlant-v1 --base lqr --decisions 4000000 --seed 0 \\
        --out agents/models/ppo-residual-lqr

It only parses its options into a :class:`~agents.training.train.TrainConfig`.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from agents.residual import DEFAULT_BASE
from agents.training.hyperparams import ALGOS
from sbw_gym.cli import HelpFormatter

__all__ = ["config_from", "main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="sbw-train",
        description="Train an SB3 agent on a steer-by-wire env and save it as a shippable model.",
        epilog="The hyperparameters come from agents/training/hyperparams/<algo>.yml (rl-baselines3-zoo's format); "
        "these options override them.",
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
    parser.add_argument("--hyperparams", type=Path, help="YAML file (default: agents/training/hyperparams/<algo>.yml)")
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


def config_from(argv: list[str]) -> object:
    """The :class:`~agents.training.train.TrainConfig` that ``sbw-train argv`` describes."""
    from agents.training.train import TrainConfig  # SB3 and torch load only once the options parse

    args = _parser().parse_args(argv)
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
        command=" ".join(["sbw-train", *(shlex.quote(a) for a in argv)]),
    )


def main(argv: list[str] | None = None) -> int:
    """Console entry point of ``sbw-train``."""
    from agents.training.train import train

    result = train(config_from(list(sys.argv[1:] if argv is None else argv)))
    meta = result.metadata
    shipped = meta["validation"]["shipped"]
    print(
        f"saved {meta['name']} to {result.out}: {meta['timesteps']} decisions in {meta['wall_time_s']:.0f} s; "
        f"validation mean |e| {shipped['mean_abs_error']:.5f} rad, max |e| {shipped['max_abs_error']:.5f} rad"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
