"""Final conditions of the optimal ascent: a state (altitude, speed, flight-path angle) or an
orbit (its conic, plane and argument of perigee), as the mission's target gives them.

Each condition is written scaled to order one (lengths over the Earth's radius R, speeds over
the circular speed at R, angular momentum over their product) so that IPOPT's tolerances mean
the same in every row. Orbit conditions use the angular momentum h = r x v and the
eccentricity vector e = v x h / mu - r / |r| (Vallado, Fundamentals of Astrodynamics and
Applications, 4th ed., 2013, sec. 2.4): |h|^2 = mu p fixes the semi-latus rectum; with a node,
h = sqrt(mu p) W fixes the plane as well (W the plane's unit normal); with an argument of
perigee, e.P = e and e.Q = 0 fix the eccentricity vector in the plane (P towards perigee,
Q = W x P), the injection point free; without one the flight injects at perigee: |r| = r_p and
r.v = 0.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from robust_ascent.config.models import Config, OrbitTarget
from robust_ascent.optimal.model import SymbolicModel
from robust_ascent.optimal.transcription import Target


def target_of(config: Config) -> Target:
    """The final conditions of the configured mission's target."""
    target = config.mission.target
    if target.orbit is not None:
        return _orbit_conditions(target.orbit)
    altitude = target.altitude_m
    speed = target.speed_mps
    sin_gamma = math.sin(math.radians(target.flight_path_angle_deg))
    relative = target.velocity_frame == "relative"

    def conditions(r: Any, v: Any, model: SymbolicModel, slack: Any
                   ) -> tuple[list[Any], list[float], list[float]]:
        unit_length = model.earth_radius_m
        unit_speed = math.sqrt(model.mu_m3ps2 / unit_length)
        velocity = model.relative_velocity(r, v) if relative else v
        radius = ca.norm_2(r)
        speed_now = ca.norm_2(velocity)
        reach = speed if slack is None else speed - slack * unit_speed
        rows = [(radius - model.earth_radius_m - altitude) / unit_length,
                (speed_now - reach) / unit_speed,
                ca.dot(r, velocity) / (radius * speed_now) - sin_gamma]
        return rows, [0.0] * 3, [0.0] * 3

    return conditions


def slack_bound(config: Config) -> float:
    """The largest shortfall a target may take (its slack's unit, optimal.transcription): a
    circular speed of speed, or of an orbit's apogee what brings it down to its perigee."""
    orbit = config.mission.target.orbit
    if orbit is None:
        return 1.0
    r_perigee, r_apogee = orbit.radii_m(config.earth.radius_m)
    return max((r_apogee - r_perigee) / config.earth.radius_m, 0.0)


def _orbit_conditions(orbit: OrbitTarget) -> Target:
    def conditions(r: Any, v: Any, model: SymbolicModel, slack: Any
                   ) -> tuple[list[Any], list[float], list[float]]:
        mu = model.mu_m3ps2
        unit_length = model.earth_radius_m
        unit_h = math.sqrt(mu * unit_length)
        # the apogee may fall short by the slack (Earth radii), the perigee held: the nearest
        # reachable orbit of the same plane, perigee and line of apsides
        r_perigee, r_apogee = orbit.radii_m(model.earth_radius_m)
        if slack is not None:
            r_apogee = r_apogee - slack * unit_length
        eccentricity = (r_apogee - r_perigee) / (r_apogee + r_perigee)
        semi_latus = 2.0 * r_apogee * r_perigee / (r_apogee + r_perigee)
        h = ca.cross(r, v)
        h_target = ca.sqrt(mu * semi_latus)
        normal = orbit.plane_normal()
        rows: list[Any] = []
        if normal is not None:
            rows.append((h - h_target * ca.DM(normal)) / unit_h)
        else:
            rows.append((ca.sumsqr(h) - mu * semi_latus) / unit_h ** 2)
            if orbit.inclination_deg is not None:
                cos_i = math.cos(math.radians(orbit.inclination_deg))
                rows.append((h[2] - h_target * cos_i) / unit_h)
        if orbit.free_injection and normal is not None:
            assert orbit.node_deg is not None and orbit.inclination_deg is not None
            assert orbit.argument_of_perigee_deg is not None
            e_vec = ca.cross(v, h) / mu - r / ca.norm_2(r)
            p_dir, q_dir = _perifocal(orbit.node_deg, orbit.inclination_deg,
                                      orbit.argument_of_perigee_deg)
            rows.append(ca.dot(e_vec, ca.DM(p_dir)) - eccentricity)
            rows.append(ca.dot(e_vec, ca.DM(q_dir)))
        else:
            rows.append((ca.norm_2(r) - r_perigee) / unit_length)
            rows.append(ca.dot(r, v) / unit_h)
        return [ca.vertcat(*rows)], [0.0], [0.0]

    return conditions


def _perifocal(node_deg: float, inclination_deg: float, perigee_deg: float
               ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(P, Q): unit vectors towards perigee and 90 deg ahead of it in the orbit's plane."""
    node = math.radians(node_deg)
    inc = math.radians(inclination_deg)
    argp = math.radians(perigee_deg)
    cn, sn, ci, si = math.cos(node), math.sin(node), math.cos(inc), math.sin(inc)
    cw, sw = math.cos(argp), math.sin(argp)
    p = (cn * cw - sn * sw * ci, sn * cw + cn * sw * ci, sw * si)
    q = (-cn * sw - sn * cw * ci, -sn * sw + cn * cw * ci, cw * si)
    return p, q
