"""Terminal state in the inertial frame and the injection orbit (two-body, mu = g0 r0^2).

The gravitational parameter is the one eq. (11) implies, mu = g0 r0^2, so the orbit is the
one the model itself would fly after injection. Inputs are arrays in SI units and radians.
"""

from __future__ import annotations

import numpy as np


def local_frame(lon_rad: np.ndarray, lat_rad: np.ndarray) -> tuple[np.ndarray, ...]:
    """Unit vectors east, north, up (ECEF components, shape (..., 3)) at lon, lat."""
    sl, cl = np.sin(lon_rad), np.cos(lon_rad)
    st, ct = np.sin(lat_rad), np.cos(lat_rad)
    zero = np.zeros_like(sl)
    east = np.stack([-sl, cl, zero], axis=-1)
    north = np.stack([-st * cl, -st * sl, ct], axis=-1)
    up = np.stack([ct * cl, ct * sl, st], axis=-1)
    return east, north, up


def cartesian_state(
    lon_rad: np.ndarray,
    lat_rad: np.ndarray,
    altitude_m: np.ndarray,
    speed_mps: np.ndarray,
    gamma_rad: np.ndarray,
    psi_rad: np.ndarray,
    earth_radius_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """ECEF position and Earth-relative velocity from eq. (1)'s spherical state.

    psi is measured from east towards north (the convention of eq. 1).
    """
    east, north, up = local_frame(lon_rad, lat_rad)
    r = (earth_radius_m + altitude_m)[..., None] * up
    cg = np.cos(gamma_rad)[..., None]
    v = speed_mps[..., None] * (
        cg * np.cos(psi_rad)[..., None] * east
        + cg * np.sin(psi_rad)[..., None] * north
        + np.sin(gamma_rad)[..., None] * up
    )
    return r, v


def inertial_velocity(
    r_m: np.ndarray, v_rel_mps: np.ndarray, rotation_rate_radps: float
) -> np.ndarray:
    """v_I = v_rel + omega x r, in the inertial frame aligned with ECEF at this instant."""
    omega = np.array([0.0, 0.0, rotation_rate_radps])
    return v_rel_mps + np.cross(omega, r_m)


def to_inertial(r_m: np.ndarray, v_inertial_mps: np.ndarray, angle_rad: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Position and inertial velocity rotated from the frame aligned with ECEF at this
    instant into the inertial frame of right ascension: about z by ``angle_rad`` (N,), the
    inertial longitude of the prime meridian then."""
    c = np.cos(angle_rad)
    s = np.sin(angle_rad)

    def rotate(x: np.ndarray) -> np.ndarray:
        return np.stack([c * x[..., 0] - s * x[..., 1], s * x[..., 0] + c * x[..., 1],
                         x[..., 2]], axis=-1)

    return rotate(r_m), rotate(v_inertial_mps)


def orbit_elements(
    r_m: np.ndarray, v_inertial_mps: np.ndarray, mu_m3ps2: float, earth_radius_m: float
) -> dict[str, np.ndarray]:
    """The osculating orbit: perigee and apogee altitude (km), eccentricity, inclination
    (deg), semi-major axis (km; negative for a hyperbola), right ascension of the ascending
    node, argument of perigee and true anomaly (deg, 0-360) (Vallado, Fundamentals of
    Astrodynamics and Applications, 4th ed., algorithm 9). The node is measured in the frame
    of ``r_m`` (``to_inertial`` for right ascension); the argument of perigee and the true
    anomaly in the orbit's plane, whatever the frame's rotation about z. Angles undefined by
    the orbit (a node at zero inclination, a perigee of a circle) are NaN. A hyperbolic or
    parabolic orbit has an infinite apogee.
    """
    r = np.linalg.norm(r_m, axis=-1)
    h_vec = np.cross(r_m, v_inertial_mps)
    h = np.linalg.norm(h_vec, axis=-1)
    e_vec = np.cross(v_inertial_mps, h_vec) / mu_m3ps2 - r_m / r[..., None]
    e = np.linalg.norm(e_vec, axis=-1)
    speed2 = np.sum(v_inertial_mps * v_inertial_mps, axis=-1)
    node_vec = np.stack([-h_vec[..., 1], h_vec[..., 0], np.zeros_like(h)], axis=-1)
    node_norm = np.linalg.norm(node_vec, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = h * h / mu_m3ps2  # semi-latus rectum: valid for every conic
        perigee = p / (1.0 + e) - earth_radius_m
        apogee = np.where(e < 1.0, p / (1.0 - e) - earth_radius_m, np.inf)
        inclination = np.degrees(np.arccos(np.clip(h_vec[..., 2] / h, -1.0, 1.0)))
        semi_major = 1.0 / (2.0 / r - speed2 / mu_m3ps2)
        defined_node = node_norm > 1e-12 * h
        node = np.where(defined_node,
                        np.degrees(np.arctan2(node_vec[..., 1], node_vec[..., 0])) % 360.0,
                        np.nan)
        n_hat = node_vec / node_norm[..., None]
        m_hat = np.cross(h_vec / h[..., None], n_hat)  # 90 deg along the orbit from the node
        perigee_angle = np.degrees(np.arctan2(np.sum(e_vec * m_hat, axis=-1),
                                              np.sum(e_vec * n_hat, axis=-1))) % 360.0
        latitude_angle = np.degrees(np.arctan2(np.sum(r_m * m_hat, axis=-1),
                                               np.sum(r_m * n_hat, axis=-1))) % 360.0
        circular = e < 1e-10
        argp = np.where(defined_node & ~circular, perigee_angle, np.nan)
        anomaly = np.where(defined_node & ~circular, (latitude_angle - perigee_angle) % 360.0,
                           np.nan)
    return {
        "perigee_altitude_km": perigee / 1000.0,
        "apogee_altitude_km": apogee / 1000.0,
        "eccentricity": e,
        "inclination_deg": inclination,
        "semi_major_axis_km": semi_major / 1000.0,
        "node_deg": node,
        "argument_of_perigee_deg": argp,
        "true_anomaly_deg": anomaly,
    }


def argument_of_latitude_rad(r_m: np.ndarray, normal: tuple[float, float, float]
                             ) -> np.ndarray:
    """Angle of positions r (inertial, (N, 3)) from the ascending node of the plane with unit
    normal ``normal``, measured in that plane, rad."""
    n = np.asarray(normal, dtype=float)
    node = np.array([-n[1], n[0], 0.0])
    node /= np.linalg.norm(node)
    across = np.cross(n, node)
    return np.arctan2(r_m @ across, r_m @ node)


def orbit_state_at(anomaly_rad: np.ndarray, semi_latus_m: float, eccentricity: float,
                   mu_m3ps2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(radius m, speed m/s, flight-path angle rad) on an orbit at true anomaly nu:
    r = p / (1 + e cos nu), v^2 = mu (2 / r - 1 / a), tan(gamma) = e sin nu / (1 + e cos nu)."""
    ring = 1.0 + eccentricity * np.cos(anomaly_rad)
    radius = semi_latus_m / ring
    inv_a = (1.0 - eccentricity**2) / semi_latus_m
    speed = np.sqrt(mu_m3ps2 * (2.0 / radius - inv_a))
    return radius, speed, np.arctan2(eccentricity * np.sin(anomaly_rad), ring)
