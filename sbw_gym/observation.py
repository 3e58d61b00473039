"""The observation layout: which slice of the flat observation holds which field.

Controllers read fields by name (``obs[..., layout["angle"]]``), never by
magic indices, so adding an optional field cannot silently shift them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ObservationLayout"]

_FIELDS = {
    # name: (unit, description)
    "reference": ("rad", "reference angle r(t_k)"),
    "angle": ("rad", "measured front-wheel angle y(t_k)"),
    "error": ("rad", "tracking error r(t_k) - y(t_k), measured"),
    "angle_rate": ("rad/s", "backward difference (y(t_k) - y(t_k-1)) / control_period; 0 at reset"),
    "commands": ("1", "past actions, newest first: index j is the action of step k-1-j"),
    "preview": ("rad", "reference preview r(t_k+1), ..., r(t_k+P)"),
    "delay": ("s", "the episode's base delay (without jitter)"),
    "measurement_age": ("s", "age of the measurement in `angle` (0 without a sensor link), at most the history's span"),
    "command_delay": ("s", "the actuator's report: the delay of the last command packet it had received then"),
}


@dataclass(frozen=True)
class ObservationLayout:
    """Sizes of the observation fields, in their fixed order.

    Examples
    --------
    >>> layout = ObservationLayout(history_length=3)
    >>> layout.size, layout["angle"], layout["commands"]
    (7, slice(1, 2, None), slice(4, 7, None))
    """

    history_length: int
    preview_steps: int = 0
    observe_delay: bool = False
    observe_network: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.history_length, int) or self.history_length < 1:
            raise ValueError(f"history_length must be an integer >= 1, got {self.history_length!r}")
        if not isinstance(self.preview_steps, int) or self.preview_steps < 0:
            raise ValueError(f"preview_steps must be an integer >= 0, got {self.preview_steps!r}")

    @property
    def sizes(self) -> dict[str, int]:
        """Field name to number of entries, in order; absent optional fields are left out."""
        sizes = {"reference": 1, "angle": 1, "error": 1, "angle_rate": 1, "commands": self.history_length}
        if self.preview_steps:
            sizes["preview"] = self.preview_steps
        if self.observe_delay:
            sizes["delay"] = 1
        if self.observe_network:
            sizes["measurement_age"] = 1
            sizes["command_delay"] = 1
        return sizes

    @property
    def size(self) -> int:
        """Length of the flat observation."""
        return sum(self.sizes.values())

    @property
    def names(self) -> tuple[str, ...]:
        """The fields present, in order."""
        return tuple(self.sizes)

    def __getitem__(self, name: str) -> slice:
        start = 0
        for field, size in self.sizes.items():
            if field == name:
                return slice(start, start + size)
            start += size
        raise KeyError(f"observation has no field {name!r}; fields: {self.names}")

    def __contains__(self, name: object) -> bool:
        return name in self.sizes

    def index(self, name: str) -> int:
        """The index of a one-entry field."""
        field = self[name]
        if field.stop - field.start != 1:
            raise KeyError(f"field {name!r} has {field.stop - field.start} entries; slice it with layout[{name!r}]")
        return field.start

    def bounds(self, control_period: float) -> tuple[np.ndarray, np.ndarray]:
        """Low and high bounds of every entry.

        Angles lie within +-pi rad (references are checked to stay there and the
        wheel's safety limit is at most pi), commands within +-1, the delay within
        what the command history spans (the env refuses a longer one; a
        measurement's age is capped there). None of the
        bounds depends on the delay, so envs that differ only in it share one space.
        """
        limits = {
            "reference": math.pi,
            "angle": math.pi,
            "error": 2 * math.pi,
            "angle_rate": 2 * math.pi / control_period,
            "commands": 1.0,
            "preview": math.pi,
        }
        low, high = [], []
        for name, size in self.sizes.items():
            if name in ("delay", "measurement_age", "command_delay"):
                low.append(np.zeros(size))
                high.append(np.full(size, self.history_length * control_period))
            else:
                low.append(np.full(size, -limits[name]))
                high.append(np.full(size, limits[name]))
        return np.concatenate(low).astype(np.float32), np.concatenate(high).astype(np.float32)

    def table(self) -> str:
        """The layout as a Markdown table (Index | Field | Unit | Description)."""
        rows = ["| Index | Field | Unit | Description |", "|---|---|---|---|"]
        for name in self.names:
            field = self[name]
            span = str(field.start) if field.stop - field.start == 1 else f"{field.start}-{field.stop - 1}"
            unit, doc = _FIELDS[name]
            rows.append(f"| {span} | `{name}` | {unit} | {doc} |")
        return "\n".join(rows)
