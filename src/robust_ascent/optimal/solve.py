"""The optimal ascent of a configured vehicle: guess, solve, refine the mesh, read the answer.

``solve_optimal`` flies the configuration's guidance law once in the kernel for the initial
guess, transcribes the phases (optimal.phases) by Radau collocation (optimal.transcription),
solves with IPOPT, and refines the mesh where it is least exact (optimal.mesh) until the final
mass moves by less than ``OptimalSettings.mass_tolerance_kg``. A state target is solved in
elastic form: the final speed may fall short of the target's by a slack that costs far more
than it could buy, so the slack is zero wherever the target can be reached, and where it
cannot the answer is the largest speed the vehicle reaches at the target's altitude and
flight-path angle (``reachable``).
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.errors import ConfigError
from robust_ascent.guidance import law_of
from robust_ascent.optimal.mesh import refine
from robust_ascent.optimal.model import SymbolicModel, inertial_from_earth_fixed
from robust_ascent.optimal.phases import PhasePlan, phase_plan
from robust_ascent.optimal.targets import slack_bound, target_of
from robust_ascent.optimal.transcription import (
    Collocation,
    PathLimits,
    Transcription,
    point_fractions,
)
from robust_ascent.optimal.watch import SettledWatch
from robust_ascent.physics.orbit import local_frame
from robust_ascent.plan import ElementArrays, compile_plan
from robust_ascent.simulate import fly

LOAD_LIMIT_SMOOTHING = 3e-6
"""On an arc where q rides its limit the axis at neighbouring points is not pinned down and
IPOPT cycles without it, so a load limit turns it on. Its cost, measured with it forced on
where it is not needed: 2.5 kg of the paper vehicle's 158.8 t (alpha limit only), 0.3 kg of
the Delta III's 7.5 t. The answer is that much low: the mass of a flyable control, a lower
bound of the true optimum."""
ACCEPTABLE_TOLERANCE = 1e-5
"""IPOPT's 'acceptable' level (scaled units), reached for ten iterations in a row, counts as
converged: the tables are piecewise linear in altitude and alpha (the kernel's interpolants),
and where the collocation points cross their nodes the gradient jumps, so the dual
infeasibility can stall near 1e-6 with the objective settled to 1e-8."""
SLACK_TOLERANCE = 2e-7
"""A target slack above this (1.6e-3 m/s of speed, 1.3 m of apogee) means out of reach."""


@dataclass(frozen=True)
class OptimalSettings:
    """How the optimal control is solved.

    ``intervals``: mesh intervals of the first mesh, shared among the phases by their
    durations (at least ``min_intervals`` each); ``degree``: the collocation polynomials'.
    The mesh is refined (optimal.mesh) until the final mass moves by less than
    ``mass_tolerance_kg``, at most ``max_refinements`` times. ``limits``: the path
    constraints. ``max_iterations`` and ``time_limit_s`` bound each IPOPT solve;
    ``tolerance`` is IPOPT's."""

    intervals: int = 40
    min_intervals: int = 2
    degree: int = 3
    mass_tolerance_kg: float = 1.0
    max_refinements: int = 4
    limits: PathLimits = field(default_factory=PathLimits)
    max_iterations: int = 500
    time_limit_s: float = 120.0
    tolerance: float = 1e-8
    smoothing: float | None = None
    """The price on the squared turn rate of the axis (optimal.transcription); None: 0, or
    ``LOAD_LIMIT_SMOOTHING`` where a q or q |alpha| limit is set."""
    vertical_rise: bool = True
    print_level: int = 0
    """IPOPT's own output (0: none, 5: a line per iteration)."""

    @classmethod
    def of(cls, config: Config) -> OptimalSettings:
        """The settings of a configuration's ``[optimal]`` table."""
        o = config.optimal
        degree = math.pi / 180.0
        return cls(intervals=o.intervals, mass_tolerance_kg=o.mass_tolerance_kg,
                   max_refinements=o.max_refinements, time_limit_s=o.time_limit_s,
                   vertical_rise=o.vertical_rise,
                   limits=PathLimits(
                       alpha_max_rad=None if o.max_alpha_deg is None
                       else o.max_alpha_deg * degree,
                       q_max_pa=None if o.max_dynamic_pressure_kpa is None
                       else o.max_dynamic_pressure_kpa * 1e3,
                       q_alpha_max_parad=None if o.max_q_alpha_kpa_deg is None
                       else o.max_q_alpha_kpa_deg * 1e3 * degree,
                       axial_max_g=o.max_axial_g))


@dataclass
class MeshSolve:
    """One mesh's solve: intervals per phase, the final mass, IPOPT's status and effort."""

    intervals: list[int]
    final_mass_kg: float
    status: str
    success: bool
    iterations: int
    solve_s: float
    build_s: float


@dataclass
class OptimalResult:
    """The optimum: its final mass, times, the solution on the finest mesh, every mesh's solve.

    ``trajectory`` holds arrays over the collocation points of all phases, in time order:
    time_s, position_m (n, 3) and velocity_mps (n, 3) inertial, mass_kg, thrust_axis (n, 3)
    (the unit thrust direction, inertial), phase (index)."""

    status: str  # "optimal", "unreachable", "failed" or "interrupted"
    message: str
    final_mass_kg: float
    final_time_s: float
    staging_time_s: float | None
    reachable_speed_mps: float | None
    reachable_apogee_altitude_m: float | None
    trajectory: dict[str, np.ndarray]
    meshes: list[MeshSolve]
    phase_plan: PhasePlan
    model: SymbolicModel
    launch_angle_rad: float
    payload_kg: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "optimal"


@contextmanager
def _sigint_seen() -> Iterator[list[bool]]:
    """A list that holds True once Ctrl-C came during the block (which still raises
    KeyboardInterrupt where it lands, as Python's own handler does). Main thread only."""
    seen: list[bool] = []
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return

    def handler(signum: int, frame: Any) -> None:
        seen.append(True)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield seen
    finally:
        signal.signal(signal.SIGINT, previous)


def _smoothing(settings: OptimalSettings) -> float:
    if settings.smoothing is not None:
        return settings.smoothing
    limits = settings.limits
    loaded = limits.q_max_pa is not None or limits.q_alpha_max_parad is not None
    return LOAD_LIMIT_SMOOTHING if loaded else 0.0


def launch_angle_rad(config: Config) -> float:
    """The angle from the Earth-fixed to the inertial frame at lift-off, about z: the site's
    right ascension less its longitude (0 without a right ascension: the frames agree)."""
    mission = config.mission
    if mission.launch_right_ascension_deg is None:
        return 0.0
    return math.radians(mission.launch_right_ascension_deg - mission.launch_longitude_deg)


def _guess_flight(config: Config) -> tuple[dict[str, np.ndarray], float]:
    """The kernel flight of the configured law and design, as inertial states and axes, and
    its staging time t1 (NaN: the law has none)."""
    law = law_of(config)
    design = law.basic_design(config)[None, :]
    plan = compile_plan(config, design)
    result = fly(plan, config, history=True)
    assert result.histories is not None
    history = result.histories[0]
    table = history.as_table()
    omega = config.earth.rotation_rate_radps
    angle = launch_angle_rad(config)
    t = table["time_s"]
    lon = np.radians(table["longitude_deg"])
    lat = np.radians(table["latitude_deg"])
    east, north, up = local_frame(lon, lat)
    radius = config.earth.radius_m + table["altitude_m"]
    gamma = np.radians(table["flight_path_angle_deg"])
    psi = np.radians(90.0 - table["heading_deg"])
    along = np.cos(psi)[:, None] * east + np.sin(psi)[:, None] * north
    v_rel = table["speed_mps"][:, None] * (np.cos(gamma)[:, None] * along
                                           + np.sin(gamma)[:, None] * up)
    theta = np.radians(table["pitch_deg"])
    chi = psi + np.radians(table["yaw_deg"])
    axis_h = np.cos(chi)[:, None] * east + np.sin(chi)[:, None] * north
    axis = np.cos(theta)[:, None] * axis_h + np.sin(theta)[:, None] * up
    turn = angle + omega * t
    position, velocity = inertial_from_earth_fixed(radius[:, None] * up, v_rel, turn, omega)
    thrust_axis, _ = inertial_from_earth_fixed(axis, np.zeros_like(axis), turn, 0.0)
    # the law's staging time (a tabulated law's from its table); nan where nothing stages
    t1 = float(law.flight(plan.designs, config).staging_time_s[0])
    if not math.isfinite(t1):
        t1 = float("nan")
    return ({"time_s": t, "position_m": position, "velocity_mps": velocity,
             "mass_kg": table["mass_kg"], "thrust_axis": thrust_axis}, t1)


def initial_state(config: Config) -> np.ndarray:
    """(r, v, m) at lift-off, inertial: on the pad, at rest on the rotating Earth."""
    mission = config.mission
    lat = math.radians(mission.launch_latitude_deg)
    lon = math.radians(mission.launch_longitude_deg)
    radius = config.earth.radius_m + mission.launch_altitude_m
    position = radius * np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon),
                                  math.sin(lat)])
    r, v = inertial_from_earth_fixed(position, np.zeros(3), launch_angle_rad(config),
                                     config.earth.rotation_rate_radps)
    mass = float(ElementArrays.nominal(config, 1).liftoff_mass_kg[0])
    return np.concatenate([r, v, [mass]])


def _share(total: int, durations: np.ndarray, floor: int) -> list[int]:
    """Intervals per phase in proportion to the phases' durations, at least ``floor``."""
    raw = total * durations / durations.sum()
    return [max(floor, round(x)) for x in raw]


def _point_times(boundaries: np.ndarray, mesh: list[np.ndarray], tau: np.ndarray
                 ) -> list[np.ndarray]:
    """Times of each phase's state points (interval starts and Radau points, then its end)."""
    return [boundaries[k] + (boundaries[k + 1] - boundaries[k]) * point_fractions(widths, tau)
            for k, widths in enumerate(mesh)]


def _interpolate(source_t: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, source_t, values[:, k]) for k in range(values.shape[1])],
                    axis=1)


def _initial_values(col: Collocation, tr: Transcription, guess: dict[str, np.ndarray],
                    t1_s: float, tf_s: float) -> np.ndarray:
    """The NLP's starting point from a flight (kernel or previous mesh), by time."""
    s = col.scales
    plan = col.plan
    boundaries = plan.boundaries(t1_s, tf_s)
    times = _point_times(boundaries, col.mesh, col.tau)
    parts: list[np.ndarray] = []
    if plan.t1_bounds_s is not None:
        low, high = plan.t1_bounds_s
        parts.append(np.array([min(max(t1_s, low), high) / s.time_s]))
    parts.append(np.array([tf_s / s.time_s]))
    if col.slack_bound is not None:
        parts.append(np.array([0.0]))
    source_t = guess["time_s"]
    state = np.concatenate([guess["position_m"], guess["velocity_mps"],
                            guess["mass_kg"][:, None]], axis=1)
    for k, t in enumerate(times):
        # keep inside the phase, so a drop at a boundary is read on the right side of it
        span = boundaries[k + 1] - boundaries[k]
        inner = np.clip(t, boundaries[k] + 1e-6 * span, boundaries[k + 1] - 1e-6 * span)
        x = _interpolate(source_t, state, inner) / s.state
        x[:, 6] = np.clip(x[:, 6], plan.final_dry_mass_kg / s.mass_kg, 1.0)
        u = _interpolate(source_t, guess["thrust_axis"], inner[1:])
        u /= np.maximum(np.linalg.norm(u, axis=1), 1e-12)[:, None]
        parts.append(x.T.ravel(order="F"))
        parts.append(u.T.ravel(order="F"))
    return np.concatenate(parts)


def _read(col: Collocation, tr: Transcription, solution: np.ndarray
          ) -> tuple[dict[str, np.ndarray], float | None, float, float]:
    """The solution as a flight (``OptimalResult.trajectory``), t1, tf, the target's slack
    (dimensionless: optimal.targets)."""
    s = col.scales
    layout = tr.layout
    f = ca.Function("read", [tr.nlp["x"]],
                    [ca.vertcat(*([layout["t1"]] if layout["t1"] is not None else []),
                                layout["tf"],
                                *([layout["slack"]] if layout["slack"] is not None else []))]
                    + [p["x"] for p in layout["phases"]] + [p["u"] for p in layout["phases"]])
    out = f(solution)
    head = np.asarray(out[0]).ravel()
    t1 = float(head[0] * s.time_s) if layout["t1"] is not None else None
    tf = float(head[1 if t1 is not None else 0] * s.time_s)
    slack = float(head[-1]) if layout["slack"] is not None else 0.0
    n_phase = len(layout["phases"])
    xs = [np.asarray(out[1 + k]) for k in range(n_phase)]
    us = [np.asarray(out[1 + n_phase + k]) for k in range(n_phase)]
    boundaries = col.plan.boundaries(t1 if t1 is not None else col.plan.t1_guess_s, tf)
    times = _point_times(boundaries, col.mesh, col.tau)
    cols: dict[str, list[np.ndarray]] = {k: [] for k in
                                         ("time_s", "state", "thrust_axis", "phase")}
    for k in range(n_phase):
        x = xs[k].T * s.state
        u = us[k].T
        vertical = col.plan.phases[k].vertical
        if vertical:
            u = x[1:, 0:3] / np.linalg.norm(x[1:, 0:3], axis=1)[:, None]
        # a phase's first point is the last one's of the phase before, and takes its axis
        # (the axis at lift-off: the first Radau point's)
        u = np.vstack([cols["thrust_axis"][-1][-1:] if cols["thrust_axis"] else u[:1], u])
        cols["time_s"].append(times[k])
        cols["state"].append(x)
        cols["thrust_axis"].append(u)
        cols["phase"].append(np.full(times[k].size, k))
    state = np.vstack(cols["state"])
    trajectory = {"time_s": np.concatenate(cols["time_s"]), "position_m": state[:, 0:3],
                  "velocity_mps": state[:, 3:6], "mass_kg": state[:, 6],
                  "thrust_axis": np.vstack(cols["thrust_axis"]),
                  "phase": np.concatenate(cols["phase"])}
    return trajectory, t1, tf, slack


def solve_optimal(config: Config, settings: OptimalSettings | None = None,
                  progress: Callable[[str], None] | None = None) -> OptimalResult:
    """The optimal ascent of the configured vehicle to its target (module docstring)."""
    settings = settings or OptimalSettings.of(config)
    say = progress or (lambda _message: None)
    law = law_of(config)
    guess, t1_guess = _guess_flight(config)
    if not math.isfinite(t1_guess):
        t1_guess = 0.5 * config.mission.vertical_rise_s
    t1_bounds = (law.variables[law.design_names.index("t1_s")].lower,
                 law.variables[law.design_names.index("t1_s")].upper) \
        if "t1_s" in law.design_names else (0.0, math.inf)
    plan = phase_plan(config, t1_guess, t1_bounds, settings.vertical_rise)
    t1_guess = plan.t1_guess_s
    aero = compile_plan(config, law.basic_design(config)[None, :]).tables
    model = SymbolicModel(aero)
    target = target_of(config)
    bound = slack_bound(config)
    tf_guess = float(min(guess["time_s"][-1], plan.max_final_time_s))
    last_start = plan.boundaries(t1_guess, tf_guess)[-2]
    if tf_guess <= last_start:
        tf_guess = 0.5 * (last_start + plan.max_final_time_s)
    x0_state = initial_state(config)
    durations = np.diff(plan.boundaries(t1_guess, tf_guess))
    mesh = [np.full(n, 1.0 / n) for n in _share(settings.intervals, durations,
                                                   settings.min_intervals)]
    meshes: list[MeshSolve] = []
    source = guess
    t1, tf = t1_guess, tf_guess
    best: tuple[Any, ...] | None = None
    status, message = "failed", ""
    for refinement in range(settings.max_refinements + 1):
        started = time.perf_counter()
        col = Collocation(model, plan, x0_state, target, settings.limits, mesh,
                          settings.degree, slack_bound=bound, smoothing=_smoothing(settings))
        tr = col.build()
        watch = SettledWatch(tr.lower_x.size, tr.lower_g.size,
                             (tr.lower_x, tr.upper_x, tr.lower_g, tr.upper_g))
        solver = ca.nlpsol("optimal", "ipopt", tr.nlp, {
            "print_time": False, "iteration_callback": watch,
            "ipopt": {"print_level": settings.print_level, "max_iter": settings.max_iterations,
                      "max_cpu_time": settings.time_limit_s, "tol": settings.tolerance,
                      "acceptable_tol": ACCEPTABLE_TOLERANCE, "acceptable_iter": 10,
                      "sb": "yes", "mu_strategy": "adaptive"}})
        x_init = _initial_values(col, tr, source, t1, tf)
        built = time.perf_counter()
        with _sigint_seen() as interrupted:
            answer = solver(x0=x_init, lbx=tr.lower_x, ubx=tr.upper_x, lbg=tr.lower_g,
                            ubg=tr.upper_g)
        if interrupted:
            # CasADi takes the KeyboardInterrupt and returns: keep the meshes before this one
            if best is None:
                raise KeyboardInterrupt
            status = "interrupted"
            message = f"interrupted on mesh {refinement + 1}; the answer is mesh {refinement}'s"
            break
        stats = solver.stats()
        solved = time.perf_counter()
        solution = np.asarray(answer["x"]).ravel()
        return_status = str(stats.get("return_status"))
        if watch.settled and watch.best is not None:
            solution = watch.best[1]
            return_status = "Settled"
        trajectory, t1_new, tf_new, slack = _read(col, tr, solution)
        mass = float(trajectory["mass_kg"][-1])
        success = bool(stats.get("success", False)) or return_status in (
            "Solved_To_Acceptable_Level", "Settled")
        intervals = [int(m.size) for m in mesh]
        meshes.append(MeshSolve(intervals, mass, return_status,
                                success, int(stats.get("iter_count", 0)), solved - built,
                                built - started))
        say(f"mesh {refinement + 1}: {sum(intervals)} intervals, final mass {mass:.2f} kg, "
            f"{return_status} after {stats.get('iter_count')} iterations "
            f"({solved - started:.1f} s)")
        if not success:
            message = (f"IPOPT stopped with '{return_status}' on mesh "
                       f"{refinement + 1}")
            if best is not None:
                message += (f"; the answer is mesh {refinement}'s (raise "
                            "optimal.time_limit_s, or lower optimal.max_refinements)")
            break
        previous = best
        best = (trajectory, t1_new, tf_new, slack, mass)
        source = dict(trajectory)
        t1 = t1_new if t1_new is not None else t1
        tf = tf_new
        if previous is not None and abs(mass - previous[4]) < settings.mass_tolerance_kg:
            status = "optimal"
            break
        mesh = refine(col, tr, solution)
    else:
        moved = abs(meshes[-1].final_mass_kg - meshes[-2].final_mass_kg)
        message = (f"the final mass still moved by {moved:.2f} kg on the last of "
                   f"{settings.max_refinements} mesh refinements (more than "
                   f"mass_tolerance_kg = {settings.mass_tolerance_kg:g}): raise "
                   "optimal.max_refinements or optimal.mass_tolerance_kg")
    if best is None:
        raise OptimalError(message + "; try more intervals, a closer initial guess "
                             "(guidance.design), or looser path limits")
    trajectory, t1_best, tf_best, slack, mass = best
    reachable = reachable_apogee = None
    orbit = config.mission.target.orbit
    if status == "optimal" and slack > SLACK_TOLERANCE:
        status = "unreachable"
        if orbit is None:
            reachable = config.mission.target.speed_mps - slack * model.circular_speed_mps
            message = (f"the target speed is out of reach: at most {reachable:.1f} m/s at the "
                       f"target's altitude and flight-path angle")
        else:
            r_apogee = orbit.radii_m(model.earth_radius_m)[1] - slack * model.earth_radius_m
            reachable_apogee = r_apogee - model.earth_radius_m
            message = (f"the target orbit is out of reach: at most an apogee of "
                       f"{reachable_apogee / 1e3:,.1f} km with its perigee, plane and line of "
                       "apsides")
    elif status == "optimal":
        message = "converged"
    return OptimalResult(status=status, message=message, final_mass_kg=mass,
                         final_time_s=tf_best, staging_time_s=t1_best,
                         reachable_speed_mps=reachable,
                         reachable_apogee_altitude_m=reachable_apogee,
                         trajectory=trajectory, meshes=meshes,
                         phase_plan=plan, model=model, launch_angle_rad=launch_angle_rad(config),
                         payload_kg=mass - plan.final_dry_mass_kg
                         + config.vehicle.payload_mass_kg)


class OptimalError(ConfigError):
    """The optimal control did not converge: what failed and what to try."""
