"""The paper's controller tunings, named and sourced, and the tunings of our extra baselines.

Each preset is a frozen record of a controller's tuning arguments; build a
controller with ``preset.build(env)`` (designed from the env's nominal model)
or ``preset.build(None, params=..., delay=..., ...)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from baselines.policy import Controller

__all__ = ["BENCH", "PRESETS", "SIM", "Preset", "preset_for"]


@dataclass(frozen=True)
class Preset:
    """A named controller tuning with its source.

    Attributes
    ----------
    name
        Stable name, e.g. ``"sim/imc-allpole"``.
    controller
        ``"module:Class"`` of the controller.
    kwargs
        The tuning arguments.
    source
        Where the numbers come from.
    """

    name: str
    controller: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def controller_class(self) -> type[Controller]:
        """The controller class this preset builds."""
        import importlib

        module, _, name = self.controller.partition(":")
        return getattr(importlib.import_module(module), name)

    def build(self, env: object | None = None, **design: Any) -> Controller:
        """A fresh controller with this tuning, designed from ``env``'s nominal model (and ``design`` overrides)."""
        cls = self.controller_class()
        if env is None:
            return cls(**self.kwargs, **design)
        return cls.from_env(env, **self.kwargs, **design)


_IMC = "baselines.imc:IMC2DOF"
_PID = "baselines.pid:PID"
_SMITH = "baselines.smith:SmithPID"
_LQR = "baselines.lqr:PredictorLQR"

# Beyond the paper. Tuned by the grid search of baselines.tuning on the nominal
# simulation plant at 90 ms, scored on the randomized training references
# (seeds 1000-1015), never on the paper's ramp. Score (mean over episodes of
# the mean / max abs error, rad): Smith-PID 0.0348 / 0.095, LQR 0.0146 / 0.059.
# Both optima lie on the edge of the grid searched (P = 400, I = 8000, D = 1 of
# P <= 400, I <= 8000, D <= 1; q_angle = 3e6 of <= 3e6, q_rate = 10 of >= 10):
# a wider grid may do a little better.
_SMITH_TUNING = {"P": 400.0, "I": 8000.0, "D": 1.0, "N": 100.0}
_LQR_TUNING = {"q_angle": 3e6, "q_rate": 10.0, "process_noise": 1e-3, "measurement_noise": 1e-4}

#: Simulation tunings (the paper's section 4.1, tau = 90 ms).
SIM: dict[str, Preset] = {
    p.name.split("/")[1]: p
    for p in (
        Preset(
            "sim/imc-allpole",
            _IMC,
            {"approximation": "all-pole", "lambda_r": 0.0055, "lambda_d": 0.4, "n": 3, "m": 3},
            "Table 4, IMC_d (all-pole), simulation",
        ),
        Preset(
            "sim/imc-nodelay",
            _IMC,
            {"approximation": "none", "lambda_r": 0.0005, "lambda_d": 0.5, "n": 2, "m": 2},
            "Table 4 and section 4.1, IMC_nd, simulation",
        ),
        Preset(
            "sim/imc-pade",
            _IMC,
            {"approximation": "pade", "lambda_r": 0.004, "lambda_d": 0.3, "n": 3, "m": 3},
            "Table 4, first-order Pade, simulation (Fig. 5)",
        ),
        Preset(
            "sim/imc-taylor",
            _IMC,
            {"approximation": "taylor", "lambda_r": 0.0005, "lambda_d": 0.25, "n": 2, "m": 2},
            "Table 4, first-order Taylor, simulation (Fig. 5)",
        ),
        Preset(
            "sim/pid",
            _PID,
            {"P": 42.48, "I": 507.4, "D": 0.0, "N": 100.0},
            "section 4.1, Simulink PID block (parallel form), simulation",
        ),
        Preset("sim/smith-pid", _SMITH, _SMITH_TUNING, "ours: grid search in baselines.tuning (see above)"),
        Preset("sim/lqr", _LQR, _LQR_TUNING, "ours: grid search in baselines.tuning (see above)"),
    )
}

#: Bench tunings (the paper's section 5, nominal model (33), tau = 80 ms).
BENCH: dict[str, Preset] = {
    p.name.split("/")[1]: p
    for p in (
        Preset(
            "bench/imc-allpole",
            _IMC,
            {"approximation": "all-pole", "lambda_r": 0.008, "lambda_d": 0.22, "n": 3, "m": 3},
            "section 5, IMC_d on the bench",
        ),
        Preset(
            "bench/imc-nodelay",
            _IMC,
            {"approximation": "none", "lambda_r": 0.01, "lambda_d": 0.6, "n": 2, "m": 2},
            "section 5, IMC_nd on the bench",
        ),
        Preset(
            "bench/pid",
            _PID,
            {"P": 28.6, "I": 143.2, "D": 0.0, "N": 100.0},
            "section 5, PID on the bench",
        ),
        Preset(
            "bench/lqr",
            _LQR,
            {**_LQR_TUNING, "measurement_noise": 1e-3},
            "ours: the simulation tuning, its Kalman filter told the bench's 1 mrad sensor noise",
        ),
    )
}

#: Every preset by its full name ("sim/pid", "bench/imc-allpole", ...).
PRESETS: dict[str, Preset] = {p.name: p for p in (*SIM.values(), *BENCH.values())}


def preset_for(name: str, bench: bool) -> Preset:
    """The bench or simulation preset called ``name``; without a bench tuning (Pade, Taylor, Smith-PID) sim's."""
    table = BENCH if bench else SIM
    if name in table:
        return table[name]
    if name in SIM:
        return SIM[name]
    raise ValueError(f"name must be one of {sorted(SIM)}, got {name!r}")
