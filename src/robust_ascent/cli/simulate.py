"""``ascent config`` and ``ascent simulate``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from robust_ascent.cli.common import check_out, config_and_design, write_out
from robust_ascent.config import default_config_text, load_config
from robust_ascent.config.io import printable, read_toml
from robust_ascent.errors import ConfigError, DesignError
from robust_ascent.guidance import law_of
from robust_ascent.optimize import load_study
from robust_ascent.optimize.template import study_template_text
from robust_ascent.physics.flight import STATUS_MESSAGES, Status
from robust_ascent.plan import compile_plan
from robust_ascent.report.trajectory import plot_history, write_history_csv
from robust_ascent.simulate import COMPLETED_NAMES, simulate
from robust_ascent.studies.phrasing import number_text


def cmd_config(args: argparse.Namespace) -> None:
    if args.config_command == "show":
        sys.stdout.write(default_config_text(args.vehicle))
        return

    if _looks_like_study(args.file):
        _check_study(args.file)
        return
    config = load_config(args.file)
    compile_plan(config, [law_of(config).basic_design(config)])  # loads the aero table
    vehicle = config.vehicle
    print(f"{printable(str(args.file))}: valid; vehicle '{vehicle.name}', "
          f"{len(vehicle.elements)} elements, "
          f"lift-off mass {vehicle.liftoff_mass_kg:,.1f} kg")


STUDY_TABLES = {"bounds", "constraints", "robust", "algorithm", "mass_statistic", "seed"}
CONFIG_TABLES = {"vehicle", "mission", "earth", "numerics", "uncertainty", "guidance", "base",
                 "attitude", "optimal"}


def _looks_like_study(file: Path) -> bool:
    """A file with study tables and no config table is a study file (a misspelt study key
    is then named as such); anything else is read, and judged, as a config."""
    try:
        keys = set(read_toml(file, "config file"))  # refuses FIFOs, devices, huge files
    except ConfigError:
        return False  # load_config gives the one-line reason
    return bool(keys & STUDY_TABLES) and not keys & CONFIG_TABLES


def _check_study(file: Path) -> None:
    study = load_study(file)

    print(f"{printable(str(file))}: valid study file; population {study.algorithm.population}, "
          f"{study.algorithm.generations} generations, robust objective "
          f"'{study.robust.objective}' over {study.robust.samples} samples, constraints by "
          f"{study.constraints.handling}")


def cmd_study(args: argparse.Namespace) -> None:
    if args.study_command == "show":
        sys.stdout.write(study_template_text())
        return

    data = read_toml(args.file, f"study file {args.file}")
    misplaced = sorted(set(data) & CONFIG_TABLES)
    if misplaced:
        raise ConfigError(f"{args.file}: [{misplaced[0]}] belongs in a configuration file "
                          "(ascent config check); a study file holds "
                          f"{', '.join(sorted(STUDY_TABLES))}")
    _check_study(args.file)


def cmd_simulate(args: argparse.Namespace) -> None:
    cfg, x = config_and_design(args)
    if args.step is not None and not (1e-3 <= args.step <= 60):
        raise DesignError(f"--step {args.step:g}: must be within 0.001-60 s")
    if args.method is not None:
        if args.step is not None and args.method != "rk4":
            raise DesignError("--step flies fixed-step RK4: drop --step, or --method "
                              f"{args.method}")
        cfg = cfg.model_copy(update={"numerics": cfg.numerics.model_copy(
            update={"method": args.method})})
    tolerances = None if args.study is None else load_study(args.study).constraints.tolerances
    check_out(args)
    result = simulate(cfg, [x], step_s=args.step, history=args.out is not None,
                      tolerances=tolerances, outputs=args.outputs)
    summary = result.summary(0)
    if args.out is not None:
        _write_simulation_outputs(args, result, summary, cfg)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        _print_summary(summary, cfg)


def _write_simulation_outputs(args: argparse.Namespace, result, summary: dict, cfg) -> None:
    assert result.histories is not None
    history = result.histories[0]
    title = f"{result.law.name}: {result.law.describe_design(result.designs[0])}"

    def write(folder: Path) -> None:
        write_history_csv(history, folder / "history.csv", cfg)
        plot_history(history, folder / "history.png", title, cfg)
        (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    write_out(args, write)


def _print_summary(summary: dict, cfg) -> None:
    target = cfg.target
    final = summary["final"]
    orbit = summary["orbit"]
    inertial = target.velocity_frame == "inertial"
    law = law_of(cfg)
    status = summary["status"]
    table = Table(
        title=f"{law.name}: {law.describe_design(summary['design'].values())}"
        f"  —  status: {status} ({STATUS_MESSAGES[Status[status.upper()]]})",
        caption=verdict_line(summary), caption_justify="left")
    for name in ("quantity", "value", "target", "miss"):
        table.add_column(name, justify="left" if name == "quantity" else "right")

    def row(label: str, value: float | None, fmt: str, goal: float | None = None) -> None:
        text = number_text(value, fmt)
        goal_text = "" if goal is None else number_text(goal, fmt)
        miss = "" if goal is None or value is None else number_text(value - goal, "+" + fmt)
        table.add_row(label, text, goal_text, miss)

    row("time (s)", final["time_s"], ".2f")
    altitude = final["altitude_m"]
    misses = summary.get("misses", {})
    if "injection" in summary.get("target", {}):
        # a free injection point: the target is the orbit's state where the flight injected
        def aim(value: float | None, miss: float | None) -> float | None:
            return None if value is None or miss is None else value - miss
        target = type(target)(
            altitude_m=aim(altitude, misses["altitude_m"]) or target.altitude_m,
            speed_mps=aim(final["inertial_speed_mps"], misses["speed_mps"]) or target.speed_mps,
            flight_path_angle_deg=aim(final["inertial_flight_path_angle_deg"],
                                      misses["flight_path_angle_deg"]) or 0.0)
    row("altitude (km)", None if altitude is None else altitude / 1e3, ".3f",
        target.altitude_m / 1e3)
    row("speed, Earth-relative (m/s)", final["speed_mps"], ".2f",
        None if inertial else target.speed_mps)
    row("speed, inertial (m/s)", final["inertial_speed_mps"], ".2f",
        target.speed_mps if inertial else None)
    row("flight-path angle, relative (deg)", final["flight_path_angle_deg"], ".3f",
        None if inertial else target.flight_path_angle_deg)
    row("flight-path angle, inertial (deg)", final["inertial_flight_path_angle_deg"], ".3f",
        target.flight_path_angle_deg if inertial else None)
    row("heading, clockwise from north (deg)", final["heading_deg"], ".3f")
    row("longitude (deg)", final["longitude_deg"], ".4f")
    row("latitude (deg)", final["latitude_deg"], ".4f")
    row("mass (kg)", final["mass_kg"], ",.1f")
    row("propellant left (kg)", final["propellant_left_kg"], ",.1f")
    goal = cfg.mission.target.orbit
    radii = None if goal is None else goal.radii_m(cfg.earth.radius_m)
    row("perigee altitude (km)", orbit["perigee_altitude_km"], ".2f",
        None if radii is None else (radii[0] - cfg.earth.radius_m) / 1e3)
    row("apogee altitude (km)", orbit["apogee_altitude_km"], ".2f",
        None if radii is None else (radii[1] - cfg.earth.radius_m) / 1e3)
    row("eccentricity", orbit["eccentricity"], ".5f",
        None if radii is None else (radii[1] - radii[0]) / (radii[1] + radii[0]))
    row("inclination (deg)", orbit["inclination_deg"], ".4f",
        None if goal is None else goal.inclination_deg)
    if goal is not None and goal.semi_major_axis_m is not None:
        row("semi-major axis (km)", orbit.get("semi_major_axis_km"), ".2f",
            goal.semi_major_axis_m / 1e3)
    if "node_deg" in orbit:
        row("node (deg)", orbit["node_deg"], ".4f", None if goal is None else goal.node_deg)
    if goal is not None and goal.argument_of_perigee_deg is not None:
        row("argument of perigee (deg)", orbit.get("argument_of_perigee_deg"), ".3f",
            goal.argument_of_perigee_deg)
        row("true anomaly (deg)", orbit.get("true_anomaly_deg"), ".3f")
    console = Console(highlight=False)
    console.print(table)
    if "guidance" in summary:
        console.print(guidance_line(summary["guidance"]))
    if "loads" in summary:
        console.print(loads_line(summary["loads"]))
    shown = {k: v for k, v in summary.get("outputs", {}).items() if v is not None}
    if shown:
        console.print("outputs: " + ", ".join(f"{k} {v:.6g}" for k, v in shown.items()))


def guidance_line(diagnostics: dict) -> str:
    """What the guidance cycles did, and a warning where some were clipped or unconverged."""
    text = (f"guidance: {diagnostics['cycles']} cycles solved, "
            f"{diagnostics['clipped_cycles']} clipped (more than straight-up thrust asked), "
            f"{diagnostics['unconverged_cycles']} with time-to-go unconverged")
    if diagnostics["unconverged_cycles"]:
        text += " (the last converged solution flew on, where there was one)"
    if diagnostics.get("held_cycles"):
        text += (f", {diagnostics['held_cycles']} held across a staging off its nominal "
                 "time")
    return text


def loads_line(loads: dict) -> str:
    """The flight's largest loads and attitude motion."""
    text = (f"loads: max q {number_text(loads['max_dynamic_pressure_pa'] / 1e3, '.2f')} kPa "
            f"at {number_text(loads['max_dynamic_pressure_time_s'], '.1f')} s, max |alpha| "
            f"{number_text(loads['max_angle_of_attack_deg'], '.2f')} deg, max q|alpha| "
            f"{number_text(loads['max_q_alpha_kpa_deg'], '.1f')} kPa deg, max pitch rate "
            f"{number_text(loads['max_attitude_rate_dps'], '.2f')} deg/s")
    step = loads["max_command_step_deg"]
    if step:
        text += f", largest command step {number_text(step, '.2f')} deg"
    return text


def verdict_line(summary: dict) -> str:
    """Whether the flight reached its target, and if not, by how much it missed what."""
    if "reached" not in summary:
        return ""
    tol = summary["tolerances"]
    plane = (f", plane {tol['inclination_deg']:g} deg" if "inclination_deg" in summary["misses"]
             else "")
    within = (f"within {tol['altitude_m']:g} m, {tol['speed_mps']:g} m/s, "
              f"{tol['flight_path_angle_deg']:g} deg{plane}")
    if summary["reached"]:
        return f"target reached ({within})"
    if summary["status"] not in COMPLETED_NAMES:
        return f"target not reached: the flight ended '{summary['status']}'"
    misses = summary["misses"]
    words = []
    for key, name, unit, scale, fmt in (
            ("altitude_m", "altitude", "km", 1e-3, "+.3f"),
            ("speed_mps", "speed", "m/s", 1.0, "+.2f"),
            ("flight_path_angle_deg", "flight-path angle", "deg", 1.0, "+.3f"),
            ("inclination_deg", "inclination", "deg", 1.0, "+.4f"),
            ("node_deg", "node", "deg", 1.0, "+.4f")):
        if key not in misses:
            continue
        miss = misses[key]
        if miss is None or abs(miss) > tol[key]:
            words.append(f"{name} {'?' if miss is None else number_text(miss * scale, fmt)} {unit}")
    perigee = summary["orbit"]["perigee_altitude_km"]
    orbit = ("; not an orbit: perigee below the surface" if perigee is not None and perigee < 0
             else "")
    return f"target NOT reached ({within}): misses {', '.join(words)}{orbit}"
