"""The runs behind every figure and table, each through ``sbw_gym.evaluation.evaluate``.

Every controller comes from :data:`baselines.POLICIES` (designed from the
env's nominal model, so tuned at the nominal delay), and every run is
seeded, so the whole study regenerates identically.

The paper's cases run under each friction law the env offers for the
comparison (:data:`FRICTION_LAWS`: the env's default stick-slip and the
paper's eq. (2), Coulomb friction with sign(0) = 0), and once without
friction, to tell what friction as such does.

The delay sweep (Figs. 4 and 6) runs under each design of :data:`DESIGNS`.
The paper says only that the controllers' "control parameters" were tuned at
90 ms (section 4.1 after Fig. 4, section 4.2 after Fig. 6), so
:data:`FIXED` designs every controller for 90 ms at every plant delay, and
:data:`MATCHED` gives the nominal model the plant's delay at each point while
the tuned constants (the filters' lambda, the PID gains) keep their 90 ms
values (the presets carry no delay of their own).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from baselines import POLICIES, make_policy
from sbw_gym.config import DEFAULT_HISTORY_LENGTH, EnvConfig, history_steps
from sbw_gym.evaluation import Trajectory, evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "BENCH_INPUTS",
    "DEFAULT_LAW",
    "DESIGNS",
    "FIXED",
    "FRICTION_LAWS",
    "MATCHED",
    "NO_FRICTION",
    "PAPER_CONTROLLERS",
    "PAPER_LAW",
    "SETTLED_WINDOW",
    "ControllerBank",
    "Run",
    "Study",
    "friction_kwargs",
    "run_delay_sweep",
    "run_settings",
    "run_study",
]

#: The paper's controllers, in its order.
PAPER_CONTROLLERS = ("imc-allpole", "imc-nodelay", "pid", "imc-pade", "imc-taylor")
#: The bench inputs of Tables 5 and 6.
BENCH_INPUTS = ("bench-ramp", "bench-sine", "bench-chirp")
#: The env's default friction law, and the paper's (eq. 2, sign(0) = 0).
DEFAULT_LAW, PAPER_LAW = "stick-slip", "coulomb"
#: The friction laws every paper case runs under.
FRICTION_LAWS = (DEFAULT_LAW, PAPER_LAW)
#: The plant variant without friction (what friction as such does).
NO_FRICTION = "none"
#: The delay sweep's designs: every controller designed for the nominal 90 ms at every plant delay, or the
#: nominal model's delay equal to the plant's at each point (the tunings, lambda and the PID gains, kept).
FIXED, MATCHED = "fixed", "matched"
DESIGNS = (FIXED, MATCHED)
#: The span (s) over which the paper reports IMC_nd's steady-state error (about -0.0070 rad, after Fig. 3).
SETTLED_WINDOW = (2.0, 5.0)

SIM_ID = "sbw_gym/SteerByWire-v1"
BENCH_ID = "sbw_gym/SteerByWireBench-v1"


def friction_kwargs(law: str) -> dict:
    """The env keyword arguments of a friction law (``"stick-slip"``, ``"coulomb"`` or ``"none"``)."""
    return {"friction": law}


@dataclass(frozen=True)
class Run:
    """A controller's metrics on one setting (averaged over its seeds)."""

    max_error: float
    mean_error: float
    peak_current: float  # the largest |commanded current| of any episode (A)
    saturation_fraction: float
    final_error: float = float("nan")  # |r - delta| at the episode's last sample (rad), recorded runs only
    settled_error: float = float("nan")  # mean signed r - delta over SETTLED_WINDOW (rad), recorded runs only
    trajectory: Trajectory | None = None


@dataclass
class Study:
    """Everything the report and figures need.

    ``sim`` is keyed by plant variant (each of :data:`FRICTION_LAWS`, and
    :data:`NO_FRICTION`), ``sweep`` by design (:data:`DESIGNS`), then variant.
    """

    controllers: tuple[str, ...]
    laws: tuple[str, ...] = FRICTION_LAWS
    sim: dict[str, dict[str, Run]] = field(default_factory=dict)  # variant -> controller -> run at 90 ms
    delays: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # design -> variant -> controller -> per delay
    sweep: dict[str, dict[str, dict[str, list[Run]]]] = field(default_factory=dict)
    bench: dict[str, dict[str, dict[str, Run]]] = field(default_factory=dict)  # law -> input -> controller -> run
    bench_seeds: tuple[int, ...] = ()

    @property
    def variants(self) -> tuple[str, ...]:
        """The plant variants of the simulation study, the friction laws first."""
        return (*self.laws, NO_FRICTION)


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


def _settled(trajectory: Trajectory) -> float:
    window = (trajectory.time >= SETTLED_WINDOW[0]) & (trajectory.time <= SETTLED_WINDOW[1])
    return float(np.mean((trajectory.reference - trajectory.angle)[window])) if window.any() else float("nan")


def run_settings(names, env_kwargs: dict, seeds=(0,), options=None, record=False) -> dict[str, Run]:
    """Each named controller (a key of :data:`baselines.POLICIES`) on the same seeded episodes, in one batch."""
    seeds = tuple(seeds)
    env = SteerByWireVectorEnv(num_envs=len(names) * len(seeds), **env_kwargs)
    bank = ControllerBank([make_policy(name, env) for name in names], len(seeds))
    results = evaluate(bank, env=env, seeds=list(seeds) * len(names), options=options, record=record)
    runs = {}
    for j, name in enumerate(names):
        mine = results[j * len(seeds) : (j + 1) * len(seeds)]
        nan = float("nan")
        trajectories = [r.trajectory for r in mine] if record else []
        runs[name] = Run(
            max_error=float(np.mean([r.metrics.max_abs_error for r in mine])),
            mean_error=float(np.mean([r.metrics.mean_abs_error for r in mine])),
            peak_current=max(float(np.max(np.abs(t.command))) for t in trajectories) if record else nan,
            saturation_fraction=float(np.mean([r.metrics.saturation_fraction for r in mine])),
            final_error=float(np.mean([abs(t.reference[-1] - t.angle[-1]) for t in trajectories])) if record else nan,
            settled_error=float(np.mean([_settled(t) for t in trajectories])) if record else nan,
            trajectory=trajectories[0] if record else None,
        )
    return runs


def run_delay_sweep(names, env_kwargs: dict, delays, design: str = FIXED) -> dict[str, list[Run]]:
    """Each controller at each plant delay of ``delays`` (s), under ``design`` (one of :data:`DESIGNS`).

    :data:`FIXED`: every controller designed for the env's nominal delay
    (``env_kwargs["delay"]``, which ``delays`` must span). :data:`MATCHED`:
    at each delay every controller designed for that delay, with the same
    tuning (an env whose fixed delay is the plant's).
    """
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(map(repr, DESIGNS))}, got {design!r}")
    nominal = float(env_kwargs["delay"])
    if not min(delays) <= nominal <= max(delays):
        raise ValueError(f"delays must span the nominal delay {nominal} s, got {list(delays)}")
    sweep_env = dict(env_kwargs)
    # A shorter control period needs more past commands to span the longest delay.
    needed = history_steps(float(max(delays)), EnvConfig.from_kwargs(**env_kwargs).control_period)
    if needed > DEFAULT_HISTORY_LENGTH:
        sweep_env["history_length"] = needed
    if design == MATCHED:
        per_delay = [run_settings(names, {**sweep_env, "delay": float(d)}) for d in delays]
    else:
        # The env's delay range spans the sweep, its middle (the controllers' design delay) is the
        # nominal delay, and the plant's is set per episode.
        low, high = float(min(delays)), float(max(delays))
        if abs((low + high) / 2 - nominal) > 1e-12:
            raise ValueError(f"delays must be centred on the nominal delay {nominal} s, got {list(delays)}")
        sweep_env["delay"] = (low, high)
        per_delay = [run_settings(names, sweep_env, options={"delay": float(d)}) for d in delays]
    return {name: [runs[name] for runs in per_delay] for name in names}


def run_study(quick: bool = False, laws: tuple[str, ...] = FRICTION_LAWS, log=print) -> Study:
    """Run the simulation study (90 ms and the delay sweep, per plant variant) and the bench study (per law).

    ``quick`` sweeps three delays and one bench seed, in 1.5 s episodes, for tests.
    """
    extras = tuple(name for name in ("imc-nodelay-filters", "smith-pid", "lqr") if name in POLICIES)
    study = Study(controllers=PAPER_CONTROLLERS + extras, laws=tuple(laws))
    sim = dict(gym.spec(SIM_ID).kwargs)
    bench = dict(gym.spec(BENCH_ID).kwargs)
    if quick:
        sim["episode_duration"] = bench["episode_duration"] = 1.5
    study.delays = (
        np.array([0.03, 0.09, 0.15]) if quick else np.array([0.03, 0.04, 0.05, 0.06, 0.075, 0.09, 0.11, 0.13, 0.15])
    )
    for variant in study.variants:
        log(f"simulation at 90 ms, friction {variant!r}")
        study.sim[variant] = run_settings(study.controllers, {**sim, **friction_kwargs(variant)}, record=True)
        names = study.controllers if variant != NO_FRICTION else PAPER_CONTROLLERS
        for design in DESIGNS:
            log(f"delay sweep {study.delays[0]:g}-{study.delays[-1]:g} s, friction {variant!r}, design {design!r}")
            sweep = run_delay_sweep(names, {**sim, **friction_kwargs(variant)}, study.delays, design)
            study.sweep.setdefault(design, {})[variant] = sweep
    study.bench_seeds = (0,) if quick else tuple(range(5))
    for law in study.laws:
        study.bench[law] = {}
        for reference in BENCH_INPUTS:
            log(f"bench, {reference}, friction {law!r}")
            study.bench[law][reference] = run_settings(
                study.controllers,
                {**bench, **friction_kwargs(law), "reference": reference},
                seeds=study.bench_seeds,
                record=True,
            )
    return study
