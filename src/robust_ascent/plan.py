"""Compile model objects into the flat SI arrays the kernel flies ("flight plans"), and fly them.

This is the one boundary between pydantic models and the physics kernels. The guidance law
answers in one call (``GuidanceLaw.flight``); the staging events (robust_ascent.staging) and the
end of flight (robust_ascent.flight_end) are computed here, vectorised over the batch, and
turned into flight segments in which the burning engines do not change. ``run_kernel`` flies a
plan on numba's threads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numba
import numpy as np

from robust_ascent.config.models import METHODS, Config, Numerics
from robust_ascent.data.aero_tables import AeroTable, load_aero_table
from robust_ascent.data.us76 import load_us76_table
from robust_ascent.errors import ConfigError
from robust_ascent.flight_end import FLIGHT_ENDS
from robust_ascent.guidance import GuidanceLaw, LawFlight, law_of
from robust_ascent.physics import flight, peg, state
from robust_ascent.physics import guidance as kernel_guidance
from robust_ascent.physics.atmosphere import exponential_table
from robust_ascent.physics.orbit import cartesian_state, inertial_velocity, orbit_elements
from robust_ascent.physics.propulsion import mass_flow_kgps
from robust_ascent.physics.step_control import step_counts
from robust_ascent.staging import EVENT_EPS_S, element_events, last_stop_s

PARALLEL_CHUNK = 8
"""Trajectories a thread takes at a time: flights of different lengths (crashes, cut-offs,
adaptive steps) then balance over the threads; the results do not depend on it."""
RESIDUAL_FRACTION = 1e-9
"""Propellant left below this fraction of the final mass counts as none (0.16 g at 160 t:
a thousand times the rounding of a depleted flight's mass, far below any real reserve)."""


@dataclass(frozen=True)
class ElementArrays:
    """Per-trajectory properties of each element, shape (N, E) (E elements, config order).

    A Monte Carlo run scales these; the nominal vehicle repeats the config's values.
    """

    thrust_vac_n: np.ndarray
    exit_area_m2: np.ndarray
    mass_flow_kgps: np.ndarray
    dry_mass_kg: np.ndarray
    propellant_mass_kg: np.ndarray
    payload_mass_kg: np.ndarray  # shape (N,)

    @classmethod
    def nominal(cls, config: Config, n: int) -> ElementArrays:
        elements = config.vehicle.elements

        def tile(values: list[float]) -> np.ndarray:
            return np.tile(np.asarray(values, dtype=np.float64), (n, 1))

        thrust = [e.engine_count * e.thrust_vac_per_engine_n for e in elements]
        area = [e.engine_count * e.nozzle_exit_area_per_engine_m2 for e in elements]
        flow = [mass_flow_kgps(t, e.isp_vac_s) for t, e in zip(thrust, elements, strict=True)]
        return cls(
            thrust_vac_n=tile(thrust),
            exit_area_m2=tile(area),
            mass_flow_kgps=tile(flow),
            dry_mass_kg=tile([e.dry_mass_kg for e in elements]),
            propellant_mass_kg=tile([e.propellant_mass_kg for e in elements]),
            payload_mass_kg=np.full(n, config.vehicle.payload_mass_kg),
        )

    @property
    def liftoff_mass_kg(self) -> np.ndarray:
        """(N,) payload, dry and propellant masses of every element."""
        return (self.payload_mass_kg + self.dry_mass_kg.sum(axis=1)
                + self.propellant_mass_kg.sum(axis=1))


@dataclass(frozen=True)
class FlightPlan:
    """Everything ``physics.flight.fly_batch`` needs for a batch of N trajectories."""

    law: GuidanceLaw
    designs: np.ndarray  # (N, law.size), rows in the order of law.design_names
    elements: ElementArrays  # the vehicle flown (dispersed in a Monte Carlo)
    separation_s: np.ndarray  # (N, E) when each element separates (inf: never)
    burnout_s: np.ndarray  # (N, E) when each burns out attached (inf: never, or separated first)
    trajectories: flight.Trajectories
    segments: flight.Segments
    burns: flight.NominalBurns
    tables: state.Tables
    numerics: flight.Numerics

    @property
    def size(self) -> int:
        return int(self.designs.shape[0])

    @property
    def method(self) -> str:
        """The stepping method, as config.models.METHODS names it."""
        return METHODS[self.numerics.method]

    @property
    def step_s(self) -> float:
        """The RK4 step (for dopri5, the history's row spacing), s."""
        return float(self.numerics.step_s)

    def max_steps(self) -> int:
        """An upper bound on the history rows of any trajectory flown with RK4 (for history
        buffers; the adaptive method's rows are counted by a first flight)."""
        end = self.segments.end
        starts = np.concatenate([np.zeros((self.size, 1)), end[:, :-1]], axis=1)
        steps = step_counts(end - starts, self.step_s).sum(axis=1)
        cycles = 0
        if self.law.closed_loop:
            # a guidance cycle can split a step in two
            cycle = float(self.trajectories.params[0, peg.CL_CYCLE])
            cycles = int(np.ceil(end[:, -1].max() / cycle)) + 1
        return int(steps.max()) + cycles + 2 * end.shape[1] + 4

    def propellant_left_kg(self, time_s: np.ndarray, mass_kg: np.ndarray) -> np.ndarray:
        """(N,) propellant aboard at the end of flight (a cut-off's reserve): the final mass
        less the payload and the dry mass of the elements still attached at ``time_s``. A
        remainder below ``RESIDUAL_FRACTION`` of the final mass is none: a flight that burns
        to depletion keeps the rounding of its mass bookkeeping (about 1e-10 kg), not
        propellant."""
        attached = self.separation_s >= np.asarray(time_s)[:, None] - EVENT_EPS_S
        el = self.elements
        mass = np.asarray(mass_kg)
        dry = el.payload_mass_kg + np.sum(np.where(attached, el.dry_mass_kg, 0.0), axis=1)
        left = mass - dry
        return np.where(left > RESIDUAL_FRACTION * np.abs(mass), left, 0.0)


def compile_plan(
    config: Config,
    designs: object,
    elements: ElementArrays | None = None,
    aero_scale: np.ndarray | None = None,
    step_s: float | None = None,
    guidance: GuidanceLaw | None = None,
    aero_table: AeroTable | None = None,
    launch_azimuth_deg: np.ndarray | None = None,
) -> FlightPlan:
    """Flight plan for each design row (and, optionally, per-trajectory vehicle properties).

    ``step_s`` flies fixed-step RK4 at that step, whatever ``numerics.method`` says.
    ``guidance`` defaults to the configuration's law. ``aero_table`` overrides loading the
    config's table (workers of a remote cluster get the table itself, not a path that may
    not exist there). ``launch_azimuth_deg`` (N,) overrides the mission's; with a target
    inclination the azimuth of each design is solved for on the nominal vehicle
    (``target_azimuth_deg``).
    """
    law = guidance if guidance is not None else law_of(config)
    answer = law.flight(designs, config)
    x = answer.designs
    n = x.shape[0]
    el = elements if elements is not None else ElementArrays.nominal(config, n)
    segments, separation, burnout = _segments(config, answer, el)
    burns = _nominal_burns(config, law, answer)
    if launch_azimuth_deg is None:
        orbit = config.mission.target.orbit
        launch_azimuth_deg = (
            target_azimuth_deg(config, law, x, aero_table)
            if orbit is not None and orbit.inclination_deg is not None
            # the 3-D law steers into the plane; a table gives the thrust's azimuth itself
            and answer.code not in (kernel_guidance.CLOSED_LOOP_3D, kernel_guidance.TABULATED)
            else np.full(n, config.launch_azimuth_deg))
    aero = aero_table or load_aero_table(config.vehicle.aerodynamics.table)
    scale = np.ones((n, 2)) if aero_scale is None else np.ascontiguousarray(aero_scale, float)
    trajectories = flight.Trajectories(
        initial=_initial_states(config, el, launch_azimuth_deg),
        law=np.full(n, answer.code, dtype=np.int64),
        params=answer.parameters,
        aero_scale=scale,
        cutoff=answer.cutoff,
    )
    return FlightPlan(law=law, designs=x, elements=el, separation_s=separation,
                      burnout_s=burnout,
                      trajectories=trajectories, segments=segments, burns=burns,
                      tables=_tables(config, aero, law.steering_rows(config)),
                      numerics=kernel_numerics(config.numerics, step_s))


def _initial_states(config: Config, el: ElementArrays, azimuth_deg: np.ndarray) -> np.ndarray:
    """(N, 7) the state at lift-off: on the pad, vertical, at the launch heading."""
    mission = config.mission
    initial = np.zeros((el.payload_mass_kg.shape[0], state.STATE_SIZE))
    initial[:, state.LONGITUDE] = math.radians(mission.launch_longitude_deg)
    initial[:, state.LATITUDE] = math.radians(mission.launch_latitude_deg)
    initial[:, state.ALTITUDE] = mission.launch_altitude_m
    initial[:, state.FLIGHT_PATH_ANGLE] = 0.5 * math.pi
    initial[:, state.HEADING] = np.radians(90.0 - np.asarray(azimuth_deg, dtype=float))
    initial[:, state.MASS] = el.liftoff_mass_kg
    return initial


def _tables(config: Config, aero: AeroTable, steering: np.ndarray) -> state.Tables:
    """What every trajectory of the batch shares: Earth, reference area, atmosphere, aero,
    and the law's steering table (GuidanceLaw.steering_rows)."""
    earth = config.earth
    if earth.atmosphere == "exponential":
        atm, spacing = exponential_table(earth.sea_level_density_kgpm3, earth.scale_height_m,
                                         earth.surface_gravity_mps2)
    else:
        atm, spacing = load_us76_table()
    env = np.zeros(state.ENV_SIZE)
    env[state.ENV_EARTH_RADIUS_M] = config.earth.radius_m
    env[state.ENV_SURFACE_GRAVITY_MPS2] = config.earth.surface_gravity_mps2
    env[state.ENV_ROTATION_RATE_RADPS] = config.earth.rotation_rate_radps
    env[state.ENV_REFERENCE_AREA_M2] = config.vehicle.aerodynamics.reference_area_m2
    env[state.ENV_ATMOSPHERE_SPACING_M] = spacing
    limits = config.attitude
    env[state.ENV_ALPHA_MAX_RAD] = (math.inf if limits.max_alpha_deg is None
                                    else math.radians(limits.max_alpha_deg))
    env[state.ENV_ALPHA_MIN_Q_PA] = limits.alpha_limit_min_q_pa
    env[state.ENV_Q_ALPHA_MAX_PARAD] = (math.inf if limits.max_q_alpha_kpa_deg is None
                                        else 1000.0 * math.radians(limits.max_q_alpha_kpa_deg))
    cubic = config.vehicle.aerodynamics.mach_interpolation == "pchip"
    return state.Tables(env=env, atm=atm, **aero.kernel_fields(cubic),
                        steering=np.ascontiguousarray(steering, dtype=float))


def kernel_numerics(numerics: Numerics, step_s: float | None = None) -> flight.Numerics:
    """The kernel's Numerics bundle of the ``[numerics]`` settings; ``step_s`` flies
    fixed-step RK4 at that step, whatever ``numerics.method`` says."""
    method = "rk4" if step_s is not None else numerics.method
    step = float(step_s if step_s is not None else numerics.step_s)
    return flight.Numerics(
        method=METHODS.index(method), step_s=step, tolerance=numerics.tolerance,
        max_step_s=numerics.max_step_s, cycle_rk4_max_s=step,
        hold_gamma_rad=math.radians(numerics.heading_hold_above_deg), track_loads=True,
        track_derived=False)


def _segments(config: Config, answer: LawFlight, el: ElementArrays
              ) -> tuple[flight.Segments, np.ndarray, np.ndarray]:
    """The flight segments, between which the burning engines do not change (eq. 3-6), and
    each element's separation and attached burnout times (N, E)."""
    x = answer.designs
    n = x.shape[0]
    t0 = config.mission.vertical_rise_s
    ign, burn, sep = element_events(config.vehicle.elements, el.propellant_mass_kg,
                                    el.mass_flow_kgps, answer.staging_time_s)
    off = np.minimum(burn, sep)
    end = FLIGHT_ENDS[config.mission.flight_end]
    # an armed cut-off ends the flight, or the last engine stop does ('depleted'): never tf
    tf = None if answer.has_cutoff else answer.final_time_s
    t_end = end.end_time_s(tf, last_stop_s(burn, sep))
    burn_in_flight = np.where(burn < sep, burn, np.inf)  # a separated element's burnout is moot
    events = np.concatenate(
        [answer.pitch_events_s, ign, burn_in_flight, sep, t_end[:, None]], axis=1)
    seg_end = np.sort(np.minimum(np.where(np.isfinite(events), events, np.inf), t_end[:, None]),
                      axis=1)
    seg_start = np.concatenate([np.zeros((n, 1)), seg_end[:, :-1]], axis=1)
    mid = 0.5 * (seg_start + seg_end)
    burning = (ign[:, None, :] <= mid[:, :, None]) & (mid[:, :, None] < off[:, None, :])
    seg_thrust = np.einsum("nke,ne->nk", burning, el.thrust_vac_n)
    seg_area = np.einsum("nke,ne->nk", burning, el.exit_area_m2)
    seg_mdot = np.einsum("nke,ne->nk", burning, el.mass_flow_kgps)

    burned = el.mass_flow_kgps * np.clip(np.minimum(sep, burn) - ign, 0.0, None)
    dropped_mass = el.dry_mass_kg + np.clip(el.propellant_mass_kg - burned, 0.0, None)
    seg_drop = np.zeros_like(seg_end)
    for e in range(el.dry_mass_kg.shape[1]):
        # an element separating at the end of flight is still on board at injection
        separates = sep[:, e] < t_end - EVENT_EPS_S
        k = np.sum(seg_end < (sep[:, e] - EVENT_EPS_S)[:, None], axis=1)
        rows = np.flatnonzero(separates)
        seg_drop[rows, k[rows]] += dropped_mass[rows, e]
    segments = flight.Segments(
        end=np.ascontiguousarray(seg_end),
        thrust_vac=seg_thrust,
        exit_area=seg_area,
        mdot=seg_mdot,
        mass_drop=seg_drop,
        vertical=np.ascontiguousarray(mid < t0),
    )
    # burnout attached: at or before its separation (a "burnout" separation is both at once)
    return segments, sep, np.where(burn <= sep, burn, np.inf)


def _nominal_burns(config: Config, law: GuidanceLaw, answer: LawFlight) -> flight.NominalBurns:
    """What guidance knows of the vehicle: the nominal segments' end times, exhaust speeds
    and m / mdot at each segment's start (a (N, 1) stub for laws that need none)."""
    n = answer.designs.shape[0]
    if not law.closed_loop:
        zero = np.zeros((n, 1))
        return flight.NominalBurns(end=zero, exhaust_speed=zero, tau_start=zero)
    el = ElementArrays.nominal(config, n)
    seg, _, _ = _segments(config, answer, el)
    start = np.concatenate([np.zeros((n, 1)), seg.end[:, :-1]], axis=1)
    initial = el.liftoff_mass_kg
    burnt = np.cumsum(seg.mdot * (seg.end - start), axis=1)
    dropped = np.cumsum(seg.mass_drop, axis=1)
    mass_end = initial[:, None] - burnt - dropped  # after each segment's drop
    mass_start = np.concatenate([initial[:, None], mass_end[:, :-1]], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        exhaust = np.where(seg.mdot > 0.0, seg.thrust_vac / seg.mdot, 0.0)
        tau = np.where(seg.mdot > 0.0, mass_start / seg.mdot, 0.0)
    return flight.NominalBurns(end=seg.end, exhaust_speed=np.ascontiguousarray(exhaust),
                               tau_start=np.ascontiguousarray(tau))


def run_kernel(plan: FlightPlan, *, history: bool = False, threads: int | None = None
               ) -> flight.Outputs:
    """The raw kernel outputs (``physics.flight.Outputs``): final states (N, 7), final times,
    status codes, guidance states, and the history buffer with each trajectory's row count
    (a (1, 0, flight.HISTORY_WIDTH) stub without history).

    ``threads`` caps numba's threads for this call (restored afterwards).
    """
    previous = numba.get_num_threads()
    if threads is not None:
        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    chunk = numba.get_parallel_chunksize()
    numba.set_parallel_chunksize(PARALLEL_CHUNK)
    try:
        rows = plan.max_steps() if history and plan.method == "rk4" else 0
        segments = plan.segments.end.shape[1] if plan.numerics.track_derived else 0
        if history and not rows:
            # adaptive steps: a first flight counts the rows (the same steps, deterministically)
            out = flight.empty_outputs(plan.size, 0, segments)
            _fly(plan, out)
            rows = int(out.history_count.max())
        out = flight.empty_outputs(plan.size, rows if history else 0, segments)
        _fly(plan, out)
        if history and int(out.history_count.max()) > rows:  # a bound that did not hold
            raise RuntimeError(f"history rows {int(out.history_count.max())} exceed the buffer "
                               f"of {rows}: FlightPlan.max_steps is wrong")
    finally:
        numba.set_parallel_chunksize(chunk)
        numba.set_num_threads(previous)
    return out


def _fly(plan: FlightPlan, out: flight.Outputs) -> None:
    """Fly the plan into ``out`` (histories recorded where its buffer holds rows)."""
    flight.fly_batch(plan.trajectories, plan.segments, plan.burns, plan.tables, plan.numerics,
                     out)


AZIMUTH_ITERATIONS = 8
INCLINATION_TOLERANCE_DEG = 1e-4
INCLINATION_REACHED_DEG = 1e-2  # a miss above this is an unreachable target, not a tolerance


def target_azimuth_deg(config: Config, law: GuidanceLaw, designs: np.ndarray,
                       aero_table: AeroTable | None = None) -> np.ndarray:
    """(N,) launch azimuths that put each design's nominal flight on the target inclination.

    The model has no out-of-plane steering (eq. 1 with mu = 0), so the launch azimuth alone
    sets the plane. Starting from the analytic azimuth (``Config.launch_azimuth_deg``), the
    secant method on the nominal flight's final inclination, to 1e-4 deg or 8 flights; a
    Monte Carlo sample flies its nominal design's azimuth, as a launch would.
    """
    orbit = config.mission.target.orbit
    assert orbit is not None and orbit.inclination_deg is not None
    goal = orbit.inclination_deg
    unique, inverse = np.unique(designs, axis=0, return_inverse=True)
    earth = config.earth

    def inclination(azimuth: np.ndarray) -> np.ndarray:
        plan = compile_plan(config, unique, guidance=law, aero_table=aero_table,
                            launch_azimuth_deg=azimuth)
        out = run_kernel(plan)
        lon, lat, h, v, gamma, psi, _ = out.final.T
        r, v_rel = cartesian_state(lon, lat, h, v, gamma, psi, earth.radius_m)
        v_in = inertial_velocity(r, v_rel, earth.rotation_rate_radps)
        return orbit_elements(r, v_in, config.mu_m3ps2, earth.radius_m)["inclination_deg"]

    a0 = np.full(len(unique), config.launch_azimuth_deg)
    e0 = inclination(a0) - goal
    # a prograde inclination falls about a degree per degree of azimuth towards east
    a1 = a0 + np.clip(e0, -5.0, 5.0)
    e1 = inclination(a1) - goal
    for _ in range(AZIMUTH_ITERATIONS):
        done = ~np.isfinite(e1) | (np.abs(e1) < INCLINATION_TOLERANCE_DEG)
        if np.all(done):
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = (e1 - e0) / (a1 - a0)
        step = np.where(np.isfinite(slope) & (np.abs(slope) > 1e-3), -e1 / slope, e1)
        a0, e0 = a1, e1
        a1 = np.where(done, a1, a1 + np.clip(step, -5.0, 5.0))
        e1 = inclination(a1) - goal
    missed = np.flatnonzero(np.abs(e1) > INCLINATION_REACHED_DEG)
    if missed.size:
        k = missed[0]
        raise ConfigError(
            f"target.orbit.inclination_deg = {goal:g}: the nominal flight of design "
            f"{law.design_dict(unique[k])} reaches {goal + e1[k]:.4f} deg at best (launch "
            f"azimuth {a1[k]:.3f} deg); choose a reachable inclination, or leave it out and "
            "set launch_azimuth_deg")
    return a1[inverse.ravel()]


def with_step(plan: FlightPlan, step_s: float) -> FlightPlan:
    """The same plan flown with fixed-step RK4 at ``step_s``."""
    numerics = plan.numerics._replace(method=flight.RK4, step_s=float(step_s),
                                      cycle_rk4_max_s=float(step_s))
    return replace(plan, numerics=numerics)


def with_derived(plan: FlightPlan) -> FlightPlan:
    """``plan`` flown measuring the derived outputs (``physics.flight.Numerics.track_derived``:
    the largest axial acceleration, the hold's release, each segment's end state)."""
    return replace(plan, numerics=plan.numerics._replace(track_derived=True))


def without_loads(plan: FlightPlan) -> FlightPlan:
    """``plan`` flown without measuring its loads (``physics.flight.Numerics.track_loads``):
    for flights whose loads nobody reads, such as an optimiser's without load limits."""
    return replace(plan, numerics=plan.numerics._replace(track_loads=False))


def with_method(plan: FlightPlan, method: str, tolerance: float | None = None) -> FlightPlan:
    """The same plan flown with ``method`` (config.models.METHODS), optionally at another
    dopri5 tolerance."""
    numerics = plan.numerics._replace(method=METHODS.index(method))
    if tolerance is not None:
        numerics = numerics._replace(tolerance=float(tolerance))
    return replace(plan, numerics=numerics)
