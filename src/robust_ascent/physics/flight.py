"""The flight of eq. (1): one driver that walks segments, guidance cycles and events, and a
stepper chosen by ``Numerics.method`` (fixed-step RK4 or adaptive Dormand-Prince 5(4)).

Each trajectory's flight is split beforehand (robust_ascent.plan) into segments between
events: end of the vertical rise t0, t1, tf, ignitions, burnouts, separations and the end of
flight. Within a segment the burning engines are fixed, so the right-hand side is smooth; its
constants are bundled once per segment (``segment_rhs``). Steps end exactly on every segment
end and, for a closed-loop law, on every guidance cycle, where the guidance re-solves
(physics.peg). At a segment's end the separated elements' mass is dropped. State events (the
heading-hold release, and a cut-off at a target speed or energy: physics.events) are located
inside the step by one root finder; a cut-off ends the flight with the propellant left
aboard, and a flight whose cut-off is armed but never met ends at the last burnout with
status 'depleted'.

The steppers, as scipy's ``solve_ivp`` splits its solvers from the driver:
- RK4 (physics.rk4): each span between boundaries in equal steps no longer than ``step_s``
  (physics.step_control.step_count);
- Dormand-Prince (physics.dopri5): the step follows the error estimate under per-trajectory
  step control (physics.step_control, at most ``max_step_s``), shortened to land on the next
  boundary; the last stage of an accepted step is the next step's first (FSAL) unless the
  right-hand side changed in between (a new segment, a guidance cycle, the hold release). A
  step that a guidance cycle, not the tolerance, ends and that is no longer than
  ``cycle_rk4_max_s`` is one RK4 step; the history gets rows between steps from the dense
  output.

The driver is one function, compiled once for each stepper (its ``adaptive`` argument is a
literal), so that the RK4 flight carries none of Dormand-Prince's state and the other way
round. Inputs and outputs travel in the namedtuple bundles below (module level, so that
numba's on-disk cache keeps working); ``fly_batch`` fills ``Outputs``. Bundles that cross into
a kernel hold scalars, or arrays only where they are taken out once (physics.eom.Rhs says
why).
"""

import math
from collections import namedtuple
from enum import IntEnum

import numpy as np
from numba import literally, prange

from robust_ascent.physics import peg
from robust_ascent.physics.dopri5 import EVALUATIONS_PER_STEP as DOPRI5_EVALUATIONS
from robust_ascent.physics.dopri5 import dense_state, dopri5_step
from robust_ascent.physics.eom import (
    Rhs,
    axial_acceleration_mps2,
    derivatives,
    sampled_attitude,
    sensed_acceleration_mps2,
)
from robust_ascent.physics.events import Crossing, Event, Step, condition, locate
from robust_ascent.physics.guidance import (
    PARAMETER_SIZE,
    first_cycle_s,
    guidance_cycle,
    guided_cutoff_agrees,
    law_state,
    runs_guidance_cycle,
)
from robust_ascent.physics.jit import inline_kernel, kernel, parallel_kernel
from robust_ascent.physics.rk4 import EVALUATIONS_PER_STEP as RK4_EVALUATIONS
from robust_ascent.physics.rk4 import rk4_step
from robust_ascent.physics.state import (
    ALTITUDE,
    ENV_ALPHA_MAX_RAD,
    ENV_ALPHA_MIN_Q_PA,
    ENV_Q_ALPHA_MAX_PARAD,
    FLIGHT_PATH_ANGLE,
    MASS,
    SPEED,
    STATE_SIZE,
    Tables,
    planet_of,
)
from robust_ascent.physics.step_control import (
    INITIAL_STEP_S,
    MIN_STEP_S,
    accepted_factor,
    before,
    fit_step,
    rejected_factor,
    step_count,
)


class Status(IntEnum):
    """How a flight ended (``Outputs.status``); STATUS_MESSAGES says it in words."""

    OK = 0
    CRASHED = 1
    STALLED = 2
    DIVERGED = 3
    DEPLETED = 4
    UNCONVERGED = 5
    OFF_TARGET = 6


STATUS_NAMES = tuple(status.name.lower() for status in Status)
STATUS_MESSAGES = {
    Status.OK: "flew to its end of flight (its cut-off, or tf) on target within "
               "mission.tolerances",
    Status.CRASHED: "altitude fell below zero",
    Status.STALLED: "speed fell below MIN_SPEED_MPS after the vertical rise (eq. 1 divides "
                    "by V)",
    Status.DIVERGED: "a state became non-finite, or the mass not positive",
    Status.DEPLETED: "the propellant ran out before the armed cut-off condition was met",
    Status.UNCONVERGED: "cut off at the target speed while guidance had not converged on the "
                        "target (its predicted cut-off more than guidance.cutoff_agreement_s "
                        "away)",
    Status.OFF_TARGET: "flew to its end of flight, but missed the target by more than "
                       "mission.tolerances",
}
"""OFF_TARGET is given outside the kernel (robust_ascent.simulate), where the target and its
tolerances are known; the kernel ends such a flight OK."""
MIN_SPEED_MPS = 1.0

# The methods of Numerics.method, and their names (config.models takes its list from them)
RK4 = 0
DOPRI5 = 1
METHOD_NAMES = ("rk4", "dopri5")
"""The names of the methods, in the order of their codes."""

HISTORY_COLUMNS = ("time_s", "longitude_rad", "latitude_rad", "altitude_m", "speed_mps",
                   "flight_path_angle_rad", "heading_rad", "mass_kg", "pitch_rad",
                   "dynamic_pressure_pa", "angle_of_attack_rad", "yaw_rad")
PITCH_COLUMN = 8
Q_COLUMN = 9
ALPHA_COLUMN = 10  # the total angle of attack flown (signed in the plane of the velocity)
YAW_COLUMN = 11  # the thrust's azimuth less the velocity's heading (0 for in-plane laws)
HISTORY_WIDTH = len(HISTORY_COLUMNS)

# Columns of Outputs.loads: the largest values over the flight's step ends (and, near the
# peaks, its history rows: LOAD_DENSE_*)
LOAD_MAX_Q = 0  # dynamic pressure, Pa
LOAD_MAX_Q_TIME = 1  # its time, s
LOAD_MAX_ALPHA = 2  # |angle of attack| flown, rad (the vertical rise's is 0)
LOAD_MAX_Q_ALPHA = 3  # q |alpha|, Pa rad
LOAD_MAX_RATE = 4  # |d(pitch)/dt| over a step, rad/s (a step of the command itself aside)
LOADS_SIZE = 5

# Columns of Outputs.derived: measured only with Numerics.track_derived (NaN otherwise)
DERIVED_MAX_AXIAL = 0  # the largest acceleration along the thrust axis, m/s^2
DERIVED_MAX_AXIAL_TIME = 1  # its time, s
DERIVED_HOLD_RELEASE_TIME = 2  # when the heading hold was released, s (NaN: never)
DERIVED_HOLD_RELEASE_MASS = 3  # the mass then, kg
DERIVED_SIZE = 4
SEGMENT_STATE_WIDTH = 1 + STATE_SIZE
"""Outputs.segment_states[i, k]: the time and state at the end of segment k, before the
mass it drops (NaN where the flight ended before it)."""

# Columns of Trajectories.cutoff
CUTOFF_KIND = 0  # an Event
CUTOFF_VALUE = 1
CUTOFF_ARMED_AT = 2  # time from which the condition is watched, s
CUTOFF_SIZE = 3

Trajectories = namedtuple("Trajectories",
                          ["initial", "law", "params", "aero_scale", "cutoff"])
"""Per trajectory i: ``initial[i]`` (7,) the state at lift-off; ``law[i]`` and ``params[i]``
(PARAMETER_SIZE wide) its guidance law; ``aero_scale[i]`` = (C_D factor, C_L factor);
``cutoff[i]`` (CUTOFF_*)."""

Segments = namedtuple("Segments",
                      ["end", "thrust_vac", "exit_area", "mdot", "mass_drop", "vertical"])
"""(N, K) per segment: end time, burning engines' summed vacuum thrust, exit area and mass
flow, the mass dropped at its end, and whether it is part of the vertical rise."""

NominalBurns = namedtuple("NominalBurns", ["end", "exhaust_speed", "tau_start"])
"""(N, K) the nominal vehicle's segments as guidance knows them: end time, exhaust velocity
T_vac / mdot (0 without thrust) and m / mdot at the segment's start, s."""

Numerics = namedtuple("Numerics", ["method", "step_s", "tolerance", "max_step_s",
                                   "cycle_rk4_max_s", "hold_gamma_rad", "track_loads",
                                   "track_derived"])
"""How eq. (1) is stepped: ``method`` (RK4 or DOPRI5); ``step_s`` the RK4 step, s (for DOPRI5
the history's row spacing); ``tolerance`` the adaptive method's relative error per step and
``max_step_s`` its longest step, s; ``cycle_rk4_max_s`` the longest step between guidance
cycles that DOPRI5 flies as one RK4 step (0: never); ``hold_gamma_rad`` the heading hold's
angle (physics.eom); ``track_loads`` whether ``Outputs.loads`` is measured (an attitude
evaluation a step, some 7 % of an open-loop flight's time; zeros when not);
``track_derived`` whether ``Outputs.derived`` and ``Outputs.segment_states`` are measured
(an aerodynamic evaluation a step for the axial acceleration)."""

Outputs = namedtuple("Outputs",
                     ["final", "final_time", "status", "gstate", "history", "history_count",
                      "evaluations", "steps", "loads", "derived", "segment_states"])
"""``final`` (N, 7), ``final_time`` (N,), ``status`` (N,) Status, ``gstate`` (N, GS_SIZE)
the guidance state at the end, ``loads`` (N, LOADS_SIZE) the largest loads and attitude
rate, ``history`` (N, rows, HISTORY_WIDTH) of HISTORY_COLUMNS with
``history_count`` (N,) rows each (counted whether recorded or not); ``evaluations`` (N,)
right-hand-side evaluations (physics.eom.derivatives) and ``steps`` (N,) steps taken,
rejected ones included; ``derived`` (N, DERIVED_SIZE) and ``segment_states`` (N, K,
SEGMENT_STATE_WIDTH), NaN unless Numerics.track_derived ((1, DERIVED_SIZE) and (1, 0,
SEGMENT_STATE_WIDTH) stubs when ``segments`` is 0)."""


def empty_outputs(n: int, history_rows: int, segments: int = 0) -> Outputs:
    """Output arrays for n trajectories (a (1, 0, HISTORY_WIDTH) history stub when
    history_rows is 0: the rows are counted, not recorded); ``segments`` > 0 gives room for
    the derived outputs of K = ``segments`` segments (Numerics.track_derived)."""
    return Outputs(
        final=np.empty((n, STATE_SIZE)),
        final_time=np.empty(n),
        status=np.empty(n, dtype=np.int64),
        gstate=np.zeros((n, peg.GS_SIZE)),
        history=np.empty((n, history_rows, HISTORY_WIDTH) if history_rows
                         else (1, 0, HISTORY_WIDTH)),
        history_count=np.zeros(n, dtype=np.int64),
        evaluations=np.zeros(n, dtype=np.int64),
        steps=np.zeros(n, dtype=np.int64),
        loads=np.zeros((n, LOADS_SIZE)),
        derived=np.full((n if segments else 1, DERIVED_SIZE), np.nan),
        segment_states=np.full((n, segments, SEGMENT_STATE_WIDTH) if segments
                               else (1, 0, SEGMENT_STATE_WIDTH), np.nan),
    )


@inline_kernel
def check_state(s, vertical):
    """Status.OK, or why the flight stops at state ``s``."""
    for j in range(STATE_SIZE):
        if not math.isfinite(s[j]):
            return Status.DIVERGED
    if s[MASS] <= 0.0:
        return Status.DIVERGED
    if s[ALTITUDE] < 0.0:
        return Status.CRASHED
    if not vertical and s[SPEED] < MIN_SPEED_MPS:
        return Status.STALLED
    return Status.OK


@inline_kernel
def _put_attitude(history, i, n, sample):
    """Row n's attitude columns from a ``sampled_attitude`` (pitch, alpha, q, yaw)."""
    history[i, n, PITCH_COLUMN] = sample[0]
    history[i, n, Q_COLUMN] = sample[2]
    history[i, n, ALPHA_COLUMN] = sample[1]
    history[i, n, YAW_COLUMN] = sample[3]


@inline_kernel
def _put_row(record, history, i, n, t, s, sample):
    """Row n of trajectory i's history (time, state, and the attitude ``sample``: pitch
    flown, dynamic pressure, angle of attack, yaw), written when recording and there is
    room; returns n + 1 (rows are counted either way)."""
    if record and n < history.shape[1]:
        history[i, n, 0] = t
        for j in range(STATE_SIZE):
            history[i, n, j + 1] = s[j]
        _put_attitude(history, i, n, sample)
    return n + 1


@inline_kernel
def _row(record, history, i, n, t, s, rhs, steering, tables):
    """``_put_row`` with the attitude evaluated here (when recording)."""
    if record and n < history.shape[1]:
        return _put_row(record, history, i, n, t, s,
                        sampled_attitude(t, s, rhs, steering, tables))
    return n + 1


LOAD_DENSE_Q_PA = 1000.0
LOAD_DENSE_FRACTION = 0.8
"""Where q or q |alpha| at a step's start or end exceeds LOAD_DENSE_FRACTION of its largest so
far (and q exceeds LOAD_DENSE_Q_PA), the loads are also sampled at the history's row times
inside the step (its dense output), so that they are the history's own: adaptive steps near
max q last many seconds, and the peak is sharp (the transonic drag rise): step ends alone
fall 1 % short of it. Elsewhere (a falling q, thin air) the step ends serve."""


@inline_kernel
def _tracked(track, t, theta, alpha, q):
    """The running largest loads (max q, its time, max |alpha|, max q |alpha|, max pitch
    rate, then the last sample's time, pitch, q and q |alpha|) with the sample at t."""
    max_q, max_q_time, max_alpha, max_q_alpha, max_rate, t_last, theta_last, _, _ = track
    if q > max_q:
        max_q = q
        max_q_time = t
    a = abs(alpha)
    max_alpha = max(max_alpha, a)
    max_q_alpha = max(max_q_alpha, q * a)
    if t > t_last:
        max_rate = max(max_rate, abs(theta - theta_last) / (t - t_last))
    return max_q, max_q_time, max_alpha, max_q_alpha, max_rate, t, theta, q, q * a


@inline_kernel
def _restarted(track, t, theta, alpha, q):
    """The running loads after the command changed at t (the last sample's time): its pitch
    and angle of attack are the new command's (a step in the command is not a rate)."""
    a = abs(alpha)
    return (track[0], track[1], max(track[2], a), max(track[3], q * a), track[4], t, theta,
            q, q * a)


@inline_kernel
def _near_peak(track, q_end, q_alpha_end):
    """Whether the step that ends with these loads is sampled inside (LOAD_DENSE_*)."""
    q = max(track[7], q_end)
    q_alpha = max(track[8], q_alpha_end)
    return q > LOAD_DENSE_Q_PA and (q >= LOAD_DENSE_FRACTION * track[0]
                                    or q_alpha > LOAD_DENSE_FRACTION * track[3])


@inline_kernel
def segment_rhs(i, k, traj, segs, holding, env):
    """The right-hand side's constants (physics.eom.Rhs) of trajectory i in segment k."""
    return Rhs(segs.thrust_vac[i, k], segs.exit_area[i, k], segs.mdot[i, k],
               segs.vertical[i, k], holding, traj.law[i], traj.aero_scale[i, 0],
               traj.aero_scale[i, 1], env[ENV_ALPHA_MAX_RAD], env[ENV_ALPHA_MIN_Q_PA],
               env[ENV_Q_ALPHA_MAX_PARAD], segs.end[i, k - 1] if k > 0 else 0.0)


@inline_kernel
def released(rhs):
    """``rhs`` with the heading hold released."""
    return Rhs(rhs.thrust_vac_n, rhs.exit_area_m2, rhs.mass_flow_kgps, rhs.vertical, False,
               rhs.law, rhs.cd_scale, rhs.cl_scale, rhs.alpha_max_rad, rhs.alpha_min_q_pa,
               rhs.q_alpha_max_parad, rhs.segment_start_s)


@kernel
def fly_one(i, traj, segs, burns, tables, numerics, out, adaptive):
    """Fly trajectory i with ``numerics`` (a Numerics bundle); results into ``out``, whose
    history rows are written when its buffer has room for them (a (1, 0, HISTORY_WIDTH) stub: not
    recorded, but counted). ``adaptive`` (a literal: the flight is compiled once for each
    stepper, so that neither carries the other's work) chooses Dormand-Prince over RK4."""
    initial = traj.initial
    s = (initial[i, 0], initial[i, 1], initial[i, 2], initial[i, 3], initial[i, 4],
         initial[i, 5], initial[i, 6])
    law = traj.law[i]
    gs = out.gstate[i]
    gs[:] = 0.0
    params = traj.params[i]
    cycling = runs_guidance_cycle(law)
    guide = peg.Guide(burns.end[i], burns.exhaust_speed[i], burns.tau_start[i],
                      peg.scratch() if cycling else np.empty((4, 1)))
    gs[peg.GS_NEXT] = first_cycle_s(law, params)
    cut_kind = int(traj.cutoff[i, CUTOFF_KIND])
    cut_value = traj.cutoff[i, CUTOFF_VALUE]
    cut_armed_at = traj.cutoff[i, CUTOFF_ARMED_AT]
    literally(adaptive)
    record = out.history.shape[1] > 0
    tolerance = numerics.tolerance
    planet = planet_of(tables.env)
    history = out.history
    hold = numerics.hold_gamma_rad
    g0 = math.nan  # the cut-off condition at the current state, when known
    t = 0.0
    holding = hold == hold  # True, typed as a plain bool: a literal would compile twice
    cut = False
    code = Status.OK
    n_rec = 0
    evaluations = 0
    steps = 0
    h = min(INITIAL_STEP_S, numerics.max_step_s)  # the step the controller proposes
    after_reject = False
    k1 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    k7 = k1
    q = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    steering = law_state(params, gs)  # the law's row and guidance state, passed by value
    env = tables.env
    rhs = segment_rhs(i, 0, traj, segs, holding, env)
    loads_on = numerics.track_loads
    derived_on = numerics.track_derived
    max_axial = -math.inf
    max_axial_time = math.nan
    sample = sampled_attitude(t, s, rhs, steering, tables)
    n_rec = _put_row(record, history, i, n_rec, t, s, sample)
    # the largest loads so far (LOAD_*) and the last samples (``_tracked``)
    track = (0.0, 0.0, 0.0, 0.0, 0.0, t, sample[0], sample[2], 0.0)
    restart = False  # the command changed: the last sample's pitch is re-evaluated
    for k in range(segs.end.shape[1]):
        tb = segs.end[i, k]
        rhs = segment_rhs(i, k, traj, segs, holding, env)
        vert = rhs.vertical
        fresh = False  # k1 is f(t, s) of this segment's right-hand side
        restart = True
        if derived_on:  # the segment's first thrust (after a drop, a lighter vehicle)
            axial = axial_acceleration_mps2(t, s, rhs, steering, tables)
            if axial > max_axial:
                max_axial, max_axial_time = axial, t
        while before(t, tb):
            te = tb
            steered = False
            if cycling and not vert:
                if not before(t, gs[peg.GS_NEXT]):
                    accel = sensed_acceleration_mps2(t, s, rhs, steering, tables)
                    guidance_cycle(law, t, s, params, gs, accel, guide, planet)
                    steering = law_state(params, gs)
                    restart = True
                    fresh = False
                te = min(tb, gs[peg.GS_NEXT])
                if before(t, gs[peg.GS_BLEND_END]):
                    te = min(te, gs[peg.GS_BLEND_END])  # the rate-limited ramp ends: a kink
                steered = gs[peg.GS_ACTIVE] != 0.0
            armed = cut_kind != Event.NONE and not vert and not before(t, cut_armed_at)
            if armed:
                if not math.isfinite(g0):  # the last step's end value serves as the next start
                    g0 = condition(cut_kind, cut_value, s, planet)
                if g0 <= 0.0:
                    cut = True  # met already when armed
                    break
            elif cut_kind != Event.NONE and not vert:
                te = min(te, cut_armed_at)
            if restart and (loads_on or record):
                now = sampled_attitude(t, s, rhs, steering, tables)
                track = _restarted(track, t, now[0], now[1], now[2])
                if record and 0 < n_rec <= history.shape[1]:
                    # the row at t shows the attitude as flown from t on
                    _put_attitude(history, i, n_rec - 1, now)
                restart = False
            if adaptive:
                dt = fit_step(h, te - t)
                classical = steered and dt == te - t and dt <= numerics.cycle_rk4_max_s
            else:
                dt = (te - t) / step_count(te - t, numerics.step_s)
                classical = True
            if classical:
                new = rk4_step(t, dt, s, rhs, steering, tables)
                evaluations += RK4_EVALUATIONS
                fresh = False
            else:
                if not fresh:
                    k1 = derivatives(t, s, rhs, steering, tables)
                    evaluations += 1
                new, k7, err, q = dopri5_step(t, dt, s, k1, rhs, steering, tables, tolerance)
                evaluations += DOPRI5_EVALUATIONS
                if not err <= 1.0 and dt > MIN_STEP_S:
                    steps += 1
                    h = max(dt * rejected_factor(err), MIN_STEP_S)
                    after_reject = True
                    fresh = True
                    continue
                factor = accepted_factor(err, after_reject)
                proposed = dt * factor
                if dt < h and factor >= 1.0:
                    proposed = h  # shortened to a boundary: the proposal stands
                h = max(min(proposed, numerics.max_step_s), MIN_STEP_S)
                after_reject = False
                fresh = True
            steps += 1
            g1 = math.nan
            kind = Event.NONE
            value = 0.0
            g_start = 0.0
            g_end = 0.0
            if holding and not vert and new[FLIGHT_PATH_ANGLE] < hold:
                kind = Event.HOLD_RELEASE
                value = hold
                g_start = s[FLIGHT_PATH_ANGLE] - hold
                g_end = new[FLIGHT_PATH_ANGLE] - hold
            elif armed:
                g1 = condition(cut_kind, cut_value, new, planet)
                if g1 <= 0.0:
                    kind = cut_kind
                    value = cut_value
                    g_start = g0
                    g_end = g1
            k_end = k7
            if kind != Event.NONE:
                step = Step(t, dt, s, k1, new, k7, q, classical)
                crossing = Crossing(kind, value, g_start, g_end)
                dt, new, k_end, q, used = locate(crossing, step, rhs, steering, tables, tolerance,
                                                 planet)
                evaluations += used
                if kind == Event.HOLD_RELEASE:
                    holding = False
                    rhs = released(rhs)
                    fresh = False
                    if derived_on:
                        out.derived[i, DERIVED_HOLD_RELEASE_TIME] = t + dt
                        out.derived[i, DERIVED_HOLD_RELEASE_MASS] = new[MASS]
                else:
                    cut = True
            t_end = t + dt if before(t + dt, te) or cut else te
            end = (0.0, 0.0, 0.0, 0.0)
            if loads_on or record:
                end = sampled_attitude(t_end, new, rhs, steering, tables)
            theta_end, alpha_end, q_end = end[0], end[1], end[2]
            if not classical:  # rows inside the step, by its dense output
                rows = step_count(dt, numerics.step_s)
                # the loads are sampled the same whether the history is recorded or not
                dense = loads_on and _near_peak(track, q_end, q_end * abs(alpha_end))
                if not record:
                    n_rec += rows - 1
                for j in range(1, rows if dense or record else 1):
                    fraction = j / rows
                    t_row = t + fraction * dt
                    s_row = dense_state(fraction, s, new, k1, k_end, dt, q)
                    row = sampled_attitude(t_row, s_row, rhs, steering, tables)
                    if dense:
                        track = _tracked(track, t_row, row[0], row[1], row[2])
                    if record:  # (unrecorded rows were counted above)
                        n_rec = _put_row(record, history, i, n_rec, t_row, s_row, row)
            if fresh:
                k1 = k7  # first same as last: the next step's first stage
            s = new
            g0 = g1  # NaN unless the step ended with the condition evaluated on its state
            t = t_end
            if loads_on:
                track = _tracked(track, t, theta_end, alpha_end, q_end)
            if derived_on:
                axial = axial_acceleration_mps2(t, s, rhs, steering, tables)
                if axial > max_axial:
                    max_axial, max_axial_time = axial, t
            n_rec = _put_row(record, history, i, n_rec, t, s, end)
            code = check_state(s, vert)
            if code != Status.OK or cut:
                break
        if derived_on and code == Status.OK and not cut:
            ends = out.segment_states[i, k]
            ends[0] = t
            for j in range(STATE_SIZE):
                ends[1 + j] = s[j]
        if code != Status.OK or cut:
            break
        drop = segs.mass_drop[i, k]
        if drop != 0.0:
            s = (s[0], s[1], s[2], s[3], s[4], s[5], s[MASS] - drop)
            n_rec = _row(record, history, i, n_rec, t, s, rhs, steering, tables)
    if code == Status.OK and cut_kind != Event.NONE:
        if not cut:
            code = Status.DEPLETED
        elif not guided_cutoff_agrees(law, t, params, gs):
            code = Status.UNCONVERGED
    loads = out.loads[i]
    loads[LOAD_MAX_Q] = track[0]
    loads[LOAD_MAX_Q_TIME] = track[1]
    loads[LOAD_MAX_ALPHA] = track[2]
    loads[LOAD_MAX_Q_ALPHA] = track[3]
    loads[LOAD_MAX_RATE] = track[4]
    if derived_on:
        out.derived[i, DERIVED_MAX_AXIAL] = max_axial
        out.derived[i, DERIVED_MAX_AXIAL_TIME] = max_axial_time
    for j in range(STATE_SIZE):
        out.final[i, j] = s[j]
    out.final_time[i] = t
    out.status[i] = code
    out.history_count[i] = n_rec
    out.evaluations[i] = evaluations
    out.steps[i] = steps


def fly_batch(traj: Trajectories, segs: Segments, burns: NominalBurns, tables: Tables,
              numerics: Numerics, out: Outputs) -> None:
    """Fly N trajectories in parallel with ``numerics.method``; results are written into the
    ``out`` bundle (with histories where its buffer holds rows: ``empty_outputs``). Threads
    take trajectories in small chunks (``plan.run_kernel`` sets numba's chunk size), so
    flights of different lengths balance. Each stepper's flight compiles on its first use."""
    if traj.params.shape[1] != PARAMETER_SIZE:
        raise ValueError(f"Trajectories.params has {traj.params.shape[1]} columns; the kernel "
                         f"reads {PARAMETER_SIZE} (physics.guidance.PARAMETER_SIZE)")
    n, segments = segs.end.shape
    if numerics.track_derived and (out.derived.shape[0] < n
                                   or out.segment_states.shape[:2] != (n, segments)):
        raise ValueError("Numerics.track_derived needs Outputs with room for them: "
                         "empty_outputs(n, rows, segments=K)")  # the kernel would write past
    batch = _fly_batch_adaptive if numerics.method == DOPRI5 else _fly_batch_fixed
    batch(traj, segs, burns, tables, numerics, out)


# the index as int64: numba types a prange index as uint64 in the parallel loop and int64
# outside it, which would compile each flight twice more
@parallel_kernel
def _fly_batch_adaptive(traj, segs, burns, tables, numerics, out):
    for i in prange(traj.initial.shape[0]):
        fly_one(np.int64(i), traj, segs, burns, tables, numerics, out, True)


@parallel_kernel
def _fly_batch_fixed(traj, segs, burns, tables, numerics, out):
    for i in prange(traj.initial.shape[0]):
        fly_one(np.int64(i), traj, segs, burns, tables, numerics, out, False)
