"""Pictures of an episode: reference, angle, error and current over time (matplotlib, imported lazily)."""

from __future__ import annotations

import numpy as np

__all__ = ["TraceRenderer"]


def _pyplot(backend: str | None):
    try:
        import matplotlib
    except ImportError as error:  # pragma: no cover - depends on the installation
        from gymnasium.error import DependencyNotInstalled

        raise DependencyNotInstalled('rendering needs matplotlib: pip install "sbw-gym[plots]"') from error
    if backend is not None:
        matplotlib.use(backend, force=False)
    import matplotlib.pyplot as plt

    return plt


class TraceRenderer:
    """Draws a trace of (t, reference, angle, commanded current) rows."""

    def __init__(self, mode: str, max_current: float) -> None:
        self.mode = mode
        self.max_current = max_current
        self._plt = _pyplot("Agg" if mode == "rgb_array" else None)
        self.figure, self.axes = self._plt.subplots(3, 1, figsize=(6.4, 6.0), sharex=True, dpi=80)
        if mode == "human":
            self._plt.ion()
            self._plt.show(block=False)

    def draw(self, trace: list[tuple[float, float, float, float]]) -> np.ndarray | None:
        data = np.asarray(trace, dtype=float).reshape(-1, 4)
        t, reference, angle, current = data.T
        top, middle, bottom = self.axes
        for ax in self.axes:
            ax.clear()
            ax.grid(True, alpha=0.3)
        top.plot(t, reference, "k--", label="reference")
        top.plot(t, angle, "C0", label="front-wheel angle")
        top.set_ylabel("angle (rad)")
        top.legend(loc="best", fontsize="small")
        middle.plot(t, reference - angle, "C3")
        middle.set_ylabel("error (rad)")
        bottom.plot(t, current, "C2")
        bottom.axhline(self.max_current, color="0.5", lw=0.8, ls=":")
        bottom.axhline(-self.max_current, color="0.5", lw=0.8, ls=":")
        bottom.set_ylabel("command (A)")
        bottom.set_xlabel("time (s)")
        self.figure.tight_layout()
        self.figure.canvas.draw()
        if self.mode == "human":
            self._plt.pause(1e-3)
            return None
        return np.asarray(self.figure.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        self._plt.close(self.figure)
