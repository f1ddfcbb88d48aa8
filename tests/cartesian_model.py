"""An independent second formulation of the ascent model, in rotating Cartesian coordinates.

This module exists only to cross-check eq. (1) as transcribed in
``robust_ascent.physics.eom.derivatives`` (spherical coordinates, Vinh 1981). It shares with
the project only the *data* of the model (atmosphere table, aerodynamic table, flight plan);
the dynamics are written here from first principles and never call the spherical equations.

Formulation
-----------
State: ECEF position r = (x, y, z) (m), Earth-relative velocity v (m/s, ECEF components) and
mass m. The frame rotates at omega about +z. Newton's law in the rotating frame:

    dr/dt = v
    dv/dt = F/m + g_vec - 2 omega x v - omega x (omega x r),   g_vec = -g0 (R/|r|)^2 r_hat
    dm/dt = -mdot

with F = thrust + drag + lift. Local frame at longitude lambda, latitude tau:
e_E = (-sin l, cos l, 0), e_N = (-sin t cos l, -sin t sin l, cos t), e_U = r_hat. With
V = |v|, the flight-path angle is gamma = atan2(v.r_hat, |v_h|) (v_h the horizontal part of v),
the heading psi = atan2(v.e_N, v.e_E) (from east towards north), and the horizontal heading
vector e_h = cos(psi) e_E + sin(psi) e_N, so v = V (cos(gamma) e_h + sin(gamma) e_U).
The unit normal in the vertical plane of v, on the up side, is
n_hat = -sin(gamma) e_h + cos(gamma) e_U. With alpha = theta(t) - gamma:

    thrust = T (cos(alpha) v_hat + sin(alpha) n_hat),  drag = -D v_hat,  lift = L n_hat.

Vertical rise (t < t0): v stays along r_hat (so r_hat is fixed), alpha = 0, and only the
radial component a.r_hat of the acceleration above is kept (thrust and drag along r_hat,
gravity, the centrifugal term omega^2 |r| cos^2(tau); Coriolis and all lateral terms are dropped).

Heading hold (after t0 while gamma > hold angle): the heading psi is held at the launch value
psi_0. Let e_psi = -sin(psi) e_E + cos(psi) e_N = r_hat x e_h, the horizontal unit vector
normal to the vertical plane of v. Since v.e_psi = 0 identically,

    0 = d/dt (v.e_psi) = a.e_psi + v.(de_psi/dt),

and with psi constant the only change of e_psi comes from the frame moving over the sphere:
de_E/dt = lambda' (sin(tau) e_N - cos(tau) e_U), de_N/dt = -lambda' sin(tau) e_E - tau' e_U,
so v.(de_psi/dt) = -V cos(gamma) sin(tau) lambda' + V sin(gamma) (lambda' cos(tau) sin(psi)
- tau' cos(psi)). With lambda' = V cos(gamma) cos(psi) / (r cos(tau)) and
tau' = V cos(gamma) sin(psi) / r the second bracket vanishes, leaving the hold rule

    a.e_psi = V^2 cos^2(gamma) cos(psi) tan(tau) / r

(the along-e_psi part of the centripetal acceleration of a path of constant heading, e.g.
V_h^2 tan(tau) / r towards the pole for a due-east heading). The e_psi component of the
physical acceleration is replaced by this value; the v_hat and n_hat components are kept in
full (Coriolis and centrifugal included). During the hold e_h, n_hat and gamma are built from
psi_0 (gamma = atan2(v.r_hat, v.e_h)), which stays well defined at gamma = 90 deg where the
vertical plane of v is not. The hold is released, for the rest of the flight, when gamma
first falls through the hold angle (a terminal event of solve_ivp, then integration resumes).

Pitch program: the model evaluates the plan's open-loop guidance law itself, from the plan's
design rows (by the law's design names) and the end of its vertical rise t0 (the end of the
last vertical segment): eq. (2) ('paper'), eq. (2) with a free final pitch theta_f
('paper-final-pitch') and the linear-tangent law ('linear-tangent': eq. (2)'s first arc to
t1, then tan(theta) linear in time from tan(theta1) at t1 to tan(theta_f) at tf, continued
past tf), each written out again below.

Cut-off: where the plan arms a speed cut-off (``trajectories.cutoff``: kind, target value,
time armed), the flight ends when the speed reaches the target, watched after the vertical
rise from the time armed; the speed is computed here in ECEF, inertial v_rel + omega x r
(|v_rel| for a relative-frame target), and the crossing is a terminal event of the adaptive
integrator. The flight ends there with its propellant aboard (no mass drop at the cut-off);
a flight that reaches the last segment's end first is 'depleted'.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from robust_ascent.physics.aerodynamics import aero_coefficients
from robust_ascent.physics.atmosphere import atmosphere
from robust_ascent.physics.events import Event
from robust_ascent.physics.flight import CUTOFF_ARMED_AT, CUTOFF_KIND, CUTOFF_VALUE

ATOL = np.array([1e-7, 1e-7, 1e-7, 1e-10, 1e-10, 1e-10, 1e-7])
_HALF_PI = 0.5 * math.pi


def _first_arc(t: float, t0: float, t1: float, theta1: float) -> float:
    """Eq. (2) up to t1: vertical to t0, then quadratic from 90 deg to theta1 at t1."""
    if t <= t0:
        return _HALF_PI
    return (_HALF_PI - theta1) / (t1 - t0) ** 2 * (t1 - t) ** 2 + theta1


def pitch_angle(t: float, t0: float, t1: float, tf: float, theta1: float) -> float:
    """Eq. (2) of the paper (written out again here, independently of the package)."""
    if t <= t1:
        return _first_arc(t, t0, t1, theta1)
    return theta1 + theta1 / (tf - t1) * (t1 - t)


def final_pitch_angle(t: float, t0: float, t1: float, tf: float, theta1: float,
                      thetaf: float) -> float:
    """Eq. (2) with theta_f at tf instead of 0: linear from theta1 at t1 (continued past tf)."""
    if t <= t1:
        return _first_arc(t, t0, t1, theta1)
    return theta1 + (thetaf - theta1) * (t - t1) / (tf - t1)


def linear_tangent_angle(t: float, t0: float, t1: float, tf: float, theta1: float,
                         thetaf: float) -> float:
    """Eq. (2)'s first arc, then tan(theta) linear in t: tan(theta1) at t1, tan(theta_f) at tf."""
    if t <= t1:
        return _first_arc(t, t0, t1, theta1)
    tan1, tanf = math.tan(theta1), math.tan(thetaf)
    return math.atan(tan1 + (tanf - tan1) * (t - t1) / (tf - t1))


_PITCH_PROGRAMS = {
    "paper": (pitch_angle, ("t1_s", "tf_s", "theta1_deg")),
    "paper-final-pitch": (final_pitch_angle, ("t1_s", "tf_s", "theta1_deg", "thetaf_deg")),
    "linear-tangent": (linear_tangent_angle, ("t1_s", "tf_s", "theta1_deg", "thetaf_deg")),
}


def pitch_program(plan, i: int):
    """theta(t) of trajectory i: the plan's law evaluated here, from its design row.

    t0 is the end of the plan's vertical rise (the last vertical segment's end); the design
    row is read by the law's design names, angles converted from degrees.
    """
    name = plan.law.name
    if name not in _PITCH_PROGRAMS:
        raise NotImplementedError(f"the Cartesian model flies no '{name}' law")
    function, names = _PITCH_PROGRAMS[name]
    row = dict(zip(plan.law.design_names, (float(x) for x in plan.designs[i]), strict=True))
    vertical = np.flatnonzero(plan.segments.vertical[i])
    t0 = float(plan.segments.end[i, vertical[-1]])
    args = [t0] + [math.radians(row[n]) if n.endswith("_deg") else row[n] for n in names]
    return lambda t: function(t, *args)


def _local_frame(x: float, y: float, z: float):
    rho = math.hypot(x, y)
    r = math.sqrt(rho * rho + z * z)
    cl, sl = x / rho, y / rho
    ct, st = rho / r, z / r
    east = (-sl, cl, 0.0)
    north = (-st * cl, -st * sl, ct)
    up = (x / r, y / r, z / r)
    return r, ct, st, east, north, up


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


class _Model:
    """Right-hand side for one trajectory and one flight phase."""

    def __init__(self, plan, i: int, coriolis: bool = True, centrifugal: bool = True,
                 hold_rule: bool = True) -> None:
        tables, traj = plan.tables, plan.trajectories
        env = tables.env
        self.tables = tables
        self.coriolis = 2.0 if coriolis else 0.0
        self.centrifugal = 1.0 if centrifugal else 0.0
        self.hold_rule = hold_rule
        self.R = float(env[0])
        self.g0 = float(env[1])
        self.omega = float(env[2])
        self.S = float(env[3])
        self.spacing = float(env[4])
        self.cubic = bool(tables.mach_cubic)
        self.pitch = pitch_program(plan, i)
        self.cd_scale = float(traj.aero_scale[i, 0])
        self.cl_scale = float(traj.aero_scale[i, 1])
        self.psi0 = float(traj.initial[i, 5])
        # per segment / phase, set by ``configure``
        self.thrust_vac = self.exit_area = self.mdot = 0.0
        self.vertical = False
        self.holding = True

    def configure(self, thrust_vac: float, exit_area: float, mdot: float, vertical: bool,
                  holding: bool) -> None:
        self.thrust_vac = float(thrust_vac)
        self.exit_area = float(exit_area)
        self.mdot = float(mdot)
        self.vertical = vertical
        self.holding = holding

    def gamma(self, y: np.ndarray) -> float:
        _, _, _, east, north, up = _local_frame(y[0], y[1], y[2])
        v = (y[3], y[4], y[5])
        vr = _dot(v, up)
        if self.holding:
            cp, sp = math.cos(self.psi0), math.sin(self.psi0)
            eh = tuple(cp * east[k] + sp * north[k] for k in range(3))
            return math.atan2(vr, _dot(v, eh))
        ve, vn = _dot(v, east), _dot(v, north)
        return math.atan2(vr, math.hypot(ve, vn))

    def inertial_velocity(self, y: np.ndarray) -> tuple[float, float, float]:
        return inertial_velocity(y, self.omega)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        tables = self.tables
        x, yy, z, vx, vy, vz, m = (float(c) for c in y)
        r, ct, st, east, north, up = _local_frame(x, yy, z)
        v = (vx, vy, vz)
        speed = math.sqrt(vx * vx + vy * vy + vz * vz)
        h = r - self.R
        _, pressure, density, sound = atmosphere(h, tables.atm, self.spacing)
        thrust = self.thrust_vac - pressure * self.exit_area if self.thrust_vac > 0.0 else 0.0
        g = self.g0 * (self.R / r) ** 2
        w = self.omega

        if self.vertical:
            # along r_hat only: v_hat = r_hat, alpha = 0
            cd, _ = aero_coefficients(speed / sound, 0.0, tables.mach_grid,
                                      tables.alpha_grid_deg, tables.aero, self.cubic)
            drag = 0.5 * density * speed * speed * self.S * cd * self.cd_scale
            vr = _dot(v, up)
            sign = 1.0 if vr >= 0.0 else -1.0
            # centrifugal -omega x (omega x r) = omega^2 (x, y, 0); its radial part:
            centrifugal_r = self.centrifugal * w * w * (x * up[0] + yy * up[1])
            ar = (thrust - sign * drag) / m - g + centrifugal_r
            return np.array([vx, vy, vz, ar * up[0], ar * up[1], ar * up[2], -self.mdot])

        # local heading frame
        vr = _dot(v, up)
        if self.holding:
            cp, sp = math.cos(self.psi0), math.sin(self.psi0)
            eh = tuple(cp * east[k] + sp * north[k] for k in range(3))
            vh = _dot(v, eh)
        else:
            ve, vn = _dot(v, east), _dot(v, north)
            vh = math.hypot(ve, vn)
            eh = (ve * east[0] + vn * north[0], ve * east[1] + vn * north[1],
                  ve * east[2] + vn * north[2])
            eh = (eh[0] / vh, eh[1] / vh, eh[2] / vh)
            cp, sp = ve / vh, vn / vh
        gamma = math.atan2(vr, vh)
        sg, cg = math.sin(gamma), math.cos(gamma)
        vhat = tuple(cg * eh[k] + sg * up[k] for k in range(3))
        nhat = tuple(-sg * eh[k] + cg * up[k] for k in range(3))

        theta = self.pitch(t)
        alpha = theta - gamma
        cd, cl = aero_coefficients(speed / sound, alpha, tables.mach_grid,
                                   tables.alpha_grid_deg, tables.aero, self.cubic)
        qs = 0.5 * density * speed * speed * self.S
        drag = qs * cd * self.cd_scale
        lift = qs * cl * self.cl_scale
        f_v = (thrust * math.cos(alpha) - drag) / m
        f_n = (thrust * math.sin(alpha) + lift) / m

        # omega = (0, 0, w): Coriolis -2 w x v, centrifugal w^2 (x, y, 0)
        a = [f_v * vhat[k] + f_n * nhat[k] - g * up[k] for k in range(3)]
        cor, cen = self.coriolis * w, self.centrifugal * w * w
        a[0] += cor * vy + cen * x
        a[1] += -cor * vx + cen * yy

        if self.holding:
            epsi = (-sp * east[0] + cp * north[0], -sp * east[1] + cp * north[1],
                    -sp * east[2] + cp * north[2])
            required = speed * speed * cg * cg * cp * (st / ct) / r if self.hold_rule else 0.0
            delta = required - _dot(a, epsi)
            a = [a[k] + delta * epsi[k] for k in range(3)]

        return np.array([vx, vy, vz, a[0], a[1], a[2], -self.mdot])


def to_spherical(y: np.ndarray, earth_radius: float) -> np.ndarray:
    """[lambda, tau, h, V, gamma, psi, m] of a Cartesian state (x, y, z, vx, vy, vz, m)."""
    r, _, _, east, north, up = _local_frame(y[0], y[1], y[2])
    v = (y[3], y[4], y[5])
    ve, vn, vu = _dot(v, east), _dot(v, north), _dot(v, up)
    return np.array([
        math.atan2(y[1], y[0]),
        math.atan2(y[2], math.hypot(y[0], y[1])),
        r - earth_radius,
        math.sqrt(ve * ve + vn * vn + vu * vu),
        math.atan2(vu, math.hypot(ve, vn)),
        math.atan2(vn, ve),
        y[6],
    ])


def to_cartesian(state: np.ndarray, earth_radius: float) -> np.ndarray:
    """Cartesian state (x, y, z, vx, vy, vz, m) of [lambda, tau, h, V, gamma, psi, m]."""
    lon, lat, h, speed, gamma, psi, m = (float(s) for s in state)
    cl, sl, ct, st = math.cos(lon), math.sin(lon), math.cos(lat), math.sin(lat)
    east = np.array([-sl, cl, 0.0])
    north = np.array([-st * cl, -st * sl, ct])
    up = np.array([ct * cl, ct * sl, st])
    v = speed * (math.cos(gamma) * (math.cos(psi) * east + math.sin(psi) * north)
                 + math.sin(gamma) * up)
    r = (earth_radius + h) * up
    return np.concatenate([r, v, [m]])


def inertial_velocity(y: np.ndarray, omega: float) -> tuple[float, float, float]:
    """v_rel + omega x r of a Cartesian state, omega = (0, 0, omega)."""
    return (y[3] - omega * y[1], y[4] + omega * y[0], y[5])


def inertial_state(y: np.ndarray, omega: float) -> tuple[float, float]:
    """(inertial speed, inertial flight-path angle) of a Cartesian state."""
    r = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
    v = inertial_velocity(y, omega)
    speed = math.sqrt(_dot(v, v))
    return speed, math.asin(_dot(v, (y[0] / r, y[1] / r, y[2] / r)) / speed)


def fly_cartesian(plan, i: int, rtol: float = 1e-11, **options) -> np.ndarray:
    """Final [lambda, tau, h, V, gamma, psi, m] of trajectory i of ``plan``, flown in ECEF
    (``flight`` without the time, status and Cartesian state)."""
    return flight(plan, i, rtol, **options)[0]


def flight(plan, i: int, rtol: float = 1e-11, *, coriolis: bool = True,
           centrifugal: bool = True, hold_rule: bool = True, cutoff_frame: str | None = None
           ) -> tuple[np.ndarray, float, str, np.ndarray]:
    """(final [lambda, tau, h, V, gamma, psi, m], final time, status, final Cartesian state)
    of trajectory i of ``plan``, flown in ECEF; status 'ok' or 'depleted'.

    ``coriolis``, ``centrifugal`` and ``hold_rule`` (all true for the model proper) switch
    off one term each, for measuring how much each contributes (a sensitivity check of the
    cross-check); with ``hold_rule`` false the e_psi acceleration is set to zero in the hold.
    ``cutoff_frame`` ('inertial' or 'relative') overrides the frame of a speed cut-off's
    speed (the plan's kind decides otherwise), for the same purpose.

    The flight plan's segments are flown one by one with solve_ivp (DOP853); at the end of
    each segment its mass drop is applied (also for zero-length segments). The heading hold
    is released at the first downward crossing of ``plan.numerics.hold_gamma_rad`` by gamma; a speed
    cut-off, when armed, ends the flight where the speed first rises through its target.
    """
    model = _Model(plan, i, coriolis, centrifugal, hold_rule)
    seg = plan.segments
    R = model.R
    y = to_cartesian(plan.trajectories.initial[i], R)
    t = 0.0
    holding = True
    hold = float(plan.numerics.hold_gamma_rad)

    cut = plan.trajectories.cutoff[i]
    cut_kind = int(cut[CUTOFF_KIND])
    cut_value = float(cut[CUTOFF_VALUE])
    armed_at = float(cut[CUTOFF_ARMED_AT])
    if cut_kind not in (Event.NONE, Event.SPEED_INERTIAL, Event.SPEED_RELATIVE):
        raise NotImplementedError(f"the Cartesian model has no cut-off of kind {cut_kind}")
    if cutoff_frame is None:
        cutoff_frame = "inertial" if cut_kind == Event.SPEED_INERTIAL else "relative"

    def below_target(_t: float, yy: np.ndarray) -> float:
        """Target speed less the speed: positive before the cut-off, zero at it."""
        v = model.inertial_velocity(yy) if cutoff_frame == "inertial" else yy[3:6]
        return cut_value - math.sqrt(_dot(v, v))

    below_target.terminal = True  # type: ignore[attr-defined]
    below_target.direction = -1  # type: ignore[attr-defined]

    def release(_t: float, yy: np.ndarray) -> float:
        return model.gamma(yy) - hold

    release.terminal = True  # type: ignore[attr-defined]
    release.direction = -1  # type: ignore[attr-defined]

    def done(status: str) -> tuple[np.ndarray, float, str, np.ndarray]:
        return to_spherical(y, R), t, status, y

    for k in range(seg.end.shape[1]):
        tb = float(seg.end[i, k])
        vertical = bool(seg.vertical[i, k])
        while tb - t > 1e-9 * (1.0 + tb):
            te = tb
            watch = cut_kind != Event.NONE and not vertical
            armed = watch and armed_at - t <= 1e-9 * (1.0 + armed_at)
            if armed and below_target(t, y) <= 0.0:
                return done("ok")  # met already when armed
            if watch and not armed:
                te = min(te, armed_at)
            model.configure(seg.thrust_vac[i, k], seg.exit_area[i, k], seg.mdot[i, k],
                            vertical, holding)
            found = []
            if holding and not vertical:
                found.append(release)
            if armed:
                found.append(below_target)
            sol = solve_ivp(model.rhs, (t, te), y, method="DOP853", rtol=rtol, atol=ATOL,
                            events=found or None)
            if sol.status == -1:
                raise RuntimeError(f"Cartesian integration failed: {sol.message}")
            y = sol.y[:, -1].copy()
            t = float(sol.t[-1])
            if sol.status == 1:
                if armed and sol.t_events[found.index(below_target)].size:
                    return done("ok")  # cut-off: the propellant left stays aboard
                holding = False
        y[6] -= seg.mass_drop[i, k]
    return done("depleted" if cut_kind != Event.NONE else "ok")
