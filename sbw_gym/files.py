"""Writing result files atomically: a reader sees the old file or the new one, never a part.

Every result the project writes (leaderboard results, reproduction reports and
figures, trained models and their metadata) goes through :func:`atomic_path`:
the data goes to a temporary file beside the target, is flushed to disk, gets
the permissions a plain ``open`` would give it, and replaces the target in one
``os.replace``. An interruption at any point leaves the previous file whole.
A folder written as one (a model folder) goes through :func:`atomic_folder`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_folder", "atomic_path", "write_text_atomic"]


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path to write to; on success it replaces ``path``, on error it is removed.

    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text()
    'done'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        with open(temporary, "rb+") as file:
            os.fsync(file.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, path)
    finally:
        if temporary.exists():
            temporary.unlink()


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8", newline="")


@contextmanager
def atomic_folder(path: str | os.PathLike) -> Iterator[Path]:
    """A new folder to build ``path`` in; on success it replaces ``path`` whole, on error it is removed.

    The folder is built beside ``path``; the old one (if any) is moved aside and
    removed only once the new one is in place, so a reader sees one or the other.

    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "model"
    >>> with atomic_folder(target) as build:
    ...     _ = (build / "metadata.json").write_text("{}")
    >>> sorted(p.name for p in target.iterdir())
    ['metadata.json']
    """
    import shutil

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        build = staging / path.name
        build.mkdir()
        yield build
        if path.exists():
            os.replace(path, staging / "old")
        os.replace(build, path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
