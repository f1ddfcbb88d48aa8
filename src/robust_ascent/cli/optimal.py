"""``ascent optimal``: the optimal ascent by direct collocation (CasADi and IPOPT)."""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys

from pydantic import ValidationError

from robust_ascent.api.runs import solve_optimal_run
from robust_ascent.cli.common import check_out, load_cli_config, write_out
from robust_ascent.errors import ConfigError

LIMIT_FLAGS = (("max_alpha", "max_alpha_deg"), ("max_q", "max_dynamic_pressure_kpa"),
               ("max_q_alpha", "max_q_alpha_kpa_deg"), ("max_axial", "max_axial_g"),
               ("intervals", "intervals"), ("mass_tolerance", "mass_tolerance_kg"))


def cmd_optimal(args: argparse.Namespace) -> int:
    if importlib.util.find_spec("casadi") is None:
        raise ConfigError("ascent optimal needs CasADi: pip install 'robust-ascent[optimal]'")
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

    run = solve_optimal_run(cfg, progress)
    data = run.summary
    if args.out is not None:
        write_out(args, run.write)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(_text(data, cfg))
    if run.status == "interrupted":
        print(f"interrupted: {data['message']}", file=sys.stderr)
        return 130
    if run.status == "failed":
        # the last converged mesh's answer was printed (and written): not a converged one
        print(f"error: {data['message']}", file=sys.stderr)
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
