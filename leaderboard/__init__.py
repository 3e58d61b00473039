"""leaderboard: score every policy on a fixed, versioned benchmark suite.

``sbw-leaderboard`` (:mod:`leaderboard.cli`) runs every shipped baseline and
SB3 model, and any ``--policy module:factory``, on the suite, and writes
``results.json``, ``results.csv``, ``leaderboard.md`` and PNG figures.

One module per concept:

- :mod:`leaderboard.suite`: the scenarios, their groups, seeds and version;
- :mod:`leaderboard.policies`: finding, building and checking policies by name;
- :mod:`leaderboard.runner`: batched, parallel runs that score only what changed;
- :mod:`leaderboard.jobs`: a job (one policy on the seeds of one scenario) and how it runs;
- :mod:`leaderboard.probes`: each policy's check and timing before the jobs;
- :mod:`leaderboard.workers`: the pool of processes the jobs run in;
- :mod:`leaderboard.trajectories`: the recorded trajectories of the tracking figures;
- :mod:`leaderboard.cache`: the results kept between runs, and the fingerprints they are kept under;
- :mod:`leaderboard.progress`: a line per finished policy and the estimate of the time left;
- :mod:`leaderboard.results`: the results file's schema, validation and atomic writes;
- :mod:`leaderboard.aggregate`: means, 95% intervals and the overall rank;
- :mod:`leaderboard.table`: the Markdown table and the README block;
- :mod:`leaderboard.plots`: the figures.

From Python::

    from leaderboard.runner import run_suite
    from leaderboard.suite import QUICK_SUITE
    summary = run_suite(QUICK_SUITE, {"mine": "my_pkg.controllers:make"}, "results/mine")
"""
