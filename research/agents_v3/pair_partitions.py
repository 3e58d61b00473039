"""Ensembles of two seeds, three at a time: every way to split 2k seeds into k pairs, against the targets.

::

    python -m research.agents_v3.pair_partitions RESULTS_JSON --agents ppo-pair-s0-s1 ppo-pair-s0-s2 ... [--out FILE]

The agents named are ensembles of two seeds (:mod:`research.agents_v3.ensemble`),
each named ``<prefix>-s<A>-s<B>``, for every pair of the seeds they are made
of. Three ensembles are three seeds of the recipe "the mean of two seeds'
networks" when no seed is in two of them: the draws are the partitions of the
six seeds into three pairs (15). For each group, as
:mod:`research.agents_v3.seed_draws` prints it: every ensemble's ratio to the
best non-privileged classical controller, and over the partitions the least
and greatest mean and the share that meets the target; then the share of the
partitions that meet every target at once. Everything printed is computed from
the file.
"""

from __future__ import annotations

import re

from research.agents_v3.groups import table_main
from research.agents_v3.seed_draws import DRAW, draws, report

_PAIR = re.compile(r".+-s(\d+)-s(\d+)")


def partitions(seeds: list[str]) -> list[list[tuple[str, str]]]:
    """Every split of ``seeds`` (an even number) into pairs, each pair in the seeds' order."""
    if not seeds:
        return [[]]
    first, rest = seeds[0], seeds[1:]
    return [[(first, other), *more] for i, other in enumerate(rest) for more in partitions(rest[:i] + rest[i + 1 :])]


def pair_draws(results: dict, agents: list[str]) -> tuple[list[dict], float, int]:
    """:func:`seed_draws.draws` over the partitions of the agents' seeds into pairs; and how many partitions."""
    pairs = {}
    for name in agents:
        match = _PAIR.fullmatch(name)
        if match is None:
            raise ValueError(f"--agents must be ensembles named <prefix>-s<A>-s<B>, got {name!r}")
        pairs[(match[1], match[2])] = name
    seeds = sorted({seed for pair in pairs for seed in pair}, key=int)
    if len(seeds) != 2 * DRAW:
        raise ValueError(f"--agents must pair {2 * DRAW} seeds, got the seeds {seeds}")
    splits = partitions(seeds)
    missing = sorted({pair for split in splits for pair in split} - set(pairs))
    if missing:
        raise ValueError(f"--agents must name an ensemble of every pair of the seeds; missing {missing}")
    index = {pair: agents.index(name) for pair, name in pairs.items()}
    rows, every = draws(results, agents, [tuple(index[pair] for pair in split) for split in splits])
    return rows, every, len(splits)


def main(argv: list[str] | None = None) -> int:
    """Print (and with --out write) the table of every partition of the seeds into ensembles of two."""

    def table(results: dict, agents: list[str], command: str) -> str:
        rows, every, count = pair_draws(results, agents)
        drawn = f"the {count} splits of the {2 * DRAW} seeds into {DRAW} pairs (three ensembles with no seed twice)"
        return report(rows, every, agents, command, drawn)

    return table_main(
        argv, "python -m research.agents_v3.pair_partitions", __doc__.split("\n\n")[0],
        "an ensemble of every pair of six seeds, named <prefix>-s<A>-s<B>", table,
    )  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
