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
from robust_ascent.physics.guidance import pitch_angle_rad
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
    MASS,
    SPEED,
)

Rhs = namedtuple("Rhs", ["thrust_vac_n", "exit_area_m2", "mass_flow_kgps", "vertical",
                         "holding", "law", "params", "gstate", "tables", "cd_scale",
                         "cl_scale"])
"""The constants of the right-hand side during one flight segment, built once per segment
(physics.flight.segment_rhs): the burning engines' summed vacuum thrust, exit area and mass
flow (eq. 3-6), the vertical-rise and heading-hold flags, the guidance law (code, parameter
row, guidance state row), the batch's Tables, and the C_D and C_L factors of the trajectory
(1 for the nominal vehicle)."""


@inline_kernel
def forces_n(h, v, alpha, rhs):
    """(thrust T (eq. 3-4), drag D, lift L (eq. 7-10), N) at altitude h, speed v and angle of
    attack alpha."""
    tables = rhs.tables
    env = tables.env
    _, pressure, density, sound = atmosphere(h, tables.atm, env[ENV_ATMOSPHERE_SPACING_M])
    cd, cl = aero_coefficients_indexed(v / sound, alpha, tables)
    drag, lift = drag_lift_n(density, v, env[ENV_REFERENCE_AREA_M2], cd * rhs.cd_scale,
                             cl * rhs.cl_scale)
    thrust = (thrust_n(rhs.thrust_vac_n, rhs.exit_area_m2, pressure) if rhs.thrust_vac_n > 0.0
              else 0.0)
    return thrust, drag, lift


@kernel
def derivatives(t_s, s, rhs):
    """Time derivatives of the state s = (lambda, tau, h, V, gamma, psi, m) by eq. (1) at time
    t_s, and the pitch theta(t) (eq. 2 or the law's): an 8-tuple, SI units and radians."""
    lat = s[LATITUDE]
    h = s[ALTITUDE]
    v = s[SPEED]
    gamma = s[FLIGHT_PATH_ANGLE]
    psi = s[HEADING]
    env = rhs.tables.env
    earth_radius = env[ENV_EARTH_RADIUS_M]
    omega = env[ENV_ROTATION_RATE_RADPS]
    r = earth_radius + h
    inv_r = 1.0 / r
    inv_m = 1.0 / s[MASS]
    theta = pitch_angle_rad(rhs.law, rhs.params, rhs.gstate, t_s)
    alpha = 0.0 if rhs.vertical else theta - gamma
    thrust, drag, lift = forces_n(h, v, alpha, rhs)
    g = gravity_mps2(r, env[ENV_SURFACE_GRAVITY_MPS2], earth_radius)

    sin_g = math.sin(gamma)
    cos_g = math.cos(gamma)
    sin_t = math.sin(lat)
    cos_t = math.cos(lat)
    sin_p = math.sin(psi)
    cos_p = math.cos(psi)
    sin_a = math.sin(alpha)
    cos_a = math.cos(alpha)
    rw2 = r * omega * omega

    dv = ((thrust * cos_a - drag) * inv_m - g * sin_g
          + rw2 * cos_t * (cos_t * sin_g - sin_t * cos_g * sin_p))
    dh = v * sin_g
    dm = -rhs.mass_flow_kgps
    if rhs.vertical:
        return 0.0, 0.0, dh, dv, 0.0, 0.0, dm, theta

    inv_v = 1.0 / v
    inv_cos_t = 1.0 / cos_t
    horizontal = v * cos_g * inv_r  # V cos(gamma) / r
    normal = thrust * sin_a + lift  # times cos(mu) = 1
    dgamma = ((normal * inv_m - g * cos_g) * inv_v + horizontal + 2.0 * omega * cos_t * cos_p
              + rw2 * inv_v * cos_t * (cos_t * cos_g + sin_t * sin_g * sin_p))
    if rhs.holding:
        dpsi = 0.0
    else:
        # the lift/thrust term carries sin(mu) = 0
        inv_cos_g = 1.0 / cos_g
        dpsi = (-horizontal * sin_t * inv_cos_t * cos_p
                + 2.0 * omega * (cos_t * sin_g * inv_cos_g * sin_p - sin_t)
                - rw2 * inv_v * inv_cos_g * cos_t * sin_t * cos_p)
    dlon = horizontal * cos_p * inv_cos_t
    dlat = horizontal * sin_p
    return dlon, dlat, dh, dv, dgamma, dpsi, dm, theta


@kernel
def sensed_acceleration_mps2(t_s, s, rhs):
    """|T + D + L| / m: what an accelerometer measures (eq. 1's non-gravitational forces)."""
    alpha = pitch_angle_rad(rhs.law, rhs.params, rhs.gstate, t_s) - s[FLIGHT_PATH_ANGLE]
    thrust, drag, lift = forces_n(s[ALTITUDE], s[SPEED], alpha, rhs)
    along = thrust * math.cos(alpha) - drag
    normal = thrust * math.sin(alpha) + lift
    return math.sqrt(along * along + normal * normal) / s[MASS]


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
