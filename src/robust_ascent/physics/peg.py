"""Closed-loop explicit ascent guidance of the PEG/UPFG family, in the plane of the orbit.

Written for this project from the published descriptions: the linear-tangent-family steering
and thrust integrals of Powered Explicit Guidance (Jaggers, "An explicit solution to the
exoatmospheric powered flight guidance and trajectory optimization problem for rocket
propelled vehicles", AIAA 1977; McHenry, Brand, Long, Cockrell, Thibodeau, "Space Shuttle
ascent guidance, navigation, and control", J. Astronaut. Sci. 27, 1979) and Unified Powered
Flight Guidance (Brand, Brown, Higgins, "Space Shuttle GN&C equation document No. 24: Unified
Powered Flight Guidance", NASA, 1973), in the two-dimensional radial/horizontal form of the
Orbiter/KSP "PEG" tutorials. docs/model.md gives the derivation; in short:

- radial motion is modelled as r'' = a(t) (A + B t), a(t) = v_e / (tau - t) the thrust
  acceleration of each remaining burn; the thrust direction's radial component is then
  f_r(t) = A + B t + (mu / r^2 - v_h^2 / r) / a(t) (gravity less centrifugal acceleration);
- A and B make r and dr/dt reach the target at the time-to-go T (two linear equations whose
  coefficients are the thrust integrals b_n = int a t^n dt, c_n, summed over the burns);
- T makes the angular momentum reach the target's: int r a f_h dt = h_T - h, with
  f_h = sqrt(1 - f_r^2), f_r linear between its values now and at T, r a cubic between its
  values now and at T; solved by Newton's method, starting from the previous cycle's T. Its
  analytic slope leaves out how A and B change with T, so near the envelope's edges the
  iterates can cycle; the trials then bracket the root (the residual grows with T), and the
  Illinois variant of regula falsi closes the bracket (``_bracketed_tgo``). A cycle that
  converges neither way is counted (GS_UNCONVERGED) and the last converged solution flies on
  (the first cycle, with none to hold, flies its last iterate).

The law uses what a flight computer has: position and velocity (navigation), the sensed
acceleration (thrust and aerodynamic force over mass) and the nominal vehicle data (exhaust
velocity, burn end times and the mass at each later ignition); never a sample's true thrust
or mass. It runs on the guidance cycle; between cycles the command is
sin(theta) = f_r0 + f_rdot (t - t_cycle). Within ``terminal_freeze_s`` of the predicted
cut-off it stops re-solving (the solution becomes ill-conditioned as T -> 0) and flies the
last command; the engines are cut when the inertial speed reaches the target's (the
integrator's cut-off event), as the Shuttle did in its last seconds. That cut-off counts as
guidance's own only when it falls within CL_AGREEMENT of the cut-off the last solution
predicted (``cutoff_agrees``): a target speed reached anywhere else means guidance had not
converged on the target, and the flight says so (physics.flight.Status.UNCONVERGED).

A new solution replaces the command at its cycle; with an attitude-rate limit the step from
the pitch flown to the new steering is flown as a ramp at that rate (``blend``), and the
largest step asked for is kept (GS_LARGEST_STEP).
"""

import math
from collections import namedtuple

import numpy as np

from robust_ascent.physics import state
from robust_ascent.physics.jit import inline_kernel, kernel

# Parameter row of the CLOSED_LOOP law (seconds, radians, metres, m/s). The steering command
# reads the first CL_STEERING_SIZE entries at every evaluation of eq. (1), where they travel
# by value (physics.guidance.law_state); the rest only the guidance cycle reads, from the row.
CL_T0 = 0
CL_T1 = 1
CL_THETA1 = 2
# Out of plane (the CLOSED_LOOP_3D law of physics.guidance; zeros otherwise):
CL_NORMAL_X = 3  # the target plane's unit normal (its angular momentum's direction), in
CL_NORMAL_Y = 4  # the inertial frame whose x axis lies at right ascension 0
CL_NORMAL_Z = 5
CL_SIDEREAL_OFFSET = 6  # inertial longitude of a point = longitude + this + omega t, rad
CL_ARC_NODES = 7  # interior nodes of a tabulated first arc (0: eq. 2's quadratic)
CL_ARC_PITCH = 8  # their pitch, rad, at t0 + k (t1 - t0) / (nodes + 1), k = 1 ... nodes
ARC_MAX_NODES = 7
CL_STEERING_SIZE = CL_ARC_PITCH + ARC_MAX_NODES
CL_HANDOVER = CL_STEERING_SIZE  # first guidance cycle (t1 + handover delay)
CL_TARGET_RADIUS = CL_STEERING_SIZE + 1  # r_T = R + h_T
CL_TARGET_RADIAL_SPEED = CL_STEERING_SIZE + 2  # v_T sin(gamma_T), inertial
CL_TARGET_HORIZONTAL_SPEED = CL_STEERING_SIZE + 3  # v_T cos(gamma_T), inertial
CL_CYCLE = CL_STEERING_SIZE + 4
CL_FREEZE = CL_STEERING_SIZE + 5
CL_AGREEMENT = CL_STEERING_SIZE + 6  # a cut-off counts as guided within this of the predicted
CL_RATE_LIMIT = CL_STEERING_SIZE + 7  # rad/s at which a new command is blended in (0: a step)
CL_ORBIT = CL_STEERING_SIZE + 8  # 1: aim at an orbit (free injection point) with CL_SEMI_LATUS
CL_SEMI_LATUS = CL_STEERING_SIZE + 9  # p = a (1 - e^2), m
CL_ECCENTRICITY = CL_STEERING_SIZE + 10
CL_PERIGEE_ARGUMENT = CL_STEERING_SIZE + 11  # from the target plane's ascending node, rad
CL_GRAVITY_INTEGRATED = CL_STEERING_SIZE + 12  # 1: f_r = A + B t, gravity apart (``_solve``)
CL_SIZE = CL_STEERING_SIZE + 13

# Per-trajectory guidance state, updated on the guidance cycle.
GS_T_CYCLE = 0  # time of the last solution
GS_FR0 = 1  # sin(theta) commanded at GS_T_CYCLE (the thrust direction's radial component)
GS_FRDOT = 2  # its rate, 1/s
GS_TGO = 3  # time-to-go predicted at GS_T_CYCLE
GS_ACTIVE = 4  # 1 once the first cycle has run
GS_BLEND_OFFSET = 5  # pitch offset, rad, faded out linearly from GS_T_CYCLE ...
GS_BLEND_END = 6  # ... to this time (the attitude-rate limit's ramp to a new command)
GS_FC0 = 7  # the thrust direction's component towards the target plane's normal (3-D)
GS_FCDOT = 8  # its rate, 1/s
GS_YAW_OFFSET = 9  # yaw offset, rad, faded out with the pitch offset (3-D)
GS_FROZEN = 10  # 1 once within the terminal freeze
GS_NEXT = 11  # time of the next cycle
GS_ITERATIONS = 12  # Newton iterations of the last cycle (diagnostics)
GS_SATURATED = 13  # cycles whose command asked for |sin(theta)| > 1 (clipped to +-90 deg)
GS_UNCONVERGED = 14  # cycles whose time-to-go iteration ended before TGO_TOLERANCE_S
GS_CYCLES = 15  # cycles solved (the terminal freeze's excepted)
GS_LARGEST_STEP = 16  # largest change of the command at a cycle, rad (before the ramp)
GS_HELD = 17  # cycles skipped across a staging off its nominal time (``_burn_as_planned``)
GS_SIZE = 18
GS_COMMAND_SIZE = GS_YAW_OFFSET + 1
"""The leading entries of the state that the steering command reads (physics.guidance)."""

FIRST_ITERATIONS = 30
CYCLE_ITERATIONS = 6
BRACKET_ITERATIONS = 40
"""Iterations of the safeguarded second phase (``_bracketed_tgo``), run only on a cycle whose
Newton iterations did not converge."""
TGO_TOLERANCE_S = 1e-3
BURN_MISMATCH = 0.25
"""Largest relative difference between the sensed acceleration and the nominal burn's
(``_burn_as_planned``) at which guidance re-solves; thrust and mass dispersions of a few
per cent stay far inside it, a staging off its nominal time is far outside."""
ORBIT_FIRST_PASSES = 3
"""Solves of an orbit target's first cycle, each re-aimed at the last's time-to-go."""
MAX_PHASES = 16
Guide = namedtuple("Guide", ["end_s", "exhaust_mps", "tau_start_s", "work"])
"""What guidance knows of one trajectory's vehicle, and its work space: the nominal segments'
end times, exhaust velocities T_vac / mdot (0 without thrust) and m / mdot at each segment's
start (s), and a (4, MAX_PHASES) array for the burns it models (``scratch()``)."""
Nav = namedtuple("Nav", ["r", "vr", "vh", "h"])
"""Radius, inertial radial and horizontal speed and angular momentum r v_h (SI): now, or the
target's. Out of plane (3-D), v_h is the horizontal speed within the target plane."""
Plane = namedtuple("Plane", ["on", "z", "vz", "gz"])
"""The out-of-plane motion that 3-D steering nulls at T (``on``; all zero in the plane): the
distance from the target plane along its normal, m, its rate, m/s, and gravity's component
along the normal, -mu z / r^3, m/s^2 (held over the burn)."""

# 4-point Gauss-Legendre nodes and weights on [-1, 1] (exact to degree 7)
_GL_X = np.array([-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                  0.8611363115940526])
_GL_W = np.array([0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                  0.3478548451374538])


@inline_kernel
def solution_pitch_rad(t_s: float, gstate: np.ndarray) -> float:
    """theta = asin(f_r0 + f_rdot (t - t_cycle)), the last solution's steering."""
    f = gstate[GS_FR0] + gstate[GS_FRDOT] * (t_s - gstate[GS_T_CYCLE])
    return math.asin(min(1.0, max(-1.0, f)))


@inline_kernel
def commanded_pitch_rad(t_s: float, gstate: np.ndarray) -> float:
    """The command between guidance cycles: the solution's steering, plus the part of the
    step to it that the attitude-rate limit has not yet flown (a linear ramp, ``blend``)."""
    theta = solution_pitch_rad(t_s, gstate)
    end = gstate[GS_BLEND_END]
    if t_s < end:
        start = gstate[GS_T_CYCLE]
        theta += gstate[GS_BLEND_OFFSET] * (end - t_s) / (end - start)
        theta = min(max(theta, -0.5 * math.pi), 0.5 * math.pi)
    return theta


@inline_kernel
def solution_direction_rad(t_s: float, gstate: np.ndarray) -> tuple[float, float]:
    """(pitch, yaw) of the last solution's steering out of plane at t: f_r and f_c linear in
    time from the cycle (``_solve``), pitch asin(f_r) and yaw atan2(f_c, f_h), the thrust's
    azimuth from the target plane's horizontal direction of motion. f_c is cut to what
    |f_r| leaves when the two ask for more than a unit vector."""
    dt = t_s - gstate[GS_T_CYCLE]
    fr = min(1.0, max(-1.0, gstate[GS_FR0] + gstate[GS_FRDOT] * dt))
    fc = gstate[GS_FC0] + gstate[GS_FCDOT] * dt
    rest = 1.0 - fr * fr
    if fc * fc > rest:
        fc = math.copysign(math.sqrt(rest), fc)
    return math.asin(fr), math.atan2(fc, math.sqrt(max(rest - fc * fc, 0.0)))


@inline_kernel
def commanded_direction_rad(t_s: float, gstate: np.ndarray) -> tuple[float, float]:
    """(pitch, yaw) commanded between cycles out of plane: the solution's, plus the parts of
    the step to it that the attitude-rate limit has not yet flown (``blend_direction``)."""
    pitch, yaw = solution_direction_rad(t_s, gstate)
    end = gstate[GS_BLEND_END]
    if t_s < end:
        fraction = (end - t_s) / (end - gstate[GS_T_CYCLE])
        pitch = min(max(pitch + gstate[GS_BLEND_OFFSET] * fraction, -0.5 * math.pi),
                    0.5 * math.pi)
        yaw += gstate[GS_YAW_OFFSET] * fraction
    return pitch, yaw


RAMP_FLOOR = 0.25
"""Where the solution itself turns at most this much short of the rate limit, the ramp to it
still moves at this fraction of the limit (the solution's own turning is not limited)."""


@inline_kernel
def _solution_pitch_rate(t_s: float, gstate: np.ndarray) -> float:
    """|d theta / dt| of the last solution at t, rad/s: f_rdot / cos(theta)."""
    f = gstate[GS_FR0] + gstate[GS_FRDOT] * (t_s - gstate[GS_T_CYCLE])
    return abs(gstate[GS_FRDOT]) / math.sqrt(max(1.0 - f * f, 1e-12))


@inline_kernel
def _ramp_rate(limit: float, own: float) -> float:
    """The ramp's rate, so that ramp and solution together turn within the limit."""
    return max(limit - own, RAMP_FLOOR * limit)


@inline_kernel
def blend_direction(t_s: float, flown_pitch_rad: float, flown_yaw_rad: float,
                    params: np.ndarray, gstate: np.ndarray) -> None:
    """``blend`` out of plane: the step from the direction flown until now to the new
    solution's, in pitch and yaw (wrapped to +-180 deg), as one ramp whose length is the
    angle between the two directions (small-angle: sqrt(d_pitch^2 + cos^2(pitch) d_yaw^2))
    over the rate limit less the solution's own turning rate."""
    pitch, yaw = solution_direction_rad(t_s, gstate)
    d_pitch = flown_pitch_rad - pitch
    d_yaw = (flown_yaw_rad - yaw + math.pi) % (2.0 * math.pi) - math.pi
    angle = math.sqrt(d_pitch * d_pitch + (math.cos(pitch) * d_yaw) ** 2)
    if angle == angle:  # a NaN command is left as the law gave it
        gstate[GS_LARGEST_STEP] = max(gstate[GS_LARGEST_STEP], angle)
    rate = params[CL_RATE_LIMIT]
    if rate > 0.0 and angle > 0.0:
        later_pitch, later_yaw = solution_direction_rad(t_s + 1.0, gstate)
        own = math.sqrt((later_pitch - pitch) ** 2 + (math.cos(pitch) * (
            (later_yaw - yaw + math.pi) % (2.0 * math.pi) - math.pi)) ** 2)  # rad/s
        rate = _ramp_rate(rate, own)
        gstate[GS_BLEND_OFFSET] = d_pitch
        gstate[GS_YAW_OFFSET] = d_yaw
        gstate[GS_BLEND_END] = t_s + angle / rate
    else:
        gstate[GS_BLEND_OFFSET] = 0.0
        gstate[GS_YAW_OFFSET] = 0.0
        gstate[GS_BLEND_END] = -math.inf


@inline_kernel
def blend(t_s: float, flown_rad: float, params: np.ndarray, gstate: np.ndarray) -> None:
    """After a new solution at t: record the step from the pitch commanded until now
    (``flown_rad``, before any angle-of-attack limit) to the solution's, and with an
    attitude-rate limit (CL_RATE_LIMIT > 0) fly it as a ramp instead of a step: the offset
    fades linearly to zero by t + |step| / rate; where the solution turns the same way, the
    ramp's rate is the limit less the solution's own (``_ramp_rate``), so the two together
    stay within the limit."""
    step = flown_rad - solution_pitch_rad(t_s, gstate)
    gstate[GS_LARGEST_STEP] = max(gstate[GS_LARGEST_STEP], abs(step))
    rate = params[CL_RATE_LIMIT]
    if rate > 0.0 and step != 0.0:
        if (step > 0.0) != (gstate[GS_FRDOT] > 0.0):  # the ramp turns the way the solution does
            # the solution's rate at the ramp's start and end: it changes along the ramp
            ramp = _ramp_rate(rate, _solution_pitch_rate(t_s, gstate))
            later = _solution_pitch_rate(t_s + abs(step) / ramp, gstate)
            rate = min(ramp, _ramp_rate(rate, later))
        gstate[GS_BLEND_OFFSET] = step
        gstate[GS_BLEND_END] = t_s + abs(step) / rate
    else:
        gstate[GS_BLEND_OFFSET] = 0.0
        gstate[GS_BLEND_END] = -math.inf


@inline_kernel
def cutoff_agrees(t_s: float, params: np.ndarray, gstate: np.ndarray) -> bool:
    """Whether a cut-off at t is guidance's own: a solution is flying and its predicted
    cut-off (GS_T_CYCLE + GS_TGO) lies within CL_AGREEMENT of t. A target speed reached far
    from it means guidance had not converged on the target."""
    if gstate[GS_ACTIVE] == 0.0:
        return False
    predicted = gstate[GS_T_CYCLE] + gstate[GS_TGO]
    return abs(predicted - t_s) <= params[CL_AGREEMENT]


@kernel
def _phases(t_s, tgo_s, accel_now, guide):
    """The burns from now to T: start offset, duration, exhaust velocity, tau at their start.

    The current burn's tau comes from the sensed acceleration; later burns' from the nominal
    mass at their ignition. The last burn stretches to T if T lies past its nominal end.
    Filled into ``guide.work`` (rows: start offset, duration, v_e, tau); returns their
    number.
    """
    end_s = guide.end_s
    exhaust_mps = guide.exhaust_mps
    tau_start_s = guide.tau_start_s
    start = guide.work[0]
    duration = guide.work[1]
    ve = guide.work[2]
    tau = guide.work[3]
    last = -1
    for j in range(end_s.shape[0]):
        if exhaust_mps[j] > 0.0:
            last = j
    if last < 0:
        return 0
    current = last
    for j in range(last + 1):
        if exhaust_mps[j] > 0.0 and end_s[j] > t_s + 1e-9:
            current = j
            break
    n = 0
    offset = 0.0
    for j in range(current, last + 1):
        if exhaust_mps[j] <= 0.0:
            continue  # a segment without thrust is not modelled (docs/model.md)
        if j == current:
            tau_j = exhaust_mps[j] / accel_now
            nominal = end_s[j] - t_s
        else:
            tau_j = tau_start_s[j]
            nominal = end_s[j] - end_s[j - 1]
        if tgo_s - offset <= 0.0 or n == start.shape[0]:
            break
        d = tgo_s - offset if j == last else min(nominal, tgo_s - offset)
        if d <= 0.0:
            continue  # an instant between two events (a burnout and its separation)
        d = min(d, 0.999 * tau_j)  # the burn cannot outlast the vehicle's whole mass
        start[n] = offset
        duration[n] = d
        ve[n] = exhaust_mps[j]
        tau[n] = tau_j
        n += 1
        offset += d
        if offset >= tgo_s:
            break
    return n


@inline_kernel
def _radius_at(x, tgo_s, now, aim):
    """The radius predicted at the fraction x of T: the cubic Hermite between the radius and
    radial speed now and at the aim."""
    h00 = (1.0 + 2.0 * x) * (1.0 - x) * (1.0 - x)
    h10 = x * (1.0 - x) * (1.0 - x)
    h01 = x * x * (3.0 - 2.0 * x)
    h11 = x * x * (x - 1.0)
    return h00 * now.r + h10 * tgo_s * now.vr + h01 * aim.r + h11 * tgo_s * aim.vr


@kernel
def _solve(tgo, n, work, now, aim, mu, accel_now, plane, integrated):
    """A, B for time-to-go T, and the angular-momentum residual and its T-derivative, over the
    n burns in ``work`` (``_phases``) from the navigated state ``now`` to the target ``aim``
    (Nav bundles): (f_r0, f_rdot, f_c0, f_cdot, residual, slope). Out of plane
    (``plane.on``), the thrust direction's component along the target plane's normal is
    linear too, f_c = C + D t, with C and D from the same thrust integrals, so that the
    distance from the plane and its rate both reach zero at T (the plane control of PEG and
    UPFG: Jaggers 1977; Brand, Brown and Higgins 1973); the horizontal component is then
    sqrt(1 - f_r^2 - f_c^2). f_c is 0 in the plane."""
    start = work[0]
    duration = work[1]
    ve = work[2]
    tau = work[3]
    r, vr, vh, h = now
    r_t, vr_t, vh_t, h_t = aim
    v0 = 0.0
    v1 = 0.0
    p0 = 0.0
    p1 = 0.0
    for k in range(n):
        s = start[k]
        d = duration[k]
        b0 = -ve[k] * math.log(1.0 - d / tau[k])
        b1 = b0 * tau[k] - ve[k] * d
        b2 = b1 * tau[k] - 0.5 * ve[k] * d * d
        c0 = b0 * d - b1
        c1 = d * b1 - b2
        rest = tgo - s - d  # coast of this burn's velocity gain to T
        v0 += b0
        v1 += s * b0 + b1
        p0 += c0 + rest * b0
        p1 += s * c0 + c1 + rest * (s * b0 + b1)
    det = v0 * p1 - v1 * p0
    dv = vr_t - vr
    dr = r_t - r - vr * tgo
    k_last = n - 1
    accel_end = ve[k_last] / (tau[k_last] - duration[k_last])
    if integrated:
        # gravity less centrifugal acceleration integrated apart, along the predicted path
        # (r the cubic Hermite below, v_h growing with the ideal speed gained, the thrust
        # integral b_0 up to t): the thrust's radial component itself is then A + B t,
        # continuous across staging, as UPFG's thrust direction is (Brand, Brown and
        # Higgins 1973)
        g1 = 0.0
        g2 = 0.0
        gained = 0.0
        for k in range(n):
            half = 0.5 * duration[k]
            for q in range(_GL_X.shape[0]):
                u = start[k] + half * (1.0 + _GL_X[q])
                radius = _radius_at(u / tgo, tgo, now, aim)
                gain = gained - ve[k] * math.log(1.0 - (u - start[k]) / tau[k])
                speed = vh + (vh_t - vh) * gain / v0
                g = mu / (radius * radius) - speed * speed / radius
                w = half * _GL_W[q]
                g1 += w * g
                g2 += w * (tgo - u) * g
            gained -= ve[k] * math.log(1.0 - duration[k] / tau[k])
        dv += g1
        dr += g2
        fr0 = (dv * p1 - v1 * dr) / det
        frdot = (v0 * dr - p0 * dv) / det
        frt = fr0 + frdot * tgo
    else:
        a = (dv * p1 - v1 * dr) / det
        b = (v0 * dr - p0 * dv) / det
        fr0 = a + (mu / (r * r) - vh * vh / r) / accel_now
        frt = a + b * tgo + (mu / (r_t * r_t) - vh_t * vh_t / r_t) / accel_end
        frdot = (frt - fr0) / tgo
    fc0 = 0.0
    fcdot = 0.0
    if plane.on:
        # v_z + int a f_c + g_z T = 0 and z + v_z T + int int a f_c + g_z T^2 / 2 = 0
        dvz = -plane.vz - plane.gz * tgo
        dz = -plane.z - plane.vz * tgo - 0.5 * plane.gz * tgo * tgo
        fc0 = (dvz * p1 - v1 * dz) / det
        fcdot = (v0 * dz - p0 * dvz) / det
    # int r a f_h dt over the burns, f_h = sqrt(1 - f_r^2 - f_c^2), r a cubic Hermite
    total = 0.0
    for k in range(n):
        half = 0.5 * duration[k]
        for q in range(_GL_X.shape[0]):
            u = start[k] + half * (1.0 + _GL_X[q])
            radius = _radius_at(u / tgo, tgo, now, aim)
            f = fr0 + frdot * u
            accel = ve[k] / (tau[k] - (u - start[k]))
            across = 1.0 - f * f
            if plane.on:
                c = fc0 + fcdot * u
                across -= c * c
            total += half * _GL_W[q] * radius * accel * math.sqrt(max(across, 0.0))
    residual = total - (h_t - h)
    slope = r_t * accel_end * math.sqrt(max(1.0 - frt * frt, 1e-6))
    return fr0, frdot, fc0, fcdot, residual, slope


@kernel
def _bracketed_tgo(t_s, lo, r_lo, hi, r_hi, accel_now, guide, now, aim, mu, plane,
                   integrated):
    """The root of the angular-momentum residual R(T) between ``lo`` (R < 0) and ``hi``
    (R > 0) by the Illinois variant of regula falsi (Dowell and Jarratt, BIT 11, 1971): the
    secant through the bracket's ends uses R's true change with T, A and B's included,
    which Newton's analytic slope leaves out. Returns (T, f_r0, f_rdot, f_c0, f_cdot,
    converged); T is NaN when a trial cannot be solved."""
    side = 0
    fr0 = np.nan
    frdot = np.nan
    fc0 = 0.0
    fcdot = 0.0
    tgo = np.nan
    for _ in range(BRACKET_ITERATIONS):
        tgo = hi - r_hi * (hi - lo) / (r_hi - r_lo)
        if not (lo < tgo < hi):
            tgo = 0.5 * (lo + hi)
        n = _phases(t_s, tgo, accel_now, guide)
        if n == 0:
            return np.nan, fr0, frdot, fc0, fcdot, False
        fr0, frdot, fc0, fcdot, residual, _ = _solve(tgo, n, guide.work, now, aim, mu,
                                                     accel_now, plane, integrated)
        if not math.isfinite(residual):
            return np.nan, fr0, frdot, fc0, fcdot, False
        if residual > 0.0:
            hi, r_hi = tgo, residual
            if side == 1:
                r_lo *= 0.5
            side = 1
        else:
            lo, r_lo = tgo, residual
            if side == -1:
                r_hi *= 0.5
            side = -1
        if hi - lo < TGO_TOLERANCE_S:
            return tgo, fr0, frdot, fc0, fcdot, True
    return tgo, fr0, frdot, fc0, fcdot, False


@inline_kernel
def scratch() -> np.ndarray:
    """Work space of one trajectory's guidance (burn starts, durations, v_e, tau)."""
    return np.empty((4, MAX_PHASES))


@inline_kernel
def _burn_as_planned(t_s, accel_now, guide):
    """Whether the sensed acceleration is that of the burn the nominal timeline puts at t,
    within BURN_MISMATCH: a booster that burns a little longer than nominal (a thrust
    dispersion), or a stage that ignites later, puts the vehicle in another burn than the
    timeline for a second or two, and a solution for the wrong burn can be far off (a
    90 deg command). Such cycles are skipped, as flight software inhibits guidance across
    staging."""
    end_s = guide.end_s
    exhaust_mps = guide.exhaust_mps
    for j in range(end_s.shape[0]):
        if end_s[j] > t_s + 1e-9:
            if exhaust_mps[j] <= 0.0:
                return accel_now <= 0.0
            start = end_s[j - 1] if j > 0 else 0.0
            expected = exhaust_mps[j] / (guide.tau_start_s[j] - (t_s - start))
            return abs(accel_now / expected - 1.0) <= BURN_MISMATCH
    return True


@inline_kernel
def normal_enu(inertial_longitude_rad, lat_rad, params):
    """The target plane's unit normal (CL_NORMAL_*) in the local east, north, up frame at
    this inertial longitude and latitude."""
    cl = math.cos(inertial_longitude_rad)
    sl = math.sin(inertial_longitude_rad)
    ct = math.cos(lat_rad)
    st = math.sin(lat_rad)
    nx = params[CL_NORMAL_X]
    ny = params[CL_NORMAL_Y]
    nz = params[CL_NORMAL_Z]
    towards = nx * cl + ny * sl  # the normal's equatorial part along the meridian's plane
    return -nx * sl + ny * cl, -st * towards + nz * ct, ct * towards + nz * st


@inline_kernel
def in_plane_azimuth_rad(t_s, lon_rad, lat_rad, params, omega_radps):
    """Azimuth (from east towards north) of the target plane's horizontal direction of
    motion at the vehicle: the direction of n x r_hat, whose local components are
    (n_north, -n_east)."""
    lam = lon_rad + params[CL_SIDEREAL_OFFSET] + omega_radps * t_s
    n_e, n_n, _ = normal_enu(lam, lat_rad, params)
    return math.atan2(-n_e, n_n)


@inline_kernel
def steers_out_of_plane(params) -> bool:
    """Whether the row carries a target plane (a unit normal; zeros: steering in the plane of
    the launch azimuth)."""
    return (params[CL_NORMAL_X] != 0.0 or params[CL_NORMAL_Y] != 0.0
            or params[CL_NORMAL_Z] != 0.0)


@inline_kernel
def _argument_of_latitude_rad(inertial_longitude_rad, lat_rad, params):
    """The vehicle's angle in the target plane from its ascending node (z x n)."""
    cl = math.cos(inertial_longitude_rad)
    sl = math.sin(inertial_longitude_rad)
    ct = math.cos(lat_rad)
    st = math.sin(lat_rad)
    nx = params[CL_NORMAL_X]
    ny = params[CL_NORMAL_Y]
    nz = params[CL_NORMAL_Z]
    along_node = ct * (nx * sl - ny * cl)
    across_node = -nz * ct * (nx * cl + ny * sl) + (nx * nx + ny * ny) * st
    return math.atan2(across_node, along_node)


@inline_kernel
def _orbit_aim(params, argument_of_latitude_rad, now, tgo_s, mu):
    """The target orbit's state (a Nav bundle) where the vehicle is predicted to be at T: its
    argument of latitude advanced by T times the mean of the angular rates now and at the
    aim (v_h / r), from the aim of the last guess; the true anomaly there is that less the
    argument of perigee. Re-aimed every cycle, the injection point floats to where the burn
    ends (``docs/model.md``, "Orbit targets")."""
    p = params[CL_SEMI_LATUS]
    e = params[CL_ECCENTRICITY]
    root = math.sqrt(mu / p)
    rate_now = now.vh / now.r
    anomaly = argument_of_latitude_rad + tgo_s * rate_now - params[CL_PERIGEE_ARGUMENT]
    for _ in range(2):  # the rate at the aim depends on the aim
        radius = p / (1.0 + e * math.cos(anomaly))
        rate_aim = root * (1.0 + e * math.cos(anomaly)) / radius
        anomaly = (argument_of_latitude_rad + 0.5 * tgo_s * (rate_now + rate_aim)
                   - params[CL_PERIGEE_ARGUMENT])
    ring = 1.0 + e * math.cos(anomaly)
    radius = p / ring
    vh = root * ring
    return Nav(radius, root * e * math.sin(anomaly), vh, radius * vh)


@kernel
def update(t_s, s, params, gstate, accel_now, guide, planet):
    """One guidance cycle at time t: re-solve A, B (and C, D out of plane) and T from the
    navigated state.

    ``s`` is the kernel state tuple (physics.state), Earth-relative; guidance works with the
    inertial radial and horizontal speeds (and, steering out of plane, the distance from the
    target plane and its rate). ``accel_now`` is the sensed acceleration, m/s^2; ``guide``
    the trajectory's Guide bundle, ``planet`` physics.state.Planet. Returns True when a new
    solution replaced the command. The command is kept (the last good solution flies on)
    when the solution is not finite, and when the time-to-go did not converge once a
    converged solution exists; the first cycle flies what it found, there being nothing
    better to hold.
    """
    gstate[GS_NEXT] = t_s + params[CL_CYCLE]
    if gstate[GS_ACTIVE] != 0.0:
        predicted = gstate[GS_TGO] - (t_s - gstate[GS_T_CYCLE])
        if gstate[GS_FROZEN] != 0.0 or predicted < params[CL_FREEZE]:
            gstate[GS_FROZEN] = 1.0
            return False
    if gstate[GS_ACTIVE] != 0.0 and not _burn_as_planned(t_s, accel_now, guide):
        gstate[GS_HELD] += 1.0
        return False  # staging off its nominal time: the last solution flies on
    lat = s[state.LATITUDE]
    r = planet.radius_m + s[state.ALTITUDE]
    v = s[state.SPEED]
    gamma = s[state.FLIGHT_PATH_ANGLE]
    psi = s[state.HEADING]
    omega_radps = planet.rotation_rate_radps
    mu = planet.mu_m3ps2
    vr = v * math.sin(gamma)
    east = v * math.cos(gamma) * math.cos(psi) + omega_radps * r * math.cos(lat)
    north = v * math.cos(gamma) * math.sin(psi)
    plane = Plane(False, 0.0, 0.0, 0.0)
    u_now = 0.0
    if steers_out_of_plane(params):
        lam = s[state.LONGITUDE] + params[CL_SIDEREAL_OFFSET] + omega_radps * t_s
        n_e, n_n, n_u = normal_enu(lam, lat, params)
        vh = (east * n_n - north * n_e) / math.sqrt(n_e * n_e + n_n * n_n)
        z = r * n_u
        plane = Plane(True, z, east * n_e + north * n_n + vr * n_u, -mu * z / (r * r * r))
        u_now = _argument_of_latitude_rad(lam, lat, params)
    else:
        vh = math.sqrt(east * east + north * north)
    orbit = params[CL_ORBIT] != 0.0
    integrated = params[CL_GRAVITY_INTEGRATED] != 0.0  # the radial model (``_solve``)
    now = Nav(r, vr, vh, r * vh)
    r_t = params[CL_TARGET_RADIUS]
    vh_t = params[CL_TARGET_HORIZONTAL_SPEED]
    aim = Nav(r_t, params[CL_TARGET_RADIAL_SPEED], vh_t, r_t * vh_t)
    end_s = guide.end_s
    exhaust_mps = guide.exhaust_mps
    passes = 1
    if gstate[GS_ACTIVE] != 0.0:
        tgo = gstate[GS_TGO] - (t_s - gstate[GS_T_CYCLE])
        iterations = CYCLE_ITERATIONS
        if orbit:
            aim = _orbit_aim(params, u_now, now, tgo, mu)
    else:
        if orbit:
            aim = _orbit_aim(params, u_now, now, 0.0, mu)
            passes = ORBIT_FIRST_PASSES
        # first guess: the ideal burn time of the speed still to gain
        dv = math.sqrt((aim.vh - vh) ** 2 + (aim.vr - vr) ** 2)
        j = 0
        for k in range(exhaust_mps.shape[0]):
            if exhaust_mps[k] > 0.0 and end_s[k] > t_s:
                j = k
                break
        tau0 = exhaust_mps[j] / accel_now
        tgo = tau0 * (1.0 - math.exp(-dv / exhaust_mps[j]))
        iterations = FIRST_ITERATIONS
    fr0 = np.nan
    frdot = np.nan
    fc0 = 0.0
    fcdot = 0.0
    used = 0
    converged = False
    for attempt in range(passes):
        if attempt > 0:
            aim = _orbit_aim(params, u_now, now, tgo, mu)  # re-aimed at the solved T
        converged = False
        # the residual R(T) grows with T: the trials on either side of its root bracket it
        lo = -1.0
        r_lo = 0.0
        hi = -1.0
        r_hi = 0.0
        for _ in range(iterations):
            n = _phases(t_s, tgo, accel_now, guide)
            if n == 0 or not tgo > 0.0:
                return False
            fr0, frdot, fc0, fcdot, residual, slope = _solve(
                tgo, n, guide.work, now, aim, mu, accel_now, plane, integrated)
            if residual < 0.0 and (lo < 0.0 or tgo > lo):
                lo, r_lo = tgo, residual
            elif residual > 0.0 and (hi < 0.0 or tgo < hi):
                hi, r_hi = tgo, residual
            step = residual / slope
            new = min(max(tgo - step, 0.5 * tgo), 1.5 * tgo + 1.0)
            used += 1
            converged = abs(new - tgo) < TGO_TOLERANCE_S
            tgo = new
            if converged:
                break
        if not converged and 0.0 < lo < hi:
            # Newton cycled (its slope leaves out how A and B change with T): close the bracket
            found, f0, fdot, c0, cdot, closed = _bracketed_tgo(t_s, lo, r_lo, hi, r_hi,
                                                               accel_now, guide, now, aim, mu,
                                                               plane, integrated)
            if closed and math.isfinite(f0) and math.isfinite(fdot):
                tgo, fr0, frdot, fc0, fcdot, converged = found, f0, fdot, c0, cdot, True
        if not math.isfinite(tgo):
            break
    if not (math.isfinite(fr0) and math.isfinite(frdot) and math.isfinite(tgo)
            and math.isfinite(fc0) and math.isfinite(fcdot)):
        return False
    gstate[GS_CYCLES] += 1.0
    if not converged:
        gstate[GS_UNCONVERGED] += 1.0
        if gstate[GS_ACTIVE] != 0.0:
            return False  # the last good solution flies on
    if abs(fr0) > 1.0:
        # an upper stage with thrust-to-weight below 1: the radial model asks for more than
        # straight-up thrust; the command is clipped until the solution is back in range
        gstate[GS_SATURATED] += 1.0
    gstate[GS_T_CYCLE] = t_s
    gstate[GS_FR0] = fr0
    gstate[GS_FRDOT] = frdot
    gstate[GS_FC0] = fc0
    gstate[GS_FCDOT] = fcdot
    gstate[GS_TGO] = tgo
    gstate[GS_ACTIVE] = 1.0
    gstate[GS_ITERATIONS] = used
    return True
