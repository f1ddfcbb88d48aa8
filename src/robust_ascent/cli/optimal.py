"""``ascent optimal``: the optimal ascent by direct collocation (CasADi and IPOPT)."""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
from pathlib import Path

from pydantic import ValidationError

from robust_ascent.cli.common import check_out, load_cli_config, write_out
from robust_ascent.config.io import config_to_toml
from robust_ascent.errors import ConfigError

LIMIT_FLAGS = (("max_alpha", "max_alpha_deg"), ("max_q", "max_dynamic_pressure_kpa"),
               ("max_q_alpha", "max_q_alpha_kpa_deg"), ("max_axial", "max_axial_g"),
               ("intervals", "intervals"), ("mass_tolerance", "mass_tolerance_kg"))


def cmd_optimal(args: argparse.Namespace) -> int:
    if importlib.util.find_spec("casadi") is None:
        raise ConfigError("ascent optimal needs CasADi: pip install 'robust-ascent[optimal]'")
    # deferred: these load CasADi
    from robust_ascent.optimal.output import (
        REPLAY_FILE,
        history,
        replay,
        summary,
        write_history_csv,
    )
    from robust_ascent.optimal.solve import solve_optimal  # deferred: CasADi
    from robust_ascent.report.optimal import plot_optimum  # deferred: CasADi

    cfg = load_cli_config(args)
    update = {field: getattr(args, flag) for flag, field in LIMIT_FLAGS
              if getattr(args, flag) is not None}
    for flag, field in LIMIT_FLAGS:
        if field in update and not math.isfinite(update[field]):
            raise ConfigError(f"--{flag.replace('_', '-')} {update[field]}: give a finite number")
    if args.speed_frame is not None:
        if cfg.mission.target.orbit is not None:
            raise ConfigError("--speed-frame applies to a state target; the config's target "
                              "is an orbit")
        target = cfg.mission.target.model_copy(update={"velocity_frame": args.speed_frame})
        cfg = cfg.model_copy(update={"mission": cfg.mission.model_copy(update={"target":
                                                                             target})})
    if update:
        data = cfg.optimal.model_dump()
        data.update(update)
        try:
            optimal = type(cfg.optimal).model_validate(data)
        except ValidationError as exc:
            error = exc.errors()[0]
            field = str(error["loc"][0])
            flag = next(f for f, name in LIMIT_FLAGS if name == field).replace("_", "-")
            raise ConfigError(f"--{flag} {data[field]}: {error['msg'].lower()}") from None
        cfg = cfg.model_copy(update={"optimal": optimal})
    check_out(args)
    quiet = args.no_progress or args.json

    def progress(message: str) -> None:
        if not quiet:
            print(message, file=sys.stderr)

    result = solve_optimal(cfg, progress=progress)
    table = history(result)
    data = summary(result, cfg, table)
    replayed, data["replay"] = replay(cfg, result, table)
    if args.out is not None:
        title = f"{cfg.vehicle.name}: optimal ascent, {result.final_mass_kg:,.1f} kg"

        def write(folder: Path) -> None:
            (folder / "optimal.json").write_text(json.dumps(data, indent=2) + "\n")
            write_history_csv(table, folder / "history.csv")
            plot_optimum(table, folder / "optimal.png", title)
            if replayed is not None:
                (folder / REPLAY_FILE).write_text(config_to_toml(replayed))

        write_out(args, write)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(_text(data, cfg))
    if result.status == "interrupted":
        print(f"interrupted: {result.message}", file=sys.stderr)
        return 130
    if result.status == "failed":
        # the last converged mesh's answer was printed (and written): not a converged one
        print(f"error: {result.message}", file=sys.stderr)
        return 1
    return 0


def _text(data: dict, cfg) -> str:
    lines = [f"{cfg.vehicle.name}: {data['status']} ({data['message']})"]
    if data["status"] == "unreachable" and data["reachable_speed_mps"] is not None:
        lines.append(f"largest reachable speed: {data['reachable_speed_mps']:.1f} m/s "
                     f"({cfg.mission.target.velocity_frame}) at "
                     f"{cfg.mission.target.altitude_m / 1e3:g} km; target "
                     f"{cfg.mission.target.speed_mps:g} m/s")
    if data["status"] == "unreachable" and data["reachable_apogee_altitude_km"] is not None:
        lines.append(f"largest reachable apogee: {data['reachable_apogee_altitude_km']:,.1f} km "
                     "(perigee, plane and line of apsides the target's)")
    lines.append(f"final mass {data['final_mass_kg']:,.2f} kg (payload capability "
                 f"{data['payload_capability_kg']:,.2f} kg) at t = {data['final_time_s']:.2f} s"
                 + ("" if data["staging_time_s"] is None
                    else f"; first staging at {data['staging_time_s']:.2f} s"))
    final, orbit = data["final"], data["orbit"]
    lines.append(f"final state: altitude {final['altitude_m'] / 1e3:.3f} km, inertial speed "
                 f"{final['inertial_speed_mps']:.2f} m/s, flight-path angle "
                 f"{final['inertial_flight_path_angle_deg']:.4f} deg; orbit "
                 f"{orbit['perigee_altitude_km']:.2f} x {orbit['apogee_altitude_km']:.2f} km, "
                 f"i = {orbit['inclination_deg']:.4f} deg")
    loads = []
    for name, entry in data["constraints"].items():
        mark = " (limit, active)" if entry.get("active") else (
            f" (limit {entry['limit']:g})" if entry["limit"] is not None else "")
        loads.append(f"{name} {entry['max']:.3f}{mark}")
    lines.append("peaks after the rise: " + ", ".join(loads))
    flown = data["replay"]
    if "error" in flown:
        lines.append(f"replay in the kernel: not flown ({flown['error']})")
    else:
        misses = flown["misses"] or {}
        lines.append("replayed open loop in the kernel (tabulated law): " + flown["status"]
                     + ", misses " + ", ".join(f"{k} {v:+.4g}" for k, v in misses.items()))
        if "note" in flown:
            lines.append(f"  ({flown['note']})")
    mesh = data["mesh"]
    lines.append("mesh: " + "; ".join(f"{sum(m['intervals'])} intervals -> "
                                      f"{m['final_mass_kg']:,.2f} kg ({m['status']}, "
                                      f"{m['iterations']} it, {m['solve_s'] + m['build_s']:.1f} s)"
                                      for m in mesh))
    return "\n".join(lines)
