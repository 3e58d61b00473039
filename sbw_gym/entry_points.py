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


def load(entry: str, argument: str = "entry") -> object:
    """The object ``entry`` (``"package.module:attribute"``) names.

    Raises
    ------
    ValueError
        When ``entry`` is not of that form, its module cannot be imported or has
        no such attribute; the message names ``argument``.
    """
    if not isinstance(entry, str) or not _ENTRY.match(entry):
        raise ValueError(f"{argument} must be a 'package.module:attribute' string, got {entry!r}")
    module_name, _, attribute = entry.partition(":")
    try:
        target: object = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(f"{argument} {entry!r}: cannot import {module_name!r} ({error})") from error
    for part in attribute.split("."):
        if not hasattr(target, part):
            raise ValueError(f"{argument} {entry!r}: {module_name!r} has no attribute {attribute!r}")
        target = getattr(target, part)
    return target
