"""The numbers the paper reports, and its claims C1-C6 (transcribed from its tables and text)."""

from __future__ import annotations

__all__ = ["BENCH_RESULTS", "CLAIMS", "IMC_ND_SETTLED_ERROR", "SIM_RESULTS"]

#: Simulation at tau = 90 ms, paper ramp (section 4.1, Figs. 3 and 5): name -> (max, mean) error (rad).
SIM_RESULTS: dict[str, tuple[float, float]] = {
    "imc-allpole": (0.024, 0.0044),
    "imc-nodelay": (0.037, 0.0106),
    "pid": (0.046, 0.0074),
    "imc-pade": (0.031, 0.0056),
    "imc-taylor": (0.037, 0.0061),
}

#: IMC_nd's steady-state error over 2-5 s on the Fig. 3 ramp at 90 ms (rad; the paragraph after Fig. 3).
IMC_ND_SETTLED_ERROR = -0.0070

#: Bench (Tables 5 and 6): input -> name -> (max, mean) error (rad).
BENCH_RESULTS: dict[str, dict[str, tuple[float, float]]] = {
    "bench-ramp": {"imc-allpole": (0.018, 0.0034), "imc-nodelay": (0.0493, 0.0132), "pid": (0.0734, 0.0121)},
    "bench-sine": {"imc-allpole": (0.054, 0.0136), "imc-nodelay": (0.0722, 0.0232), "pid": (0.0813, 0.0427)},
    "bench-chirp": {"imc-allpole": (0.0638, 0.0145), "imc-nodelay": (0.0881, 0.0236), "pid": (0.1108, 0.0426)},
}

CLAIMS: dict[str, str] = {
    "C1": "At 90 ms IMC_d has the smallest maximum and mean error.",
    "C2": "IMC_d's mean error is nearly insensitive to the delay (first falls, then rises slowly around "
    "its 90 ms tuning point); IMC_nd's grows markedly with delay, PID's somewhat (Fig. 4).",
    "C3": "At 30 ms IMC_d and IMC_nd are about equal.",
    "C4": "At 90 ms all-pole < Pade < Taylor in both errors.",
    "C5": "Below about 50 ms all-pole is slightly worse than Taylor and Pade, above it clearly better (Fig. 6).",
    "C6": "On the bench IMC_d has the smallest maximum and mean error for ramp, sine and chirp.",
}
