"""The delay sweep delay by delay: agents against the group's best classical controller, from a ``results.json``.

::

    python -m research.agents_v3.sweep_delays RESULTS_JSON --agents A [B ...] [--out FILE]

The leaderboard's ``delay-sweep`` group runs the same seeded random references
at each of its delays. For each delay: the best non-privileged classical
controller of the whole group (as :mod:`research.agents_v3.groups` picks it),
its mean error there, and each agent's mean error over it with the 95% paired
bootstrap interval over that delay's episodes; the last column is the
agents' mean (each episode's error averaged over them), as for seeds of one
recipe. Everything printed is computed from the file.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from leaderboard.intervals import ratio_interval
from research.agents_v3.groups import _interval, best_classical, table_main

GROUP = "delay-sweep"


def delay_errors(results: dict) -> dict[str, dict[float, dict[int, float]]]:
    """The delay sweep's mean tracking errors (rad): policy -> delay (s) -> seed -> error."""
    table: dict = defaultdict(lambda: defaultdict(dict))
    for episode in results["episodes"]:
        if episode["group"] == GROUP:
            table[episode["policy"]][float(episode["delay"])][int(episode["seed"])] = float(
                episode["metrics"]["mean_abs_error"]
            )
    return table


def compare(results: dict, agents: list[str]) -> tuple[str, list[dict]]:
    """The best classical controller's name and one row per delay (see the module docstring)."""
    errors = delay_errors(results)
    missing = [name for name in agents if name not in errors]
    if missing:
        raise ValueError(f"agents {missing} have no {GROUP} episodes in the results; they have {sorted(errors)}")
    best = best_classical(results, GROUP)
    rows = []
    for delay in sorted(errors[best]):
        seeds = sorted(errors[best][delay])
        base = np.array([errors[best][delay][s] for s in seeds])
        per_agent = np.array([[errors[name][delay][s] for s in seeds] for name in agents])
        rows.append(
            {
                "delay": delay,
                "best_error": float(base.mean()),
                "ratios": [ratio_interval(e, base) for e in per_agent],
                "mean": ratio_interval(per_agent.mean(axis=0), base),
            }
        )
    return best, rows


def report(best: str, rows: list[dict], agents: list[str], command: str) -> str:
    """The markdown table of :func:`compare`'s rows."""
    names = " | ".join(f"`{name}`" for name in agents)
    lines = [
        f"`{command}`",
        "",
        f"The delay sweep's mean tracking error over `{best}`'s (the group's best non-privileged classical "
        f"controller) at each delay; 95% paired bootstrap intervals over the delay's episodes.",
        "",
        f"| delay (ms) | `{best}` (mrad) | {names} | mean |",
        "|---:|---:|" + "---:|" * (len(agents) + 1),
    ]
    for row in rows:
        cells = " | ".join(_interval(r) for r in row["ratios"])
        lines.append(
            f"| {1000 * row['delay']:g} | {1000 * row['best_error']:.2f} | {cells} | {_interval(row['mean'])} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print (and with --out write) the table of the agents named, delay by delay."""

    def table(results: dict, agents: list[str], command: str) -> str:
        return report(*compare(results, agents), agents, command)

    return table_main(
        argv, "python -m research.agents_v3.sweep_delays", __doc__.split("\n\n")[0],
        "the agents, as named in the results", table,
    )  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
