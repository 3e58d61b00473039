"""How the beyond-the-paper baselines are tuned: Nelder-Mead over log-gains on held-out training episodes.

Run ``python -m baselines.tuning`` (all controllers, both objectives; two to
four minutes per pair on one core) or, for one pair,
``python -m baselines.tuning --controller lqr --objective bench``. The run
prints each optimum, its score and the check that it is interior; the
chosen values are copied into :mod:`baselines.presets` by hand, with the
run's numbers beside them.

The procedure, for each controller (:data:`TUNABLES`) and each objective
(:data:`OBJECTIVES`):

1. The objective is the mean over a fixed batch of seeded episodes of each
   episode's mean absolute tracking error |r - delta| (rad), computed with
   :func:`sbw_gym.evaluation.evaluate`, plus :data:`SATURATION_PENALTY` times
   the mean fraction of steps at the current limit. Without that term the
   objective has no interior optimum: it keeps falling, by less than 1%
   per decade, as the LQR weight on the angle grows towards the cheap-control
   limit (1 % of steps saturated at q_angle = 1e10), and on the bench it
   drives the Smith-PID's proportional gain to 1e4 A/rad, where the sensor
   noise makes the current chatter between the limits (14 % of steps
   saturated). The penalty lets a controller use the limit on the random
   references' steps, but not live on it. The episodes are random references
   (``reference="random"``: ramps, sines, chirps and steps) with seeds
   1000-1023, disjoint from the leaderboard's seeds (0 .. n-1) and from its
   fixed references, so the tuning never sees what the controllers are
   scored on.

   - ``sim``: the training distribution of ``sbw_gym/SteerByWireRandom-v1``,
     the paper's simulation plant with the base delay drawn per episode in
     20-150 ms (the controllers are designed for its nominal 85 ms). The
     tuning therefore has to be robust to the delay's spread, which is what
     the leaderboard's delay sweeps, random delays and jitter ask of it.
   - ``bench``: the bench plant (``params="bench"``: 35 ms sensor low-pass
     and 1 mrad noise) with its 45 ms transport delay, as
     ``sbw_gym/SteerByWireBench-v1`` but on random references.

2. A coarse grid first, so that the local search starts in the right basin:
   every gain at :attr:`Tunable.start` times 1/:data:`GRID_FACTOR`, 1 and
   :data:`GRID_FACTOR` (27 candidates for three gains, scored in one batch).
   The landscape has several basins (for the LQR, a fast disturbance
   observer destabilizes the loop whenever the delay differs from the design
   delay, whatever the LQR weights), and Nelder-Mead alone, started from the
   earlier grid's optimum, descends into the wrong one.
3. From each of the :data:`STARTS` best grid points, the tuned gains
   (:attr:`Tunable.names`) are searched in log10 space by scipy's
   Nelder-Mead, with an initial simplex a factor :data:`SIMPLEX_FACTOR` wide
   along each gain and at most ``max_evaluations`` batches of episodes per
   start; the best point any search visited is the optimum.
4. The optimum is checked to be interior: every gain multiplied and divided
   by :data:`NEIGHBOUR_FACTOR`, the others held, must score worse.
5. The start and the optimum are scored again on fresh validation seeds
   (:data:`VALIDATION_SEEDS`, same distribution), to show the gain is not an
   artefact of the training episodes.
"""

from __future__ import annotations

import argparse
import itertools
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize

from baselines.policy import Controller
from sbw_gym.entry_points import load
from sbw_gym.evaluation import evaluate
from sbw_gym.vector_env import SteerByWireVectorEnv

__all__ = [
    "GRID_FACTOR",
    "NEIGHBOUR_FACTOR",
    "OBJECTIVES",
    "SATURATION_PENALTY",
    "SIMPLEX_FACTOR",
    "STARTS",
    "TUNABLES",
    "VALIDATION_SEEDS",
    "Objective",
    "Score",
    "Tunable",
    "TuningResult",
    "main",
    "report",
    "score",
    "tune",
]

#: The tuning episodes' seeds: disjoint from the leaderboard's (0 .. n-1).
SEEDS = tuple(range(1000, 1024))
#: Objective cost (rad) of the whole episode at the current limit: 1 % of steps saturated costs 1 mrad.
SATURATION_PENALTY = 0.1
#: Validation seeds: the same distribution, other episodes.
VALIDATION_SEEDS = tuple(range(2000, 2016))
#: The coarse grid spans this factor either way of the start along each gain.
GRID_FACTOR = 10.0
#: Nelder-Mead runs from this many of the best grid points.
STARTS = 2
#: The initial simplex spans this factor along each gain.
SIMPLEX_FACTOR = 4.0
#: The interior check moves each gain by this factor either way.
NEIGHBOUR_FACTOR = 1.5


@dataclass(frozen=True)
class Objective:
    """The episodes a tuning is scored on.

    Attributes
    ----------
    name
        ``"sim"`` or ``"bench"``: which preset table the tuning is for.
    env_kwargs
        Keyword arguments of the vector env.
    seeds
        One episode per seed.
    """

    name: str
    env_kwargs: Mapping[str, Any]
    seeds: tuple[int, ...] = SEEDS


#: Objective name -> the episodes it scores (see the module docstring).
OBJECTIVES: dict[str, Objective] = {
    "sim": Objective("sim", {"params": "sim", "delay": (0.02, 0.15), "reference": "random"}),
    "bench": Objective("bench", {"params": "bench", "delay": 0.045, "reference": "random"}),
}


@dataclass(frozen=True)
class Tunable:
    """A controller and the gains the search moves.

    Attributes
    ----------
    controller
        ``"module:Class"`` of the controller.
    names
        The tuned keyword arguments (all > 0; searched in log10 space).
    start
        Their starting values.
    fixed
        Keyword arguments held fixed.
    """

    controller: str
    names: tuple[str, ...]
    start: tuple[float, ...]
    fixed: Mapping[str, Any] = field(default_factory=dict)

    def controller_class(self) -> type[Controller]:
        """The controller class."""
        return load(self.controller)


#: Controller name -> what is tuned, from where (the earlier grid-search optima).
TUNABLES: dict[str, Tunable] = {
    "smith-pid": Tunable("baselines.smith:SmithPID", ("P", "I", "D"), (400.0, 8000.0, 1.0), {"N": 100.0}),
    # q_rate is held: at the q_angle the search visits (>= 1e7) it changes the objective by < 0.1 % from
    # 1e-7 to 10, so a search over it only wanders along a flat valley.
    "lqr": Tunable("baselines.lqr:PredictorLQR", ("q_angle", "process_noise"), (3e6, 1e-3), {"q_rate": 10.0}),
}


class Score(tuple):
    """(mean abs error, max abs error, saturation fraction, rms current), each the mean over the episodes."""

    def __new__(cls, mean_error: float, max_error: float, saturation: float, rms_current: float = 0.0) -> Score:
        return super().__new__(cls, (float(mean_error), float(max_error), float(saturation), float(rms_current)))

    @property
    def objective(self) -> float:
        """What the tuning minimizes (rad): mean error + :data:`SATURATION_PENALTY` x saturation fraction."""
        return self[0] + SATURATION_PENALTY * self[2]

    @property
    def mean_error(self) -> float:
        """Mean over episodes of the mean |r - delta| (rad)."""
        return self[0]

    @property
    def max_error(self) -> float:
        """Mean over episodes of the max |r - delta| (rad)."""
        return self[1]

    @property
    def saturation(self) -> float:
        """Mean fraction of steps at the current limit."""
        return self[2]

    @property
    def rms_current(self) -> float:
        """Mean over episodes of the rms commanded current (A)."""
        return self[3]


@dataclass(frozen=True)
class TuningResult:
    """The outcome of :func:`tune`."""

    controller: str
    objective: str
    gains: dict[str, float]
    score: Score
    start_score: Score
    evaluations: int
    neighbours: dict[str, tuple[Score, Score]]  # gain -> (score at gain / factor, at gain * factor)
    validation: tuple[Score, Score]  # (start, optimum) on the validation seeds
    seconds: float

    @property
    def interior(self) -> bool:
        """Whether every neighbour scores a higher objective than the optimum."""
        return all(lo.objective > self.score.objective and hi.objective > self.score.objective
                   for lo, hi in self.neighbours.values())  # fmt: skip


class _Bank:
    """Several controllers side by side in one batch: rows ``j*n .. (j+1)*n`` go to controller j."""

    def __init__(self, controllers: Sequence[Controller], rows_each: int) -> None:
        self.controllers = list(controllers)
        self.rows_each = rows_each

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        actions = np.empty((obs.shape[0], 1))
        for j, controller in enumerate(self.controllers):
            rows = slice(j * self.rows_each, (j + 1) * self.rows_each)
            starts = None if episode_start is None else np.asarray(episode_start)[rows]
            actions[rows], _ = controller.predict(obs[rows], episode_start=starts, deterministic=deterministic)
        return actions, None


def score(
    controller: str | type[Controller], candidates: Sequence[Mapping[str, Any]], objective: Objective
) -> list[Score]:
    """The score of each candidate tuning (keyword arguments of ``controller``) on ``objective``, in one batch."""
    cls = Tunable(controller, (), ()).controller_class() if isinstance(controller, str) else controller
    seeds = list(objective.seeds)
    env = SteerByWireVectorEnv(num_envs=len(seeds) * len(candidates), **objective.env_kwargs)
    bank = _Bank([cls.from_env(env, **dict(kwargs)) for kwargs in candidates], len(seeds))
    results = evaluate(bank, env=env, seeds=seeds * len(candidates))
    scores = []
    for j in range(len(candidates)):
        mine = [r.metrics for r in results[j * len(seeds) : (j + 1) * len(seeds)]]
        scores.append(
            Score(
                np.mean([m.mean_abs_error for m in mine]),
                np.mean([m.max_abs_error for m in mine]),
                np.mean([m.saturation_fraction for m in mine]),
                np.mean([m.rms_current for m in mine]),
            )
        )
    return scores


def tune(name: str, objective: str | Objective, max_evaluations: int = 50, log=print) -> TuningResult:
    """Tune controller ``name`` (a key of :data:`TUNABLES`) on ``objective`` (a key of :data:`OBJECTIVES`)."""
    if name not in TUNABLES:
        raise ValueError(f"name must be one of {sorted(TUNABLES)}, got {name!r}")
    if isinstance(objective, str):
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {sorted(OBJECTIVES)}, got {objective!r}")
        objective = OBJECTIVES[objective]
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or max_evaluations < 1:
        raise ValueError(f"max_evaluations must be an integer >= 1, got {max_evaluations!r}")
    tunable = TUNABLES[name]
    start = time.perf_counter()
    cache: dict[tuple[float, ...], Score] = {}

    def kwargs_of(logs) -> dict[str, Any]:
        return {**tunable.fixed, **{k: float(10.0**v) for k, v in zip(tunable.names, logs, strict=True)}}

    def objective_value(logs) -> float:
        key = tuple(round(float(v), 6) for v in logs)
        if key not in cache:
            cache[key] = score(tunable.controller, [kwargs_of(key)], objective)[0]
            log(f"  {name}/{objective.name} #{len(cache)}: {_format(kwargs_of(key), tunable.names)} -> "
                f"objective {cache[key].objective:.5f} rad")  # fmt: skip
        return cache[key].objective

    x0 = np.log10(np.asarray(tunable.start, dtype=float))
    offsets = math.log10(GRID_FACTOR) * np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=len(x0))))
    grid = [tuple(round(float(v), 6) for v in x0 + offset) for offset in offsets]
    for key, value in zip(grid, score(tunable.controller, [kwargs_of(key) for key in grid], objective), strict=True):
        cache[key] = value
    grid_best = min(grid, key=lambda key: cache[key].objective)
    log(f"  {name}/{objective.name} grid of {len(grid)}: best {_format(kwargs_of(grid_best), tunable.names)} -> "
        f"objective {cache[grid_best].objective:.5f} rad")  # fmt: skip
    for rank, key in enumerate(sorted(grid, key=lambda key: cache[key].objective)[:STARTS]):
        x1 = np.asarray(key)
        if rank:
            log(f"  {name}/{objective.name} restart from grid point {_format(kwargs_of(key), tunable.names)}")
        simplex = np.vstack([x1, x1 + math.log10(SIMPLEX_FACTOR) * np.eye(len(x1))])
        minimize(
            objective_value,
            x1,
            method="Nelder-Mead",
            options={"initial_simplex": simplex, "maxfev": max_evaluations, "xatol": 0.01, "fatol": 1e-6},
        )
    best_logs = min(cache, key=lambda key: cache[key].objective)  # the best of every evaluation
    best = kwargs_of(best_logs)
    step = math.log10(NEIGHBOUR_FACTOR)
    around = []
    for i in range(len(best_logs)):
        for sign in (-1.0, 1.0):
            logs = list(best_logs)
            logs[i] += sign * step
            around.append(kwargs_of(logs))
    near = score(tunable.controller, around, objective)
    held_out = Objective(objective.name, objective.env_kwargs, VALIDATION_SEEDS)
    validation = score(tunable.controller, [kwargs_of(x0), best], held_out)
    neighbours = {n: (near[2 * i], near[2 * i + 1]) for i, n in enumerate(tunable.names)}
    return TuningResult(
        controller=name,
        objective=objective.name,
        gains={k: best[k] for k in tunable.names},
        score=cache[best_logs],
        start_score=cache[tuple(round(float(v), 6) for v in x0)],
        evaluations=len(cache) + len(around) + 2,
        neighbours=neighbours,
        validation=(validation[0], validation[1]),
        seconds=time.perf_counter() - start,
    )


def _format(kwargs: Mapping[str, Any], names: Sequence[str]) -> str:
    return ", ".join(f"{k}={kwargs[k]:.4g}" for k in names)


def _describe(s: Score) -> str:
    return (
        f"objective {s.objective:.5f} rad (mean error {s.mean_error:.5f}, max {s.max_error:.4f} rad, "
        f"saturated {s.saturation:.2%}, rms current {s.rms_current:.1f} A)"
    )


def report(result: TuningResult) -> str:
    """A few lines describing ``result``: the optimum, its score, the start's, the interior check."""
    f = NEIGHBOUR_FACTOR
    lines = [
        f"{result.controller} on {result.objective}: {_format(result.gains, list(result.gains))}",
        f"  optimum: {_describe(result.score)}",
        f"  start:   {_describe(result.start_score)}",
        f"  {result.evaluations} evaluations in {result.seconds:.0f} s",
        f"  validation seeds {VALIDATION_SEEDS[0]}-{VALIDATION_SEEDS[-1]}: start {_describe(result.validation[0])}",
        f"                              optimum {_describe(result.validation[1])}",
        f"  interior (each gain x/÷ {f:g} scores worse): {result.interior}",
    ]
    for name, (lo, hi) in result.neighbours.items():
        lines.append(f"    {name}: /{f:g} {lo.objective:.5f}, x{f:g} {hi.objective:.5f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Tune the chosen controllers on the chosen objectives and print the results."""
    parser = argparse.ArgumentParser(prog="python -m baselines.tuning", description=__doc__.splitlines()[0])
    parser.add_argument("--controller", choices=sorted(TUNABLES), action="append", help="default: all")
    parser.add_argument("--objective", choices=sorted(OBJECTIVES), action="append", help="default: all")
    parser.add_argument(
        "--max-evaluations", type=int, default=50, help="Nelder-Mead evaluations per start (default 50)"
    )
    parser.add_argument("--quiet", action="store_true", help="print only the results")
    args = parser.parse_args(argv)
    log = (lambda message: None) if args.quiet else (lambda message: print(message, flush=True))
    for objective in args.objective or sorted(OBJECTIVES, reverse=True):
        for name in args.controller or list(TUNABLES):
            print(report(tune(name, objective, args.max_evaluations, log=log)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
