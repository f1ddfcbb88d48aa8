"""Eq. (1) term by term as the paper prints it: the oracle of the kernel's right-hand side.

physics.eom.derivatives arranges eq. (1) for speed (shared reciprocals, V cos(gamma) / r
formed once); this module writes every division of eq. (1) where the paper has it, with the
forces of eq. (3)-(11) from their own kernels and the aerodynamic coefficients by binary
search (physics.aerodynamics.aero_coefficients) rather than the kernel's O(1) index tables.
tests/physics/test_dopri5.py holds the two within rounding. Plain Python: it is a reference,
not a kernel.
"""

from __future__ import annotations

import math

from robust_ascent.physics import state
from robust_ascent.physics.aerodynamics import aero_coefficients, drag_lift_n
from robust_ascent.physics.atmosphere import atmosphere
from robust_ascent.physics.gravity import gravity_mps2
from robust_ascent.physics.guidance import law_pitch_rad
from robust_ascent.physics.propulsion import thrust_n


def derivatives(t_s, s, rhs, law_state, tables):
    """d/dt of (lambda, tau, h, V, gamma, psi, m) by eq. (1), and theta(t): as the kernel's."""
    lat, h, v = s[state.LATITUDE], s[state.ALTITUDE], s[state.SPEED]
    gamma, psi, m = s[state.FLIGHT_PATH_ANGLE], s[state.HEADING], s[state.MASS]
    env = tables.env
    earth_radius = env[state.ENV_EARTH_RADIUS_M]
    omega = env[state.ENV_ROTATION_RATE_RADPS]
    r = earth_radius + h
    theta = law_pitch_rad(rhs.law, law_state, t_s)
    alpha = 0.0 if rhs.vertical else theta - gamma
    _, pressure, density, sound = atmosphere(h, tables.atm, env[state.ENV_ATMOSPHERE_SPACING_M])
    if not rhs.vertical:
        # the attitude limits, as docs/model.md states them: the bounds that apply, the least
        q = 0.5 * density * v * v
        bounds = [rhs.alpha_max_rad] if q >= rhs.alpha_min_q_pa else []
        if q > 0.0:
            bounds.append(rhs.q_alpha_max_parad / q)
        bound = min(bounds, default=math.inf)
        if abs(alpha) > bound:
            alpha = math.copysign(bound, alpha)
            theta = gamma + alpha
    cd, cl = aero_coefficients(v / sound, alpha, tables.mach_grid, tables.alpha_grid_deg,
                               tables.aero, tables.mach_cubic)
    drag, lift = drag_lift_n(density, v, env[state.ENV_REFERENCE_AREA_M2], cd * rhs.cd_scale,
                             cl * rhs.cl_scale)
    thrust = (thrust_n(rhs.thrust_vac_n, rhs.exit_area_m2, pressure) if rhs.thrust_vac_n > 0.0
              else 0.0)
    g = gravity_mps2(r, env[state.ENV_SURFACE_GRAVITY_MPS2], earth_radius)

    dv = ((thrust * math.cos(alpha) - drag) / m - g * math.sin(gamma)
          + r * omega**2 * math.cos(lat) * (math.cos(lat) * math.sin(gamma)
                                            - math.sin(lat) * math.cos(gamma) * math.sin(psi)))
    dh = v * math.sin(gamma)
    dm = -rhs.mass_flow_kgps
    if rhs.vertical:
        return 0.0, 0.0, dh, dv, 0.0, 0.0, dm, theta
    dgamma = ((thrust * math.sin(alpha) + lift) / (m * v) - g * math.cos(gamma) / v
              + v * math.cos(gamma) / r + 2.0 * omega * math.cos(lat) * math.cos(psi)
              + r * omega**2 / v * math.cos(lat) * (math.cos(lat) * math.cos(gamma)
                                                    + math.sin(lat) * math.sin(gamma)
                                                    * math.sin(psi)))
    if rhs.holding:
        dpsi = 0.0
    else:
        dpsi = (-v / r * math.tan(lat) * math.cos(gamma) * math.cos(psi)
                + 2.0 * omega * (math.cos(lat) * math.tan(gamma) * math.sin(psi) - math.sin(lat))
                - r * omega**2 / (v * math.cos(gamma)) * math.cos(lat) * math.sin(lat)
                * math.cos(psi))
    dlon = v * math.cos(gamma) * math.cos(psi) / (r * math.cos(lat))
    dlat = v * math.cos(gamma) * math.sin(psi) / r
    return dlon, dlat, dh, dv, dgamma, dpsi, dm, theta
