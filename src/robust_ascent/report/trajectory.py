"""Time-history CSV and figure of one trajectory (h, V, gamma, m, theta against time).

Speeds, flight-path angles and headings are named by their frame: ``relative_*`` (Earth-
relative, the state of eq. 1) and, where the configuration is known, ``inertial_*``
(v_I = v_rel + omega x r, the frame the default velocity target is given in).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from robust_ascent.physics.orbit import cartesian_state, inertial_velocity
from robust_ascent.report.pyplot import pyplot
from robust_ascent.simulate import TrajectoryHistory

if TYPE_CHECKING:
    from robust_ascent.config.models import Config

FRAME_WORDS = {"inertial": "inertial", "relative": "Earth-relative"}


def history_table(history: TrajectoryHistory, config: Config | None = None
                  ) -> dict[str, np.ndarray]:
    """Columns of one history in report units, speeds and angles named by frame.

    Without ``config`` (whose Earth gives the rotation) only the Earth-relative columns.
    """
    table = history.as_table()
    out: dict[str, np.ndarray] = {
        "time_s": table["time_s"],
        "altitude_m": table["altitude_m"],
        "relative_speed_mps": table["speed_mps"],
        "relative_flight_path_angle_deg": table["flight_path_angle_deg"],
    }
    if config is not None:
        speed, gamma = inertial_speed_and_angle(history, config)
        out["inertial_speed_mps"] = speed
        out["inertial_flight_path_angle_deg"] = gamma
    out["relative_heading_deg"] = table["heading_deg"]
    for key in ("longitude_deg", "latitude_deg", "mass_kg", "pitch_deg", "angle_of_attack_deg",
                "dynamic_pressure_pa"):
        out[key] = table[key]
    return out


def inertial_speed_and_angle(history: TrajectoryHistory, config: Config
                             ) -> tuple[np.ndarray, np.ndarray]:
    """Inertial speed (m/s) and flight-path angle (deg) along a history, computed as the
    terminal result computes them (simulate.terminal_result)."""
    d = history.data
    earth = config.earth
    r, v_rel = cartesian_state(d[:, 1], d[:, 2], d[:, 3], d[:, 4], d[:, 5], d[:, 6],
                               earth.radius_m)
    v_in = inertial_velocity(r, v_rel, earth.rotation_rate_radps)
    speed = np.linalg.norm(v_in, axis=-1)
    radial = np.sum(v_in * r, axis=-1) / np.linalg.norm(r, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma = np.degrees(np.arcsin(np.clip(radial / speed, -1.0, 1.0)))
    return speed, gamma


def in_target_frame(history: TrajectoryHistory, config: Config) -> dict[str, np.ndarray]:
    """time_s, altitude_m, speed_mps and flight_path_angle_deg, the last two in the frame of
    the configuration's velocity target (``mission.target.velocity_frame``)."""
    table = history.as_table()
    if config.target.velocity_frame == "inertial":
        speed, gamma = inertial_speed_and_angle(history, config)
    else:
        speed, gamma = table["speed_mps"], table["flight_path_angle_deg"]
    return {"time_s": table["time_s"], "altitude_m": table["altitude_m"],
            "speed_mps": speed, "flight_path_angle_deg": gamma}


def write_history_csv(history: TrajectoryHistory, path: Path,
                      config: Config | None = None) -> None:
    """history.csv: one row per step, columns named by frame (``history_table``)."""
    table = history_table(history, config)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(list(table))
        for row in zip(*table.values(), strict=True):
            writer.writerow([f"{v:.10g}" for v in row])


def plot_history(history: TrajectoryHistory, path: Path, title: str,
                 config: Config | None = None) -> None:
    """history.png: ``history_figure``."""
    plt = pyplot()
    fig = history_figure(history, title, config)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def history_figure(history: TrajectoryHistory, title: str, config: Config | None = None
                   ) -> Any:
    """h, V, gamma, m and theta against time (a matplotlib Figure, not saved). With
    ``config`` speed and flight-path angle are in the target's frame, with the target drawn;
    without it Earth-relative."""
    plt = pyplot()

    table = history.as_table()
    if config is None:
        frame = "relative"
        framed = {"speed_mps": table["speed_mps"],
                  "flight_path_angle_deg": table["flight_path_angle_deg"]}
        goals: dict[str, tuple[float, str]] = {}
    else:
        frame = config.target.velocity_frame
        framed = in_target_frame(history, config)
        target = config.target
        goals = {"altitude_m": (target.altitude_m * 1e-3,
                                f"target, {target.altitude_m / 1e3:g} km"),
                 "speed_mps": (target.speed_mps, f"target, {target.speed_mps:g} m/s"),
                 "flight_path_angle_deg": (target.flight_path_angle_deg,
                                           f"target, γ = {target.flight_path_angle_deg:g} deg")}
    word = FRAME_WORDS[frame]
    panels = (
        ("altitude_m", table["altitude_m"], "altitude h [km]", 1e-3),
        ("speed_mps", framed["speed_mps"], f"{word} speed V [m/s]", 1.0),
        ("flight_path_angle_deg", framed["flight_path_angle_deg"],
         f"{word} flight-path angle γ [deg]", 1.0),
        ("mass_kg", table["mass_kg"], "mass m [t]", 1e-3),
        ("pitch_deg", table["pitch_deg"], "pitch angle θ [deg]", 1.0),
    )
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 11), sharex=True)
    t = table["time_s"]
    for ax, (key, values, label, scale) in zip(axes, panels, strict=True):
        ax.plot(t, np.asarray(values) * scale, lw=1.4, label="trajectory")
        if key in goals:
            value, text = goals[key]
            ax.axhline(value, color="k", ls="--", lw=1, label=text)
            ax.legend(fontsize=8, loc="best")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time since lift-off [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return fig
