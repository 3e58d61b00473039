"""What a policy is and where it comes from: the ``about`` block of ``results.json``.

:func:`describe` reads, for one policy, what its entry string leads to and
nothing else, so the same code and model files give the same block:

- a classical baseline (``baselines.*:factory``): the first line of its
  factory's docstring, and its tuning (the preset's arguments and source,
  simulation and bench) when a preset carries its name;
- a shipped SB3 agent (``agent:<name>``): a line built from its
  ``metadata.json``: the algorithm, the base controller of a residual agent,
  the env id it trained on, the training command, seed, timesteps, and why
  this run was kept;
- any other policy (``--policy``): its factory's docstring.

Every block says whether the policy reads privileged information
(:func:`leaderboard.policies.is_privileged`). A policy that cannot be
imported still gets a block, its description saying why.
"""

from __future__ import annotations

import importlib
from typing import Any

from leaderboard.policies import AGENT_PREFIX, PolicyError, is_privileged, load_factory

__all__ = ["KINDS", "describe"]

#: The kinds of policy, as :func:`describe` names them.
KINDS = ("baseline", "agent", "user")

# The metadata keys copied into an agent's block, as they are (all are plain JSON values).
_AGENT_KEYS = ("algo", "env_id", "env_kwargs", "command", "seed", "timesteps", "n_envs", "kept", "shipped_because")


# SB3's spelling of the algorithms' names.
_ALGORITHMS = {"ppo": "PPO", "sac": "SAC", "td3": "TD3", "a2c": "A2C", "recurrentppo": "RecurrentPPO", "tqc": "TQC"}


def _first_line(text: str | None) -> str:
    lines = [line.strip() for line in (text or "").strip().splitlines()]
    paragraph = []
    for line in lines:
        if not line:
            break
        paragraph.append(line)
    return " ".join(paragraph).replace("``", "")  # reST literals read as plain text on a page


def _kind(entry: str) -> str:
    if entry.startswith(AGENT_PREFIX):
        return "agent"
    return "baseline" if entry.partition(":")[0].split(".")[0] == "baselines" else "user"


def _tuning(name: str) -> list[dict[str, Any]]:
    """The simulation and bench presets called ``name`` (empty if none is)."""
    try:
        presets = importlib.import_module("baselines.presets")
    except ImportError:
        return []
    found = []
    for plant, table in (("sim", presets.SIM), ("bench", presets.BENCH)):
        preset = table.get(name)
        if preset is not None:
            found.append(
                {
                    "plant": plant,
                    "controller": preset.controller,
                    "kwargs": dict(preset.kwargs),
                    "source": preset.source,
                }
            )
    return found


def _plants(agent: dict[str, Any]) -> str:
    plants = agent.get("plants") or {}
    return "".join(f", with a network of its own for the {plant} plant" for plant in plants)


def _agent(model: str) -> dict[str, Any]:
    try:
        agents = importlib.import_module("agents")
        meta = agents.read_metadata(model)
    except Exception as error:  # a missing or corrupt model file: the block says so
        return {"description": f"SB3 agent {model!r}; its metadata cannot be read: {error}"}
    agent = meta.get("agent") or {}
    base = agent.get("base")
    algo = _ALGORITHMS.get(str(meta.get("algo")), str(meta.get("algo", "?")))
    what = f"{algo} agent" + (f", a residual correction on {base}" if base else "")
    block: dict[str, Any] = {
        "description": f"{what}, trained on {meta.get('env_id', '?')}{_plants(agent)}.",
        "source": f"agents/models/{model}/metadata.json",
        "training": {k: meta[k] for k in _AGENT_KEYS if k in meta},
    }
    if agent:
        block["training"]["agent"] = agent
    return block


def describe(name: str, entry: str) -> dict[str, Any]:
    """The ``about`` block of policy ``name`` with entry ``entry`` (see the module docstring).

    Returns a JSON-ready dict with ``kind`` (one of :data:`KINDS`), ``entry``,
    ``privileged``, ``description`` (one line) and, where known, ``source``
    (the file it comes from), ``tuning`` (a baseline's presets) and
    ``training`` (an agent's command, env id and the decisions behind it).

    >>> block = describe("pid", "baselines.factories:pid")
    >>> block["kind"], block["privileged"], block["description"]
    ('baseline', False, "The paper's PID baseline.")
    """
    kind = _kind(entry)
    block: dict[str, Any] = {"kind": kind, "entry": entry, "privileged": is_privileged(entry)}
    if kind == "agent":
        block.update(_agent(entry[len(AGENT_PREFIX) :]))
        return block
    module = entry.partition(":")[0]
    block["source"] = module.replace(".", "/") + ".py"
    try:
        factory = load_factory(entry)
    except PolicyError as error:
        block["description"] = f"cannot be imported: {error}"
        return block
    block["description"] = _first_line(getattr(factory, "__doc__", None)) or f"{entry} (no docstring)"
    if kind == "baseline":
        tuning = _tuning(name)
        if tuning:
            block["tuning"] = tuning
    return block
