r"""Where the every-condition agent loses on the jitter group, and whether taking its steady correction away helps.

::

    python -m research.agents_v3.steady_correction [--episodes 24] > research/agents_v3/steady-correction.md

Three tables (markdown):

1. The leaderboard's jitter group (``jitter/random/90+-30ms``, its 16 seeds; a
   diagnosis only, nothing here is selected on it): per episode, the mean error
   of the shipped ``ppo-residual-every``, of its base alone
   (``lqr_gentle_delay_estimate_wide``) and of ``lqr-gentle`` (the group's best
   classical controller), and the kind of reference.
2. The episodes where the agent is more than 1.3 times ``lqr-gentle``: the error
   and the total current in the last 2 s, where the reference is held.
3. Two acting-time changes that take the network's steady correction away, on
   the first ``--episodes`` validation episodes
   (``agents.training.selection.SELECTION_SEEDS``) of the randomized-delay,
   jitter, network and randomized-everything ids and of long holds (120-165 ms,
   the paper's friction), as ratios to ``lqr-delay-estimate``: a washout (the
   decisions minus their first-order low-pass of time constant T, so a constant
   correction fades with T) and a hold fade (once the reference has been held
   for A seconds the correction decays with time constant T).
"""

from __future__ import annotations

import argparse
import functools
import sys

import gymnasium as gym
import numpy as np

from agents.registry import load_own
from agents.smoothing import CorrectionFilter, FilterState
from agents.supervisor import HoldSupervisor, SupervisorState
from agents.training.selection import SELECTION_SEEDS, episode_errors

AGENT = "ppo-residual-every"
BEST = "lqr-delay-estimate"
WASHOUTS = (0.5, 1.0, 2.0, 4.0)
FADES = ((0.3, 0.3), (0.3, 1.0), (0.6, 0.3), (0.6, 1.0), (1.0, 0.5))
IDS = (
    ("`SteerByWireRandom-v1`", "SteerByWireRandom-v1", {}),
    ("`SteerByWireJitter-v1`", "SteerByWireJitter-v1", {}),
    ("`SteerByWireNetwork-v1`", "SteerByWireNetwork-v1", {}),
    ("`SteerByWireRandomAll-v1`", "SteerByWireRandomAll-v1", {}),
    ("long holds (120-165 ms, the paper's friction)", "SteerByWireRandom-v1",
     {"delay": (0.12, 0.165), "friction": "coulomb"}),
)  # fmt: skip


class _WashoutState(FilterState):
    def smooth(self, due: np.ndarray, decisions: np.ndarray) -> None:
        self.value[due] += self.weight * (decisions[due] - self.value[due])
        decisions[due] -= self.value[due]


class Washout(CorrectionFilter):
    """The decisions minus their low-pass: a constant correction fades with ``time_constant``."""

    def state(self, num_envs: int, decision_time: float) -> FilterState:
        return _WashoutState(self, num_envs, decision_time)


class _FadeState(SupervisorState):
    def __init__(self, settings: FadingSupervisor, num_envs: int, decision_time: float) -> None:
        super().__init__(settings, num_envs, decision_time)
        self.after, self.fade = settings.after, settings.fade

    def supervise(self, reference: np.ndarray, due: np.ndarray, decisions: np.ndarray) -> None:
        super().supervise(reference, due, decisions)
        held = due & (self.held_for > self.after)
        decisions[held] *= np.exp(-(self.held_for[held] - self.after) / self.fade)


class FadingSupervisor(HoldSupervisor):
    """The shipped hold supervisor; then, once the reference is held past ``after`` s, the correction decays."""

    def __init__(self, after: float, fade: float) -> None:
        super().__init__()
        object.__setattr__(self, "after", after)
        object.__setattr__(self, "fade", fade)

    def state(self, num_envs: int, decision_time: float) -> SupervisorState:
        return _FadeState(self, num_envs, decision_time)


def _own(env: object, supervisor: HoldSupervisor | None = None, smoothing: CorrectionFilter | None = None) -> object:
    policy = load_own(AGENT, env)
    if supervisor is not None:
        policy.supervisor = supervisor
    policy.correction_filter = smoothing
    return policy


def jitter_tables() -> list[str]:
    """Tables 1 and 2, on the leaderboard's jitter group."""
    import agents
    from baselines import make_policy
    from baselines.factories import lqr_gentle_delay_estimate_wide
    from leaderboard.suite import get_suite
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    (scenario,) = [s for s in get_suite("sbw-suite").scenarios if s.group == "jitter"]
    seeds = list(scenario.seeds)
    builds = {
        f"`{AGENT}`": functools.partial(agents.load, AGENT),
        "its base alone": lqr_gentle_delay_estimate_wide,
        "`lqr-gentle`": functools.partial(make_policy, "lqr-gentle"),
    }
    runs = {}
    for name, build in builds.items():
        env = SteerByWireVectorEnv(num_envs=len(seeds), **scenario.env_kwargs())
        runs[name] = evaluate(build(env), env=env, seeds=seeds, record=True)
    names = list(builds)
    lines = [f"### The jitter group's episodes (`{scenario.name}`)", "",
             "| seed | reference | " + " | ".join(f"{n} (mrad)" for n in names) + " | agent / `lqr-gentle` |",
             "|---:|---|" + "---:|" * (len(names) + 1)]  # fmt: skip
    losses = []
    for i, seed in enumerate(seeds):
        errors = [1e3 * runs[n][i].metrics.mean_abs_error for n in names]
        reference = runs[names[0]][i].trajectory.reference
        moves = np.abs(np.diff(reference)) > 1e-9
        kind = "steps and holds" if moves.mean() < 0.01 else "continuous"
        lines.append(f"| {seed} | {kind}, up to {np.abs(reference).max():.3f} rad | "
                     + " | ".join(f"{e:.2f}" for e in errors) + f" | {errors[0] / errors[2]:.2f} |")  # fmt: skip
        if errors[0] > 1.3 * errors[2]:
            losses.append(i)
    means = [1e3 * np.mean([r.metrics.mean_abs_error for r in runs[n]]) for n in names]
    lines.append("| mean | | " + " | ".join(f"{m:.3f}" for m in means) + f" | {means[0] / means[2]:.3f} |")
    lines += ["", "### Where the agent is more than 1.3 times `lqr-gentle`: the last 2 s", "",
              "| seed | " + " | ".join(f"{n}: error (mrad), current (A)" for n in names) + " |",
              "|---:|" + "---|" * len(names)]  # fmt: skip
    for i in losses:
        cells = []
        for n in names:
            t = runs[n][i].trajectory
            tail = t.time >= t.time[-1] - 2.0
            error = 1e3 * np.abs(t.reference[tail] - t.angle[tail]).mean()
            cells.append(f"{error:.2f}, {t.current[tail].mean():+.2f}")
        lines.append(f"| {seeds[i]} | " + " | ".join(cells) + " |")
    if not losses:
        lines.append("| none | " + " | ".join("" for _ in names) + " |")
    return lines


def validation_table(episodes: int) -> list[str]:
    """Table 3: the washouts and the hold fades on validation episodes."""
    from baselines import make_policy

    seeds = list(SELECTION_SEEDS[:episodes])
    variants = [("as shipped", None, None)]
    variants += [(f"washout {t:g} s", None, Washout(t)) for t in WASHOUTS]
    variants += [(f"fade after {a:g} s, {t:g} s", FadingSupervisor(a, t), None) for a, t in FADES]
    lines = [f"### Taking the steady correction away: mean error over `{BEST}`'s, {len(seeds)} validation episodes "
             f"per case (seeds {seeds[0]}-{seeds[-1]})", "",
             "| case | " + " | ".join(v[0] for v in variants) + " |", "|---|" + "---:|" * len(variants)]  # fmt: skip
    for label, env_id, extra in IDS:
        kwargs = {**gym.spec(f"sbw_gym/{env_id}").kwargs, **extra}
        best = episode_errors(functools.partial(make_policy, BEST), kwargs, seeds)[0].mean()
        cells = []
        for _, supervisor, smoothing in variants:
            build = functools.partial(_own, supervisor=supervisor, smoothing=smoothing)
            cells.append(f"{episode_errors(build, kwargs, seeds)[0].mean() / best:.3f}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def main(argv: list[str] | None = None) -> int:
    """Print the tables."""
    import torch

    torch.set_num_threads(1)
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=24)
    args = parser.parse_args(argv)
    if not 1 <= args.episodes <= len(SELECTION_SEEDS):
        parser.error(f"--episodes must be 1-{len(SELECTION_SEEDS)}, got {args.episodes}")
    print(f"`python -m research.agents_v3.steady_correction {' '.join(argv)}`".replace(" `", "`"))
    print()
    print("\n".join([*jitter_tables(), "", *validation_table(args.episodes)]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
