"""Scored results kept between runs, so that only what changed is scored again, and never a stale score.

A policy's episodes on a suite are kept under a key of these parts:

- the suite's fingerprint (:meth:`leaderboard.suite.Suite.fingerprint`: its
  scenarios, seeds, plants and references);
- the environment's fingerprint: a hash of the source files of the
  ``sbw_gym`` package (the simulator, the references, the metrics), which make
  the episodes as much as the policy does, and the versions of the libraries
  the episodes run on (:data:`LIBRARIES`);
- the policy's *behaviour* (:func:`leaderboard.behaviour.behaviour_fingerprint`):
  its actions on fixed probe observations of every family of the suite,
  computed anew at every run, so that anything that changes what the policy
  does (a retrained model, a data file, an environment variable, any module it
  imports) gets it scored again;
- the policy's files (:func:`policy_fingerprint`), which see what the probe's
  short episodes might miss: for ``"agent:<name>"`` every file of the model's
  folder and the source files of the ``agents`` and ``baselines`` packages; for
  ``"saved:<path>"`` the model file and what its loader reads beside it (or
  every file of the run folder); for
  ``"package.module:factory"`` the source files of the factory's top-level
  package (or its module's file) and the entry string;
- the package version (``sbw_gym.__version__``) and the results schema version.

A policy that cannot be built or probed has no behaviour fingerprint: it fails
the run (:mod:`leaderboard.runner`) and is never taken from the cache.

The cache is a folder of JSON records, one per key, each written atomically
with a checksum of its episodes. A record is used only if it reads whole: a
JSON object of the right shape, its key the key looked up, its checksum that of
its episodes, each episode of the results schema's form, and exactly one
episode for every (scenario, seed) of the suite. Anything else is reported
(:attr:`CacheRead.problem` names the file and what is wrong) and the policy is
scored again, its record rewritten. Tracking trajectories (for the figures)
are kept beside them, one ``.npz`` per (policy, scenario, seed) with a
checksum of its arrays, and are recorded again when they do not read whole.

The folder is one per user by default (:func:`default_folder`: the
platform's cache folder, or ``$SBW_GYM_CACHE``), shared by every ``--out``, so
scoring from any folder rescores only what changed. It holds a ``.gitignore``
of ``*``, so that a cache inside a tracked folder never shows in ``git status``.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import json
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import sbw_gym
from leaderboard.policies import AGENT_PREFIX, SAVED_PREFIX
from leaderboard.results import EPISODE_SCHEMA, SCHEMA_VERSION, check_schema
from leaderboard.suite import Scenario, Suite
from sbw_gym.evaluation import Trajectory
from sbw_gym.files import atomic_path, write_text_atomic

__all__ = [
    "CACHE_ENVIRONMENT_VARIABLE",
    "LIBRARIES",
    "CacheError",
    "CacheRead",
    "ResultCache",
    "default_folder",
    "environment_fingerprint",
    "files_fingerprint",
    "policy_fingerprint",
]

#: Overrides :func:`default_folder`.
CACHE_ENVIRONMENT_VARIABLE = "SBW_GYM_CACHE"
#: The libraries whose versions are part of the environment's fingerprint: they compute the episodes.
LIBRARIES = ("numpy", "numba", "scipy", "control", "gymnasium", "torch", "stable-baselines3", "sb3-contrib")


class CacheError(Exception):
    """The cache folder cannot be used (it is a file, or cannot be created); the message names it."""


@dataclass(frozen=True)
class CacheRead:
    """What a look-up found: the episodes of a record that reads whole, or None and, if a record was there, why not."""

    episodes: list[dict[str, Any]] | None
    problem: str | None = None


def default_folder() -> Path:
    """``$SBW_GYM_CACHE``, else the platform's cache folder for sbw-gym (``~/.cache/sbw-gym/leaderboard`` on Linux)."""
    override = os.environ.get(CACHE_ENVIRONMENT_VARIABLE)
    if override:
        return Path(override)
    import platformdirs

    return Path(platformdirs.user_cache_dir("sbw-gym")) / "leaderboard"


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


def _library_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in LIBRARIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def environment_fingerprint() -> str:
    """The fingerprint of the ``sbw_gym`` package's source files and of the versions of :data:`LIBRARIES`."""
    sources = _source_fingerprint("sbw_gym")
    assert sources is not None  # this very module imported it
    versions = json.dumps(_library_versions(), sort_keys=True)
    return hashlib.sha256(f"{sources}\0{versions}".encode()).hexdigest()[:16]


def policy_fingerprint(entry: str, models_dir: str | os.PathLike | None = None) -> str | None:
    """The fingerprint of the files a policy entry is known to load (the module docstring); None if not found.

    Parameters
    ----------
    entry
        ``"agent:<name>"``, ``"saved:<path>"`` or ``"package.module:factory"``.
    models_dir
        Where the agents' model folders are (default ``agents.MODELS_DIR``).
    """
    parts = [entry]
    packages: Sequence[str]
    if entry.startswith(AGENT_PREFIX):
        if models_dir is None:
            try:
                from agents import MODELS_DIR as models_dir
            except ImportError:
                return None
        folder = Path(models_dir) / entry[len(AGENT_PREFIX) :]
        if not folder.is_dir():
            return None
        parts.append(files_fingerprint([p for p in folder.rglob("*") if p.is_file()], folder))
        packages = ("agents", "baselines")
    elif entry.startswith(SAVED_PREFIX):
        path = Path(entry[len(SAVED_PREFIX) :])
        if path.is_file():
            # what the loader reads beside a .zip: an sbw-train folder's metadata and normalization, a zoo run's
            # <env>/ folder (its config, args and normalization)
            beside = [path.with_name(n) for n in ("metadata.json", "vecnormalize.pkl") if path.with_name(n).is_file()]
            zoo = path.with_suffix("")
            beside += [p for p in zoo.rglob("*") if p.is_file()] if zoo.is_dir() else []
            parts.append(files_fingerprint([path, *beside], path.parent))
        elif path.is_dir():
            parts.append(files_fingerprint([p for p in path.rglob("*") if p.is_file()], path))
        else:
            return None
        packages = ("agents", "baselines")
    else:
        packages = (entry.partition(":")[0].split(".")[0],)
    for package in packages:
        fingerprint = _source_fingerprint(package)
        if fingerprint is None:
            return None
        parts.append(fingerprint)
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:16]


def _checksum(value: Any) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


_RECORD_EPISODE = {**EPISODE_SCHEMA, "required": [k for k in EPISODE_SCHEMA["required"] if k != "policy"]}


class ResultCache:
    """The cache folder (see the module docstring); ``folder`` is created on the first write.

    Raises
    ------
    CacheError
        When ``folder`` exists and is not a folder.
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise CacheError(f"the cache folder {self.folder} is a file, not a folder: remove it or pass another")
        self._environment: str | None = None

    def key(self, suite: Suite, policy: str, behaviour: str) -> dict[str, Any]:
        """The full key of the results of a policy with files ``policy`` and behaviour ``behaviour`` on ``suite``."""
        if self._environment is None:  # once per cache object: a run sees one version of the sources
            self._environment = environment_fingerprint()
        return {
            "suite": suite.fingerprint(),
            "environment": self._environment,
            "policy": policy,
            "behaviour": behaviour,
            "package_version": str(sbw_gym.__version__),
            "schema_version": SCHEMA_VERSION,
        }

    def _path(self, key: dict[str, Any], suffix: str = ".json") -> Path:
        return self.folder / f"{_checksum(key)[:24]}{suffix}"

    def _prepare(self) -> None:
        try:
            if not (self.folder / ".gitignore").exists():
                write_text_atomic(
                    self.folder / ".gitignore", "# written by sbw-leaderboard: a cache, never tracked\n*\n"
                )
        except OSError as error:
            raise CacheError(f"cannot write the cache folder {self.folder}: {error}") from error

    def load(self, suite: Suite, policy: str | None, behaviour: str | None, name: str) -> CacheRead:
        """The cached episodes of a policy on ``suite``, recorded under ``name`` (see the module docstring)."""
        if policy is None or behaviour is None:
            return CacheRead(None)
        key = self.key(suite, policy, behaviour)
        path = self._path(key)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return CacheRead(None)
        except (OSError, UnicodeDecodeError) as error:
            return CacheRead(None, f"{path} cannot be read ({error})")
        try:
            episodes = _record_episodes(json.loads(text), key, suite)
        except ValueError as error:
            return CacheRead(None, f"{path} is damaged ({error})")
        return CacheRead([{"policy": name, **e} for e in episodes])

    def store(
        self, suite: Suite, policy: str | None, behaviour: str | None, entry: str, episodes: Sequence[dict[str, Any]]
    ) -> None:
        """Keep a policy's complete episodes on ``suite`` (nothing for a policy without both fingerprints)."""
        if policy is None or behaviour is None:
            return
        self._prepare()
        key = self.key(suite, policy, behaviour)
        stripped = [{k: v for k, v in e.items() if k != "policy"} for e in episodes]
        document = {"key": key, "entry": entry, "checksum": _checksum(stripped), "episodes": stripped}
        write_text_atomic(self._path(key), json.dumps(document, separators=(",", ":")) + "\n")

    def write_record(self, name: str, text: str) -> None:
        """A file of the run's own (its times), kept beside the cache."""
        self._prepare()
        write_text_atomic(self.folder / name, text)

    def _trajectory_path(self, suite: Suite, policy: str, behaviour: str, scenario: Scenario, seed: int) -> Path:
        key = {**self.key(suite, policy, behaviour), "scenario": scenario.name, "seed": int(seed)}
        return self._path(key, ".npz")

    def load_trajectory(
        self, suite: Suite, policy: str | None, behaviour: str | None, scenario: Scenario, seed: int
    ) -> Trajectory | None:
        """A kept trajectory of a policy on ``scenario``'s episode ``seed``, or None (also for one that is damaged)."""
        if policy is None or behaviour is None:
            return None
        path = self._trajectory_path(suite, policy, behaviour, scenario, seed)
        try:
            with np.load(path) as data:
                arrays = {name: data[name] for name in Trajectory.__dataclass_fields__}
                stored = str(data["checksum"])
        except Exception:  # absent, truncated, empty, not an npz, a field missing: recorded again
            return None
        return Trajectory(**arrays) if stored == _arrays_checksum(arrays) else None

    def store_trajectory(
        self,
        suite: Suite,
        policy: str | None,
        behaviour: str | None,
        scenario: Scenario,
        seed: int,
        trajectory: Trajectory,
    ) -> None:
        """Keep a trajectory (nothing for a policy without both fingerprints)."""
        if policy is None or behaviour is None:
            return
        self._prepare()
        path = self._trajectory_path(suite, policy, behaviour, scenario, seed)
        arrays = {name: np.asarray(getattr(trajectory, name)) for name in Trajectory.__dataclass_fields__}
        with atomic_path(path) as temporary, open(temporary, "wb") as file:
            np.savez(file, checksum=np.array(_arrays_checksum(arrays)), **arrays)


def _arrays_checksum(arrays: dict[str, np.ndarray]) -> str:
    digest = hashlib.sha256()
    for name in sorted(arrays):
        array = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}\0{array.dtype.str}\0{array.shape}\0".encode() + array.tobytes())
    return digest.hexdigest()


def _record_episodes(record: Any, key: dict[str, Any], suite: Suite) -> list[dict[str, Any]]:
    """The episodes of a cache record that reads whole; ``ValueError`` saying what is wrong otherwise."""
    if not isinstance(record, dict):
        raise ValueError(f"a record must be a JSON object, got {type(record).__name__}")
    for field in ("key", "checksum", "episodes"):
        if field not in record:
            raise ValueError(f"the record has no {field!r}")
    if record["key"] != key:
        raise ValueError("its key is not the one it is filed under")
    episodes = record["episodes"]
    if not isinstance(episodes, list):
        raise ValueError(f"'episodes' must be a list, got {type(episodes).__name__}")
    if record["checksum"] != _checksum(episodes):
        raise ValueError("its checksum does not match its episodes")
    for i, episode in enumerate(episodes):
        check_schema(episode, _RECORD_EPISODE, f"episodes[{i}]")
    have = [(e["scenario"], e["seed"]) for e in episodes]
    expected = {(s.name, seed) for s in suite.scenarios for seed in s.seeds}
    if len(have) != len(set(have)) or set(have) != expected:
        missing = len(expected - set(have))
        raise ValueError(f"it is incomplete: {len(set(have))} distinct episodes, {missing} of {len(expected)} missing")
    return episodes
