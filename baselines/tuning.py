"""How the beyond-the-paper baselines were tuned: a grid search on the training references.

The Smith-PID and the predictor LQR are tuned for the nominal simulation
plant (friction, tanh aligning torque, 90 ms) on the randomized training
references (``reference="random"``, ramps, sines, chirps and steps; seeds
1000-1015), not on the paper's ramp they are later scored on: the score is
the mean absolute error, with the max error as tie-break. Run
``python -m baselines.tuning`` to redo it; the chosen values are written into
:mod:`baselines.presets` by hand, with the run's numbers beside them.
"""

from __future__ import annotations

import itertools

import numpy as np

from sbw_gym.evaluation import evaluate

__all__ = ["GRIDS", "score", "search"]

SEEDS = tuple(range(1000, 1016))

#: Controller name -> (class path, grid of tuning arguments).
GRIDS = {
    "smith-pid": (
        "baselines.smith:SmithPID",
        {"P": [100.0, 200.0, 400.0, 800.0, 1600.0], "I": [2000.0, 8000.0, 16000.0, 32000.0], "D": [0.0, 1.0, 2.0]},
    ),
    "lqr": (
        "baselines.lqr:PredictorLQR",
        {"q_angle": [1e6, 3e6, 1e7, 3e7], "q_rate": [1.0, 10.0, 100.0], "process_noise": [3e-4, 1e-3, 3e-3]},
    ),
}


def score(controller, env_kwargs: dict | None = None, seeds=SEEDS) -> tuple[float, float]:
    """Mean over episodes of (mean abs error, max abs error), rad."""
    results = evaluate(controller, seeds=seeds, env_kwargs={"reference": "random", **(env_kwargs or {})})
    return (
        float(np.mean([r.metrics.mean_abs_error for r in results])),
        float(np.mean([r.metrics.max_abs_error for r in results])),
    )


def search(name: str, env_kwargs: dict | None = None) -> list[tuple[tuple[float, float], dict]]:
    """Every grid point of ``name`` with its score, best first."""
    import importlib

    path, grid = GRIDS[name]
    module, _, cls_name = path.partition(":")
    cls = getattr(importlib.import_module(module), cls_name)
    rows = []
    for values in itertools.product(*grid.values()):
        kwargs = dict(zip(grid, values))
        rows.append((score(cls(**kwargs), env_kwargs), kwargs))
    return sorted(rows, key=lambda row: row[0])


if __name__ == "__main__":
    for controller in GRIDS:
        rows = search(controller)
        for (mean, peak), kwargs in rows[:5]:
            print(f"{controller}: mean {mean:.5f} max {peak:.4f} rad  {kwargs}")
