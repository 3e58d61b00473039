"""The agents' error over the best classical controller's as the plant or the delay leaves the training range.

::

    python -m research.out_of_range.out_of_range [--agents NAME_OR_MODEL_DIR,...] [--seeds 64]
        [--factors mass,damping,aligning_coefficient,friction_torque,current_gain,delay] [--out-dir DIR]

The shipped agents were trained with the plant drawn per episode in
:data:`sbw_gym.registration.PLANT_RANDOMIZATION` (mass and damping x0.75-1.25,
aligning coefficient and friction torque x0.7-1.3, current gain x0.9-1.1) and
base delays of 20-150 ms. This moves one factor at a time away from the
training range, the others nominal, and sets each agent's mean tracking error
against the best classical controller's on the same episodes.

Distance is a *range multiple* m: for a training range [lo, hi] around its
centre c (1 for a plant factor, 85 ms for the delay), the value is
c + m (hi - c) above and c - m (c - lo) below (:func:`range_value`), so m = 1
is the training range's edge and m = 1.5 half as far again; m in
:data:`MULTIPLES` on both sides. A value that is not physical (a scale or a
delay at or below 0) is dropped and listed; a value the env refuses (a delay
beyond the 200 ms its observation's command history spans) is listed with the
env's message.

- Plant factors: the true plant is the paper's ``sim`` preset with that one
  parameter scaled, the controllers' nominal model staying ``sim``: the
  leaderboard's mismatch mechanism (a :class:`leaderboard.suite.Plant` turned
  into env arguments by :meth:`leaderboard.suite.Scenario.env_kwargs`), at a
  fixed 90 ms delay (the suite's mismatch delay), random references.
- Delay: the ``sim`` plant at fixed delays from the training range's centre
  outward, and at 180 and 195 ms, near the features' 200 ms history
  (:data:`NEAR_HISTORY`); random references.

Every policy runs on the same held-out episodes, ``--seeds`` of them (64 by
default: a random reference's episodes differ so much that 8 leave a ratio's
interval about three times as wide, sqrt(64 / 8), and decide little), from
:data:`SEED` on (500000 on:
apart from the training seeds, 1000000 on, the validation and selection
seeds, 100000-100199, the leaderboard's, 0-15, ``research.compare``'s, 200000
on, ``research.per_scenario``'s, 300000 on, and the other research
experiments', 400000 on), all of a condition's episodes as one batch. The best
classical controller of a condition is the one of :data:`CLASSICAL` (the
non-privileged ones of the leaderboard) with the least mean error there; the
ratio's 95% interval is the paired bootstrap over the episodes of
:func:`leaderboard.intervals.ratio_interval`. An agent's verdict lists the
conditions within 1.5x the training range (m <= 1.5) where its ratio exceeds 1.
Where it loses, its residual base alone is scored on the same episodes, which
says whether falling back to the base there would help; beside it the table
has ``lqr-gentle`` told the delay, the base's law without its delay estimate.
Where an agent on the shipped base (:data:`ESTIMATE_BASE`) loses at a delay,
it is scored again on every delay with the estimate's candidates widened from
20-150 ms to :data:`WIDE_CANDIDATES` (:func:`wide_estimate_base`), and so is
that base alone: whether the loss is the estimate's range or the network's.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from leaderboard.intervals import ratio_interval
from leaderboard.suite import PLANTS, Plant, Scenario
from research.per_scenario import _label
from sbw_gym.files import atomic_path, write_text_atomic
from sbw_gym.params import PRESETS
from sbw_gym.registration import ENV_KWARGS, PLANT_RANDOMIZATION

__all__ = [
    "CLASSICAL",
    "ESTIMATE_BASE",
    "FACTORS",
    "MULTIPLES",
    "NEAR_HISTORY",
    "WIDE_CANDIDATES",
    "Condition",
    "Row",
    "conditions",
    "losses",
    "main",
    "range_value",
    "wide_estimate_base",
]

MULTIPLES = (0.0, 0.5, 1.0, 1.25, 1.5, 2.0, 3.0)
"""The range multiples m scored on each side of each factor's training range (0: the centre)."""
INSIDE = 1.5
"""The verdict's reach: conditions with m at most this."""
PLANT_FACTORS = tuple(PLANT_RANDOMIZATION)
FACTORS = (*PLANT_FACTORS, "delay")
DELAY_RANGE = ENV_KWARGS["SteerByWireRandomAll-v1"]["delay"]
"""The training's base delays (s): 20-150 ms, centre 85 ms, half-width 65 ms."""
NEAR_HISTORY = (0.180, 0.195)
"""Delays (s) near the 200 ms the agents' history features span."""
PLANT_DELAY = 0.09
"""The plant factors' fixed delay (s), the leaderboard's mismatch group's."""
CLASSICAL = ("imc-allpole", "lqr", "lqr-gentle", "lqr-delay-estimate")
"""The non-privileged classical controllers the agents are set against."""
SEED = 500_000
RATIO_TICKS = (0.25, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0)
FINE_RATIO_TICKS = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5, 1.7, 2.0, 2.5, 3.0)
"""The figure's ratio ticks: on a panel that spans more than a factor of 4, and on one that spans less."""
NOMINAL = PRESETS["sim"]


def range_value(low: float, high: float, multiple: float, side: str) -> float:
    """The value ``multiple`` times as far from the centre of [``low``, ``high``] as that range's edge on ``side``.

    The centre is 1 for a range of scales that holds 1 (a plant factor) and the midpoint otherwise (the delay);
    ``side`` is ``"above"`` (c + m (high - c)) or ``"below"`` (c - m (c - low)).

    >>> range_value(0.75, 1.25, 1.5, "below"), range_value(0.02, 0.15, 1.0, "above")
    (0.625, 0.15)
    """
    if not low < high:
        raise ValueError(f"low, high must be a range with low < high, got {low!r}, {high!r}")
    if not multiple >= 0:
        raise ValueError(f"multiple must be >= 0, got {multiple!r}")
    if side not in ("above", "below"):
        raise ValueError(f"side must be 'above' or 'below', got {side!r}")
    centre = 1.0 if low <= 1.0 <= high else 0.5 * (low + high)
    return centre + multiple * (high - centre) if side == "above" else centre - multiple * (centre - low)


def _range(factor: str) -> tuple[float, float]:
    return DELAY_RANGE if factor == "delay" else PLANT_RANDOMIZATION[factor]


@dataclass(frozen=True)
class Condition:
    """One factor at one value, the others nominal.

    Attributes
    ----------
    factor
        A name of :data:`FACTORS`.
    multiple
        Signed range multiple: negative below the centre, positive above.
    value
        The plant factor's scale, or the delay (s).
    """

    factor: str
    multiple: float
    value: float

    @property
    def label(self) -> str:
        """The value as the tables print it: ``x1.375`` or ``182.5 ms``."""
        return f"{1e3 * self.value:g} ms" if self.factor == "delay" else f"x{self.value:g}"

    def scenario(self, seeds: Sequence[int]) -> Scenario:
        """The condition as a leaderboard scenario on ``seeds`` (a plant factor's plant added to its ``PLANTS``)."""
        if self.factor == "delay":
            plant, delay = "sim", self.value
        else:
            plant, delay = f"out-of-range/{self.factor}-x{self.value:g}", PLANT_DELAY
            if self.value != 1.0:
                PLANTS.setdefault(
                    plant,
                    Plant(
                        NOMINAL.scaled(**{self.factor: self.value}),
                        NOMINAL,
                        f"sim plant with {self.factor} x{self.value:g}; nominal model = sim",
                    ),
                )
            else:
                plant = "sim"
        return Scenario(
            f"out-of-range/{self.factor}/{self.label}", "out-of-range", plant, "random", delay, seeds=tuple(seeds)
        )


def conditions(factors: Sequence[str] = FACTORS) -> tuple[list[Condition], list[tuple[str, float, float]]]:
    """The conditions of ``factors``, and those dropped as unphysical as (factor, signed multiple, value).

    Each factor's centre once (m = 0), then each multiple below and above, ordered by signed multiple; the
    delay also at :data:`NEAR_HISTORY`, placed at their multiples.
    """
    kept, dropped = [], []
    for factor in factors:
        if factor not in FACTORS:
            raise ValueError(f"factor must be one of {', '.join(FACTORS)}, got {factor!r}")
        low, high = _range(factor)
        points = {0.0: range_value(low, high, 0.0, "above")}
        for m in MULTIPLES[1:]:
            points[-m] = range_value(low, high, m, "below")
            points[m] = range_value(low, high, m, "above")
        if factor == "delay":
            centre, half = 0.5 * (low + high), 0.5 * (high - low)
            points.update({(d - centre) / half: d for d in NEAR_HISTORY})
        for signed in sorted(points):
            value = round(points[signed], 12)
            if value <= 0:
                dropped.append((factor, signed, value))
            else:
                kept.append(Condition(factor, signed, value))
    return kept, dropped


@dataclass(frozen=True)
class Row:
    """One condition's scores for one agent: the agent's and the classical controllers' errors, or a refusal."""

    condition: Condition
    agent: str
    classical: dict[str, float]  # name -> mean error (rad)
    best: str
    agent_error: float
    ratio: float
    low: float
    high: float
    refused: str | None = None


def losses(rows: Sequence[Row], agent: str, inside: float = INSIDE) -> list[Row]:
    """The rows of ``agent`` within ``inside`` range multiples where its ratio to the best classical exceeds 1."""
    return [
        r
        for r in rows
        if r.agent == agent and r.refused is None and abs(r.condition.multiple) <= inside + 1e-9 and r.ratio > 1.0
    ]


def _errors(build: Callable[[object], object], env_kwargs: dict, seeds: Sequence[int]) -> np.ndarray:
    """Per-episode mean absolute errors (rad) of ``build(env)`` on ``seeds``, one batch."""
    from agents.training.selection import episode_errors

    return episode_errors(build, env_kwargs, seeds)[0]


def _refusal(env_kwargs: dict) -> str | None:
    """The env's message if it refuses ``env_kwargs``, else None."""
    from sbw_gym.vector_env import SteerByWireVectorEnv

    try:
        SteerByWireVectorEnv(num_envs=1, **env_kwargs).close()
    except ValueError as error:
        return str(error)
    return None


def _classical_builder(name: str) -> Callable[[object], object]:
    from baselines import make_policy

    return lambda env: make_policy(name, env)


def _agent_builder(name: str) -> Callable[[object], object]:
    import agents

    return lambda env: agents.load(name, env=env)


def _agent_kwargs(name: str) -> dict:
    from agents.registry import env_arguments

    return env_arguments(name)


def score(
    conds: Sequence[Condition], agent_names: Sequence[str], seeds: Sequence[int], log: Callable[[str], None]
) -> tuple[list[Row], dict[tuple[Condition, str], np.ndarray]]:
    """Every agent's and classical controller's per-episode errors on each condition, as rows and raw errors."""
    from baselines import env_arguments

    rows, raw = [], {}
    cache: dict[tuple, dict[str, np.ndarray]] = {}  # the centre is the same condition for every plant factor
    for cond in conds:
        kwargs = cond.scenario(seeds).env_kwargs()
        key = (repr(kwargs["params"]), repr(kwargs["nominal_params"]), kwargs["delay"])
        refused = _refusal(kwargs)
        if refused is not None:
            log(f"{cond.factor} {cond.label}: refused by the env: {refused}")
            for agent in agent_names:
                rows.append(Row(cond, agent, {}, "", math.nan, math.nan, math.nan, math.nan, refused))
            continue
        if key not in cache:
            started = time.perf_counter()
            errors = {
                name: _errors(_classical_builder(name), {**kwargs, **env_arguments(name)}, seeds) for name in CLASSICAL
            }
            for agent in agent_names:
                errors[agent] = _errors(_agent_builder(agent), {**kwargs, **_agent_kwargs(agent)}, seeds)
            cache[key] = errors
            log(f"{cond.factor} {cond.label}: scored in {time.perf_counter() - started:.0f} s")
        errors = cache[key]
        means = {name: float(errors[name].mean()) for name in CLASSICAL}
        best = min(CLASSICAL, key=means.__getitem__)
        for agent in agent_names:
            interval = ratio_interval(errors[agent], errors[best])
            rows.append(
                Row(cond, agent, means, best, float(errors[agent].mean()), interval.mean, interval.low, interval.high)
            )
            raw[cond, agent] = errors[agent]
        for name in CLASSICAL:
            raw[cond, name] = errors[name]
    return rows, raw


def _interval(low: float, high: float) -> str:
    return f"[{low:.3f}, {high:.3f}]" if not math.isnan(low) else "none (fewer than 4 episodes)"


def _multiple(signed: float) -> str:
    return f"{'-' if signed < 0 else '+' if signed > 0 else ''}{abs(signed):.3g}"


def _table(factor: str, rows: Sequence[Row], agent_names: Sequence[str]) -> list[str]:
    value = "delay" if factor == "delay" else "scale"
    head = ["m", value, *(f"`{n}`" for n in CLASSICAL), "best classical"]
    for agent in agent_names:
        head += [f"`{_label(agent)}`", "ratio", "95% interval"]
    lines = [
        "| " + " | ".join(head) + " |",
        "|" + "---:|" * 2 + "---:|" * len(CLASSICAL) + "---|" + "---:|---:|---|" * len(agent_names),
    ]
    by_condition: dict[Condition, dict[str, Row]] = {}
    for r in rows:
        if r.condition.factor == factor:
            by_condition.setdefault(r.condition, {})[r.agent] = r
    for cond, per_agent in by_condition.items():
        first = next(iter(per_agent.values()))
        cells = [_multiple(cond.multiple), cond.label]
        if first.refused is not None:
            cells += ["refused by the env"] + [""] * (len(CLASSICAL) - 1) + [""] + ["", "", ""] * len(agent_names)
        else:
            cells += [f"{1e3 * first.classical[n]:.2f}" for n in CLASSICAL] + [f"`{first.best}`"]
            for agent in agent_names:
                r = per_agent[agent]
                cells += [f"{1e3 * r.agent_error:.2f}", f"{r.ratio:.3f}", _interval(r.low, r.high)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _base_finding(
    agent: str, lost: Sequence[Row], seeds: Sequence[int], raw: dict, log: Callable[[str], None]
) -> list[str]:
    """Score the agent's residual base alone on the conditions it loses; the measured finding, as lines."""
    from agents.registry import read_metadata
    from sbw_gym.entry_points import load

    base = (read_metadata(agent).get("agent") or {}).get("base")
    if not base:
        return [f"`{_label(agent)}` has no residual base (a plain agent): no fallback to measure.", ""]
    build = load(base, argument="base")
    told = "lqr-gentle"  # the gentle LQR designed for the condition's delay, which the plant factors' envs fix
    lines = [
        f"`{_label(agent)}`'s base `{base}` alone on the conditions it loses, on the same episodes (mrad), beside "
        f"`{told}` (the gentle LQR designed for the condition's known delay):",
        "",
        f"| factor | value | m | agent | its base alone | `{told}` | best classical | agent / base | 95% interval "
        "| base / best classical | 95% interval |",
        "|---|---:|---:|---:|---:|---:|---|---:|---|---:|---|",
    ]
    worse, clearly_worse, lowered, base_wins, told_better = [], [], [], [], []
    for r in lost:
        kwargs = r.condition.scenario(seeds).env_kwargs()
        base_errors = _errors(build, {**kwargs, **_agent_kwargs(agent)}, seeds)
        agent_errors, best_errors = raw[r.condition, agent], raw[r.condition, r.best]
        own = ratio_interval(agent_errors, base_errors)
        fallback = ratio_interval(base_errors, best_errors)
        log(f"base {base} on {r.condition.factor} {r.condition.label}: {1e3 * base_errors.mean():.2f} mrad")
        name = f"{r.condition.factor} {r.condition.label}"
        if own.mean > 1:
            worse.append(name)
            lowered.append(f"{name} {r.ratio:.3f} -> {fallback.mean:.3f}")
        if own.low > 1:
            clearly_worse.append(name)
        if fallback.mean <= 1:
            base_wins.append(name)
        if r.classical[told] < base_errors.mean():
            told_better.append(f"{name} {1e3 * r.classical[told]:.2f} against {1e3 * base_errors.mean():.2f}")
        lines.append(
            f"| {r.condition.factor} | {r.condition.label} | {_multiple(r.condition.multiple)} "
            f"| {1e3 * r.agent_error:.2f} | {1e3 * base_errors.mean():.2f} | {1e3 * r.classical[told]:.2f} "
            f"| `{r.best}` {1e3 * r.classical[r.best]:.2f} | {own.mean:.3f} | {_interval(own.low, own.high)} "
            f"| {fallback.mean:.3f} | {_interval(fallback.low, fallback.high)} |"
        )

    def listed(names: list[str]) -> str:
        return f"{len(names)} of {len(lost)}" + (f" ({'; '.join(names)})" if names else "")

    lines += [
        "",
        f"- The residual (the network's corrections) raises the error over its base alone on {listed(worse)}; "
        f"clearly (the interval above 1) on {listed(clearly_worse)}. There, falling back to the base would lower "
        f"the ratio to the best classical controller ({'; '.join(lowered) or 'nowhere'}).",
        f"- The base alone is at or below the best classical controller on {listed(base_wins)}: only there would "
        "the fallback remove the loss.",
        f"- `{told}`, the gentle LQR told the condition's delay, is below the base (mrad) on {listed(told_better)}: "
        "there part of the base's loss is its delay estimate, which picks among fixed candidate delays "
        f"({_candidates()}).",
        "",
    ]
    return lines


def _candidates() -> str:
    """The delay estimate's candidate delays, as the controller's defaults give them."""
    import inspect

    from baselines.scheduled_lqr import DelayScheduledLQR

    parameters = inspect.signature(DelayScheduledLQR).parameters
    low, high = parameters["delay_range"].default
    spacing = parameters["lag_spacing"].default
    return f"`DelayScheduledLQR`'s defaults: {1e3 * low:g}-{1e3 * high:g} ms, {1e3 * spacing:g} ms apart"


ESTIMATE_BASE = "baselines.factories:lqr_gentle_delay_estimate"
"""The residual base whose delay estimate :func:`wide_estimate_base` widens."""
WIDE_CANDIDATES = (0.005, 0.195)
"""The widened estimate's candidate delays (s): every delay the 200 ms history leaves room for, 5 ms apart."""


def wide_estimate_base(env: object) -> object:
    """:data:`ESTIMATE_BASE` with its delay estimate's candidates over :data:`WIDE_CANDIDATES`.

    The same law (``lqr-gentle`` on the env's nominal model, the estimate's other settings as they are), so an
    agent on it sees what it saw in training wherever the estimate picks a delay of the training range.
    """
    from baselines.factories import is_bench
    from baselines.presets import preset_for
    from baselines.scheduled_lqr import DelayScheduledLQR

    kwargs = preset_for("lqr-gentle", is_bench(env)).kwargs
    return DelayScheduledLQR.from_env(env, schedule="estimate", delay_range=WIDE_CANDIDATES, **kwargs)


def _wide_finding(
    agent: str, rows: Sequence[Row], seeds: Sequence[int], raw: dict, log: Callable[[str], None]
) -> list[str]:
    """The agent with its base's estimate widened (and that base alone) on every delay condition, as lines."""
    import json
    import shutil
    import tempfile

    from agents.registry import MODELS_DIR, read_metadata

    metadata = read_metadata(agent)
    wide_entry = "research.out_of_range.out_of_range:wide_estimate_base"
    delays = [r for r in rows if r.agent == agent and r.condition.factor == "delay" and r.refused is None]
    lines = [
        f"The agent on its base with the delay estimate's candidates widened to {1e3 * WIDE_CANDIDATES[0]:g}-"
        f"{1e3 * WIDE_CANDIDATES[1]:g} ms (`{wide_entry}`: the same network and law; only the estimate's candidates "
        "differ), and that base alone, on every delay, the same episodes (mrad):",
        "",
        "| delay | m | agent | agent, wide estimate | wide base alone | best classical | agent, wide / best "
        "| 95% interval |",
        "|---:|---:|---:|---:|---:|---|---:|---|",
    ]
    with tempfile.TemporaryDirectory() as folder:
        model = Path(folder) / "wide-estimate"
        shutil.copytree(Path(agent) if Path(agent).is_dir() else MODELS_DIR / agent, model)
        metadata["agent"]["base"] = wide_entry
        write_text_atomic(model / "metadata.json", json.dumps(metadata, indent=2) + "\n")
        won, lost_inside, base_won, base_lost = [], [], [], []
        for r in delays:
            kwargs = {**r.condition.scenario(seeds).env_kwargs(), **_agent_kwargs(agent)}
            wide_agent = _errors(_agent_builder(str(model)), kwargs, seeds)
            wide_base = _errors(wide_estimate_base, kwargs, seeds)
            best = raw[r.condition, r.best]
            ratio = ratio_interval(wide_agent, best)
            log(f"wide estimate on delay {r.condition.label}: agent {1e3 * wide_agent.mean():.2f} mrad")
            if abs(r.condition.multiple) <= INSIDE + 1e-9:
                (lost_inside if ratio.mean > 1 else won).append(f"{r.condition.label} {ratio.mean:.3f}")
                if ratio.mean > 1:
                    (base_won if wide_base.mean() <= best.mean() else base_lost).append(
                        f"{r.condition.label} {wide_base.mean() / best.mean():.3f}"
                    )
            lines.append(
                f"| {r.condition.label} | {_multiple(r.condition.multiple)} | {1e3 * r.agent_error:.2f} "
                f"| {1e3 * wide_agent.mean():.2f} | {1e3 * wide_base.mean():.2f} | `{r.best}` {1e3 * best.mean():.2f} "
                f"| {ratio.mean:.3f} | {_interval(ratio.low, ratio.high)} |"
            )
    lines += [
        "",
        f"With the widened estimate the agent is at or below the best classical controller on {len(won)} of the "
        f"{len(won) + len(lost_inside)} delays within {INSIDE:g}x ({'; '.join(won) or 'none'}) and above it on "
        f"{len(lost_inside)} ({'; '.join(lost_inside) or 'none'}).",
    ]
    if base_won:
        lines.append(
            f"Of those, the widened base alone is at or below the best classical controller on {len(base_won)} "
            f"({'; '.join(base_won)}, its ratio): there the network's corrections are the loss, and the agent should "
            "fall back to the widened base."
        )
    if base_lost:
        lines.append(
            f"The widened base alone is above the best classical controller on {len(base_lost)} of them too "
            f"({'; '.join(base_lost)}, its ratio): there the base's law itself falls short of the best classical "
            "controller, and no fallback to the base removes the loss."
        )
    lines.append("")
    return lines


def figure(rows: Sequence[Row], factors: Sequence[str], agent_names: Sequence[str], path: Path) -> None:
    """Each agent's ratio to the best classical against the signed range multiple, a panel per factor."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker

    columns = min(3, len(factors))
    lines_of = math.ceil(len(factors) / columns)
    fig, axes = plt.subplots(lines_of, columns, figsize=(4.6 * columns, 3.6 * lines_of), squeeze=False)
    for ax, factor in zip(axes.flat, factors, strict=False):
        for edge in (-INSIDE, -1.0, 1.0, INSIDE):
            ax.axvline(edge, color="0.6" if abs(edge) == 1.0 else "0.8", ls="--" if abs(edge) == 1.0 else ":", lw=1)
        ax.axhline(1.0, color="k", lw=0.8)
        refused = []
        for agent in agent_names:
            mine = [r for r in rows if r.agent == agent and r.condition.factor == factor]
            refused = [r.condition.label for r in mine if r.refused is not None]
            scored = [r for r in mine if r.refused is None]
            x = np.array([r.condition.multiple for r in scored])
            y = np.array([r.ratio for r in scored])
            low = np.array([r.low for r in scored])
            high = np.array([r.high for r in scored])
            yerr = np.vstack([y - low, high - y]) if not np.isnan(low).any() else None
            ax.errorbar(x, y, yerr=yerr, marker="o", ms=4, capsize=2, label=f"{_label(agent)}")
        title = factor.replace("_", " ")
        if refused:
            title += f"\n(refused by the env: {', '.join(refused)})"
        ax.set_title(title, fontsize=10)
        ax.axvspan(-1.0, 1.0, color="0.93", zorder=0)
        ax.set_yscale("log")  # a ratio: twice as bad and half as bad lie as far from 1
        bottom, top = ax.get_ylim()
        ax.yaxis.set_major_locator(ticker.FixedLocator(RATIO_TICKS if top / bottom > 4 else FINE_RATIO_TICKS))
        ax.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        ax.yaxis.set_minor_locator(ticker.NullLocator())
        ax.set_xlabel("range multiple m (below < 0 < above)")
        ax.set_ylabel("agent / best classical")
        ax.grid(alpha=0.3, which="both")
    for ax in list(axes.flat)[len(factors) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8, loc="best")
    fig.suptitle(
        "Mean error over the best classical controller's (95% intervals); dashed: training edge, dotted: 1.5x",
        fontsize=10,
    )
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Score the conditions, write the tables and the figure."""
    parser = argparse.ArgumentParser(
        prog="python -m research.out_of_range.out_of_range", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--agents",
        default="ppo-residual-all",
        help="shipped model names or model folders, comma-separated (default ppo-residual-all)",
    )
    parser.add_argument("--seeds", type=int, default=64, help=f"episodes per condition, seeds {SEED} on (1-100000)")
    parser.add_argument("--factors", default=",".join(FACTORS), help=f"comma-separated, of {', '.join(FACTORS)}")
    parser.add_argument(
        "--out-dir",
        type=Path,
        default=Path(__file__).parent,
        help="where out-of-range.md and out-of-range.png go (default: this folder)",
    )
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if not 1 <= args.seeds <= 100_000:
        parser.error(f"--seeds must be a whole number of episodes from 1 to 100000, got {args.seeds}")
    factors = [f.strip() for f in args.factors.split(",") if f.strip()]
    bad = [f for f in factors if f not in FACTORS]
    if not factors or bad:
        parser.error(f"--factors must name some of {', '.join(FACTORS)}, comma-separated; got {args.factors!r}")
    agent_names = [a.strip() for a in args.agents.split(",") if a.strip()]
    from agents.registry import ModelFileError, read_metadata

    try:
        for agent in agent_names:
            read_metadata(agent)
    except (ValueError, ModelFileError) as error:
        parser.error(f"--agents: {error}")
    if not agent_names:
        parser.error("--agents must name at least one shipped model or model folder")
    import torch

    torch.set_num_threads(1)
    seeds = list(range(SEED, SEED + args.seeds))
    command = f"python -m research.out_of_range.out_of_range {' '.join(sys.argv[1:] if argv is None else argv)}"
    conds, dropped = conditions(factors)

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    started = time.perf_counter()
    rows, raw = score(conds, agent_names, seeds, log)
    lines = [
        f"`{command.strip()}`",
        "",
        f"Mean tracking error (mrad) over {args.seeds} held-out episodes per condition (seeds {seeds[0]}-{seeds[-1]}, "
        "random references), one factor away from the training range at a time, the others nominal; plant factors "
        f"at {1e3 * PLANT_DELAY:g} ms with the controllers' nominal model the `sim` preset. m is the signed range "
        "multiple (m = +-1: the training range's edge). Ratio: the agent's mean error over the best classical "
        "controller's, with its 95% paired bootstrap interval over the episodes (`leaderboard.intervals`). The "
        "classical controllers are designed on the env's nominal model, which at a fixed delay has that delay (as on "
        "the leaderboard's delay sweep), `lqr-delay-estimate` estimating it online as the agent's base does.",
        "",
    ]
    if dropped:
        lines += [
            "Dropped as unphysical (a value at or below 0): "
            + ", ".join(
                f"{f} m = {_multiple(m)} ({f'{1e3 * v:g} ms' if f == 'delay' else f'x{v:g}'})" for f, m, v in dropped
            )
            + ".",
            "",
        ]
    refusals = {r.condition: r.refused for r in rows if r.refused is not None}
    if refusals:
        lines += [
            "Refused by the env: " + "; ".join(f'{c.factor} {c.label} ("{msg}")' for c, msg in refusals.items()) + ".",
            "",
        ]
    for factor in factors:
        lines += [f"## {factor}", "", *_table(factor, rows, agent_names), ""]
    lines += [
        "## Verdict",
        "",
        f"The conditions within {INSIDE:g}x the training range (|m| <= {INSIDE:g}) where "
        "the agent's mean error exceeds the best classical controller's (ratio above 1):",
        "",
    ]
    findings = []
    for agent in agent_names:
        lost = losses(rows, agent)
        if not lost:
            lines += [f"- `{_label(agent)}`: none", ""]
            continue
        lines += [
            f"- `{_label(agent)}`: {len(lost)} conditions",
            "",
            "| factor | value | m | ratio | 95% interval | best classical |",
            "|---|---:|---:|---:|---|---|",
        ]
        lines += [
            f"| {r.condition.factor} | {r.condition.label} | {_multiple(r.condition.multiple)} | {r.ratio:.3f} "
            f"| {_interval(r.low, r.high)} | `{r.best}` |"
            for r in lost
        ]
        lines.append("")
        findings += _base_finding(agent, lost, seeds, raw, log)
        base = (read_metadata(agent).get("agent") or {}).get("base")
        if base == ESTIMATE_BASE and any(r.condition.factor == "delay" for r in lost):
            findings += _wide_finding(agent, rows, seeds, raw, log)
    if findings:
        lines += ["## Why: the residual base alone where the agent loses", "", *findings]
    elapsed = time.perf_counter() - started
    log(f"scored in {elapsed:.0f} s")
    out = args.out_dir
    write_text_atomic(out / "out-of-range.md", "\n".join(lines) + "\n")
    figure(rows, factors, agent_names, out / "out-of-range.png")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
