"""Guidance laws: pitch angle theta(t) above the local horizontal; alpha = theta - gamma.

A law is an integer code, a row of parameters and, for closed-loop laws, a row of guidance
state that the integrator updates on the guidance cycle (physics/peg.py); ``params`` and
``gstate`` below may be arrays or tuples of floats. The flight hands them on joined, as one
tuple (``law_state``: the row's STEERING_SIZE leading entries, then the GS_COMMAND_SIZE
leading entries of the state: all that the command reads), which numba passes by value at
little cost. The integrator calls
one dispatch function, ``pitch_angle_rad``, and never changes when a law is added: add a code,
a branch here and a law class in robust_ascent.guidance (docs/extending.md).

Parameter rows (seconds and radians):
- PAPER_PITCH, eq. (2): [t0, t1, tf, theta1].
- PAPER_FINAL_PITCH: [t0, t1, tf, theta1, theta_f]: eq. (2) with theta_f at tf instead of 0.
- LINEAR_TANGENT: [t0, t1, tf, theta1, theta_f]: eq. (2)'s first arc to t1, then
  tan(theta) linear in time from tan(theta1) at t1 to tan(theta_f) at tf (continued past tf).
- CLOSED_LOOP: see ``physics.peg.CL_*``: eq. (2)'s first arc to t1, theta1 held until the
  handover, then the explicit guidance's command sin(theta) = f_r0 + f_rdot (t - t_cycle).
- CLOSED_LOOP_3D: the same row with a target plane (CL_NORMAL_*, and an orbit to aim at):
  the first arc flies in the plane of the velocity as CLOSED_LOOP's; after the handover the
  thrust also has a yaw, towards the target plane (``steering_rad``; physics.eom flies it).
- TABULATED: no parameters; the thrust's pitch and azimuth are piecewise polynomials of time
  in the batch's steering table (physics.state.Tables.steering, ``tabulated_direction_rad``),
  flown open loop with yaw from the end of the vertical rise (an optimum of ascent optimal,
  replayed).
"""

import math

import numpy as np
from numba.np.unsafe.ndarray import to_fixed_tuple

from robust_ascent.physics import peg, state
from robust_ascent.physics.jit import inline_kernel
from robust_ascent.physics.peg import GS_COMMAND_SIZE

PAPER_PITCH = 0
PAPER_FINAL_PITCH = 1
LINEAR_TANGENT = 2
CLOSED_LOOP = 3
CLOSED_LOOP_3D = 4
TABULATED = 5

PARAMETER_SIZE = peg.CL_SIZE
"""Width of the kernel's parameter rows (a law's row is zero-padded to it)."""
STEERING_SIZE = peg.CL_STEERING_SIZE
"""The leading entries of a row that the command reads at every evaluation (``law_state``);
an open-loop law's whole row must fit in them."""

HALF_PI = 0.5 * np.pi


@inline_kernel
def first_arc_rad(t_s: float, t0_s: float, t1_s: float, theta1_rad: float) -> float:
    """Eq. (2) up to t1: vertical to t0, then quadratic from 90 deg to theta1 at t1."""
    if t_s <= t0_s:
        return HALF_PI
    d = t1_s - t_s
    return (HALF_PI - theta1_rad) / ((t1_s - t0_s) * (t1_s - t0_s)) * d * d + theta1_rad


@inline_kernel
def paper_pitch_rad(t_s: float, t0_s: float, t1_s: float, tf_s: float, theta1_rad: float) -> float:
    """Eq. (2): vertical to t0, quadratic to theta1 at t1, then linear, reaching 0 at tf
    (continued past tf, down to -90 deg, when a cut-off ends the flight after tf)."""
    if t_s <= t1_s:
        return first_arc_rad(t_s, t0_s, t1_s, theta1_rad)
    # continued past tf when a cut-off ends the flight later; never beyond straight down
    return max(theta1_rad + theta1_rad / (tf_s - t1_s) * (t1_s - t_s), -HALF_PI)


@inline_kernel
def final_pitch_rad(t_s: float, t0_s: float, t1_s: float, tf_s: float, theta1_rad: float,
                    thetaf_rad: float) -> float:
    """Eq. (2) with a free final pitch: linear from theta1 at t1 to theta_f at tf (continued
    past tf within +-90 deg)."""
    if t_s <= t1_s:
        return first_arc_rad(t_s, t0_s, t1_s, theta1_rad)
    theta = theta1_rad + (thetaf_rad - theta1_rad) * (t_s - t1_s) / (tf_s - t1_s)
    return min(max(theta, -HALF_PI), HALF_PI)  # continued past tf, within +-90 deg


@inline_kernel
def linear_tangent_rad(t_s: float, t0_s: float, t1_s: float, tf_s: float, theta1_rad: float,
                       thetaf_rad: float) -> float:
    """Eq. (2)'s first arc, then tan(theta) linear in time (the vacuum-optimal steering of a
    flat-Earth, constant-gravity ascent: Bryson & Ho, Applied Optimal Control, sec. 2.7)."""
    if t_s <= t1_s:
        return first_arc_rad(t_s, t0_s, t1_s, theta1_rad)
    tan1 = math.tan(theta1_rad)
    return math.atan(tan1 + (math.tan(thetaf_rad) - tan1) * (t_s - t1_s) / (tf_s - t1_s))


@inline_kernel
def tabulated_arc_rad(t_s: float, params: np.ndarray) -> float:
    """A tabulated first arc: vertical to t0, then linear in time through the CL_ARC_NODES
    nodes' pitch (CL_ARC_PITCH ..., equally spaced in [t0, t1]) to theta1 at t1."""
    t0 = params[peg.CL_T0]
    if t_s <= t0:
        return HALF_PI
    nodes = int(params[peg.CL_ARC_NODES])
    f = (t_s - t0) / (params[peg.CL_T1] - t0) * (nodes + 1)
    k = min(int(f), nodes)
    lo = HALF_PI if k == 0 else params[peg.CL_ARC_PITCH + k - 1]
    hi = params[peg.CL_THETA1] if k == nodes else params[peg.CL_ARC_PITCH + k]
    return lo + (hi - lo) * (f - k)


@inline_kernel
def closed_loop_pitch_rad(t_s: float, params: np.ndarray, gstate: np.ndarray) -> float:
    """Open-loop first arc until the guidance's first cycle, then the guidance's command."""
    if gstate[peg.GS_ACTIVE] == 0.0:
        if t_s <= params[peg.CL_T1]:
            if params[peg.CL_ARC_NODES] > 0.0:
                return tabulated_arc_rad(t_s, params)
            return first_arc_rad(t_s, params[peg.CL_T0], params[peg.CL_T1],
                                 params[peg.CL_THETA1])
        return params[peg.CL_THETA1]  # held between t1 and the handover
    return peg.commanded_pitch_rad(t_s, gstate)


# Columns of a steering table's row (Tables.steering): one interval [start, end) of time and
# the coefficients of the pitch and of the thrust's azimuth (rad, from east towards north) as
# cubics in (t - start), highest power first (scipy.interpolate.PPoly's order)
STEER_START = 0
STEER_END = 1
STEER_PITCH = 2  # 4 coefficients
STEER_AZIMUTH = 6  # 4 coefficients
STEERING_COLUMNS = 10


@inline_kernel
def tabulated_direction_rad(t_s: float, steering: np.ndarray,
                            segment_start_s: float) -> tuple[float, float]:
    """(pitch above the local horizontal, azimuth of the thrust from east towards north) of
    the steering table at t, in a flight segment that starts at ``segment_start_s``: the row
    whose interval holds t (by bisection on the starts, which increase), held at the
    table's first and last values outside it. A time where the table jumps ends a segment
    (the law's pitch events): there the row before the jump is the segment's that ends and
    the row after it the segment's that starts, so that a step's last stage at the jump
    flies the control of its own side."""
    lo = 0
    hi = steering.shape[0] - 1
    while lo < hi:  # the last row that starts before t (at t, where t starts the segment)
        mid = (lo + hi + 1) // 2
        start = steering[mid, STEER_START]
        if start < t_s or (start == t_s and t_s <= segment_start_s):
            lo = mid
        else:
            hi = mid - 1
    start = steering[lo, STEER_START]
    dt = min(max(t_s - start, 0.0), steering[lo, STEER_END] - start)
    p = STEER_PITCH
    a = STEER_AZIMUTH
    pitch = ((steering[lo, p] * dt + steering[lo, p + 1]) * dt + steering[lo, p + 2]) * dt \
        + steering[lo, p + 3]
    azimuth = ((steering[lo, a] * dt + steering[lo, a + 1]) * dt + steering[lo, a + 2]) * dt \
        + steering[lo, a + 3]
    return pitch, azimuth


@inline_kernel
def runs_guidance_cycle(law: int) -> bool:
    """True for a law whose command is re-solved on a guidance cycle (``guidance_cycle``)."""
    return law in (CLOSED_LOOP, CLOSED_LOOP_3D)


@inline_kernel
def yaws(law: int, command: tuple) -> bool:
    """Whether the law's thrust has a yaw out of the velocity's vertical plane now (the 3-D
    law once guidance flies, the tabulated law always; ``command`` the guidance state the
    law reads)."""
    return law == TABULATED or (law == CLOSED_LOOP_3D and command[peg.GS_ACTIVE] != 0.0)


@inline_kernel
def steering_rad(law_state: tuple, t_s: float, lon_rad: float, lat_rad: float,
                 omega_radps: float) -> tuple[float, float]:
    """(pitch above the local horizontal, azimuth of the thrust from east towards north) of
    the 3-D law at t, at a vehicle at (lon, lat): guidance's pitch and yaw, the yaw measured
    from the target plane's horizontal direction of motion there."""
    params, command = law_state[:STEERING_SIZE], law_state[STEERING_SIZE:]
    pitch, yaw = peg.commanded_direction_rad(t_s, command)  # type: ignore[arg-type]
    return pitch, peg.in_plane_azimuth_rad(t_s, lon_rad, lat_rad, params, omega_radps) + yaw


@inline_kernel
def first_cycle_s(law: int, params: np.ndarray) -> float:
    """Time of a guided law's first guidance cycle, s (inf for an open-loop law)."""
    if runs_guidance_cycle(law):
        return params[peg.CL_HANDOVER]
    return math.inf


@inline_kernel
def guidance_cycle(law, t_s, s, params, gstate, accel_mps2, guide, planet):
    """Re-solve a guided law's command at its cycle time t from the navigated state ``s`` and
    the sensed acceleration, into ``gstate`` (the physics.peg.GS_* layout, whose GS_NEXT and
    GS_ACTIVE the flight reads); ``guide`` and ``planet`` as physics.peg.update takes them."""
    if law == CLOSED_LOOP:
        flown = closed_loop_pitch_rad(t_s, params, gstate)
        if peg.update(t_s, s, params, gstate, accel_mps2, guide, planet):
            peg.blend(t_s, flown, params, gstate)
    elif law == CLOSED_LOOP_3D:
        lon = s[state.LONGITUDE]
        lat = s[state.LATITUDE]
        if gstate[peg.GS_ACTIVE] != 0.0:
            pitch, yaw = peg.commanded_direction_rad(t_s, gstate)
        else:  # the first arc flies in the plane of the velocity
            pitch = closed_loop_pitch_rad(t_s, params, gstate)
            yaw = s[state.HEADING] - peg.in_plane_azimuth_rad(t_s, lon, lat, params,
                                                              planet.rotation_rate_radps)
        if peg.update(t_s, s, params, gstate, accel_mps2, guide, planet):
            peg.blend_direction(t_s, pitch, yaw, params, gstate)


@inline_kernel
def guided_cutoff_agrees(law, t_s, params, gstate) -> bool:
    """Whether a cut-off at t agrees with the guided law's own prediction of it (True for a
    law without one: its cut-off is the condition itself)."""
    if runs_guidance_cycle(law):
        return peg.cutoff_agrees(t_s, params, gstate)
    return True


@inline_kernel
def pitch_angle_rad(law: int, params: np.ndarray, gstate: np.ndarray, t_s: float) -> float:
    """Pitch angle of guidance law ``law`` (parameters ``params``, state ``gstate``) at t."""
    if law == PAPER_PITCH:
        return paper_pitch_rad(t_s, params[0], params[1], params[2], params[3])
    if law == PAPER_FINAL_PITCH:
        return final_pitch_rad(t_s, params[0], params[1], params[2], params[3], params[4])
    if law == LINEAR_TANGENT:
        return linear_tangent_rad(t_s, params[0], params[1], params[2], params[3], params[4])
    if law == CLOSED_LOOP:
        return closed_loop_pitch_rad(t_s, params, gstate)
    if law == CLOSED_LOOP_3D:
        if gstate[peg.GS_ACTIVE] == 0.0:
            return closed_loop_pitch_rad(t_s, params, gstate)
        return peg.commanded_direction_rad(t_s, gstate)[0]
    if law == TABULATED:  # asked only in the vertical rise: its table flies with yaw after
        return HALF_PI
    return np.nan  # unknown law: the trajectory reports 'diverged' rather than crash the batch


@inline_kernel
def law_pitch_rad(law: int, law_state: tuple, t_s: float) -> float:
    """``pitch_angle_rad`` of a law state: the parameter row and the guidance command's state
    joined in one tuple of floats (``law_state``), the form in which the flight hands them on."""
    params, command = law_state[:STEERING_SIZE], law_state[STEERING_SIZE:]
    return pitch_angle_rad(law, params, command, t_s)  # type: ignore[arg-type]


@inline_kernel
def law_state(params: np.ndarray, gstate: np.ndarray) -> tuple:
    """What the steering command reads, as one tuple of floats: the STEERING_SIZE leading
    entries of the parameter row and the GS_COMMAND_SIZE leading entries of ``gstate``."""
    row: tuple = to_fixed_tuple(params[:STEERING_SIZE], STEERING_SIZE)  # type: ignore[call-arg]
    command: tuple = to_fixed_tuple(gstate[:GS_COMMAND_SIZE], GS_COMMAND_SIZE)
    return row + command
