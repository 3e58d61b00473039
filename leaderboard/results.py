"""The results file: its schema, validation, atomic writes and the CSV export.

``results.json`` is one JSON object (:data:`SCHEMA` is its JSON Schema, also
printed by ``sbw-leaderboard schema``)::

    {
      "schema": "sbw-leaderboard/results", "schema_version": 2,
      "suite": {"name": "sbw-suite", "version": "1", "fingerprint": "...", "scenarios": [...]},
      "package_version": "0.1.0",
      "complete": true,                      # every (policy, scenario) either ran or failed
      "policies": {"imc-allpole": "baselines....:factory", ...},
      "episodes": [                          # sorted by (policy, scenario, seed)
        {"policy": "pid", "scenario": "paper/paper-ramp/90ms", "group": "paper",
         "plant": "sim", "reference": "paper-ramp", "delay": 0.09, "seed": 0,
         "terminated": false,
         "metrics": {"max_abs_error": ..., "mean_abs_error": ..., "rms_error": ...,
                     "rms_current": ..., "saturation_fraction": ..., "steps": 5000}},
        ...],
      "failures": [                          # sorted by (policy, scenario)
        {"policy": "mine", "scenario": null, "error": "cannot import module 'mine': ..."}],
      "about": {                             # optional: what each policy is (leaderboard.about)
        "pid": {"kind": "baseline", "entry": "baselines.factories:pid", "privileged": false,
                "description": "The paper's PID baseline.", "source": "baselines/factories.py", ...}}
    }

Units: errors in rad, current in A, ``delay`` is the episode's base delay in s
(drawn per episode in the random-delay scenarios). A failure's ``scenario`` is
null when the policy failed before any scenario ran (import, build or first
``predict`` check).

Everything is deterministic: the same command gives the same content, so a
rerun that reproduces the results leaves the file as it was. The run's times
(wall time, the CPU time of the jobs, when it finished) go beside the
runner's cache, ``.cache/last-run.json``, never into a tracked file. Files
of earlier versions held them in an optional ``run`` object, still accepted
and left out of comparisons (:func:`deterministic_content`).

Files are written atomically (a temporary file in the same folder, then
``os.replace``), so an interrupted write leaves the previous file whole.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sbw_gym.files import write_text_atomic

__all__ = [
    "CSV_COLUMNS",
    "EPISODE_SCHEMA",
    "METRICS",
    "SCHEMA",
    "SCHEMA_ID",
    "SCHEMA_VERSION",
    "atomic_write_text",
    "check_schema",
    "deterministic_content",
    "episodes_csv",
    "read_results",
    "validate",
    "write_results",
]

SCHEMA_ID = "sbw-leaderboard/results"
#: 2: metrics stored with leaderboard.precision.STORED_DIGITS significant digits, the optional ``about`` block.
SCHEMA_VERSION = 2

#: The per-episode metrics, as in :class:`sbw_gym.metrics.EpisodeMetrics`.
METRICS = ("max_abs_error", "mean_abs_error", "rms_error", "rms_current", "saturation_fraction", "steps")

_NUMBER = {"type": "number"}
_SCENARIO = {
    "type": "object",
    "required": ["name", "group", "plant", "reference", "delay", "delay_jitter", "seeds", "episode_duration"],
    "properties": {
        "name": {"type": "string"},
        "group": {"type": "string"},
        "plant": {"type": "string"},
        "reference": {"type": "string"},
        "delay": {"type": ["number", "array"], "items": _NUMBER},
        "delay_jitter": _NUMBER,
        "seeds": {"type": "array", "items": {"type": "integer", "minimum": 0}},
        "episode_duration": _NUMBER,
    },
}
#: One episode of ``episodes``; also the form of the cache's records (:mod:`leaderboard.cache`).
EPISODE_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["policy", "scenario", "group", "plant", "reference", "delay", "seed", "terminated", "metrics"],
    "additionalProperties": False,
    "properties": {
        "policy": {"type": "string"},
        "scenario": {"type": "string"},
        "group": {"type": "string"},
        "plant": {"type": "string"},
        "reference": {"type": "string"},
        "delay": {"type": "number", "minimum": 0},
        "seed": {"type": "integer", "minimum": 0},
        "terminated": {"type": "boolean"},
        "metrics": {
            "type": "object",
            "required": list(METRICS),
            "additionalProperties": False,
            "properties": {
                **{m: {"type": "number", "minimum": 0} for m in METRICS[:-1]},
                "steps": {"type": "integer", "minimum": 1},
            },
        },
    },
}

_ABOUT = {
    "type": "object",
    "required": ["kind", "entry", "privileged", "description"],
    "properties": {
        "kind": {"enum": ["baseline", "agent", "user"]},
        "entry": {"type": "string"},
        "privileged": {"type": "boolean"},
        "description": {"type": "string"},
        "source": {"type": "string"},
        "tuning": {"type": "array", "items": {"type": "object"}},
        "training": {"type": "object"},
    },
}

#: JSON Schema (draft 2020-12) of results.json; :func:`validate` checks it.
SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "sbw-leaderboard results",
    "type": "object",
    "required": [
        "schema",
        "schema_version",
        "suite",
        "package_version",
        "complete",
        "policies",
        "episodes",
        "failures",
    ],
    "additionalProperties": False,
    "properties": {
        "schema": {"enum": [SCHEMA_ID]},
        "schema_version": {"enum": [SCHEMA_VERSION]},
        "suite": {
            "type": "object",
            "required": ["name", "version", "fingerprint", "scenarios"],
            "properties": {
                "name": {"type": "string"},
                "version": {"type": "string"},
                "fingerprint": {"type": "string"},
                "scenarios": {"type": "array", "items": _SCENARIO},
            },
        },
        "package_version": {"type": "string"},
        "complete": {"type": "boolean"},
        "policies": {"type": "object", "additionalProperties": {"type": "string"}},
        "episodes": {"type": "array", "items": EPISODE_SCHEMA},
        "failures": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["policy", "scenario", "error"],
                "additionalProperties": False,
                "properties": {
                    "policy": {"type": "string"},
                    "scenario": {"type": ["string", "null"]},
                    "error": {"type": "string"},
                },
            },
        },
        "run": {"type": "object"},
        # optional: what each policy is and where it comes from (leaderboard.about.describe)
        "about": {"type": "object", "additionalProperties": _ABOUT},
    },
}

_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
    "null": lambda v: v is None,
}


def check_schema(value: Any, schema: Mapping[str, Any], path: str) -> None:
    """Check ``value`` against ``schema`` (the JSON Schema subset :data:`SCHEMA` uses); ``ValueError`` at ``path``."""
    if "enum" in schema and value not in schema["enum"]:
        raise ValueError(f"{path} must be one of {schema['enum']}, got {value!r}")
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_TYPES[t](value) for t in types):
            raise ValueError(f"{path} must be of type {' or '.join(types)}, got {value!r}")
    if "minimum" in schema and _TYPES["number"](value) and value < schema["minimum"]:
        raise ValueError(f"{path} must be >= {schema['minimum']}, got {value!r}")
    if isinstance(value, dict):
        for key in schema.get("required", ()):
            if key not in value:
                raise ValueError(f"{path} is missing the required key {key!r}")
        properties = schema.get("properties", {})
        extra = schema.get("additionalProperties", True)
        for key, item in value.items():
            if key in properties:
                check_schema(item, properties[key], f"{path}.{key}")
            elif extra is False:
                raise ValueError(f"{path} has an unknown key {key!r}")
            elif isinstance(extra, dict):
                check_schema(item, extra, f"{path}.{key}")
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            check_schema(item, schema["items"], f"{path}[{i}]")


def validate(document: Any, name: str = "results") -> None:
    """Check a results document against :data:`SCHEMA` and its internal consistency.

    Raises ``ValueError`` naming the offending path, e.g.
    ``results.episodes[3].metrics.rms_error must be of type number``.
    """
    check_schema(document, SCHEMA, name)
    scenarios = {s["name"]: s for s in document["suite"]["scenarios"]}
    seen: set[tuple[str, str, int]] = set()
    for i, e in enumerate(document["episodes"]):
        where = f"{name}.episodes[{i}]"
        if e["policy"] not in document["policies"]:
            raise ValueError(f"{where}.policy {e['policy']!r} is not in {name}.policies")
        scenario = scenarios.get(e["scenario"])
        if scenario is None:
            raise ValueError(f"{where}.scenario {e['scenario']!r} is not a scenario of the suite")
        if e["group"] != scenario["group"] or e["seed"] not in scenario["seeds"]:
            raise ValueError(f"{where} does not match scenario {e['scenario']!r} (group or seed)")
        key = (e["policy"], e["scenario"], e["seed"])
        if key in seen:
            raise ValueError(f"{where} repeats (policy, scenario, seed) {key}")
        seen.add(key)
    for i, f in enumerate(document["failures"]):
        if f["scenario"] is not None and f["scenario"] not in scenarios:
            raise ValueError(f"{name}.failures[{i}].scenario {f['scenario']!r} is not a scenario of the suite")


def deterministic_content(document: Mapping[str, Any]) -> dict[str, Any]:
    """The document without its ``run`` field (timestamps, wall times)."""
    return {k: v for k, v in document.items() if k != "run"}


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` so that readers see the old file or the new one, never a part."""
    write_text_atomic(path, text)


def write_results(path: str | os.PathLike, document: Mapping[str, Any]) -> None:
    """Validate and atomically write a results document."""
    validate(document)
    atomic_write_text(path, json.dumps(document, indent=1, sort_keys=False) + "\n")


def read_results(path: str | os.PathLike) -> dict[str, Any]:
    """Read and validate a results file."""
    path = Path(path)
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not valid JSON: {error}") from error
    validate(document, name=path.name)
    return document


#: Columns of results.csv, one row per episode.
CSV_COLUMNS = ("policy", "scenario", "group", "plant", "reference", "delay", "seed", "terminated", *METRICS)


def episodes_csv(episodes: Iterable[Mapping[str, Any]]) -> str:
    """The episodes as CSV text with :data:`CSV_COLUMNS`."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for e in episodes:
        writer.writerow([*(e[c] for c in CSV_COLUMNS[:8]), *(e["metrics"][m] for m in METRICS)])
    return buffer.getvalue()
