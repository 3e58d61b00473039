"""Factories the leaderboard finds by name: ``factory(env) -> Controller``.

Each builds a fresh controller designed from ``sbw_gym.nominal_model(env)``
(a gym env, wrapped or not, or the vector env), with the paper's bench tuning
when the nominal model has a sensor filter
(``params.sensor_filter_time_constant > 0``, the bench preset) and the
simulation tuning otherwise. The paper tunes Pade and Taylor only in
simulation; on the bench those two use the simulation tuning (designed for
the bench's nominal delay). The Smith-PID and the LQR have bench tunings of
their own (:mod:`baselines.tuning`), and on the bench both model the sensor
filter from the nominal params themselves.
"""

from __future__ import annotations

from baselines.policy import Controller
from baselines.presets import preset_for
from sbw_gym.nominal import nominal_model

__all__ = [
    "imc_allpole",
    "imc_nodelay",
    "imc_nodelay_filters",
    "imc_pade",
    "imc_taylor",
    "is_bench",
    "lqr",
    "lqr_delay_estimate",
    "lqr_delay_oracle",
    "pid",
    "smith_pid",
]


def is_bench(env: object) -> bool:
    """Whether the env's nominal model is the bench's (its angle sensor is low-pass filtered)."""
    return nominal_model(env).params.sensor_filter_time_constant > 0


def _build(name: str, env: object) -> Controller:
    return preset_for(name, is_bench(env)).build(env)


def imc_allpole(env: object) -> Controller:
    """The paper's IMC_d: 2DOF IMC with the all-pole delay approximation."""
    return _build("imc-allpole", env)


def imc_pade(env: object) -> Controller:
    """2DOF IMC with the first-order Pade approximation."""
    return _build("imc-pade", env)


def imc_taylor(env: object) -> Controller:
    """2DOF IMC with the first-order Taylor approximation."""
    return _build("imc-taylor", env)


def imc_nodelay(env: object) -> Controller:
    """The paper's IMC_nd: 2DOF IMC whose nominal model (internal model and filters) has no delay."""
    return _build("imc-nodelay", env)


def imc_nodelay_filters(env: object) -> Controller:
    """Not the paper's: IMC_nd's delay-free filters around the exact delayed internal model."""
    return _build("imc-nodelay-filters", env)


def pid(env: object) -> Controller:
    """The paper's PID baseline."""
    return _build("pid", env)


def smith_pid(env: object) -> Controller:
    """A Smith predictor around a PID tuned for the delay-free plant (ours, beyond the paper)."""
    return _build("smith-pid", env)


def lqr(env: object) -> Controller:
    """The predictor-based discrete LQR with a disturbance observer (ours, beyond the paper)."""
    return _build("lqr", env)


def _scheduled(env: object, schedule: str) -> Controller:
    from baselines.scheduled_lqr import DelayScheduledLQR

    return DelayScheduledLQR.from_env(env, schedule=schedule, **preset_for("lqr", is_bench(env)).kwargs)


def lqr_delay_oracle(env: object) -> Controller:
    """The LQR told each episode's true base delay (privileged: it needs the env's ``observe_delay=True``).

    Where every episode has the same delay and no jitter, knowing it is knowing
    the nominal model's: the oracle is then the LQR designed for it (the same law,
    ``tests/baselines/test_scheduled_lqr.py``), stepped by its compiled kernel.
    """
    low, high = nominal_model(env).delay_range
    if low == high and "delay" in nominal_model(env).layout:
        return _build("lqr", env)
    return _scheduled(env, "oracle")


#: The leaderboard builds this policy's envs with ``observe_delay=True``: it reads the true delay.
lqr_delay_oracle.observe_delay = True


def lqr_delay_estimate(env: object) -> Controller:
    """The LQR scheduled on an online estimate of the delay from its commands and the measured angle."""
    return _scheduled(env, "estimate")
