"""The network's figure for the manual: what the links do to packets, in one simulated stretch of an episode.

    python docs/figures/network_timeline.py   # writes docs/figures/network-timeline.png

The env is ``SteerByWireNetwork-v1``'s network with its losses raised to 20% in bursts of 6 (so that a 120 ms
window shows several) and fixed link latencies (20 +- 1.5 ms to the actuator, so that packets overtake each other, and
5 ms from the sensor). The controller means to apply a sine of current. Sent one command per packet, the sine arrives
20 ms late and a loss holds the last command; sent as horizon packets of the sine's next 40 values (the 20 ms delay
and a burst of 20 losses), the actuator plays each value at the instant it was meant for, through the losses.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sbw_gym.env import SteerByWireEnv
from sbw_gym.files import atomic_path
from sbw_gym.registration import NETWORK

OUT = Path(__file__).with_name("network-timeline.png")
SEED = 1
STEPS = 400
WINDOW = (0.18, 0.30)  # s
HORIZON = 40
KWARGS = {**NETWORK, "delay": 0.02, "delay_jitter": 0.0015, "sensor_delay": 0.005,
          "packet_loss": {"loss": 0.2, "burst": 6.0},
          "sensor_packet_loss": {"loss": 0.2, "burst": 6.0}}  # fmt: skip


def _sine(k: np.ndarray) -> np.ndarray:
    return 0.5 * np.sin(2 * np.pi * 8.0 * k * 1e-3)


def _episode(horizon: int) -> dict[str, np.ndarray]:
    env = SteerByWireEnv(**KWARGS, horizon=horizon)
    env.reset(seed=SEED)
    rows = []
    for k in range(STEPS):
        packet = _sine(k + np.arange(horizon)).astype(np.float32)
        _, _, _, _, info = env.step(packet)
        rows.append((info["delay"], info["current"], info["measurement_age"]))
    delay, current, age = (np.array(column) for column in zip(*rows, strict=True))
    return {"delay": delay, "current": current / env.config.max_current, "age": age}


def main() -> None:
    """Simulate the stretch twice (hold last, horizon packets) and draw it."""
    held, planned = _episode(1), _episode(HORIZON)
    period = 1e-3
    sent = np.arange(STEPS) * period
    lost = np.isnan(held["delay"])
    arrival = np.where(lost, np.inf, sent + np.nan_to_num(held["delay"]))
    # a packet is stale when a later one arrives no later (the actuator drops it)
    later = np.minimum.accumulate(arrival[::-1])[::-1]
    stale = ~lost & np.append(later[1:] <= arrival[:-1], False)
    inside = (sent >= WINDOW[0]) & (sent <= WINDOW[1])

    figure, axes = plt.subplots(3, 1, figsize=(9, 7.2), sharex=True, height_ratios=(1.1, 1.6, 0.9))
    ax = axes[0]
    for m in np.flatnonzero(inside & ~lost):
        ax.plot([sent[m], arrival[m]], [1, 0], color="tab:orange" if stale[m] else "tab:blue", lw=0.8, alpha=0.8)
    ax.plot(sent[inside & lost], np.ones((inside & lost).sum()), "x", color="tab:red", ms=5, label="lost")
    ax.plot([], [], color="tab:blue", label="delivered")
    ax.plot([], [], color="tab:orange", label="stale (overtaken, dropped)")
    ax.set_yticks([0, 1], ["actuator", "controller"])
    ax.set_ylim(-0.25, 1.25)
    ax.set_title("Command packets: sent at the controller, delayed by the link and the CAN bus, lost in bursts")
    ax.legend(loc="upper right", fontsize=8, ncol=3)

    ax = axes[1]
    ax.step(sent, _sine(np.arange(STEPS)), where="post", color="k", lw=0.9, ls=(0, (3, 3)), zorder=3,
            label="meant for that instant")  # fmt: skip
    ax.step(sent + period, held["current"], where="post", color="tab:red", lw=1.4, label="applied: hold last")
    ax.step(sent + period, planned["current"], where="post", color="tab:green", lw=1.4,
            label=f"applied: horizon packets of {HORIZON}")  # fmt: skip
    for m in np.flatnonzero(inside & lost):  # where the lost packets would have arrived
        due = sent[m] + KWARGS["delay"]
        ax.axvspan(due, due + period, color="tab:red", alpha=0.08, lw=0)
    ax.set_ylabel("current / max_current")
    ax.set_title("What the actuator applies: late and held where packets are lost (shaded: when they were due),\n"
                 "or, from horizon packets, each planned entry at its instant")  # fmt: skip
    ax.legend(loc="lower left", fontsize=8)

    ax = axes[2]
    ax.step(sent + period, held["age"] * 1e3, where="post", color="tab:purple", lw=1.2)
    ax.set_ylabel("age (ms)")
    ax.set_xlabel("time (s)")
    ax.set_title("Sensor link: the age of the measurement the policy sees (5 ms and the bus, losses in bursts)")
    ax.set_xlim(*WINDOW)
    figure.tight_layout()
    with atomic_path(OUT) as path:
        figure.savefig(path, dpi=110, format="png")
    plt.close(figure)
    print(f"wrote {OUT.name}: {lost.sum()} of {STEPS} command packets lost ({lost.mean():.0%}), {stale.sum()} stale")


if __name__ == "__main__":
    main()
