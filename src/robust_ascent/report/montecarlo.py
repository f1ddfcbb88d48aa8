"""Files and figures of a Monte Carlo run: samples and results (npz), summary (JSON, CSV),
and figures like the paper's Figures 6-9 (h and V against time for the samples with the
nominal trajectory over them; histograms of the final altitude and speed).

Speeds and flight-path angles are named by frame in samples.npz (``relative_*`` and
``inertial_*``) and summary.csv (the target's frame, ``<frame>_speed_mps``); the figures
show them in the target's frame (``mission.target.velocity_frame``) with the target drawn.
summary.json keeps its keys (its ``speed_mps`` is in the frame ``velocity_frame`` names)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.config.models import Config, Tolerances
from robust_ascent.report.output import naming, save_npz
from robust_ascent.report.pyplot import pyplot
from robust_ascent.report.trajectory import FRAME_WORDS, in_target_frame
from robust_ascent.studies.montecarlo import DrawnHistories, MonteCarloResult, quantities

STAT_KEYS = ("mean", "std", "mean_abs_dev_from_target", "p05", "p50", "p95", "min", "max")
SAMPLE_NAMES = {"speed_mps": "relative_speed_mps",
                "flight_path_angle_deg": "relative_flight_path_angle_deg",
                "heading_deg": "relative_heading_deg"}
"""samples.npz names of the Earth-relative terminal quantities (SimulationResult names)."""


def summary_csv_name(name: str, frame: str) -> str:
    """summary.csv's name of a summary quantity: speed and angle carry the target's frame."""
    return f"{frame}_{name}" if name in ("speed_mps", "flight_path_angle_deg") else name


def write_montecarlo_outputs(mc: MonteCarloResult, config: Config, folder: Path,
                             drawn: DrawnHistories) -> None:
    """Write every artifact of a run into ``folder`` (a scratch folder; see output_folder);
    ``drawn`` are the histories its dispersion figures draw
    (studies.montecarlo.drawn_histories)."""
    result = mc.result
    arrays: dict[str, Any] = {
        "factors": mc.factors,
        "factor_labels": np.array(mc.factor_labels),
        "design": np.array(mc.design),
        "design_names": np.array(mc.law.design_names),
        "law": np.array(mc.law.name),
        "seed": np.array(mc.seed),
        "sampler": np.array(mc.sampler),
        "status": result.status_names(),
    }
    arrays["velocity_frame"] = np.array(config.target.velocity_frame)  # the target's frame
    for key in ("time_s", "altitude_m", "speed_mps", "flight_path_angle_deg",
                "inertial_speed_mps", "inertial_flight_path_angle_deg", "heading_deg",
                "longitude_deg", "latitude_deg", "mass_kg", "perigee_altitude_km",
                "apogee_altitude_km", "eccentricity", "inclination_deg"):
        arrays[SAMPLE_NAMES.get(key, key)] = getattr(result, key)
    if mc.propellant_left_kg is not None:
        arrays["propellant_left_kg"] = mc.propellant_left_kg
    tolerances = Tolerances(**mc.summary["success"]["tolerances"])
    arrays["success"] = result.reached(config.target, tolerances)  # ok and within the tolerances
    arrays.update(reached_arrays(mc, config, tolerances))
    save_npz(folder / "samples.npz", arrays)  # the same run gives the same bytes
    with naming(folder / "summary.json"):
        (folder / "summary.json").write_text(json.dumps(mc.summary, indent=2) + "\n")
    with naming(folder / "summary.csv"), (folder / "summary.csv").open("w",
                                                                      newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["quantity", *STAT_KEYS])
        names = [*quantities(config, result)]
        if "propellant_left_kg" in mc.summary:
            names.append("propellant_left_kg")
        for name in names:
            stats = mc.summary[name]
            writer.writerow([summary_csv_name(name, config.target.velocity_frame),
                             *("" if stats[k] is None else f"{stats[k]:.10g}"
                               for k in STAT_KEYS)])
    with naming(folder / "reliability.csv"), (folder / "reliability.csv").open(
            "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["quantity", "value"])
        success_stats = mc.summary["success"]
        writer.writerow(["success_fraction", success_stats["fraction"]])
        writer.writerow(["success_ci95_low", success_stats["ci95"][0]])
        writer.writerow(["success_ci95_high", success_stats["ci95"][1]])
        for key, value in mc.summary.get("reserve", {}).items():
            writer.writerow([f"reserve_{key}", "" if value is None else value])
        needed = mc.summary["samples_for_confidence"]["samples_with_no_failure"]
        writer.writerow(["samples_with_no_failure_for_probability", needed])
        if "payload_capability_kg" in mc.summary:
            writer.writerow(["payload_capability_kg", mc.summary["payload_capability_kg"]])
    write_dispersion_figures(mc, config, folder, drawn)


def reached_arrays(mc: MonteCarloResult, config: Config,
                   tolerances: Tolerances) -> dict[str, np.ndarray]:
    """samples.npz's per-sample verdict: ``reached`` (ended ok within the tolerances), the
    misses of the target (``miss_altitude_m``, ``miss_speed_mps``,
    ``miss_flight_path_angle_deg``: final minus target, speed and angle in the target's
    frame ``velocity_frame``) and the tolerances used (``tolerance_*``, the same units)."""
    reached = mc.reached if mc.reached is not None else mc.result.reached(config.target,
                                                                          tolerances)
    misses = mc.misses if mc.misses is not None else mc.result.target_misses(config.target)
    arrays = {"reached": reached}
    for j, name in enumerate(("altitude_m", "speed_mps", "flight_path_angle_deg")):
        arrays[f"miss_{name}"] = misses[:, j]
        arrays[f"tolerance_{name}"] = np.array(getattr(tolerances, name))
    return arrays


DEFAULT_FIGURE_NAMES: dict[str, str | None] = {
    "altitude": "dispersion_altitude.png",
    "speed": "dispersion_speed.png",
    "altitude_histogram": "histogram_altitude.png",
    "speed_histogram": "histogram_speed.png",
}


def write_dispersion_figures(mc: MonteCarloResult, config: Config, folder: Path,
                             drawn: DrawnHistories | None,
                             names: dict[str, str | None] | None = None,
                             title: str = "") -> None:
    """Figures like the paper's 6-9: h(t) and V(t) of the ``drawn`` samples over the nominal,
    and histograms of the final altitude and speed. ``names`` picks the files (kind -> name;
    None leaves that figure out); without ``drawn`` only the histograms can be asked for."""
    plt = pyplot()

    chosen = {**DEFAULT_FIGURE_NAMES, **(names or {})}
    figures = dispersion_figures(mc, config, drawn, title,
                                 kinds=[k for k, name in chosen.items() if name is not None])
    for kind, fig in figures.items():
        name = chosen[kind]
        assert name is not None
        with naming(folder / name):
            fig.savefig(folder / name, dpi=120)
        plt.close(fig)


def dispersion_figures(mc: MonteCarloResult, config: Config, drawn: DrawnHistories | None,
                       title: str = "", kinds: list[str] | None = None) -> dict[str, Any]:
    """The matplotlib figures of ``write_dispersion_figures`` (kind -> Figure), not saved:
    "altitude", "speed" (against time, of the ``drawn`` histories) and "altitude_histogram",
    "speed_histogram"."""
    plt = pyplot()

    kinds = list(DEFAULT_FIGURE_NAMES) if kinds is None else kinds
    target = config.target
    word = FRAME_WORDS[target.velocity_frame]
    label = (f"{title + ': ' if title else ''}{mc.law.describe_design(mc.design)}\n"
             f"{mc.samples} samples ({mc.sampler}, seed {mc.seed})")
    figures: dict[str, Any] = {}
    goals = {"altitude_m": (target.altitude_m * 1e-3, f"target, {target.altitude_m / 1e3:g} km"),
             "speed_mps": (target.speed_mps, f"target, {target.speed_mps:g} m/s")}
    timed = [(kind, key, ylabel, scale) for kind, key, ylabel, scale in (
        ("altitude", "altitude_m", "altitude h [km]", 1e-3),
        ("speed", "speed_mps", f"{word} speed V [m/s]", 1.0),
    ) if kind in kinds]
    if timed:
        if drawn is None:
            raise ValueError(f"{', '.join(k for k, *_ in timed)} against time need the drawn "
                             "histories (studies.montecarlo.drawn_histories)")
        count = len(drawn.samples)
        what = {"altitude": "Altitude", "speed": f"{word.capitalize()} speed"}
        for kind, key, ylabel, scale in timed:
            fig, ax = plt.subplots(figsize=(7, 4.5))
            for history in drawn.samples:
                table = in_target_frame(history, config)
                ax.plot(table["time_s"], table[key] * scale, color="0.6", lw=0.5, alpha=0.5)
            table = in_target_frame(drawn.nominal, config)
            ax.plot(table["time_s"], table[key] * scale, color="C3", lw=2, label="nominal")
            if count:
                ax.plot([], [], color="0.6", lw=0.8, label=f"{count} dispersed samples")
            value, text = goals[key]
            ax.axhline(value, color="k", ls="--", lw=1, label=text)
            ax.set_xlabel("time since lift-off [s]")
            ax.set_ylabel(ylabel)
            ax.set_title(f"{what[kind]} of {count} of {mc.samples} dispersed trajectories\n"
                         f"{label}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fig.tight_layout()
            figures[kind] = fig

    values = quantities(config, mc.result)
    ok = mc.result.ok
    for kind, key, xlabel, scale, unit in (
        ("altitude_histogram", "altitude_m", "final altitude [km]", 1e-3, "km"),
        ("speed_histogram", "speed_mps", f"final {word} speed [m/s]", 1.0, "m/s"),
    ):
        if kind not in kinds:
            continue
        fig, ax = plt.subplots(figsize=(7, 4.5))
        data = values[key][0][ok] * scale
        ax.hist(data, bins=min(60, max(10, int(np.sqrt(data.size)))), color="C0", alpha=0.8,
                label=f"{data.size} samples ending ok")
        value, text = goals[key]
        ax.axvline(value, color="k", ls="--", label=text)
        stats = mc.summary[key]
        if stats["mean"] is not None:
            ax.axvline(stats["mean"] * scale, color="C3",
                       label=f"mean, {stats['mean'] * scale:.1f} {unit}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("samples")
        quantity = "altitude" if key == "altitude_m" else f"{word} speed"
        ax.set_title(f"Final {quantity} of {mc.samples} dispersed trajectories\n{label}",
                     fontsize=9)
        ax.legend(fontsize=8)
        fig.tight_layout()
        figures[kind] = fig
    return figures
