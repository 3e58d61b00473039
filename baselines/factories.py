"""Factories the leaderboard finds by name: ``factory(env) -> Controller``.

Each builds a fresh controller designed from ``sbw_gym.nominal_model(env)``
(a gym env, wrapped or not, or the vector env), with the paper's bench tuning
when the nominal model has a sensor filter (``sensor_lag > 0``, the bench
preset) and the simulation tuning otherwise. The paper tunes Pade and Taylor
only in simulation; on the bench those two use the simulation tuning
(designed for the bench's nominal delay). The Smith-PID and the LQR have
bench tunings of their own (:mod:`baselines.tuning`), and on the bench both
model the sensor filter themselves, predicting over the transport delay.

A factory whose policy needs env arguments beyond the scenario's states them
as its attribute ``env_arguments`` (a dict, e.g. ``{"observe_network": True}``:
the leaderboard builds that policy's envs with them, and
``baselines.env_arguments(name)`` lists them); ``observe_delay = True`` marks
a policy that reads privileged information (the true delay).

A policy that is a preset and nothing more has its factory made by
:func:`preset_factory`; ``baselines.POLICIES`` names each factory by its
``"baselines.factories:name"`` string.
"""

from __future__ import annotations

from collections.abc import Callable

from baselines.packet_lqr import HORIZON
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
    "lqr_gentle",
    "lqr_gentle_delay_estimate",
    "lqr_gentle_delay_estimate_ahead",
    "lqr_gentle_delay_estimate_wide",
    "lqr_packets",
    "lqr_timestamps",
    "pid",
    "preset_factory",
    "smith_pid",
]


def is_bench(env: object) -> bool:
    """Whether the env's nominal model is the bench's (its angle sensor is low-pass filtered)."""
    return nominal_model(env).sensor_lag > 0


def preset_factory(name: str, summary: str) -> Callable[[object], Controller]:
    """The factory ``env -> Controller`` of the preset policy ``name``, documented by ``summary``.

    It builds ``preset_for(name, is_bench(env)).build(env)``: the bench
    tuning on the bench, the simulation tuning otherwise, designed from the
    env's nominal model, and names the controller ``name``.
    """

    def factory(env: object) -> Controller:
        controller = preset_for(name, is_bench(env)).build(env)
        controller.name = name
        return controller

    factory.__name__ = factory.__qualname__ = name.replace("-", "_")
    factory.__doc__ = summary
    return factory


imc_allpole = preset_factory("imc-allpole", "The paper's IMC_d: 2DOF IMC with the all-pole delay approximation.")
imc_pade = preset_factory("imc-pade", "2DOF IMC with the first-order Pade approximation.")
imc_taylor = preset_factory("imc-taylor", "2DOF IMC with the first-order Taylor approximation.")
imc_nodelay = preset_factory(
    "imc-nodelay", "The paper's IMC_nd: 2DOF IMC whose nominal model (internal model and filters) has no delay."
)
imc_nodelay_filters = preset_factory(
    "imc-nodelay-filters", "Not the paper's: IMC_nd's delay-free filters around the exact delayed internal model."
)
pid = preset_factory("pid", "The paper's PID baseline.")
smith_pid = preset_factory(
    "smith-pid", "A Smith predictor around a PID tuned for the delay-free plant (ours, beyond the paper)."
)
lqr = preset_factory("lqr", "The predictor-based discrete LQR with a disturbance observer (ours, beyond the paper).")
lqr_gentle = preset_factory(
    "lqr-gentle", "The predictor LQR with a tenth of its angle weight: composed under per-command jitter (ours)."
)


def _scheduled(env: object, schedule: str, preset: str = "lqr", **options: object) -> Controller:
    from baselines.scheduled_lqr import DelayScheduledLQR

    return DelayScheduledLQR.from_env(env, schedule=schedule, **preset_for(preset, is_bench(env)).kwargs, **options)


def lqr_delay_oracle(env: object) -> Controller:
    """The LQR told each episode's true base delay (privileged: it needs the env's ``observe_delay=True``).

    Where every episode has the same delay and no jitter, knowing it is knowing
    the nominal model's: the oracle is then the LQR designed for it (the same law,
    ``tests/baselines/test_scheduled_lqr.py``), stepped by its compiled kernel.
    """
    low, high = nominal_model(env).delay_range
    if low == high and "delay" in nominal_model(env).layout:
        return lqr(env)
    return _scheduled(env, "oracle")


#: The leaderboard builds this policy's envs with ``observe_delay=True``: it reads the true delay.
lqr_delay_oracle.observe_delay = True


def lqr_delay_estimate(env: object) -> Controller:
    """The LQR scheduled on an online estimate of the delay from its commands and the measured angle."""
    return _scheduled(env, "estimate")


def lqr_gentle_delay_estimate(env: object) -> Controller:
    """``lqr-gentle`` scheduled on the online delay estimate of ``lqr-delay-estimate`` (a residual base, ours)."""
    return _scheduled(env, "estimate", "lqr-gentle")


#: The candidate delays (s) of :func:`lqr_gentle_delay_estimate_wide`'s estimate: every delay 5 ms apart that the
#: observation's 200 ms command history leaves room for.
WIDE_ESTIMATE = (0.005, 0.195)


def lqr_gentle_delay_estimate_wide(env: object) -> Controller:
    """``lqr_gentle_delay_estimate`` with its estimate's candidates over :data:`WIDE_ESTIMATE` (a residual base, ours).

    The same law and estimator; only the candidates reach past the randomized ids' 20-150 ms. At a delay past the
    last candidate the estimate stops at it, and a residual agent corrects a base that plans for too short a delay
    (``research/out_of_range/out-of-range.md``: ``ppo-residual-all`` at 166-183 ms, 1.09-1.21 times the best
    classical error on its base, 0.96-0.98 on this one, inside 20-150 ms within 0.03 mrad of it).
    """
    return _scheduled(env, "estimate", "lqr-gentle", delay_range=WIDE_ESTIMATE)


def lqr_gentle_delay_estimate_ahead(env: object) -> Controller:
    """``lqr_gentle_delay_estimate`` run 20 ms past the estimated delay (a residual base, ours).

    Its observer and prediction horizon take the candidate lag 20 ms longer
    than the estimate's choice. ``lqr-gentle``'s error falls as its lag grows
    past the true delay (``research/delay_estimate/jitter-lag.txt``). Of 0, 10,
    20 and 30 ms (``research/delay_estimate/lag-bias.txt``) 30 ms lowers the mean
    error a little further than 20 but raises the max error under jitter over
    the unbiased estimate's (90.5 against 87.8 mrad), where 20 ms lowers it.
    """
    return _scheduled(env, "estimate", "lqr-gentle", lag_bias=0.02)


def lqr_timestamps(env: object) -> Controller:
    """The LQR scheduled on the loop's delay read from the packets' timestamps (it needs ``observe_network=True``).

    The delay is the measurement's age plus the actuator's report of its last
    command packet's delay (:mod:`baselines.scheduled_lqr`, schedule
    ``"timestamps"``): what a networked controller knows, not privileged.
    """
    return _scheduled(env, "timestamps")


#: The leaderboard builds this policy's envs with the packets' timestamps in the observation.
lqr_timestamps.env_arguments = {"observe_network": True}


def lqr_packets(env: object) -> Controller:
    """The predictor LQR as a packet-based predictive controller (it needs ``horizon=HORIZON``, 200).

    Each packet carries its predicted commands for the next 200 periods
    (:mod:`baselines.packet_lqr`), which the actuator plays through lost packets.
    """
    from baselines.packet_lqr import PacketLQR

    return PacketLQR.from_env(env, horizon=HORIZON, **preset_for("lqr", is_bench(env)).kwargs)


#: The leaderboard builds this policy's envs to send horizon packets of its length.
lqr_packets.env_arguments = {"horizon": HORIZON}
