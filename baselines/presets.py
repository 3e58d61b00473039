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
        from sbw_gym.entry_points import load

        return load(self.controller)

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

# Beyond the paper: the Smith-PID and the predictor LQR, tuned by ``python -m baselines.tuning``
# (coarse log-grid, then Nelder-Mead over log-gains from the two best grid points). The objective
# is the mean over 24 seeded random-reference episodes (seeds 1000-1023, held out from the
# leaderboard's seeds and fixed references) of the mean |r - delta| plus 0.1 rad x the fraction of
# steps at the current limit; "validation" is the same on seeds 2000-2015. Values are the run's,
# rounded to 4 digits. Objective values in rad (mean error, fraction of steps saturated).
#
# Simulation: the training distribution of SteerByWireRandom-v1 (sim plant, base delay drawn per
# episode in 20-150 ms, designed for the nominal 85 ms), so the tunings must survive the delay's
# spread. The earlier grid-search tunings (P 400, I 8000, D 1; q_angle 3e6, process noise 1e-3),
# tuned at 90 ms only, score 0.170 and 0.214 there (saturated 54 % and 76 % of the steps: they
# go unstable when the delay is off the design delay).
# - Smith-PID: objective 0.0297 (mean 0.0297, 0.04 %), validation 0.0278. Interior, but next to an
#   instability: I x 1.5 scores 0.099 and D / 1.5 scores 0.097 (the longest delays' episodes
#   diverge); P / 1.5 0.0297, P x 1.5 0.0311.
# - LQR (q_rate held at 10: flat): objective 0.0093 (mean 0.0088, 0.51 %), validation 0.0111.
#   q_angle is flat (x or / 1.5: 0.0093); process noise x 1.5 scores 0.070: a faster disturbance
#   observer destabilizes the loop for delays off the design delay. On the paper ramp at 90 ms it
#   is at the current limit for 23 of 5000 steps (0.46 %), at the ramp's start and end, where its
#   target, the reference extrapolated over the delay, jumps by slope x 91 ms.
_SMITH_TUNING = {"P": 25.92, "I": 8523.0, "D": 6.832, "N": 100.0}
_LQR_TUNING = {"q_angle": 2.616e8, "q_rate": 10.0, "process_noise": 1.86e-4}
# lqr-gentle: the simulation tuning with a tenth of its angle weight. The objective above is flat in
# q_angle over a decade, but the weight sets how the LQR takes per-command jitter: on held-out jitter
# episodes (90 +- 30 ms) the tuned LQR's mean max error is 103 mrad against 84 without the jitter, at a
# ramp's start (a bang at the current limit, whose commands the jitter reorders) and after it; with a
# tenth of the weight it is 84 either way, and its mean error 7.3 mrad against 7.8
# (research/lqr_gentle/lqr-gentle.md, by research/lqr_gentle/lqr_gentle.py). The weight is the one of
# five (2.6e8, 1e8, 5e7, 2.6e7, 1e7) with the least mean error on training episodes of
# SteerByWireRandomAll-v1 (seeds 0-63, every randomized condition); the bench keeps its own tuning.
_LQR_GENTLE_TUNING = {**_LQR_TUNING, "q_angle": 2.6e7}

# Bench: the bench plant (35 ms sensor low-pass, 1 mrad noise) at its 45 ms transport delay, on
# random references. Both controllers model the sensor filter themselves (from the nominal params;
# the LQR's Kalman filter is also told the nominal sensor noise). The earlier grid-search tunings,
# with the sensor now modelled, score 0.0207 (Smith-PID) and 0.0091 (LQR); before the sensor was
# modelled the Smith-PID was the bench's worst controller (max error 0.23 rad, at the limit).
# - Smith-PID: objective 0.0173 (mean 0.0170, 0.30 %), validation 0.0145 (start 0.0173). Interior:
#   P x 1.5 scores 0.041 (noise-driven chatter), I x 1.5 0.029, D / 1.5 0.020.
# - LQR: objective 0.0050 (mean 0.0045, 0.57 %), validation 0.0053 (start 0.0082). Interior and
#   smooth (every neighbour 0.0050-0.0051).
_SMITH_BENCH_TUNING = {"P": 7530.0, "I": 5.958e5, "D": 152.8, "N": 100.0}
_LQR_BENCH_TUNING = {"q_angle": 2.453e9, "q_rate": 10.0, "process_noise": 0.0167}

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
            "Table 4 and section 4.1, IMC_nd (no delay in the internal model or the filters), simulation",
        ),
        Preset(
            "sim/imc-nodelay-filters",
            _IMC,
            {"approximation": "none", "lambda_r": 0.0005, "lambda_d": 0.5, "n": 2, "m": 2, "model_delay": True},
            "ours, not the paper's: IMC_nd's filters and tuning around the exact delayed internal model",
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
        Preset("sim/smith-pid", _SMITH, _SMITH_TUNING, "ours: baselines.tuning, objective 'sim' (see above)"),
        Preset("sim/lqr", _LQR, _LQR_TUNING, "ours: baselines.tuning, objective 'sim' (see above)"),
        Preset("sim/lqr-gentle", _LQR, _LQR_GENTLE_TUNING, "ours: the 'sim' LQR with a tenth of its angle weight"),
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
            "bench/imc-nodelay-filters",
            _IMC,
            {"approximation": "none", "lambda_r": 0.01, "lambda_d": 0.6, "n": 2, "m": 2, "model_delay": True},
            "ours, not the paper's: the bench IMC_nd's filters around the exact delayed internal model",
        ),
        Preset(
            "bench/pid",
            _PID,
            {"P": 28.6, "I": 143.2, "D": 0.0, "N": 100.0},
            "section 5, PID on the bench",
        ),
        Preset("bench/smith-pid", _SMITH, _SMITH_BENCH_TUNING, "ours: baselines.tuning, objective 'bench' (see above)"),
        Preset("bench/lqr", _LQR, _LQR_BENCH_TUNING, "ours: baselines.tuning, objective 'bench' (see above)"),
        Preset("bench/lqr-gentle", _LQR, _LQR_BENCH_TUNING, "ours: the bench LQR (the gentle weight is for the sim)"),
    )
}

#: Every preset by its full name ("sim/pid", "bench/imc-allpole", ...).
PRESETS: dict[str, Preset] = {p.name: p for p in (*SIM.values(), *BENCH.values())}


def preset_for(name: str, bench: bool) -> Preset:
    """The bench or simulation preset called ``name``; without a bench tuning (Pade, Taylor) sim's."""
    table = BENCH if bench else SIM
    if name in table:
        return table[name]
    if name in SIM:
        return SIM[name]
    raise ValueError(f"name must be one of {sorted(SIM)}, got {name!r}")
