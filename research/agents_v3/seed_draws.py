"""How often three seeds of a recipe meet the targets: every draw of :data:`DRAW` seeds from the n trained.

::

    python -m research.agents_v3.seed_draws RESULTS_JSON --agents S1 S2 S3 S4 [...] [--out FILE]

The agents named are n seeds of one recipe, each trained from scratch. For
each leaderboard group: every seed's mean error over the group's best
non-privileged classical controller's (:func:`research.agents_v3.groups.compare`),
their mean and standard deviation, and over all C(n, 3) draws of three seeds
the least and greatest three-seed mean and the share of draws whose mean meets
the group's target; then the share of draws that meet every group's target at
once, the done-when's test. A three-seed mean's ratio is the mean of its seeds'
ratios, the reference being the same episodes of the same controller. The
draws share seeds, so the shares are what this set of seeds gives, not an
estimate with independent trials; with n seeds they take C(n, 3) values.
Everything printed is computed from the file.
"""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np

from research.agents_v3.groups import compare, table_main

DRAW = 3
"""Seeds per draw: the issue's "the mean of at least three seeds"."""


def draws(results: dict, agents: list[str], picks: list[tuple[int, ...]] | None = None) -> tuple[list[dict], float]:
    """One row per group and the share of the draws that meet every target at once.

    ``picks`` are the draws, as indices into ``agents`` (default: every :data:`DRAW` of them).
    """
    if len(set(agents)) != len(agents) or len(agents) <= DRAW:
        raise ValueError(f"--agents must name more than {DRAW} distinct seeds, got {agents}")
    rows, _ = compare(results, agents)
    picks = list(combinations(range(len(agents)), DRAW)) if picks is None else picks
    met_all = np.ones(len(picks), dtype=bool)
    out = []
    for row in rows:
        ratios = np.array([r.mean for r in row["ratios"]])
        means = np.array([ratios[list(pick)].mean() for pick in picks])
        met = means <= row["target"]
        met_all &= met
        out.append(
            {
                "group": row["group"],
                "episodes": row["episodes"],
                "best": row["best"],
                "ratios": ratios,
                "mean": float(ratios.mean()),
                "std": float(ratios.std(ddof=1)),
                "draws": (float(means.min()), float(means.max())),
                "met": float(met.mean()),
                "target": row["target"],
            }
        )
    return out, float(met_all.mean())


def report(rows: list[dict], every: float, agents: list[str], command: str, drawn: str | None = None) -> str:
    """The markdown table of :func:`draws`' rows; ``drawn`` says what the draws were (default: every three)."""
    names = " | ".join(f"`{name}`" for name in agents)
    drawn = drawn or f"the {comb(len(agents), DRAW)} draws of {DRAW} of the {len(agents)} seeds"
    lines = [
        f"`{command}`",
        "",
        f"Each seed's mean tracking error over the group's best non-privileged classical controller's; the seeds' "
        f"mean and standard deviation; over {drawn}, the least and greatest {DRAW}-seed mean and the share of draws "
        "whose mean meets the target.",
        "",
        f"| group (episodes) | best classical | {names} | mean | std | {DRAW}-seed means | target | draws met |",
        "|---|---|" + "---:|" * len(agents) + "---:|---:|---|---:|---:|",
    ]
    for row in rows:
        cells = " | ".join(f"{r:.3f}" for r in row["ratios"])
        low, high = row["draws"]
        lines.append(
            f"| {row['group']} ({row['episodes']}) | `{row['best']}` | {cells} | {row['mean']:.3f} | "
            f"{row['std']:.3f} | {low:.3f}-{high:.3f} | {row['target']:g} | {100 * row['met']:.0f}% |"
        )
    lines += ["", f"Draws of {DRAW} seeds whose mean meets every group's target at once: {100 * every:.0f}%."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Print (and with --out write) the table of every draw of three seeds from the agents named."""

    def table(results: dict, agents: list[str], command: str) -> str:
        rows, every = draws(results, agents)
        return report(rows, every, agents, command)

    return table_main(
        argv, "python -m research.agents_v3.seed_draws", __doc__.split("\n\n")[0],
        f"more than {DRAW} seeds of one recipe, as named in the results", table,
    )  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
