"""Equations of motion, eq. (1): a variable-mass point over a rotating spherical Earth.

The state is physics.state's tuple (lambda, tau, h, V, gamma, psi, m). The velocity roll angle
mu and gimbal angle delta are zero, as in the paper, so lift and thrust act in the vertical
plane of the velocity.

Two numerical conventions, both needed because eq. (1) divides by V and by cos(gamma)
(docs/model.md, "Vertical rise and heading hold"):
- ``vertical``: during 0 <= t <= t0 the vehicle rises along the local vertical; only h, V and
  m evolve, with gamma = 90 deg and psi at the launch heading.
- ``holding``: after t0, psi is held while gamma is above the hold angle (89 deg by default).

The right-hand side is written for speed: eq. (1)'s eleven divisions become five shared
reciprocals (1/r, 1/m, 1/V, 1/cos(tau), 1/cos(gamma)), V cos(gamma) / r is formed once for the
gamma, psi, lambda and tau equations, and each angle's sine and cosine are taken once
(divisions are slow on current CPUs); gravity (eq. 11), thrust (eq. 3-4) and drag and lift
(eq. 7-8) are the functions of their own modules. tests/eom_oracle.py keeps eq. (1) term by term as
printed, and a test holds the two within rounding.
"""

import math
from collections import namedtuple

from robust_ascent.physics.aerodynamics import aero_coefficients_indexed, drag_lift_n
from robust_ascent.physics.atmosphere import atmosphere
from robust_ascent.physics.gravity import gravity_mps2
from robust_ascent.physics.guidance import (
    STEERING_SIZE,
    TABULATED,
    law_pitch_rad,
    steering_rad,
    tabulated_direction_rad,
    yaws,
)
from robust_ascent.physics.jit import inline_kernel, kernel
from robust_ascent.physics.propulsion import thrust_n
from robust_ascent.physics.state import (
    ALTITUDE,
    ENV_ATMOSPHERE_SPACING_M,
    ENV_EARTH_RADIUS_M,
    ENV_REFERENCE_AREA_M2,
    ENV_ROTATION_RATE_RADPS,
    ENV_SURFACE_GRAVITY_MPS2,
    FLIGHT_PATH_ANGLE,
    HEADING,
    LATITUDE,
    LONGITUDE,
    MASS,
    SPEED,
)

Rhs = namedtuple("Rhs", ["thrust_vac_n", "exit_area_m2", "mass_flow_kgps", "vertical",
                         "holding", "law", "cd_scale", "cl_scale", "alpha_max_rad",
                         "alpha_min_q_pa", "q_alpha_max_parad", "segment_start_s"])
"""The constants of the right-hand side during one flight segment, built once per segment
(physics.flight.segment_rhs): the burning engines' summed vacuum thrust, exit area and mass
flow (eq. 3-6), the vertical-rise and heading-hold flags, the guidance law's code
(physics.guidance), the C_D and C_L factors of the trajectory (1 for the nominal vehicle),
and the attitude limits (``flown_alpha_rad``; inf: none): |alpha| at most alpha_max_rad
where q >= alpha_min_q_pa, and q |alpha| at most q_alpha_max_parad (Pa rad), and when the
segment starts (s: a steering table's jump at a segment's end belongs to the next one).

Scalars only. The right-hand side's other inputs travel beside it, each as it is cheapest for
numba: the law's state (``law_state``, one tuple of floats: physics.guidance.law_state) and
the batch's Tables, whose arrays a kernel takes out once and hands on one by one. An array in
a bundle passed to an inlined function, or a tuple inside the bundle, is copied and counted on
every call: measured on the right-hand side alone, 310 ns an evaluation this way against
440-780 ns with the tables or the law's rows inside the bundle (and 380 ns for the form before,
which took every quantity as its own argument)."""


@inline_kernel
def forces_n(speed_mps, pressure_pa, density_kgpm3, cd, cl, reference_area_m2, rhs):
    """(thrust T (eq. 3-4), drag D, lift L (eq. 7-8), N) in air of that pressure and density,
    with the tabulated coefficients cd, cl (scaled by the trajectory's factors here)."""
    drag, lift = drag_lift_n(density_kgpm3, speed_mps, reference_area_m2, cd * rhs.cd_scale,
                             cl * rhs.cl_scale)
    thrust = (thrust_n(rhs.thrust_vac_n, rhs.exit_area_m2, pressure_pa) if rhs.thrust_vac_n > 0.0
              else 0.0)
    return thrust, drag, lift


@inline_kernel
def flown_alpha_rad(commanded_rad, q_pa, rhs):
    """The angle of attack flown for a commanded one, within the attitude limits: the
    vehicle's attitude control keeps |alpha| <= alpha_max where the dynamic pressure q is at
    least alpha_min_q_pa, and q |alpha| <= q_alpha_max (the structural load), whatever the
    law commands. Exactly the command when no limit is set (the limits are inf)."""
    limit = rhs.alpha_max_rad if q_pa >= rhs.alpha_min_q_pa else math.inf
    if q_pa > 0.0:
        limit = min(limit, rhs.q_alpha_max_parad / q_pa)
    return min(max(commanded_rad, -limit), limit)


@inline_kernel
def _yawing(rhs, law_state):
    """Whether this evaluation flies a thrust with yaw (the in-plane laws never do: their
    arithmetic is that of eq. (1) as before)."""
    return not rhs.vertical and yaws(rhs.law, law_state[STEERING_SIZE:])


@inline_kernel
def axis_in_velocity_frame(theta_rad, chi_rad, gamma_rad, psi_rad):
    """The thrust axis of pitch theta and azimuth chi (from east towards north) in the
    velocity frame of (gamma, psi): components along the velocity, along the normal in its
    vertical plane (up side) and along the horizontal normal towards increasing psi. In the
    vertical plane (chi = psi) they are (cos alpha, sin alpha, 0), alpha = theta - gamma."""
    ct = math.cos(theta_rad)
    st = math.sin(theta_rad)
    d = chi_rad - psi_rad
    cd = math.cos(d)
    sg = math.sin(gamma_rad)
    cg = math.cos(gamma_rad)
    return ct * cg * cd + st * sg, -ct * sg * cd + st * cg, ct * math.sin(d)


@kernel
def attitude_out_of_plane(t_s, s, rhs, law_state, tables):
    """``attitude`` of a law whose thrust has a yaw (physics.guidance.yaws), and the axis in
    the velocity frame: (pitch flown, total angle of attack acos(u_v) >= 0, q, pressure,
    density, sound, u_v, u_n, u_l). An attitude limit turns the axis towards the velocity in
    the plane of the two (``flown_alpha_rad``). Compiled once and called, not inlined: only
    the 3-D and tabulated laws take this branch, and the in-plane laws' kernels stay their
    size."""
    v = s[SPEED]
    gamma = s[FLIGHT_PATH_ANGLE]
    env = tables.env
    _, pressure, density, sound = atmosphere(s[ALTITUDE], tables.atm,
                                             env[ENV_ATMOSPHERE_SPACING_M])
    q = 0.5 * density * v * v
    if rhs.law == TABULATED:
        theta, chi = tabulated_direction_rad(t_s, tables.steering, rhs.segment_start_s)
    else:
        theta, chi = steering_rad(law_state, t_s, s[LONGITUDE], s[LATITUDE],
                                  env[ENV_ROTATION_RATE_RADPS])
    u_v, u_n, u_l = axis_in_velocity_frame(theta, chi, gamma, s[HEADING])
    alpha = math.acos(min(1.0, max(-1.0, u_v)))
    flown = flown_alpha_rad(alpha, q, rhs)
    if flown != alpha and alpha == alpha:  # clipped (not NaN)
        scale = math.sin(flown) / math.sqrt(u_n * u_n + u_l * u_l)
        u_v = math.cos(flown)
        u_n *= scale
        u_l *= scale
        alpha = flown
        theta = math.asin(min(1.0, max(-1.0, u_v * math.sin(gamma) + u_n * math.cos(gamma))))
    return theta, alpha, q, pressure, density, sound, u_v, u_n, u_l


@kernel
def forces_out_of_plane(s, rhs, law_state, tables, t_s):
    """(along the velocity, along its vertical normal, lateral) thrust + aerodynamic force,
    N, the pitch flown, and the total angle of attack, thrust, drag and lift (N), for a law
    whose thrust has a yaw: thrust along the axis, drag against the velocity, lift
    C_L(M, alpha) along the axis's part normal to the velocity (the plane of the total angle
    of attack; bank angle mu = 0 in that plane)."""
    theta, alpha, _, pressure, density, sound, u_v, u_n, u_l = attitude_out_of_plane(
        t_s, s, rhs, law_state, tables)
    v = s[SPEED]
    cd, cl = aero_coefficients_indexed(v / sound, alpha, tables.mach_grid, tables.mach_index,
                                       tables.alpha_grid_deg, tables.alpha_index, tables.aero,
                                       tables.mach_cubic)
    thrust, drag, lift = forces_n(v, pressure, density, cd, cl,
                                  tables.env[ENV_REFERENCE_AREA_M2], rhs)
    side = math.sqrt(u_n * u_n + u_l * u_l)
    lift_n = lift * u_n / side if side > 0.0 else 0.0
    lift_l = lift * u_l / side if side > 0.0 else 0.0
    return (thrust * u_v - drag, thrust * u_n + lift_n, thrust * u_l + lift_l, theta, alpha,
            thrust, drag, lift)


@inline_kernel
def attitude(t_s, s, rhs, law_state, tables):
    """(pitch theta flown, angle of attack alpha = theta - gamma, dynamic pressure q Pa, and
    the atmosphere's pressure, density and speed of sound) at time t and state s: the law's
    command (eq. 2 or the law's) within the attitude limits; alpha is 0 in the vertical
    rise. A law with yaw reports its total angle of attack (``attitude_out_of_plane``)."""
    if _yawing(rhs, law_state):
        theta, alpha, q, pressure, density, sound, _, _, _ = attitude_out_of_plane(
            t_s, s, rhs, law_state, tables)
        return theta, alpha, q, pressure, density, sound
    v = s[SPEED]
    gamma = s[FLIGHT_PATH_ANGLE]
    _, pressure, density, sound = atmosphere(s[ALTITUDE], tables.atm,
                                             tables.env[ENV_ATMOSPHERE_SPACING_M])
    q = 0.5 * density * v * v
    theta = law_pitch_rad(rhs.law, law_state, t_s)
    if rhs.vertical:
        return theta, 0.0, q, pressure, density, sound
    commanded = theta - gamma
    alpha = flown_alpha_rad(commanded, q, rhs)
    if alpha != commanded and commanded == commanded:  # clipped (not NaN)
        theta = gamma + alpha
    return theta, alpha, q, pressure, density, sound


@kernel
def sampled_attitude(t_s, s, rhs, law_state, tables):
    """What the flight records of its attitude at a sample (a step's end, a history row):
    (pitch flown, angle of attack, q, yaw), the angle of attack the total one and the yaw
    the thrust's azimuth less the velocity's heading for a law with yaw (0 otherwise).
    Compiled once and called: the flight loop samples at five places, and inlined there the
    attitude's every branch would be compiled five times over."""
    if _yawing(rhs, law_state):
        theta, alpha, q, _, _, _, u_v, u_n, u_l = attitude_out_of_plane(t_s, s, rhs,
                                                                        law_state, tables)
        gamma = s[FLIGHT_PATH_ANGLE]
        return theta, alpha, q, math.atan2(u_l, u_v * math.cos(gamma)
                                           - u_n * math.sin(gamma))
    theta, alpha, q, _, _, _ = attitude(t_s, s, rhs, law_state, tables)
    return theta, alpha, q, 0.0


@inline_kernel
def _rates(s, rhs, env, along_n, normal_n, lateral_n, theta):
    """Eq. (1) from the forces along V, normal to it in the vertical plane and lateral (N):
    the 8-tuple of ``derivatives``. In the vertical rise only h, V and m change; while the
    heading is held d(psi)/dt = 0 (physics.eom's module docstring). An in-plane thrust gives
    lateral_n = 0, whose term is then exactly 0 (the bitwise in-plane equations)."""
    lat = s[LATITUDE]
    v = s[SPEED]
    gamma = s[FLIGHT_PATH_ANGLE]
    psi = s[HEADING]
    earth_radius = env[ENV_EARTH_RADIUS_M]
    omega = env[ENV_ROTATION_RATE_RADPS]
    r = earth_radius + s[ALTITUDE]
    inv_r = 1.0 / r
    inv_m = 1.0 / s[MASS]
    g = gravity_mps2(r, env[ENV_SURFACE_GRAVITY_MPS2], earth_radius)
    sin_g = math.sin(gamma)
    cos_g = math.cos(gamma)
    sin_t = math.sin(lat)
    cos_t = math.cos(lat)
    sin_p = math.sin(psi)
    cos_p = math.cos(psi)
    rw2 = r * omega * omega

    dv = (along_n * inv_m - g * sin_g
          + rw2 * cos_t * (cos_t * sin_g - sin_t * cos_g * sin_p))
    dh = v * sin_g
    dm = -rhs.mass_flow_kgps
    if rhs.vertical:
        return 0.0, 0.0, dh, dv, 0.0, 0.0, dm, theta

    inv_v = 1.0 / v
    inv_cos_t = 1.0 / cos_t
    horizontal = v * cos_g * inv_r  # V cos(gamma) / r
    dgamma = ((normal_n * inv_m - g * cos_g) * inv_v + horizontal + 2.0 * omega * cos_t * cos_p
              + rw2 * inv_v * cos_t * (cos_t * cos_g + sin_t * sin_g * sin_p))
    if rhs.holding:
        dpsi = 0.0
    else:
        inv_cos_g = 1.0 / cos_g
        dpsi = (lateral_n * inv_m * inv_v * inv_cos_g
                - horizontal * sin_t * inv_cos_t * cos_p
                + 2.0 * omega * (cos_t * sin_g * inv_cos_g * sin_p - sin_t)
                - rw2 * inv_v * inv_cos_g * cos_t * sin_t * cos_p)
    dlon = horizontal * cos_p * inv_cos_t
    dlat = horizontal * sin_p
    return dlon, dlat, dh, dv, dgamma, dpsi, dm, theta


@kernel
def derivatives_out_of_plane(t_s, s, rhs, law_state, tables):
    """``derivatives`` for a thrust with yaw: eq. (1) with the lateral force F_l in the
    heading equation, d(psi)/dt += F_l / (m V cos(gamma)) (Vinh, Busemann and Culp,
    Hypersonic and Planetary Entry Flight Mechanics, 1980, ch. 2: the bank angle's
    sin(mu) term, here the thrust's and lift's own lateral parts)."""
    along, normal, lateral, theta, _, _, _, _ = forces_out_of_plane(s, rhs, law_state, tables,
                                                                     t_s)
    return _rates(s, rhs, tables.env, along, normal, lateral, theta)


@inline_kernel
def _forces(t_s, s, rhs, law_state, tables):
    """(pitch flown, angle of attack, thrust, drag, lift), N, at time t and state s: the
    attitude, then eq. (3)-(10) (for a law with yaw, alpha is the total angle)."""
    v = s[SPEED]
    theta, alpha, _, pressure, density, sound = attitude(t_s, s, rhs, law_state, tables)
    cd, cl = aero_coefficients_indexed(v / sound, alpha, tables.mach_grid, tables.mach_index,
                                       tables.alpha_grid_deg, tables.alpha_index, tables.aero,
                                       tables.mach_cubic)
    thrust, drag, lift = forces_n(v, pressure, density, cd, cl,
                                  tables.env[ENV_REFERENCE_AREA_M2], rhs)
    return theta, alpha, thrust, drag, lift


@kernel
def derivatives(t_s, s, rhs, law_state, tables):
    """Time derivatives of the state s = (lambda, tau, h, V, gamma, psi, m) by eq. (1) at time
    t_s, and the pitch theta(t) (eq. 2 or the law's): an 8-tuple, SI units and radians. ``rhs``
    is the segment's Rhs, ``law_state`` the law's parameters and guidance state
    (physics.guidance.law_state), ``tables`` the batch's physics.state.Tables."""
    if _yawing(rhs, law_state):
        return derivatives_out_of_plane(t_s, s, rhs, law_state, tables)
    # written out, not through _forces: inlined here that measured 8-9 % slower (numba;
    # benchmarks/derived_outputs.py --only none against the parent commit, 2026-12-17)
    v = s[SPEED]
    env = tables.env
    theta, alpha, _, pressure, density, sound = attitude(t_s, s, rhs, law_state, tables)
    cd, cl = aero_coefficients_indexed(v / sound, alpha, tables.mach_grid, tables.mach_index,
                                       tables.alpha_grid_deg, tables.alpha_index, tables.aero,
                                       tables.mach_cubic)
    thrust, drag, lift = forces_n(v, pressure, density, cd, cl, env[ENV_REFERENCE_AREA_M2], rhs)
    # in the plane of V: the normal force times cos(mu) = 1, no lateral one (sin(mu) = 0)
    return _rates(s, rhs, env, thrust * math.cos(alpha) - drag,
                  thrust * math.sin(alpha) + lift, 0.0, theta)


@kernel
def accelerations_mps2(t_s, s, rhs, law_state, tables):
    """(sensed, axial), m/s^2, at time t and state s: |T + D + L| / m, what an accelerometer
    measures (eq. 1's non-gravitational forces), and (T - D cos(alpha) + L sin(alpha)) / m,
    the non-gravitational acceleration along the thrust axis (the longitudinal load factor
    times g0), alpha the total angle of attack flown. Drag lies along -V and lift normal to V
    in the plane of V and the axis, so their parts along the axis are -D cos(alpha) and
    L sin(alpha), in the plane or out of it. One compiled function for both: each inlined
    copy of the forces cost the first compile some ten seconds."""
    if _yawing(rhs, law_state):
        along, normal, lateral, _, alpha, thrust, drag, lift = forces_out_of_plane(
            s, rhs, law_state, tables, t_s)
        axial = (thrust - drag * math.cos(alpha) + lift * math.sin(alpha)) / s[MASS]
        return math.sqrt(along * along + normal * normal + lateral * lateral) / s[MASS], axial
    _, alpha, thrust, drag, lift = _forces(t_s, s, rhs, law_state, tables)
    axial = (thrust - drag * math.cos(alpha) + lift * math.sin(alpha)) / s[MASS]
    along = thrust * math.cos(alpha) - drag
    normal = thrust * math.sin(alpha) + lift
    return math.sqrt(along * along + normal * normal) / s[MASS], axial


@inline_kernel
def sensed_acceleration_mps2(t_s, s, rhs, law_state, tables):
    """|T + D + L| / m (``accelerations_mps2``)."""
    return accelerations_mps2(t_s, s, rhs, law_state, tables)[0]


@inline_kernel
def axial_acceleration_mps2(t_s, s, rhs, law_state, tables):
    """(T - D cos(alpha) + L sin(alpha)) / m (``accelerations_mps2``)."""
    return accelerations_mps2(t_s, s, rhs, law_state, tables)[1]


@inline_kernel
def inertial_speed_mps(s, earth_radius_m, omega_radps):
    """|v + omega x r| from the Earth-relative state (the frame of the speed targets)."""
    v = s[SPEED]
    cos_g = math.cos(s[FLIGHT_PATH_ANGLE])
    east = v * cos_g * math.cos(s[HEADING]) + omega_radps * (earth_radius_m + s[ALTITUDE]) \
        * math.cos(s[LATITUDE])
    north = v * cos_g * math.sin(s[HEADING])
    up = v * math.sin(s[FLIGHT_PATH_ANGLE])
    return math.sqrt(east * east + north * north + up * up)
