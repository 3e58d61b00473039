"""``"module:name"`` strings, resolved the way ``gymnasium.register`` resolves an ``entry_point``.

Policies, base controllers and factories are named by such strings wherever
an object cannot be passed itself: on a command line, in a YAML file, in a
worker process.
"""

from __future__ import annotations

import importlib
import re

__all__ = ["load"]

_ENTRY = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


def load(entry: str, argument: str | None = None) -> object:
    """The object ``entry`` (``"package.module:attribute"``) names.

    Raises
    ------
    ValueError
        When ``entry`` is not of that form, its module cannot be imported (the
        message gives the import's own error) or has no such attribute; the
        message starts with ``argument`` when one is given.
    """
    prefix = f"{argument}: " if argument else ""
    if not isinstance(entry, str) or not _ENTRY.match(entry):
        raise ValueError(f"{prefix}entry {entry!r} is not of the form package.module:attribute")
    module_name, _, attribute = entry.partition(":")
    try:
        target: object = importlib.import_module(module_name)
    except Exception as error:  # any error of the imported code, not only ImportError
        raise ValueError(f"{prefix}cannot import module {module_name!r}: {type(error).__name__}: {error}") from error
    for part in attribute.split("."):
        if not hasattr(target, part):
            raise ValueError(f"{prefix}module {module_name!r} has no attribute {attribute!r}")
        target = getattr(target, part)
    return target
