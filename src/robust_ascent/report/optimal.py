"""The figure of an optimal ascent (``ascent optimal``): its time history against time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.report.pyplot import pyplot


def plot_optimum(table: dict[str, np.ndarray], path: Path, title: str) -> None:
    """optimal.png: ``optimum_figure``."""
    plt = pyplot()
    fig = optimum_figure(table, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def optimum_figure(table: dict[str, np.ndarray], title: str) -> Any:
    """Altitude, speed, pitch and yaw, angle of attack and q against time (a matplotlib
    Figure, not saved)."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    t = table["time_s"]
    axes[0, 0].plot(t, table["altitude_m"] / 1e3)
    axes[0, 0].set_ylabel("altitude (km)")
    axes[0, 1].plot(t, table["relative_speed_mps"], label="Earth-relative")
    axes[0, 1].plot(t, table["inertial_speed_mps"], label="inertial")
    axes[0, 1].set_ylabel("speed (m/s)")
    axes[0, 1].legend()
    # the yaw and alpha are measured from the velocity, whose direction means nothing while it
    # is near the vertical or near zero (the rise, from rest): left out there
    steep = ((table["relative_flight_path_angle_deg"] > 85.0)
             | (table["relative_speed_mps"] < 10.0))
    axes[1, 0].plot(t, table["pitch_deg"], label="pitch")
    axes[1, 0].plot(t, np.where(steep, np.nan, table["yaw_deg"]), label="yaw")
    axes[1, 0].plot(t, np.where(steep, np.nan, table["angle_of_attack_deg"]),
                    label="angle of attack")
    axes[1, 0].set_ylabel("deg")
    axes[1, 0].legend()
    axes[1, 1].plot(t, table["dynamic_pressure_pa"] / 1e3)
    axes[1, 1].set_ylabel("dynamic pressure (kPa)")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
