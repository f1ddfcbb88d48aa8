"""Public simulation API: ``simulate()`` flies a batch and returns a typed result."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent import derived
from robust_ascent.config import load_config, with_law
from robust_ascent.config.models import Config, Target, Tolerances
from robust_ascent.guidance import PAPER_PITCH_PROGRAM, GuidanceLaw, law_of
from robust_ascent.jsonable import json_float
from robust_ascent.physics import flight, peg
from robust_ascent.physics.orbit import (
    argument_of_latitude_rad,
    cartesian_state,
    inertial_velocity,
    orbit_elements,
    orbit_state_at,
    to_inertial,
)
from robust_ascent.physics.state import MASS
from robust_ascent.plan import ElementArrays, FlightPlan, compile_plan, run_kernel, with_derived

STATUS_NAMES = flight.STATUS_NAMES


@dataclass(frozen=True)
class TrajectoryHistory:
    """Time history of one trajectory: columns of ``flight.HISTORY_COLUMNS`` (SI, rad)."""

    data: np.ndarray  # (steps, flight.HISTORY_WIDTH)

    def column(self, name: str) -> np.ndarray:
        return self.data[:, flight.HISTORY_COLUMNS.index(name)]

    def as_table(self) -> dict[str, np.ndarray]:
        """Columns in report units: time_s, altitude_m, speed_mps, angles in degrees, mass_kg."""
        d = self.data
        gamma = d[:, 5]
        pitch = d[:, 8]
        return {
            "time_s": d[:, 0],
            "altitude_m": d[:, 3],
            "speed_mps": d[:, 4],
            "flight_path_angle_deg": np.degrees(gamma),
            "heading_deg": (90.0 - np.degrees(d[:, 6])) % 360.0,
            "longitude_deg": np.degrees(d[:, 1]),
            "latitude_deg": np.degrees(d[:, 2]),
            "mass_kg": d[:, 7],
            "pitch_deg": np.degrees(pitch),
            "angle_of_attack_deg": np.degrees(d[:, flight.ALPHA_COLUMN]),
            "yaw_deg": np.degrees(d[:, flight.YAW_COLUMN]),
            "dynamic_pressure_pa": d[:, flight.Q_COLUMN],
        }

    def to_dataframe(self) -> Any:
        """``as_table()`` as a pandas DataFrame, one row per sample of the history."""
        import pandas as pd  # deferred: pandas is slow to import, and only frames need it

        return pd.DataFrame(self.as_table())


@dataclass(frozen=True)
class GuidanceDiagnostics:
    """What a guided law's cycles did, per trajectory (N,): cycles solved, cycles whose
    command asked for more than straight-up thrust and was clipped, cycles whose time-to-go
    iteration ended unconverged (the last converged solution flown on), the iterations of the
    last cycle, and the cycles skipped across a staging off its nominal time (held: the
    sensed acceleration was not the nominal burn's)."""

    cycles: np.ndarray
    clipped_cycles: np.ndarray
    unconverged_cycles: np.ndarray
    last_iterations: np.ndarray
    held_cycles: np.ndarray

    NAMES = ("cycles", "clipped_cycles", "unconverged_cycles", "last_iterations",
             "held_cycles")

    @classmethod
    def from_state(cls, gstate: np.ndarray) -> GuidanceDiagnostics:
        """From the kernel's final guidance states (N, physics.peg.GS_SIZE)."""
        return cls.from_columns(gstate[:, [peg.GS_CYCLES, peg.GS_SATURATED, peg.GS_UNCONVERGED,
                                           peg.GS_ITERATIONS, peg.GS_HELD]])

    @classmethod
    def from_columns(cls, columns: np.ndarray) -> GuidanceDiagnostics:
        """From an (N, 5) array of the NAMES columns (``columns()``)."""
        c = np.asarray(columns).astype(np.int64)
        return cls(*(c[:, j] for j in range(len(cls.NAMES))))

    def columns(self) -> np.ndarray:
        """(N, 5) int64: the NAMES columns."""
        return np.column_stack([getattr(self, name) for name in self.NAMES])

    def summary(self, i: int) -> dict[str, int]:
        return {name: int(getattr(self, name)[i]) for name in self.NAMES}


@dataclass(frozen=True)
class LoadDiagnostics:
    """The largest loads and attitude motion of each flight (N,), over its integration steps'
    ends and, near the peaks, its history rows (physics.flight.LOAD_*): dynamic pressure and
    its time, |angle of attack| flown, q |alpha|, the pitch rate (over each sample interval)
    and the largest step of a guided command at a guidance cycle (0 for an open-loop law;
    with an attitude-rate limit it is flown as a ramp, not a step)."""

    max_dynamic_pressure_pa: np.ndarray
    max_dynamic_pressure_time_s: np.ndarray
    max_angle_of_attack_deg: np.ndarray
    max_q_alpha_kpa_deg: np.ndarray
    max_attitude_rate_dps: np.ndarray
    max_command_step_deg: np.ndarray

    NAMES = ("max_dynamic_pressure_pa", "max_dynamic_pressure_time_s",
             "max_angle_of_attack_deg", "max_q_alpha_kpa_deg", "max_attitude_rate_dps",
             "max_command_step_deg")

    @classmethod
    def from_outputs(cls, loads: np.ndarray, gstate: np.ndarray,
                     closed_loop: bool) -> LoadDiagnostics:
        """From the kernel's loads (N, LOADS_SIZE) and final guidance states."""
        step = gstate[:, peg.GS_LARGEST_STEP] if closed_loop else np.zeros(len(loads))
        return cls(loads[:, flight.LOAD_MAX_Q], loads[:, flight.LOAD_MAX_Q_TIME],
                   np.degrees(loads[:, flight.LOAD_MAX_ALPHA]),
                   np.degrees(loads[:, flight.LOAD_MAX_Q_ALPHA]) / 1000.0,
                   np.degrees(loads[:, flight.LOAD_MAX_RATE]), np.degrees(step))

    @classmethod
    def from_columns(cls, columns: np.ndarray) -> LoadDiagnostics:
        """From an (N, 6) array of the NAMES columns (``columns()``)."""
        c = np.asarray(columns, dtype=float)
        return cls(*(c[:, j] for j in range(len(cls.NAMES))))

    def columns(self) -> np.ndarray:
        """(N, 6) float: the NAMES columns."""
        return np.column_stack([getattr(self, name) for name in self.NAMES])

    def summary(self, i: int) -> dict[str, float | None]:
        return {name: json_float(getattr(self, name)[i]) for name in self.NAMES}


def within_tolerances(misses: np.ndarray, tolerances: Tolerances) -> np.ndarray:
    """(N,) bool: misses (N, 3: altitude m, speed m/s, flight-path angle deg) all within
    ``tolerances`` (False for NaN)."""
    scale = np.array([tolerances.altitude_m, tolerances.speed_mps,
                      tolerances.flight_path_angle_deg])
    with np.errstate(invalid="ignore"):
        return np.all(np.abs(misses) <= scale, axis=1)


def plane_within(plane_misses: np.ndarray | None, tolerances: Tolerances) -> np.ndarray | bool:
    """(N,) bool: the misses of a target plane (N, 2: inclination, node, deg) within
    ``tolerances``; True where the target has no plane (None)."""
    if plane_misses is None:
        return True
    scale = np.array([tolerances.inclination_deg, tolerances.node_deg])
    with np.errstate(invalid="ignore"):
        return np.all(np.abs(plane_misses) <= scale, axis=1)


def classify(status: np.ndarray, misses: np.ndarray, tolerances: Tolerances,
             plane_misses: np.ndarray | None = None) -> np.ndarray:
    """The kernel's statuses with 'off_target' for a flight that ended 'ok' but missed the
    target by more than the mission's ``tolerances`` (``within_tolerances``; and the target
    plane's, ``plane_within``, where it has one)."""
    within = within_tolerances(misses, tolerances) & plane_within(plane_misses, tolerances)
    return np.where((status == flight.Status.OK) & ~within, int(flight.Status.OFF_TARGET),
                    status)


COMPLETED = (flight.Status.OK, flight.Status.OFF_TARGET, flight.Status.UNCONVERGED)
"""The statuses of a flight that flew to its end of flight (on target or not): its final
state is a result of the design, not of a failure."""
COMPLETED_NAMES = tuple(STATUS_NAMES[code] for code in COMPLETED)


@dataclass(frozen=True)
class SimulationResult:
    """Terminal states of N trajectories (arrays of shape (N,)), and histories if asked.

    ``heading_deg`` is the azimuth of the Earth-relative velocity, clockwise from north.
    Speeds and flight-path angles come in both frames; the orbit is the osculating two-body
    orbit at the end of flight with mu = g0 r0^2 (eq. 11). ``time_s`` is the end of flight:
    tf, the cut-off, or the last burnout of a 'depleted' flight. ``designs`` rows follow
    ``law.design_names``. ``target`` is the mission's (state) target the flight aimed at and
    ``tolerances`` how far a flight may miss it and count as reached (the mission's by
    default): ``target_misses()`` and ``reached()`` use them. Status 'ok' means on target
    within the mission's tolerances; 'off_target' and 'unconverged' flights flew to their end
    of flight too (``completed``).
    """

    designs: np.ndarray
    status_code: np.ndarray
    time_s: np.ndarray
    altitude_m: np.ndarray
    speed_mps: np.ndarray
    flight_path_angle_deg: np.ndarray
    inertial_speed_mps: np.ndarray
    inertial_flight_path_angle_deg: np.ndarray
    heading_deg: np.ndarray
    longitude_deg: np.ndarray
    latitude_deg: np.ndarray
    mass_kg: np.ndarray
    perigee_altitude_km: np.ndarray
    apogee_altitude_km: np.ndarray
    eccentricity: np.ndarray
    inclination_deg: np.ndarray
    histories: tuple[TrajectoryHistory, ...] | None = None
    law: GuidanceLaw = PAPER_PITCH_PROGRAM
    propellant_left_kg: np.ndarray | None = None  # aboard at the end of flight
    target: Target | None = None
    tolerances: Tolerances = field(default_factory=Tolerances)
    guidance: GuidanceDiagnostics | None = None  # a guided law's cycles, per trajectory
    loads: LoadDiagnostics | None = None  # the largest loads and attitude rates
    semi_major_axis_km: np.ndarray | None = None
    node_deg: np.ndarray | None = None  # right ascension; None without the launch's
    argument_of_perigee_deg: np.ndarray | None = None
    true_anomaly_deg: np.ndarray | None = None
    aim: np.ndarray | None = None  # (N, 3) a free-injection orbit's state where each flight
    # injected: altitude m, inertial speed m/s, flight-path angle deg (the misses' reference)
    plane_misses: np.ndarray | None = None  # (N, 2) inclination and node misses, deg
    derived: dict[str, np.ndarray] | None = None  # the outputs asked for (robust_ascent.derived)

    @property
    def size(self) -> int:
        return int(self.status_code.shape[0])

    @property
    def status(self) -> list[str]:
        return [STATUS_NAMES[c] for c in self.status_code]

    @property
    def ok(self) -> np.ndarray:
        return self.status_code == flight.Status.OK

    @property
    def completed(self) -> np.ndarray:
        """(N,) bool: flew to its end of flight, on target ('ok') or not ('off_target',
        'unconverged'); not crashed, stalled, diverged or depleted."""
        return np.isin(self.status_code, COMPLETED)

    @property
    def depleted(self) -> np.ndarray:
        """(N,) bool: the propellant ran out before the armed cut-off (none left aboard)."""
        return self.status_code == flight.Status.DEPLETED

    def status_counts(self) -> dict[str, int]:
        """How many trajectories ended with each status that occurs, by name (counted on the
        codes: no Python object per trajectory)."""
        counts = np.bincount(self.status_code, minlength=len(STATUS_NAMES))
        return {name: int(count) for name, count in zip(STATUS_NAMES, counts, strict=False)
                if count}

    def status_names(self) -> np.ndarray:
        """(N,) the status names as a numpy string array (for files)."""
        return np.asarray(STATUS_NAMES)[self.status_code]

    def speed_in(self, frame: str) -> np.ndarray:
        """Final speed in ``frame`` ("inertial" or "relative"), m/s."""
        return self.inertial_speed_mps if frame == "inertial" else self.speed_mps

    def flight_path_angle_in(self, frame: str) -> np.ndarray:
        """Final flight-path angle in ``frame`` ("inertial" or "relative"), deg."""
        return (self.inertial_flight_path_angle_deg if frame == "inertial"
                else self.flight_path_angle_deg)

    def _target(self, target: Any) -> Any:
        target = self.target if target is None else target
        if target is None:
            raise ValueError("this result carries no target: give target= (a config's "
                             "Config.target)")
        return target

    def target_misses(self, target: Any = None) -> np.ndarray:
        """(N, 3) misses of the target (default the one flown for): altitude m, speed m/s,
        flight-path angle deg, speed and angle in the target's velocity frame."""
        target = self._target(target)
        if self.aim is not None and target == self.target:
            # an orbit with a free injection point: its state where the flight injected
            return np.column_stack([self.altitude_m - self.aim[:, 0],
                                    self.inertial_speed_mps - self.aim[:, 1],
                                    self.inertial_flight_path_angle_deg - self.aim[:, 2]])
        frame = target.velocity_frame
        return np.column_stack([self.altitude_m - target.altitude_m,
                                self.speed_in(frame) - target.speed_mps,
                                self.flight_path_angle_in(frame)
                                - target.flight_path_angle_deg])

    def reached(self, target: Any = None, tolerances: Tolerances | None = None) -> np.ndarray:
        """(N,) bool: flew to its end of flight (``completed``) within ``tolerances`` of every
        target (target frame); both default to the result's own."""
        tolerances = self.tolerances if tolerances is None else tolerances
        return (self.completed & within_tolerances(self.target_misses(target), tolerances)
                & plane_within(self.plane_misses, tolerances))

    def summary(self, i: int = 0) -> dict[str, Any]:
        """Trajectory i as the JSON object of ``ascent simulate --json``: law, design,
        status, whether the target was reached (with the target, the misses and the
        tolerances, when the result carries its target), final state and orbit."""
        final = {
            key: json_float(getattr(self, key)[i])
            for key in ("time_s", "altitude_m", "speed_mps", "flight_path_angle_deg",
                        "inertial_speed_mps", "inertial_flight_path_angle_deg", "heading_deg",
                        "longitude_deg", "latitude_deg", "mass_kg")
        }
        final["propellant_left_kg"] = (None if self.propellant_left_kg is None
                                       else json_float(self.propellant_left_kg[i]))
        orbit = {
            key: json_float(getattr(self, key)[i])
            for key in ("perigee_altitude_km", "apogee_altitude_km", "eccentricity",
                        "inclination_deg", "semi_major_axis_km", "node_deg",
                        "argument_of_perigee_deg", "true_anomaly_deg")
            if getattr(self, key) is not None
        }
        summary: dict[str, Any] = {
            "law": self.law.name,
            "design": self.law.design_dict(self.designs[i]),
            "status": STATUS_NAMES[self.status_code[i]],
        }
        if self.target is not None:
            misses = self.target_misses()[i]
            summary["reached"] = bool(self.reached()[i])
            summary["target"] = {
                "altitude_m": self.target.altitude_m, "speed_mps": self.target.speed_mps,
                "flight_path_angle_deg": self.target.flight_path_angle_deg,
                "velocity_frame": self.target.velocity_frame}
            summary["misses"] = {
                key: json_float(value) for key, value in zip(
                    ("altitude_m", "speed_mps", "flight_path_angle_deg"), misses, strict=True)}
            if self.aim is not None:
                summary["target"]["injection"] = (
                    "free: the misses are from the target orbit's state at the flight's "
                    "injection point")
            if self.plane_misses is not None:
                summary["misses"]["inclination_deg"] = json_float(self.plane_misses[i, 0])
                summary["misses"]["node_deg"] = json_float(self.plane_misses[i, 1])
            summary["tolerances"] = self.tolerances.model_dump()
        if self.guidance is not None:
            summary["guidance"] = self.guidance.summary(i)
        if self.loads is not None:
            summary["loads"] = self.loads.summary(i)
        if self.derived:
            summary["outputs"] = {name: json_float(values[i])
                                  for name, values in self.derived.items()}
        return {**summary, "final": final, "orbit": orbit}

    FRAME_COLUMNS = ("time_s", "altitude_m", "speed_mps", "flight_path_angle_deg",
                     "inertial_speed_mps", "inertial_flight_path_angle_deg", "heading_deg",
                     "longitude_deg", "latitude_deg", "mass_kg", "perigee_altitude_km",
                     "apogee_altitude_km", "eccentricity", "inclination_deg")

    def to_dataframe(self) -> Any:
        """One row per trajectory: its design variables, status and ``reached``, final state
        and orbit (FRAME_COLUMNS), propellant left, loads (``loads_*``) and the derived
        outputs asked for."""
        import pandas as pd  # deferred: pandas is slow to import, and only frames need it

        columns: dict[str, Any] = {name: self.designs[:, j]
                                   for j, name in enumerate(self.law.design_names)}
        columns["status"] = self.status_names()
        if self.target is not None:
            columns["reached"] = self.reached()
        columns.update({name: getattr(self, name) for name in self.FRAME_COLUMNS})
        if self.propellant_left_kg is not None:
            columns["propellant_left_kg"] = self.propellant_left_kg
        if self.loads is not None:
            columns.update({f"loads_{name}": getattr(self.loads, name)
                            for name in self.loads.NAMES})
        columns.update(self.derived or {})
        return pd.DataFrame(columns)


def simulate(
    config: Config | str | Path | None = None,
    designs: object = None,
    *,
    elements: ElementArrays | None = None,
    aero_scale: np.ndarray | None = None,
    step_s: float | None = None,
    history: bool = False,
    threads: int | None = None,
    law: str | None = None,
    tolerances: Tolerances | None = None,
    outputs: Sequence[str] | str | None = None,
) -> SimulationResult:
    """Fly each design row (the configuration's law's design variables; [t1_s, tf_s,
    theta1_deg], eq. 16, for the paper's) with the batched kernel (``numerics.method``;
    ``step_s`` flies fixed-step RK4 at that step).

    ``elements`` and ``aero_scale`` give per-trajectory vehicle properties (Monte Carlo);
    by default every trajectory flies the nominal vehicle. ``threads`` caps numba's threads.
    ``law`` names a guidance law to fly instead of the configuration's (its settings from
    the configuration where they apply). A trajectory that crashes, diverges or runs out of
    propellant before its cut-off gets a status, never an exception. ``tolerances`` (the
    mission's by default) decide which flights ``reached()`` the target. ``outputs`` names
    derived per-trajectory outputs (robust_ascent.derived: peaks, staging states) for
    ``derived``.

    ``config`` may also be what load_config takes (a packaged vehicle's name, a file's path,
    TOML text; None: the packaged default); ``designs`` None flies the law's basic design.
    """
    if not isinstance(config, Config):
        config = load_config(config)
    if law is not None:
        config = with_law(config, law)
    if designs is None:
        designs = [law_of(config).basic_design(config)]
    plan = compile_plan(config, designs, elements=elements, aero_scale=aero_scale, step_s=step_s)
    return fly(plan, config, history=history, threads=threads, tolerances=tolerances,
               outputs=outputs)


def fly(
    plan: FlightPlan, config: Config, *, history: bool = False, threads: int | None = None,
    tolerances: Tolerances | None = None, outputs: Sequence[str] | str | None = None,
) -> SimulationResult:
    """Fly a compiled plan and derive the terminal quantities (and the derived ``outputs``
    named: robust_ascent.derived)."""
    names = derived.check_outputs(outputs)
    if derived.needs_kernel(names):
        plan = with_derived(plan)
    out = run_kernel(plan, history=history, threads=threads)
    histories = (
        tuple(TrajectoryHistory(out.history[i, : out.history_count[i]].copy())
              for i in range(plan.size))
        if history else None
    )
    left = plan.propellant_left_kg(out.final_time, out.final[:, MASS])
    return terminal_result(plan.designs, out.final, out.final_time, out.status, config,
                           histories, law=plan.law, propellant_left_kg=left,
                           tolerances=tolerances,
                           guidance=(GuidanceDiagnostics.from_state(out.gstate)
                                     if plan.law.closed_loop else None),
                           loads=(LoadDiagnostics.from_outputs(out.loads, out.gstate,
                                                               plan.law.closed_loop)
                                  if plan.numerics.track_loads else None),
                           derived=(derived.as_table(names, config,
                                                     derived.columns(names, config, plan, out))
                                    if names else None))


def terminal_result(
    designs: np.ndarray,
    final: np.ndarray,
    final_time: np.ndarray,
    status: np.ndarray,
    config: Config,
    histories: tuple[TrajectoryHistory, ...] | None = None,
    law: GuidanceLaw = PAPER_PITCH_PROGRAM,
    propellant_left_kg: np.ndarray | None = None,
    tolerances: Tolerances | None = None,
    guidance: GuidanceDiagnostics | None = None,
    loads: LoadDiagnostics | None = None,
    derived: dict[str, np.ndarray] | None = None,
) -> SimulationResult:
    """Derive inertial speed, flight-path angle, heading and orbit from final states (N, 7),
    and the statuses: the kernel's, with 'off_target' for a flight that ended 'ok' beyond
    ``config.mission.tolerances`` of ``config.target`` (``classify``). The result carries the
    target and the ``tolerances`` that ``reached()`` applies (default the mission's)."""
    earth = config.earth
    lon, lat, h, v, gamma, psi, m = final.T
    r, v_rel = cartesian_state(lon, lat, h, v, gamma, psi, earth.radius_m)
    v_in = inertial_velocity(r, v_rel, earth.rotation_rate_radps)
    speed_in = np.linalg.norm(v_in, axis=-1)
    radial = np.sum(v_in * r, axis=-1) / np.linalg.norm(r, axis=-1)
    with np.errstate(invalid="ignore"):
        gamma_in = np.degrees(np.arcsin(np.clip(radial / speed_in, -1.0, 1.0)))
    mu = earth.surface_gravity_mps2 * earth.radius_m**2
    r_eci, v_eci = to_inertial(r, v_in, config.sidereal_offset_rad
                               + earth.rotation_rate_radps * np.asarray(final_time))
    orbit = orbit_elements(r_eci, v_eci, mu, earth.radius_m)
    aim, plane_misses = _orbit_target_misses(config, r_eci, orbit, mu)
    result = SimulationResult(
        designs=designs,
        status_code=np.asarray(status),
        time_s=final_time,
        altitude_m=h,
        speed_mps=v,
        flight_path_angle_deg=np.degrees(gamma),
        inertial_speed_mps=speed_in,
        inertial_flight_path_angle_deg=gamma_in,
        heading_deg=(90.0 - np.degrees(psi)) % 360.0,
        longitude_deg=(np.degrees(lon) + 180.0) % 360.0 - 180.0,
        latitude_deg=np.degrees(lat),
        mass_kg=m,
        perigee_altitude_km=orbit["perigee_altitude_km"],
        apogee_altitude_km=orbit["apogee_altitude_km"],
        eccentricity=orbit["eccentricity"],
        inclination_deg=orbit["inclination_deg"],
        histories=histories,
        law=law,
        propellant_left_kg=propellant_left_kg,
        target=config.target,
        tolerances=tolerances if tolerances is not None else config.mission.tolerances,
        guidance=guidance,
        loads=loads,
        semi_major_axis_km=orbit["semi_major_axis_km"],
        node_deg=(orbit["node_deg"] if config.mission.launch_right_ascension_deg is not None
                  else None),
        argument_of_perigee_deg=orbit["argument_of_perigee_deg"],
        true_anomaly_deg=orbit["true_anomaly_deg"],
        aim=aim,
        plane_misses=plane_misses,
        derived=derived,
    )
    return replace(result, status_code=classify(result.status_code, result.target_misses(),
                                                config.mission.tolerances, plane_misses))


def _orbit_target_misses(config: Config, r_eci: np.ndarray, orbit: dict[str, np.ndarray],
                         mu: float) -> tuple[np.ndarray | None, np.ndarray | None]:
    """For an orbit target with a plane: the plane's misses (N, 2: inclination, node, deg),
    and, where the injection point is free, the target orbit's state at each flight's
    argument of latitude (N, 3: altitude m, speed m/s, flight-path angle deg)."""
    target = config.mission.target.orbit
    normal = None if target is None else target.plane_normal()
    if target is None or normal is None:
        return None, None
    assert target.inclination_deg is not None and target.node_deg is not None
    plane = np.column_stack([orbit["inclination_deg"] - target.inclination_deg,
                             (orbit["node_deg"] - target.node_deg + 180.0) % 360.0 - 180.0])
    if not target.free_injection:
        return None, plane
    assert target.argument_of_perigee_deg is not None
    semi_latus, e = target.conic(config.earth.radius_m)
    anomaly = (argument_of_latitude_rad(r_eci, normal)
               - np.radians(target.argument_of_perigee_deg))
    radius, speed, gamma = orbit_state_at(anomaly, semi_latus, e, mu)
    return np.column_stack([radius - config.earth.radius_m, speed, np.degrees(gamma)]), plane
