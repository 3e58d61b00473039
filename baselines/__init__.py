"""Classical controllers of the reference paper behind one policy interface.

Every controller is a Stable-Baselines3 ``PolicyPredictor``
(:class:`baselines.policy.Controller`). :data:`POLICIES` maps stable names to
``"module:factory"`` strings; each factory takes an env and returns a fresh
controller designed from its nominal model::

    import gymnasium as gym
    from baselines import make_policy
    env = gym.make("sbw_gym:SteerByWire-v1")
    imc = make_policy("imc-allpole", env)
"""

from __future__ import annotations

from baselines.imc import IMC2DOF
from baselines.lqr import PredictorLQR
from baselines.pid import PID
from baselines.policy import Controller
from baselines.smith import SmithPID
from sbw_gym.entry_points import load

__all__ = [
    "IMC2DOF",
    "PID",
    "POLICIES",
    "PRIVILEGED",
    "Controller",
    "PredictorLQR",
    "SmithPID",
    "env_arguments",
    "make_policy",
]

#: Stable policy name -> "module:factory"; ``factory(env)`` returns a fresh Controller.
POLICIES: dict[str, str] = {
    "imc-allpole": "baselines.factories:imc_allpole",
    "imc-pade": "baselines.factories:imc_pade",
    "imc-taylor": "baselines.factories:imc_taylor",
    "imc-nodelay": "baselines.factories:imc_nodelay",
    "imc-nodelay-filters": "baselines.factories:imc_nodelay_filters",
    "pid": "baselines.factories:pid",
    "smith-pid": "baselines.factories:smith_pid",
    "lqr": "baselines.factories:lqr",
    "lqr-gentle": "baselines.factories:lqr_gentle",
    "lqr-delay-estimate": "baselines.factories:lqr_delay_estimate",
    "lqr-delay-oracle": "baselines.factories:lqr_delay_oracle",
    "lqr-timestamps": "baselines.factories:lqr_timestamps",
    "lqr-packets": "baselines.factories:lqr_packets",
}

#: Policies that read privileged information (the env built for them with ``observe_delay=True``).
PRIVILEGED: frozenset[str] = frozenset({"lqr-delay-oracle"})


def env_arguments(name: str) -> dict[str, object]:
    """The env arguments the policy ``name`` needs beyond an env's defaults ({} for most).

    Its factory's ``env_arguments`` (the packets' timestamps in the
    observation, horizon packets), and ``observe_delay=True`` for a
    privileged one (:data:`PRIVILEGED`).
    """
    if name not in POLICIES:
        raise ValueError(f"name must be one of {sorted(POLICIES)}, got {name!r}")
    factory = load(POLICIES[name])
    arguments = dict(getattr(factory, "env_arguments", None) or {})
    if getattr(factory, "observe_delay", False):
        arguments["observe_delay"] = True
    return arguments


def make_policy(name: str, env: object) -> Controller:
    """A fresh controller called ``name`` (a key of :data:`POLICIES`), designed for ``env``."""
    if name not in POLICIES:
        raise ValueError(f"name must be one of {sorted(POLICIES)}, got {name!r}")
    policy = load(POLICIES[name])(env)
    policy.name = name
    return policy
