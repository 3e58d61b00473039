"""Scored results kept between runs, so that only what changed is scored again.

A policy's episodes on a suite are kept under a key of four parts:

- the suite's fingerprint (:meth:`leaderboard.suite.Suite.fingerprint`: its
  scenarios, seeds, plants and references);
- the environment's fingerprint: a hash of the source files of the
  ``sbw_gym`` package (the simulator, the references, the metrics), since
  they make the episodes as much as the policy does;
- the policy's fingerprint (:func:`policy_fingerprint`);
- the package version (``sbw_gym.__version__``) and the results schema version.

The policy's fingerprint follows one rule, with known limits:

- ``"agent:<name>"``: every file of the model's folder
  (``agents/models/<name>/``: the network, the normalization statistics, the
  metadata) and the source files of the ``agents`` and ``baselines``
  packages (the agent's observation features and, for a residual agent, its
  base controller);
- ``"package.module:factory"``: the source files (``*.py``) of the
  factory's top-level package, or the module's own file when it is not in a
  package, and the entry string itself.

What the rule cannot see: code the factory imports from other packages, data
files it reads outside its model folder, environment variables, installed
library versions. After changing any of those, run with ``--no-cache``. A
policy whose fingerprint cannot be computed (its module cannot be found) is
never taken from the cache.

The cache is a folder of JSON files, one per key, each written atomically; it
holds a ``.gitignore`` of ``*`` so that a cache inside a tracked results
folder never shows in ``git status``. Only complete results are kept (every
scenario scored, no failure); episodes are stored without the policy's name,
so the same policy under another name is found too. Tracking trajectories
(for the figures) are kept beside them, one ``.npz`` per (policy, scenario,
seed).
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import sbw_gym
from leaderboard.policies import AGENT_PREFIX
from leaderboard.results import SCHEMA_VERSION
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import Trajectory
from sbw_gym.files import atomic_path, write_text_atomic

__all__ = ["CACHE_NAME", "ResultCache", "environment_fingerprint", "files_fingerprint", "policy_fingerprint"]

#: The cache's folder inside a run's output folder.
CACHE_NAME = ".cache"


def files_fingerprint(files: Iterable[Path], root: Path) -> str:
    """A hash of the files' paths relative to ``root`` and their bytes, in sorted order."""
    digest = hashlib.sha256()
    for path in sorted(Path(f) for f in files):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()[:16]


def _package_files(directory: Path) -> list[Path]:
    return [p for p in directory.rglob("*.py") if "__pycache__" not in p.parts]


def _source_fingerprint(top_level: str) -> str | None:
    """The fingerprint of a top-level package's ``*.py`` files, or of a plain module's file; None if not found."""
    try:
        spec = importlib.util.find_spec(top_level)
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if spec.submodule_search_locations:
        directory = Path(next(iter(spec.submodule_search_locations)))
        return files_fingerprint(_package_files(directory), directory.parent)
    if spec.origin and os.path.isfile(spec.origin):
        origin = Path(spec.origin)
        return files_fingerprint([origin], origin.parent)
    return None


def environment_fingerprint() -> str:
    """The fingerprint of the ``sbw_gym`` package's source files."""
    fingerprint = _source_fingerprint("sbw_gym")
    assert fingerprint is not None  # this very module imported it
    return fingerprint


def policy_fingerprint(entry: str, models_dir: str | os.PathLike | None = None) -> str | None:
    """The fingerprint of a policy entry by the rule of the module docstring; None if it cannot be computed.

    Parameters
    ----------
    entry
        ``"agent:<name>"`` or ``"package.module:factory"``.
    models_dir
        Where the agents' model folders are (default ``agents.MODELS_DIR``).
    """
    parts = [entry]
    if entry.startswith(AGENT_PREFIX):
        if models_dir is None:
            try:
                from agents import MODELS_DIR as models_dir
            except ImportError:
                return None
        folder = Path(models_dir) / entry[len(AGENT_PREFIX) :]
        if not folder.is_dir():
            return None
        files = [p for p in folder.rglob("*") if p.is_file()]
        parts.append(files_fingerprint(files, folder))
        packages: Sequence[str] = ("agents", "baselines")
    else:
        module = entry.partition(":")[0]
        packages = (module.split(".")[0],)
    for package in packages:
        fingerprint = _source_fingerprint(package)
        if fingerprint is None:
            return None
        parts.append(fingerprint)
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:16]


class ResultCache:
    """The cache folder (see the module docstring); ``folder`` is created on the first write."""

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)
        self._environment: str | None = None

    def key(self, suite: Suite, policy: str) -> dict[str, Any]:
        """The full key of a policy fingerprint's results on ``suite``."""
        if self._environment is None:  # once per cache object: a run sees one version of the sources
            self._environment = environment_fingerprint()
        return {
            "suite": suite.fingerprint(),
            "environment": self._environment,
            "policy": policy,
            "package_version": str(sbw_gym.__version__),
            "schema_version": SCHEMA_VERSION,
        }

    def _path(self, key: dict[str, Any], suffix: str = ".json") -> Path:
        name = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:24]
        return self.folder / f"{name}{suffix}"

    def _prepare(self) -> None:
        if not (self.folder / ".gitignore").exists():
            write_text_atomic(self.folder / ".gitignore", "# written by sbw-leaderboard: a cache, never tracked\n*\n")

    def load(self, suite: Suite, policy: str | None, name: str) -> list[dict[str, Any]] | None:
        """The cached episodes of fingerprint ``policy`` on ``suite``, recorded under ``name``; None on a miss."""
        if policy is None:
            return None
        key = self.key(suite, policy)
        path = self._path(key)
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if stored.get("key") != key:
            return None
        return [{"policy": name, **e} for e in stored["episodes"]]

    def store(self, suite: Suite, policy: str | None, entry: str, episodes: Sequence[dict[str, Any]]) -> None:
        """Keep a policy's complete episodes on ``suite`` (nothing for a policy without a fingerprint)."""
        if policy is None:
            return
        self._prepare()
        key = self.key(suite, policy)
        stripped = [{k: v for k, v in e.items() if k != "policy"} for e in episodes]
        document = {"key": key, "entry": entry, "episodes": stripped}
        write_text_atomic(self._path(key), json.dumps(document, separators=(",", ":")) + "\n")

    def write_record(self, name: str, text: str) -> None:
        """A file of the run's own (its times), kept beside the cache."""
        self._prepare()
        write_text_atomic(self.folder / name, text)

    def _trajectory_key(self, suite: Suite, policy: str, scenario: Scenario, seed: int) -> dict[str, Any]:
        return {**self.key(suite, policy), "scenario": scenario.name, "seed": int(seed)}

    def load_trajectory(self, suite: Suite, policy: str | None, scenario: Scenario, seed: int) -> Trajectory | None:
        """A kept trajectory of ``policy`` on ``scenario``'s episode ``seed``, or None."""
        if policy is None:
            return None
        path = self._path(self._trajectory_key(suite, policy, scenario, seed), ".npz")
        try:
            with np.load(path) as data:
                return Trajectory(**{name: data[name] for name in Trajectory.__dataclass_fields__})
        except (OSError, ValueError, KeyError):
            return None

    def store_trajectory(
        self, suite: Suite, policy: str | None, scenario: Scenario, seed: int, trajectory: Trajectory
    ) -> None:
        """Keep a trajectory (nothing for a policy without a fingerprint)."""
        if policy is None:
            return
        self._prepare()
        path = self._path(self._trajectory_key(suite, policy, scenario, seed), ".npz")
        with atomic_path(path) as temporary, open(temporary, "wb") as file:
            np.savez(file, **{name: getattr(trajectory, name) for name in Trajectory.__dataclass_fields__})
