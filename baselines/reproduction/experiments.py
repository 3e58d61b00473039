"""The runs behind every figure and table, each through ``sbw_gym.evaluation.evaluate``.

Every controller comes from :data:`baselines.POLICIES` (designed from the
env's nominal model, so tuned at the nominal delay), and every run is
seeded, so the whole study regenerates identically.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from baselines import POLICIES, make_policy
from sbw_gym.evaluation import Trajectory, evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "BENCH_INPUTS",
    "PAPER_CONTROLLERS",
    "VARIANTS",
    "ControllerBank",
    "Run",
    "Study",
    "run_study",
]

#: The paper's controllers, in its order.
PAPER_CONTROLLERS = ("imc-allpole", "imc-nodelay", "pid", "imc-pade", "imc-taylor")
#: The bench inputs of Tables 5 and 6.
BENCH_INPUTS = ("bench-ramp", "bench-sine", "bench-chirp")
#: Plant variants of the simulation study: the paper's plant, and the same without Coulomb friction
#: (to tell what friction does to each claim).
VARIANTS: dict[str, dict] = {"nominal": {}, "no friction": {"friction": False}}

SIM_ID = "sbw_gym/SteerByWire-v1"
BENCH_ID = "sbw_gym/SteerByWireBench-v1"


@dataclass(frozen=True)
class Run:
    """A controller's metrics on one setting (averaged over its seeds)."""

    max_error: float
    mean_error: float
    peak_current: float  # the largest |commanded current| of any episode (A)
    saturation_fraction: float
    final_error: float = float("nan")  # |r - delta| at the episode's last sample (rad), recorded runs only
    trajectory: Trajectory | None = None


@dataclass
class Study:
    """Everything the report and figures need."""

    controllers: tuple[str, ...]
    sim: dict[str, dict[str, Run]] = field(default_factory=dict)  # variant -> controller -> run at 90 ms
    delays: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sweep: dict[str, dict[str, list[Run]]] = field(default_factory=dict)  # variant -> controller -> per delay
    bench: dict[str, dict[str, Run]] = field(default_factory=dict)  # input -> controller -> run
    bench_seeds: tuple[int, ...] = ()
    commands: list[str] = field(default_factory=list)


class ControllerBank:
    """Several policies side by side in one batch: rows ``groups[j]`` of each observation go to policy j.

    This runs every controller of a setting in one vector env, one
    :func:`~sbw_gym.evaluation.evaluate` call, so the env's per-step cost is
    paid once for all of them.
    """

    def __init__(self, policies, rows_each: int) -> None:
        self.policies = list(policies)
        self.rows_each = rows_each

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        actions = np.empty((obs.shape[0], 1))
        for j, policy in enumerate(self.policies):
            rows = slice(j * self.rows_each, (j + 1) * self.rows_each)
            starts = None if episode_start is None else np.asarray(episode_start)[rows]
            actions[rows], _ = policy.predict(obs[rows], episode_start=starts, deterministic=deterministic)
        return actions, None


def _runs(names, env_kwargs: dict, seeds=(0,), options=None, record=False) -> dict[str, Run]:
    """Each named controller on the same seeded episodes, all in one batch."""
    seeds = tuple(seeds)
    env = SteerByWireVectorEnv(num_envs=len(names) * len(seeds), **env_kwargs)
    bank = ControllerBank([make_policy(name, env) for name in names], len(seeds))
    results = evaluate(bank, env=env, seeds=list(seeds) * len(names), options=options, record=record)
    runs = {}
    for j, name in enumerate(names):
        mine = results[j * len(seeds) : (j + 1) * len(seeds)]
        peak = max(float(np.max(np.abs(r.trajectory.command))) for r in mine) if record else float("nan")
        final = (
            float(np.mean([abs(r.trajectory.reference[-1] - r.trajectory.angle[-1]) for r in mine]))
            if record
            else float("nan")
        )
        runs[name] = Run(
            max_error=float(np.mean([r.metrics.max_abs_error for r in mine])),
            mean_error=float(np.mean([r.metrics.mean_abs_error for r in mine])),
            peak_current=peak,
            saturation_fraction=float(np.mean([r.metrics.saturation_fraction for r in mine])),
            final_error=final,
            trajectory=mine[0].trajectory if record else None,
        )
    return runs


def run_study(quick: bool = False, log=print) -> Study:
    """Run the simulation study (90 ms and the delay sweep) and the bench study.

    ``quick`` sweeps three delays and one bench seed, in 1.5 s episodes, for tests.
    """
    extras = tuple(name for name in ("smith-pid", "lqr") if name in POLICIES)
    study = Study(controllers=PAPER_CONTROLLERS + extras)
    sim = dict(gym.spec(SIM_ID).kwargs)
    bench = dict(gym.spec(BENCH_ID).kwargs)
    if quick:
        sim["episode_duration"] = bench["episode_duration"] = 1.5
    study.delays = (
        np.array([0.03, 0.09, 0.15]) if quick else np.array([0.03, 0.04, 0.05, 0.06, 0.075, 0.09, 0.11, 0.13, 0.15])
    )
    for variant, changes in VARIANTS.items():
        log(f"simulation at 90 ms, {variant} plant")
        study.sim[variant] = _runs(study.controllers, {**sim, **changes}, record=True)
        # Tuned at 90 ms: the env's nominal delay is the middle of its range, the plant's is set per episode.
        sweep_env = {**sim, **changes, "delay": (0.03, 0.15)}
        names = study.controllers if variant == "nominal" else PAPER_CONTROLLERS
        log(f"delay sweep {study.delays[0]:g}-{study.delays[-1]:g} s, {variant} plant")
        per_delay = [_runs(names, sweep_env, options={"delay": float(d)}) for d in study.delays]
        study.sweep[variant] = {name: [runs[name] for runs in per_delay] for name in names}
    study.bench_seeds = (0,) if quick else tuple(range(5))
    for reference in BENCH_INPUTS:
        log(f"bench, {reference}")
        study.bench[reference] = _runs(
            study.controllers, {**bench, "reference": reference}, seeds=study.bench_seeds, record=True
        )
    return study
