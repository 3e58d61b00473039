"""Agents against the best classical controller on every leaderboard group, from a leaderboard's ``results.json``.

::

    python -m research.agents_v3.groups RESULTS_JSON --agents A [B ...] [--out FILE]

The agents named are taken as the seeds of one recipe. For each group of the
suite: the best classical controller that reads nothing privileged (the
least group mean error among the results' baselines without the privileged
mark), each agent's mean error over it as a ratio with its 95% paired
bootstrap interval over the group's episodes (an episode is a (scenario,
seed) pair, the same for both; :func:`leaderboard.intervals.ratio_interval`),
the same for the seeds' mean (each episode's error averaged over the seeds),
the seeds' spread, rliable's probability that an episode of the seeds' mean
beats the classical controller's, and the verdict against the targets:
at most :data:`TARGET` times the best classical controller's mean error, and
:data:`RANDOMIZED_TARGET` times on the groups whose condition is drawn per
episode or per packet (:data:`RANDOMIZED`). Everything printed is computed
from the file.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from leaderboard.intervals import probability_of_improvement, ratio_interval
from sbw_gym.files import write_text_atomic

TARGET = 0.9
RANDOMIZED_TARGET = 0.8
RANDOMIZED = ("random-delay", "jitter", "network")
"""The groups whose delay is drawn per episode (random-delay, network) or per command (jitter)."""


def episode_errors(results: dict) -> dict[str, dict[str, dict[tuple[str, int], float]]]:
    """The mean tracking errors (rad): policy -> group -> (scenario, seed) -> error."""
    table: dict = defaultdict(lambda: defaultdict(dict))
    for episode in results["episodes"]:
        key = (episode["scenario"], int(episode["seed"]))
        table[episode["policy"]][episode["group"]][key] = float(episode["metrics"]["mean_abs_error"])
    return table


def classical(results: dict) -> list[str]:
    """The results' baselines that read nothing privileged."""
    return [name for name, about in results["about"].items() if about["kind"] == "baseline" and not about["privileged"]]


def best_classical(results: dict, group: str, errors: dict | None = None) -> str:
    """The group's best non-privileged classical controller: the least mean error over the group's episodes.

    ``errors`` is :func:`episode_errors` of the results, when the caller has it already.
    """
    errors = episode_errors(results) if errors is None else errors
    baselines = [name for name in classical(results) if group in errors.get(name, {})]
    if not baselines:
        raise ValueError(f"the results have no non-privileged classical controller on {group}")
    return min(baselines, key=lambda name: np.mean(list(errors[name][group].values())))


def compare(results: dict, agents: list[str]) -> tuple[list[dict], list[str]]:
    """One row per group (see the module docstring) and the group names, in the suite's order."""
    errors = episode_errors(results)
    missing = [name for name in agents if name not in errors]
    if missing:
        raise ValueError(f"agents {missing} have no episodes in the results; they have {sorted(errors)}")
    groups = list(dict.fromkeys(e["group"] for e in results["episodes"]))
    rows = []
    for group in groups:
        best = best_classical(results, group, errors)
        keys = sorted(errors[best][group])
        base = np.array([errors[best][group][k] for k in keys])
        per_agent = np.array([[errors[name][group][k] for k in keys] for name in agents])
        mean = per_agent.mean(axis=0)
        target = RANDOMIZED_TARGET if group in RANDOMIZED else TARGET
        ratios = [ratio_interval(errors_, base) for errors_ in per_agent]
        together = ratio_interval(mean, base)
        rows.append(
            {
                "group": group,
                "episodes": len(keys),
                "best": best,
                "best_error": float(base.mean()),
                "ratios": ratios,
                "mean": together,
                "spread": (min(r.mean for r in ratios), max(r.mean for r in ratios)),
                "improvement": probability_of_improvement(-mean, -base),
                "target": target,
                "met": together.mean <= target,
                "seeds_met": sum(r.mean <= target for r in ratios),
            }
        )
    return rows, groups


def _interval(interval) -> str:
    if np.isnan(interval.low):
        return f"{interval.mean:.3f}"
    return f"{interval.mean:.3f} [{interval.low:.3f}, {interval.high:.3f}]"


def report(rows: list[dict], agents: list[str], command: str) -> str:
    """The markdown table of :func:`compare`'s rows."""
    names = " | ".join(f"`{name}`" for name in agents)
    lines = [
        f"`{command}`",
        "",
        f"Mean tracking error over the best non-privileged classical controller's, per leaderboard group; 95% paired "
        f"bootstrap intervals over the group's episodes; target <= {TARGET:g} (<= {RANDOMIZED_TARGET:g} on "
        f"{', '.join(RANDOMIZED)}); P(better): rliable's probability that an episode of the seeds' mean has the "
        f"smaller error.",
        "",
        f"| group (episodes) | best classical (mrad) | {names} | seeds' mean | spread | P(better) | target | met |",
        "|---|---|" + "---:|" * len(agents) + "---:|---|---:|---:|---|",
    ]
    for row in rows:
        cells = " | ".join(_interval(r) for r in row["ratios"])
        low, high = row["spread"]
        verdict = f"{'yes' if row['met'] else 'no'} ({row['seeds_met']} of {len(agents)} seeds alone)"
        lines.append(
            f"| {row['group']} ({row['episodes']}) | `{row['best']}` {1000 * row['best_error']:.2f} | {cells} | "
            f"{_interval(row['mean'])} | {low:.3f}-{high:.3f} | {row['improvement']:.2f} | {row['target']:g} | "
            f"{verdict} |"
        )
    met = sum(row["met"] for row in rows)
    lines += ["", f"The seeds' mean meets the target on {met} of {len(rows)} groups."]
    return "\n".join(lines) + "\n"


def table_main(argv: list[str] | None, prog: str, description: str, agents_help: str, table) -> int:
    """A table command: read RESULTS_JSON, print ``table(results, agents, command)`` (and with --out write it).

    A missing or malformed file, or agents the results lack, is one line and exit 2.
    """
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("results", type=Path, help="a leaderboard's results.json")
    parser.add_argument("--agents", nargs="+", required=True, help=agents_help)
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    try:
        results = json.loads(args.results.read_text())
        text = table(results, args.agents, " ".join([prog, *argv]))
    except (OSError, ValueError, KeyError) as error:
        parser.error(f"{args.results}: {error}")
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Print (and with --out write) the table of the agents named against the best classical controller."""

    def table(results: dict, agents: list[str], command: str) -> str:
        rows, _ = compare(results, agents)
        return report(rows, agents, command)

    return table_main(
        argv, "python -m research.agents_v3.groups", __doc__.split("\n\n")[0],
        "the seeds of one recipe, as named in the results", table,
    )  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
