"""Files and figures of a Monte Carlo run: samples and results (npz), summary (JSON, CSV),
and figures like the paper's Figures 6-9 (report.dispersion: h and V against time for the
samples with the nominal trajectory over them, histograms of the final quantities).

Speeds and flight-path angles are named by frame in samples.npz (``relative_*`` and
``inertial_*``) and summary.csv (the target's frame, ``<frame>_speed_mps``); the figures
show them in the target's frame (``mission.target.velocity_frame``) with the target drawn.
summary.json keeps its keys (its ``speed_mps`` is in the frame ``velocity_frame`` names)."""

from __future__ import annotations

import csv
import importlib.util
import json
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.config.models import Config, Tolerances
from robust_ascent.errors import ConfigError
from robust_ascent.report.dispersion import write_dispersion_figures
from robust_ascent.report.output import naming, save_npz
from robust_ascent.studies.montecarlo import (
    DrawnHistories,
    MonteCarloResult,
    factor_names,
    quantities,
)

STAT_KEYS = ("mean", "std", "mean_abs_dev_from_target", "p05", "p50", "p95", "min", "max")
SAMPLE_NAMES = {"speed_mps": "relative_speed_mps",
                "flight_path_angle_deg": "relative_flight_path_angle_deg",
                "heading_deg": "relative_heading_deg"}
"""samples.npz names of the Earth-relative terminal quantities (SimulationResult names)."""


def summary_csv_name(name: str, frame: str) -> str:
    """summary.csv's name of a summary quantity: speed and angle carry the target's frame."""
    return f"{frame}_{name}" if name in ("speed_mps", "flight_path_angle_deg") else name


RUN_WIDE = ("factors", "factor_labels", "design", "design_names", "law", "seed", "sampler",
            "velocity_frame")
"""samples.npz's entries that are the run's, not a sample's (with the ``tolerance_*``); the
factors go into the frame a column each."""
SAMPLE_FORMATS = ("npz", "parquet")
"""How the per-sample arrays are written: samples.npz (numpy), or samples.parquet (the
table of ``samples_frame``; needs pyarrow, the ``parquet`` extra)."""


def require_parquet(what: str) -> None:
    """ConfigError, before any work, where pyarrow (the ``parquet`` extra) is missing."""
    if importlib.util.find_spec("pyarrow") is None:
        raise ConfigError(f"{what} needs pyarrow: pip install 'robust-ascent[parquet]'")


def write_montecarlo_outputs(mc: MonteCarloResult, config: Config, folder: Path,
                             drawn: DrawnHistories, samples_format: str = "npz") -> None:
    """Write every artifact of a run into ``folder`` (a scratch folder; see output_folder);
    ``drawn`` are the histories its dispersion figures draw
    (studies.montecarlo.drawn_histories); ``samples_format`` one of SAMPLE_FORMATS."""
    arrays = sample_arrays(mc, config)
    if samples_format == "parquet":
        with naming(folder / "samples.parquet"):
            samples_frame(mc, config, arrays).to_parquet(folder / "samples.parquet")
    else:
        save_npz(folder / "samples.npz", arrays)  # the same run gives the same bytes
    _write_summaries(mc, config, folder)
    write_dispersion_figures(mc, config, folder, drawn)


def samples_frame(mc: MonteCarloResult, config: Config,
                  arrays: dict[str, Any] | None = None) -> Any:
    """A pandas DataFrame, one row per sample: every per-sample array of samples.npz (its
    factors as ``factor_<name>`` columns: ``factor_names``), its run-wide entries (seed,
    law, tolerances) left out."""
    import pandas as pd  # deferred: pandas is slow to import, and only frames need it

    arrays = sample_arrays(mc, config) if arrays is None else arrays
    columns: dict[str, Any] = {f"factor_{name}": mc.factors[:, j]
                               for j, name in enumerate(factor_names(config))}
    columns.update({name: value for name, value in arrays.items()
                    if name not in RUN_WIDE and not name.startswith("tolerance_")})
    return pd.DataFrame(columns)


def sample_arrays(mc: MonteCarloResult, config: Config) -> dict[str, Any]:
    """samples.npz's arrays: the run's settings, each sample's factors, terminal state,
    status and verdict, guidance and load diagnostics, and the derived outputs asked for."""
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
    if result.guidance is not None:  # per sample: what its guidance cycles did
        arrays.update({f"guidance_{name}": column for name, column in zip(
            result.guidance.NAMES, result.guidance.columns().T, strict=True)})
    if result.loads is not None:  # per sample: its largest loads and attitude rates
        arrays.update({f"loads_{name}": getattr(result.loads, name)
                       for name in result.loads.NAMES})
    if result.derived:  # the derived outputs asked for (robust_ascent.derived), by name
        arrays.update(result.derived)
    return arrays


def _write_summaries(mc: MonteCarloResult, config: Config, folder: Path) -> None:
    """summary.json, summary.csv and reliability.csv."""
    result = mc.result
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


def reached_arrays(mc: MonteCarloResult, config: Config,
                   tolerances: Tolerances) -> dict[str, np.ndarray]:
    """samples.npz's per-sample verdict: ``reached`` (flew to its end within the tolerances), the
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
