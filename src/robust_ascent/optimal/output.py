"""The optimum in report units: its time history, summary (JSON), CSV and figure.

The collocation solution is inertial Cartesian (optimal.model); the history turns it into the
quantities the other commands report: altitude, Earth-relative and inertial speed and
flight-path angle, heading, longitude and latitude (Earth-fixed), and the attitude: pitch
(the axis above the local horizontal), yaw (the axis's azimuth less the velocity's), the
axis's azimuth, angle of attack, q, q |alpha| and the axial acceleration, all at the
collocation points; and the optimum's steering as the tabulated law's table, which replays it
in the kernel (``replay_config``).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from scipy.interpolate import CubicSpline

from robust_ascent.errors import RobustAscentError
from robust_ascent.guidance import law_named
from robust_ascent.optimal.solve import OptimalResult
from robust_ascent.physics.orbit import orbit_elements
from robust_ascent.simulate import simulate

ALPHA_MIN_Q_PA = 100.0
"""The reported peak angle of attack is taken where q is at least this (at lift-off from rest
the angle is undefined; the limit itself holds everywhere after the rise)."""
HISTORY_COLUMNS = (
    "time_s", "phase", "altitude_m", "relative_speed_mps", "inertial_speed_mps",
    "relative_flight_path_angle_deg", "inertial_flight_path_angle_deg", "heading_deg",
    "longitude_deg", "latitude_deg", "mass_kg", "pitch_deg", "yaw_deg", "thrust_azimuth_deg",
    "angle_of_attack_deg", "dynamic_pressure_pa", "q_alpha_kpa_deg", "axial_acceleration_g")


def history(result: OptimalResult) -> dict[str, np.ndarray]:
    """The optimum's time history (``HISTORY_COLUMNS``) at its collocation points."""
    tr = result.trajectory
    model = result.model
    t = tr["time_s"]
    r = tr["position_m"]
    v = tr["velocity_mps"]
    u = tr["thrust_axis"]
    omega = model.rotation_rate_radps
    angle = result.launch_angle_rad + omega * t
    # Earth-fixed position: the inertial one turned back by the Earth's rotation since lift-off
    c, s = np.cos(angle), np.sin(angle)
    x_e = c * r[:, 0] + s * r[:, 1]
    y_e = -s * r[:, 0] + c * r[:, 1]
    radius = np.linalg.norm(r, axis=1)
    up = r / radius[:, None]
    v_rel = v - np.stack([-omega * r[:, 1], omega * r[:, 0], np.zeros_like(t)], axis=1)
    east_i = np.stack([-r[:, 1], r[:, 0], np.zeros_like(t)], axis=1)
    east_i /= np.linalg.norm(east_i, axis=1)[:, None]
    north_i = np.cross(up, east_i)

    def frame_angles(vec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(elevation above the horizontal, azimuth from east towards north), rad."""
        norm = np.maximum(np.linalg.norm(vec, axis=1), 1e-12)
        elevation = np.arcsin(np.clip(np.sum(vec * up, axis=1) / norm, -1.0, 1.0))
        azimuth = np.arctan2(np.sum(vec * north_i, axis=1), np.sum(vec * east_i, axis=1))
        return elevation, azimuth

    gamma_rel, psi_rel = frame_angles(v_rel)
    gamma_in, _ = frame_angles(v)
    pitch, chi = frame_angles(u)
    yaw = (chi - psi_rel + math.pi) % (2.0 * math.pi) - math.pi
    loads = _loads(result, r, v, u, tr["phase"])
    alpha_deg = np.degrees(loads[:, 2])
    return {
        "time_s": t, "phase": tr["phase"].astype(float),
        "altitude_m": radius - model.earth_radius_m,
        "relative_speed_mps": np.linalg.norm(v_rel, axis=1),
        "inertial_speed_mps": np.linalg.norm(v, axis=1),
        "relative_flight_path_angle_deg": np.degrees(gamma_rel),
        "inertial_flight_path_angle_deg": np.degrees(gamma_in),
        "heading_deg": (90.0 - np.degrees(psi_rel)) % 360.0,
        "longitude_deg": np.degrees(np.arctan2(y_e, x_e)),
        "latitude_deg": np.degrees(np.arcsin(np.clip(r[:, 2] / radius, -1.0, 1.0))),
        "mass_kg": tr["mass_kg"], "pitch_deg": np.degrees(pitch), "yaw_deg": np.degrees(yaw),
        "thrust_azimuth_deg": (90.0 - np.degrees(chi)) % 360.0,
        "angle_of_attack_deg": alpha_deg, "dynamic_pressure_pa": loads[:, 1],
        "q_alpha_kpa_deg": loads[:, 1] * alpha_deg / 1e3,
        "axial_acceleration_g": loads[:, 3],
    }


def _loads(result: OptimalResult, r: np.ndarray, v: np.ndarray, u: np.ndarray,
           phase: np.ndarray) -> np.ndarray:
    """[cos alpha, q, alpha, axial g] at each point, by its phase's propulsion."""
    out = np.zeros((r.shape[0], 4))
    x = np.concatenate([r, v, result.trajectory["mass_kg"][:, None]], axis=1)
    for k, p in enumerate(result.phase_plan.phases):
        rows = np.flatnonzero(phase == k)
        if rows.size == 0:
            continue
        _, loads = result.model.phase_functions(p.propulsion, p.vertical)
        out[rows] = np.asarray(loads.map(rows.size)(ca.DM(x[rows].T), ca.DM(u[rows].T))).T
    return out


def summary(result: OptimalResult, config: Any, table: dict[str, np.ndarray] | None = None
            ) -> dict[str, Any]:
    """The JSON summary: objective, final state and orbit, constraint activity, solver."""
    table = table if table is not None else history(result)
    tr = result.trajectory
    model = result.model
    elements = orbit_elements(tr["position_m"][-1], tr["velocity_mps"][-1], model.mu_m3ps2,
                              model.earth_radius_m)
    limits = config.optimal
    after_rise = table["phase"] >= 0
    for k, phase in enumerate(result.phase_plan.phases):
        if phase.vertical:
            after_rise &= table["phase"] != k

    def peak(column: str) -> dict[str, float]:
        where = after_rise
        if column == "angle_of_attack_deg":  # undefined at rest: where the air pushes
            where = after_rise & (table["dynamic_pressure_pa"] >= ALPHA_MIN_Q_PA)
        values = np.where(where, np.abs(table[column]), -np.inf)
        i = int(np.argmax(values))
        return {"value": float(values[i]), "time_s": float(table["time_s"][i])}

    activity = {}
    for name, column, limit in (
            ("angle_of_attack_deg", "angle_of_attack_deg", limits.max_alpha_deg),
            ("dynamic_pressure_kpa", "dynamic_pressure_pa", limits.max_dynamic_pressure_kpa),
            ("q_alpha_kpa_deg", "q_alpha_kpa_deg", limits.max_q_alpha_kpa_deg),
            ("axial_acceleration_g", "axial_acceleration_g", limits.max_axial_g)):
        p = peak(column)
        if column == "dynamic_pressure_pa":
            p["value"] /= 1e3
        entry: dict[str, Any] = {"max": p["value"], "at_time_s": p["time_s"], "limit": limit}
        if limit is not None:
            entry["active"] = bool(p["value"] >= limit * (1.0 - 1e-4))
        activity[name] = entry
    final = {k: float(table[k][-1]) for k in HISTORY_COLUMNS if k != "phase"}
    orbit = {k: float(v) for k, v in elements.items()}
    return {
        "status": result.status,
        "message": result.message,
        "final_mass_kg": result.final_mass_kg,
        "payload_capability_kg": result.payload_kg,
        "final_time_s": result.final_time_s,
        "staging_time_s": result.staging_time_s,
        "reachable_speed_mps": result.reachable_speed_mps,
        "reachable_apogee_altitude_km": None if result.reachable_apogee_altitude_m is None
        else result.reachable_apogee_altitude_m / 1e3,
        "final": final,
        "orbit": orbit,
        "constraints": activity,
        "phases": [{"burning": list(p.burning), "vertical": p.vertical,
                    "thrust_vac_n": p.propulsion.thrust_vac_n,
                    "mass_flow_kgps": p.propulsion.mass_flow_kgps}
                   for p in result.phase_plan.phases],
        "first_arc_design": first_arc_design(result, config, table),
        "mesh": [{"intervals": m.intervals, "final_mass_kg": m.final_mass_kg,
                  "status": m.status, "iterations": m.iterations, "solve_s": m.solve_s,
                  "build_s": m.build_s} for m in result.meshes],
    }


def first_arc_design(result: OptimalResult, config: Any, table: dict[str, np.ndarray]
                     ) -> dict[str, float] | None:
    """The optimum's first arc as a design of ``closed-loop-tabulated``: t1 the optimum's
    staging time, the pitch at the law's nodes (k/8 of [t0, t1]) and at t1 read off the
    optimum, so that the kernel flies the optimal first arc (linear between the nodes) and
    guidance from t1 on, under dispersions too. None where the optimum has no staging time
    or flies out of plane (a yaw above 2 deg on the arc below 75 deg of flight-path angle:
    the law's arc is in the plane)."""
    t1 = result.staging_time_s
    if t1 is None:
        return None
    law = law_named("closed-loop-tabulated")
    t0 = config.mission.vertical_rise_s
    time_s = table["time_s"]
    # the yaw is read once the velocity is off the vertical (its azimuth means little there)
    arc = ((time_s >= t0) & (time_s <= t1)
           & (table["relative_flight_path_angle_deg"] < 75.0))
    if np.max(np.abs(table["yaw_deg"][arc]), initial=0.0) > 2.0:
        return None
    # the arc's own points (the booster's phase): the staging instant's pitch is the arc's
    before = np.flatnonzero(time_s <= t1)
    keep = before[np.concatenate([np.diff(time_s[before]) > 0.0, [True]])]
    design: dict[str, float] = {}
    for name in law.design_names:
        if name == "t1_s":
            design[name] = float(t1)
        elif name == "theta1_deg":
            design[name] = float(np.interp(t1, time_s[keep], table["pitch_deg"][keep]))
        else:
            k = int(name.removeprefix("theta_n").removesuffix("_deg"))
            at = t0 + k * (t1 - t0) / (len(law.design_names) - 1)
            design[name] = float(np.interp(at, time_s[keep], table["pitch_deg"][keep]))
    return design


REPLAY_FILE = "replay.toml"
"""The replay's configuration, as ``ascent optimal --out`` writes it beside the optimum."""
VERTICAL_AXIS_COS = 1e-6
"""An axis within this (cosine of its pitch) of the vertical has no azimuth to speak of: the
table takes its neighbour's."""


def steering_table(result: OptimalResult, table: dict[str, np.ndarray]) -> dict[str, Any]:
    """The optimum's steering as ``guidance.steering`` (config.models.SteeringTable): pitch
    and azimuth at each phase's Radau points after the vertical rise, where the collocation
    defines the control, and at each phase's start the value of that phase's own spline
    there (a time given twice: the table is interpolated phase by phase, as the control was
    solved). The azimuth is unwrapped, and taken from the next point where the axis is
    vertical."""
    time_s = table["time_s"]
    phase = table["phase"].astype(int)
    pitch = table["pitch_deg"]
    vertical = np.cos(np.radians(pitch)) < VERTICAL_AXIS_COS
    if np.all(vertical):
        raise ValueError("the optimum's thrust axis is vertical throughout: no azimuth to fly")
    defined = np.flatnonzero(~vertical)
    azimuth = table["thrust_azimuth_deg"][
        defined[np.minimum(np.searchsorted(defined, np.arange(pitch.size)), defined.size - 1)]]
    azimuth = np.unwrap(azimuth, period=360.0)
    times: list[float] = []
    pitches: list[float] = []
    azimuths: list[float] = []
    for k, p in enumerate(result.phase_plan.phases):
        rows = np.flatnonzero(phase == k)
        if p.vertical or rows.size < 3:
            continue
        start, own = rows[0], rows[1:]  # the first point's axis is the phase before's
        t = time_s[own]
        for values, out in ((pitch[own], pitches), (azimuth[own], azimuths)):
            spline = CubicSpline(t, values, bc_type="not-a-knot")
            out.extend([float(spline(time_s[start])), *map(float, values)])
        times.extend([float(time_s[start]), *map(float, t)])
    return {"time_s": times, "pitch_deg": pitches, "azimuth_deg": azimuths,
            "interpolation": "cubic", "t1_s": result.staging_time_s}


def replay_config(config: Any, result: OptimalResult,
                  table: dict[str, np.ndarray] | None = None) -> Any:
    """``config`` with the tabulated law flying the optimum's steering (``steering_table``):
    the kernel replays the optimum open loop, and ``ascent montecarlo`` disperses it."""
    table = table if table is not None else history(result)
    data = config.toml_data()
    data["guidance"] = {"law": "tabulated", "steering": steering_table(result, table)}
    data["mission"]["flight_end"] = "tf"  # the engines cut at the optimum's final time
    if data["guidance"]["steering"]["t1_s"] is None:
        del data["guidance"]["steering"]["t1_s"]
    return type(config).model_validate(data)


def replay(config: Any, result: OptimalResult, table: dict[str, np.ndarray]
           ) -> tuple[Any | None, dict[str, Any]]:
    """The optimum replayed open loop in the kernel (``replay_config``): the replay's config
    (None where it cannot be built) and its JSON entry: status, misses from the target,
    final mass and how far the kernel's final state is from the optimum's."""
    try:
        replayed = replay_config(config, result, table)
        flown = simulate(replayed, np.zeros((1, 0))).summary(0)
    except (RobustAscentError, ValueError) as exc:
        return None, {"error": str(exc)}
    final = flown["final"]
    entry: dict[str, Any] = {
        "config": REPLAY_FILE, "status": flown["status"], "reached": flown.get("reached"),
        "misses": flown.get("misses"), "final_mass_kg": final["mass_kg"],
        "from_optimum": {
            "altitude_m": final["altitude_m"] - float(table["altitude_m"][-1]),
            "inertial_speed_mps": final["inertial_speed_mps"]
            - float(table["inertial_speed_mps"][-1]),
            "inertial_flight_path_angle_deg": final["inertial_flight_path_angle_deg"]
            - float(table["inertial_flight_path_angle_deg"][-1])}}
    if not config.optimal.vertical_rise and config.mission.vertical_rise_s > 0:
        entry["note"] = (f"the kernel flies the mission's vertical rise "
                         f"({config.mission.vertical_rise_s:g} s), which this optimum did not "
                         "(optimal.vertical_rise = false): part of the miss is that")
    return replayed, entry


def write_history_csv(table: dict[str, np.ndarray], path: Path) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(HISTORY_COLUMNS)
        for i in range(table["time_s"].size):
            writer.writerow([f"{table[c][i]:.10g}" for c in HISTORY_COLUMNS])
