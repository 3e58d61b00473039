"""Score shipped agents against the classical baselines on held-out episodes.

::

    python -m research.compare [--models NAME ...] [--episodes 50] [--out research/RESULTS.md]

Scenarios: the randomized delay (20-150 ms, random references and the paper's
ramp) and the mismatched plants of the leaderboard (90 ms, mass and aligning
stiffness +-20%, damping -+20%, random references), on seeds disjoint from
training, validation and the leaderboard's (from 200000 on). Every policy is
scored by :func:`sbw_gym.evaluation.evaluate` at the 1 ms control period.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sbw_gym.config import DEFAULT_CONTROL_PERIOD, delay_steps
from sbw_gym.files import write_text_atomic

__all__ = ["SCENARIOS", "main", "policy_factories", "score"]

TEST_SEED = 200_000

_PLUS = {"mass": 1.2, "damping": 0.8, "aligning_coefficient": 1.2}
_MINUS = {"mass": 0.8, "damping": 1.2, "aligning_coefficient": 0.8}


def _mismatched(scale: dict[str, float]) -> Any:
    from sbw_gym.params import PRESETS

    return PRESETS["sim"].scaled(**scale)


SCENARIOS: dict[str, Callable[[], dict[str, Any]]] = {
    "random-delay/random": lambda: {"delay": (0.02, 0.15), "reference": "random"},
    "random-delay/paper-ramp": lambda: {"delay": (0.02, 0.15), "reference": "paper-ramp"},
    "mismatch-plus/random": lambda: {
        "params": _mismatched(_PLUS),
        "nominal_params": "sim",
        "delay": 0.09,
        "reference": "random",
    },
    "mismatch-minus/random": lambda: {
        "params": _mismatched(_MINUS),
        "nominal_params": "sim",
        "delay": 0.09,
        "reference": "random",
    },
}
"""Scenario name -> env kwargs (built lazily)."""


def score(make: Callable[[Any], Any], env_kwargs: dict[str, Any], seeds: Sequence[int]) -> dict[str, float]:
    """Mean of the paper's metrics of ``make(env)`` over ``seeds`` in one batched env."""
    from agents.training.validation import summarize
    from sbw_gym.evaluation import evaluate
    from sbw_gym.vector_env import SteerByWireVectorEnv

    env = SteerByWireVectorEnv(num_envs=len(seeds), **env_kwargs)
    return summarize(evaluate(make(env), env=env, seeds=seeds))


def delay_floor(env_kwargs: dict[str, Any], seeds: Sequence[int]) -> dict[str, float]:
    """Error of an output that is the reference delayed by the episode's delay, ``y(t) = r(t - tau)``.

    What perfect tracking of the delayed reference leaves: a controller beats
    it only by anticipating the reference (no preview is observed).
    """
    from sbw_gym.evaluation import evaluate

    results = evaluate(_Zero(), seeds=seeds, env_kwargs=env_kwargs, record=True)
    means, maxima = [], []
    for result in results:
        reference = result.trajectory.reference
        lag = delay_steps(result.delay, env_kwargs.get("control_period", DEFAULT_CONTROL_PERIOD))
        delayed = np.concatenate([np.zeros(lag), reference[: len(reference) - lag]])
        means.append(np.mean(np.abs(reference - delayed)))
        maxima.append(np.max(np.abs(reference - delayed)))
    return {"mean_abs_error": float(np.mean(means)), "max_abs_error": float(np.mean(maxima))}


class _Zero:
    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros((len(observation), 1)), None


def policy_factories(models: Sequence[str]) -> dict[str, Callable[[Any], Any]]:
    """Name -> ``env -> policy`` for every baselines policy and the given models (names or folders)."""
    import agents
    from baselines import POLICIES, make_policy

    table: dict[str, Callable[[Any], Any]] = {}
    for name in POLICIES:
        table[name] = lambda env, name=name: make_policy(name, env)
    for name in models:
        table[name] = lambda env, name=name: agents.make(env, name=name)
    return table


def main(argv: list[str] | None = None) -> int:
    """Print (and optionally write) a markdown table of every policy on every scenario."""
    import torch

    torch.set_num_threads(1)
    import agents

    parser = argparse.ArgumentParser(prog="python -m research.compare", description=__doc__.split("\n\n")[0])
    parser.add_argument("--models", nargs="*", help="shipped model names (default: all)")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--out", type=Path)
    parser.add_argument(
        "--target",
        nargs="+",
        action="append",
        default=[],
        help="training seeds of one agent configuration (names or folders), scored against issue 5's targets; "
        "repeat for more configurations",
    )
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    models = agents.available() if args.models is None else args.models
    models = [*models, *(m for group in args.target for m in group if m not in models)]
    seeds = tuple(range(TEST_SEED, TEST_SEED + args.episodes))
    policies = policy_factories(models)
    rows: dict[str, dict[str, dict[str, float]]] = {}
    for scenario, kwargs in SCENARIOS.items():
        env_kwargs = kwargs()
        varied = env_kwargs["reference"] == "random" or isinstance(env_kwargs["delay"], tuple)
        scenario_seeds = seeds if varied else seeds[:1]
        rows.setdefault("(delay floor: y = r(t - tau))", {})[scenario] = delay_floor(env_kwargs, scenario_seeds)
        for name, make in policies.items():
            started = time.perf_counter()
            try:
                rows.setdefault(name, {})[scenario] = score(make, env_kwargs, scenario_seeds)
            except Exception as error:  # a baseline that cannot be built for a scenario is reported, not fatal
                print(f"{name} on {scenario}: {error}", file=sys.stderr)
                continue
            print(
                f"{scenario:26s} {name:28s} mean |e| {rows[name][scenario]['mean_abs_error']:.5f} "
                f"max |e| {rows[name][scenario]['max_abs_error']:.5f} ({time.perf_counter() - started:.1f} s)",
                file=sys.stderr,
            )
    command = "python -m research.compare " + " ".join(sys.argv[1:] if argv is None else argv)
    text = _INTRO.format(command=command.strip(), episodes=args.episodes, first=seeds[0], last=seeds[-1])
    text += _table(rows, list(SCENARIOS))
    for group in args.target:
        text += "\n" + _against_target(rows, list(SCENARIOS), group)
    print(text)
    if args.out:
        write_text_atomic(args.out, text)
    return 0


_INTRO = """# Agents against the classical baselines

Written by `{command}`.

Every policy is scored with `sbw_gym.evaluation.evaluate` at the 1 ms control
period on {episodes} held-out episodes per scenario (seeds {first}..{last}:
disjoint from the training seeds, 1000000 on, the validation seeds
100000-100049 and the leaderboard's 0..n-1; the paper-ramp scenario's
reference is fixed and its delay drawn per seed). Scenarios: the randomized
delay (20-150 ms per episode) with random references and with the paper's
ramp; the leaderboard's mismatched plants (90 ms; mass and aligning
coefficient x1.2 and damping x0.8, or the reverse; every controller told the
nominal plant). The delay-floor row is an output equal to the reference
delayed by the episode's delay: perfect tracking of the delayed reference,
beaten only by anticipating the reference (no preview is observed).

Each cell: mean |e| (mrad) / mean over episodes of the max |e| (mrad), and in
brackets both as ratios to imc-allpole. Last column: the means of those ratios
over the four scenarios. Rows `runs/...` are further training seeds of a
shipped configuration (its metadata's command with another `--seed`, and a
longer `--time-limit` where runs shared the machine; the limit was not reached).

"""


def _table(rows: dict[str, dict[str, dict[str, float]]], scenarios: list[str]) -> str:
    imc = rows.get("imc-allpole", {})
    lines = [
        "| policy | " + " | ".join(scenarios) + " | mean ratio to IMC (mean, max) |",
        "|---|" + "---|" * (len(scenarios) + 1),
    ]
    for name, cells in rows.items():
        parts, mean_ratios, max_ratios = [], [], []
        for scenario in scenarios:
            cell = cells.get(scenario)
            if cell is None:
                parts.append("n/a")
                continue
            ref = imc.get(scenario)
            text = f"{1e3 * cell['mean_abs_error']:.2f} / {1e3 * cell['max_abs_error']:.2f}"
            if ref:
                mean_ratio = cell["mean_abs_error"] / ref["mean_abs_error"]
                max_ratio = cell["max_abs_error"] / ref["max_abs_error"]
                mean_ratios.append(mean_ratio)
                max_ratios.append(max_ratio)
                text += f" ({mean_ratio:.2f}, {max_ratio:.2f})"
            parts.append(text)
        summary = f"{np.mean(mean_ratios):.2f}, {np.mean(max_ratios):.2f}" if mean_ratios else "n/a"
        lines.append(f"| {name} | " + " | ".join(parts) + f" | {summary} |")
    return "\n".join(lines) + "\n"


TARGETS = {"mean": 0.5, "max": 0.9, "best": 0.8}
"""Issue 5's targets: mean |e| at most 0.5x the IMC's and 0.8x the best classical baseline's, max |e| 0.9x the IMC's."""


def _ratios(cells: dict[str, dict[str, float]], imc: dict[str, dict[str, float]], scenarios: list[str]) -> dict:
    """Per-scenario ratios of mean |e| to the IMC's, and the means over the scenarios of the mean and max ratios."""
    per = {s: cells[s]["mean_abs_error"] / imc[s]["mean_abs_error"] for s in scenarios}
    maxima = [cells[s]["max_abs_error"] / imc[s]["max_abs_error"] for s in scenarios]
    return {"per": per, "mean": float(np.mean(list(per.values()))), "max": float(np.mean(maxima))}


def _against_target(rows: dict[str, dict[str, dict[str, float]]], scenarios: list[str], target: list[str]) -> str:
    """The target table: each training seed's ratios, their mean, the targets and the computed verdicts."""
    from baselines import POLICIES

    imc = rows["imc-allpole"]
    classical = {name: _ratios(rows[name], imc, scenarios) for name in POLICIES if name in rows}
    best = min(classical, key=lambda name: classical[name]["mean"])
    seeds = {name: _ratios(rows[name], imc, scenarios) for name in target}
    for ratios in seeds.values():
        ratios["best"] = ratios["mean"] / classical[best]["mean"]
    lines = [
        f"## Against the target (issue 5): {', '.join(f'`{name}`' for name in target)}",
        "",
        f"The best classical baseline over these scenarios is `{best}` (mean ratio to the IMC "
        f"{classical[best]['mean']:.3f}); the ratio to it is the agent's mean ratio divided by that one.",
        "",
        "| | " + " | ".join(f"`{name}`" for name in target) + " | mean over seeds | target | verdict (mean) |",
        "|---|" + "---|" * (len(target) + 3),
    ]

    def line(label: str, values: list[float], key: str | None) -> str:
        mean = float(np.mean(values))
        if key is None:
            tail = " | | "
        else:
            met = sum(v <= TARGETS[key] for v in values)
            verdict = "met" if mean <= TARGETS[key] else "not met"
            tail = f" | <= {TARGETS[key]} | {verdict} ({met} of {len(values)} seeds) "
        return f"| {label} | " + " | ".join(f"{v:.3f}" for v in values) + f" | {mean:.3f}{tail}|"

    lines.append(
        line("mean-error ratio to the IMC, mean over the scenarios", [r["mean"] for r in seeds.values()], "mean")
    )
    for scenario in scenarios:
        lines.append(line(f"... {scenario}", [r["per"][scenario] for r in seeds.values()], None))
    lines.append(line("max-error ratio to the IMC, mean over the scenarios", [r["max"] for r in seeds.values()], "max"))
    lines.append(
        line(f"mean-error ratio to the best classical baseline ({best})", [r["best"] for r in seeds.values()], "best")
    )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
