"""Several training runs at once as Ray tasks: ``sbw-train --seeds 0-5`` (:func:`train_runs`).

::

    sbw-train --algo ppo --seeds 0-5 [--ray-address ADDRESS] [--threads 1]

Each run is one :func:`~agents.training.train.train` call in a Ray task that
reserves ``threads`` CPUs and sets torch's (and numba's) thread count to the
CPUs Ray assigned it, so Ray runs as many seeds at once as the cluster has
CPUs for and queues the rest: on one machine that is what starting the runs
by hand, one per core, gives, without oversubscribing the cores. Without an
address a local Ray instance is started for the command and stopped after it;
``--ray-address`` (or ``RAY_ADDRESS``) joins a running cluster
(``ray start --head`` on one machine, ``ray start --address HEAD:6379`` on the
others), whose nodes must have the project installed at the same version.

A task trains into a scratch folder on its node and sends the whole run folder
back; the command unpacks it to ``runs/<name>-s<seed>/`` where it was started,
the same folder a single ``sbw-train --seed <seed>`` leaves, so
``python -m agents.training.selection runs/<name>-s*`` and
``python -m research.per_scenario --seeds '<name>=runs/<name>-s*/model'`` take
the set as they take one run. A run that fails is reported with its error and
leaves nothing; the others finish.

Why Ray core rather than Ray Tune: a seed is one function call with one result
(its run folder), and nothing is searched, stopped early or compared while it
runs. Core tasks give exactly what is needed (a CPU reservation per run, a
cluster scheduler, one run's failure kept from the others) and leave the run
folder as ``sbw-train`` writes it; Tune would wrap each run in its own trial
folders, reporting loop and result directory. The same call takes any list of
configs, so a grid of variants is a list of :class:`TrainConfig` too.
"""

from __future__ import annotations

import io
import os
import re
import socket
import tarfile
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

__all__ = ["MAX_SEEDS", "RunOutcome", "parse_seeds", "train_runs"]

MAX_SEEDS = 1000
"""The most seeds one command takes."""

_SEEDS = re.compile(r"(\d+)(?:-(\d+))?")


def parse_seeds(text: str) -> tuple[int, ...]:
    """The seeds ``text`` names: a range ``0-5`` (both ends included), a list ``0,2,7`` or both (``0-2,9``).

    Examples
    --------
    >>> parse_seeds("0-3")
    (0, 1, 2, 3)
    >>> parse_seeds("4,0-1")
    (4, 0, 1)
    """
    seeds: list[int] = []
    for part in str(text).split(","):
        match = _SEEDS.fullmatch(part.strip())
        if not match:
            raise ValueError(f"--seeds must be whole numbers >= 0 as a range 0-5 or a list 0,2,7, got {text!r}")
        first = int(match[1])
        last = int(match[2]) if match[2] is not None else first
        if last < first:
            raise ValueError(f"--seeds range {part.strip()!r} runs backwards; write it low-high, as 0-5")
        seeds.extend(range(first, last + 1))
        if len(seeds) > MAX_SEEDS:
            raise ValueError(f"--seeds names more than {MAX_SEEDS} seeds: {text!r}")
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    if repeated:
        raise ValueError(f"--seeds names seed {repeated[0]} twice in {text!r}")
    return tuple(seeds)


@dataclass(frozen=True)
class RunOutcome:
    """One run of :func:`train_runs`: its folder and metadata, or the error it failed with."""

    seed: int
    name: str
    run_dir: Path | None
    """``runs/<name>``, where the command was started (None if the run failed)."""
    metadata: dict | None
    """The shipped model's ``metadata.json`` (None if the run failed)."""
    error: str | None
    """``"ExceptionType: message"`` of a failed run, else None."""
    node: str
    """The host the run trained on."""
    wall_time_s: float
    """Seconds from the task's start to its end on its node (set-up, training, validation)."""


def _train_task(config: Any, hyperparams: str | None) -> dict[str, Any]:
    """Train ``config`` in a scratch folder on this node; its run folder comes back as a tar archive.

    ``hyperparams`` is the text of the config's YAML file, read where the command was started
    (a node of a cluster need not have the file).
    """
    import numba
    import ray
    import torch

    from agents.training.train import train

    started = time.time()
    cpus = ray.get_runtime_context().get_assigned_resources().get("CPU", 1.0)
    threads = max(1, int(cpus))
    torch.set_num_threads(threads)
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    with tempfile.TemporaryDirectory(prefix="sbw-train-") as scratch:
        if hyperparams is not None:
            path = Path(scratch) / Path(config.hyperparams).name
            path.write_text(hyperparams)
            config = replace(config, hyperparams=path)
        log_dir = Path(scratch) / config.name
        result = train(replace(config, log_dir=log_dir, out=None, threads=threads, progress_bar=False))
        buffer = io.BytesIO()
        with tarfile.open(fileobj=buffer, mode="w") as archive:  # checkpoints are zips already: no compression
            archive.add(log_dir, arcname=config.name)
    return {
        "metadata": result.metadata,
        "archive": buffer.getvalue(),
        "node": socket.gethostname(),
        "wall_time_s": time.time() - started,
    }


def _unpack(archive: bytes, name: str, runs_dir: Path) -> Path:
    """Unpack a run's archive to ``runs_dir/name`` (all at once: the folder appears complete or not at all)."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{name}-", dir=runs_dir) as scratch:
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(scratch, filter="data")
        target = runs_dir / name
        os.replace(Path(scratch) / name, target)
    return target


def _cause(error: BaseException) -> str:
    """A failed task's error as one line, ``"Type: message"`` of what the training raised."""
    cause = getattr(error, "cause", None) or error
    text = str(cause).strip().splitlines()
    return f"{type(cause).__name__}: {text[-1] if text else ''}".rstrip(": ")


def train_runs(
    configs: Sequence[Any],
    runs_dir: str | Path = "runs",
    address: str | None = None,
    threads: int = 1,
    report: Callable[[str], None] = print,
) -> list[RunOutcome]:
    """Train each of ``configs`` (:class:`~agents.training.train.TrainConfig`, each named) as a Ray task.

    Parameters
    ----------
    configs
        The runs, each with a ``name`` of its own; their ``log_dir`` and ``out`` are ignored (each
        run's folder is ``runs_dir/<name>``, its model ``runs_dir/<name>/model``).
    runs_dir
        Where the run folders are gathered, on the machine that calls this.
    address
        A Ray cluster's address (``HOST:PORT`` of ``ray start --head``, or ``"auto"``); None starts
        a local Ray instance for the call (unless one is running in this process already) and stops it after.
    threads
        CPUs each task reserves; its torch and numba threads are the CPUs Ray assigns it.
    report
        Called with a line as the runs start and as each ends.

    Returns
    -------
    list of RunOutcome
        One per config, in the order given; a run that failed has its ``error`` and no folder.
    """
    import ray

    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be a whole number of CPUs >= 1, got {threads!r}")
    runs_dir = Path(runs_dir)
    names = [c.name for c in configs]
    if not names or any(not n for n in names) or len(set(names)) != len(names):
        raise ValueError(f"configs must be one or more runs, each with a name of its own, got names {names}")
    taken = [n for n in names if (runs_dir / n).exists()]
    if taken:
        raise ValueError(f"run folder {runs_dir / taken[0]} exists: move it away or pick another --name")
    address = address or os.environ.get("RAY_ADDRESS") or None
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(
            # "local": a new instance of this command's own, never one a stale ray start left on the machine
            address=address or "local",
            include_dashboard=False,
            log_to_driver=False,
            logging_level="warning",
            configure_logging=True,
            # Ray starts its workers at nice 15 by default; a local instance shares its machine with the
            # user's other work, and seeds trained at nice 0 run as fast as the same runs started by hand.
            _system_config=None if address else {"worker_niceness": 0},
        )
    try:
        nodes = [n for n in ray.nodes() if n.get("Alive")]
        node_cpus = [int(n["Resources"].get("CPU", 0)) for n in nodes]
        if max(node_cpus, default=0) < threads:
            raise ValueError(
                f"threads ({threads}) must fit on one Ray node; the largest has {max(node_cpus, default=0)} CPUs"
            )
        at_once = sum(c // threads for c in node_cpus)
        report(
            f"Ray: {sum(node_cpus)} CPUs on {len(nodes)} node(s); {len(configs)} run(s) of {threads} CPU and "
            f"{threads} torch thread(s) each, {min(at_once, len(configs))} at a time"
        )
        task = ray.remote(num_cpus=threads)(_train_task)
        started = time.time()
        pending = {
            task.remote(config, Path(config.hyperparams).read_text() if config.hyperparams else None): config
            for config in configs
        }
        outcomes: dict[str, RunOutcome] = {}
        while pending:
            (done,), _ = ray.wait(list(pending), num_returns=1)
            config = pending.pop(done)
            try:
                result = ray.get(done)
            except Exception as error:  # a failed run is reported; the others go on
                outcomes[config.name] = RunOutcome(config.seed, config.name, None, None, _cause(error), "", 0.0)
                report(f"{config.name}: failed after {time.time() - started:.0f} s: {_cause(error)}")
                continue
            run_dir = _unpack(result["archive"], config.name, runs_dir)
            meta = result["metadata"]
            outcomes[config.name] = RunOutcome(
                config.seed, config.name, run_dir, meta, None, result["node"], result["wall_time_s"]
            )
            shipped = meta["validation"]["shipped"]
            report(
                f"{config.name}: {run_dir} from {result['node']}: {meta['timesteps']} decisions in "
                f"{meta['wall_time_s']:.0f} s ({meta['timesteps'] / max(meta['wall_time_s'], 1e-9):.0f}/s); "
                f"validation mean |e| {shipped['mean_abs_error']:.5f} rad"
            )
    finally:
        if started_here:
            ray.shutdown()
    return [outcomes[name] for name in names]
