"""Cross-check of the thrust with yaw (eq. 1 with its lateral term, physics.eom) against a
second formulation written here: Cartesian, in an inertial frame.

The flight is the Delta III GTO benchmark's closed-loop design (delta-iii-gto): after the
first arc, guidance steers the thrust out of the launch plane into the target plane (node
269.8 deg) while it climbs to the transfer orbit, whose injection point is free (the engines
cut at the orbit's energy). The kernel flies it by the reference path (Dormand-Prince at
tolerance 1e-12). The model here starts from the kernel's state at the handover and flies to
the cut-off in an inertial frame (the Earth-fixed frame at lift-off): dr/dt = v,
dv/dt = (T u + D) / m - mu r / |r|^3, with drag D = -1/2 rho S C_D |v_rel| v_rel against the
Earth-relative velocity v_rel = v - omega x r, rho = rho0 exp(-h / H), and the thrust axis u
built here from guidance's solution as a vector: u = f_r r_hat + f_h i_h + f_c i_c, with
i_h = unit(n x r_hat) the target plane's horizontal direction of motion, i_c = r_hat x i_h,
f_r and f_c linear in time from the cycle and f_h = sqrt(1 - f_r^2 - f_c^2). The kernel's
pitch, yaw and velocity-frame components, its spherical state and its heading equation are
never used. Guidance itself (physics.peg.update, the flight computer's algorithm) is called
on the same cycle from the state navigated here, as the kernel calls it.

The benchmark has no lift (C_L = 0): the lift's lateral share is not seen here (a unit test
below checks that the 3-D axis reduces to the in-plane one).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from robust_ascent.config import load_config
from robust_ascent.physics import flight, peg
from robust_ascent.physics.eom import axis_in_velocity_frame
from robust_ascent.physics.state import Planet
from robust_ascent.plan import compile_plan, run_kernel
from robust_ascent.reference import reference_plan

from cartesian_model import to_cartesian, to_spherical

DESIGN = (75.2, 40.176)  # the closed-loop optimum of the benchmark (README)
# Required agreement at the cut-off: the 5 m and 0.05 m/s. Measured 2026-12-17: the
# two formulations agree to 5e-6 m, 8e-9 m/s and 5e-10 s in the cut-off time (both
# integrators at their tight tolerances, the same guidance solutions); without the yaw (f_c
# held at zero here) they part by 61 km and 46 m/s (test_the_check_sees_the_yaw).
TOL_POSITION_M = 5.0
TOL_VELOCITY_MPS = 0.05
RTOL = 1e-11


def _rotation_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def benchmark():
    config = load_config(vehicle="delta-iii-gto")
    plan = compile_plan(config, [DESIGN])
    out = run_kernel(reference_plan(plan), history=True)
    return config, plan, out


class InertialFlight:
    """The guided flight from the handover in inertial Cartesian coordinates (see the top)."""

    def __init__(self, config, plan, yaw: bool = True) -> None:
        earth = config.earth
        self.R = earth.radius_m
        self.omega = earth.rotation_rate_radps
        self.mu = earth.surface_gravity_mps2 * self.R**2
        self.rho0 = earth.sea_level_density_kgpm3
        self.H = earth.scale_height_m
        aero = config.vehicle.aerodynamics
        assert aero.table == "constant_cd050"
        self.cd = 0.5
        self.S = aero.reference_area_m2
        self.params = np.array(plan.trajectories.params[0])
        offset = self.params[peg.CL_SIDEREAL_OFFSET]
        normal_ra = self.params[peg.CL_NORMAL_X:peg.CL_NORMAL_Z + 1]
        self.normal = _rotation_z(-offset) @ normal_ra  # in the Earth-fixed frame at t = 0
        self.gstate = np.zeros(peg.GS_SIZE)
        burns = plan.burns
        self.guide = peg.Guide(np.array(burns.end[0]), np.array(burns.exhaust_speed[0]),
                               np.array(burns.tau_start[0]), np.empty((4, peg.MAX_PHASES)))
        self.planet = Planet(self.R, self.omega, self.mu)
        self.segments = plan.segments
        self.cutoff_energy = float(plan.trajectories.cutoff[0, flight.CUTOFF_VALUE])
        self.yaw = yaw
        self.thrust = self.mdot = 0.0

    # --- frames ---------------------------------------------------------------------------
    def earth_fixed(self, t: float, y: np.ndarray) -> np.ndarray:
        """The state as the kernel holds it: [lambda, tau, h, V, gamma, psi, m]."""
        rot = _rotation_z(-self.omega * t)
        r = y[:3]
        v_rel = y[3:6] - np.cross([0.0, 0.0, self.omega], r)
        return to_spherical(np.concatenate([rot @ r, rot @ v_rel, y[6:]]), self.R)

    def inertial(self, t: float, s: np.ndarray) -> np.ndarray:
        cart = to_cartesian(s, self.R)
        rot = _rotation_z(self.omega * t)
        r = rot @ cart[:3]
        v = rot @ cart[3:6] + np.cross([0.0, 0.0, self.omega], r)
        return np.concatenate([r, v, cart[6:]])

    # --- forces ---------------------------------------------------------------------------
    def axis(self, t: float, r: np.ndarray) -> np.ndarray:
        g = self.gstate
        r_hat = r / np.linalg.norm(r)
        i_h = np.cross(self.normal, r_hat)
        i_h /= np.linalg.norm(i_h)
        i_c = np.cross(r_hat, i_h)
        dt = t - g[peg.GS_T_CYCLE]
        f_r = min(1.0, max(-1.0, g[peg.GS_FR0] + g[peg.GS_FRDOT] * dt))
        f_c = g[peg.GS_FC0] + g[peg.GS_FCDOT] * dt if self.yaw else 0.0
        f_c = math.copysign(min(abs(f_c), math.sqrt(1.0 - f_r * f_r)), f_c)
        f_h = math.sqrt(max(1.0 - f_r * f_r - f_c * f_c, 0.0))
        return f_r * r_hat + f_h * i_h + f_c * i_c

    def forces(self, t: float, y: np.ndarray) -> np.ndarray:
        """Thrust plus drag, N."""
        r, v = y[:3], y[3:6]
        h = np.linalg.norm(r) - self.R
        v_rel = v - np.cross([0.0, 0.0, self.omega], r)
        drag = -0.5 * self.rho0 * math.exp(-h / self.H) * self.S * self.cd \
            * np.linalg.norm(v_rel) * v_rel
        return self.thrust * self.axis(t, r) + drag

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        r = y[:3]
        accel = self.forces(t, y) / y[6] - self.mu * r / np.linalg.norm(r) ** 3
        return np.concatenate([y[3:6], accel, [-self.mdot]])

    def energy_left(self, _t: float, y: np.ndarray) -> float:
        v = y[3:6]
        return self.cutoff_energy - (0.5 * v @ v - self.mu / np.linalg.norm(y[:3]))

    # --- the flight -----------------------------------------------------------------------
    def fly(self, t_start: float, s_start: np.ndarray) -> tuple[float, np.ndarray]:
        """(cut-off time, inertial state there) from the kernel's state at t_start."""
        y = self.inertial(t_start, s_start)
        t = t_start
        seg = self.segments
        event = self.energy_left
        event.__func__.terminal = True  # type: ignore[attr-defined]
        event.__func__.direction = -1  # type: ignore[attr-defined]
        self.gstate[peg.GS_NEXT] = self.params[peg.CL_HANDOVER]
        for k in range(seg.end.shape[1]):
            tb = float(seg.end[0, k])
            if tb <= t + 1e-9:
                continue
            self.thrust = float(seg.thrust_vac[0, k])  # no exit area: no back-pressure
            self.mdot = float(seg.mdot[0, k])
            while t < tb - 1e-9:
                if t >= self.gstate[peg.GS_NEXT] - 1e-9:
                    accel = np.linalg.norm(self.forces(t, y)) / y[6]
                    peg.update(t, tuple(self.earth_fixed(t, y)), self.params, self.gstate,
                               accel, self.guide, self.planet)
                te = min(tb, self.gstate[peg.GS_NEXT])
                sol = solve_ivp(self.rhs, (t, te), y, method="DOP853", rtol=RTOL,
                                atol=1e-9, events=event)
                y = sol.y[:, -1].copy()
                t = float(sol.t[-1])
                if sol.status == 1:
                    return t, y
            y[6] -= seg.mass_drop[0, k]
        raise AssertionError("the Cartesian flight reached no cut-off")


def _kernel_handover(plan, out) -> tuple[float, np.ndarray]:
    handover = float(plan.trajectories.params[0, peg.CL_HANDOVER])
    rows = out.history[0, :out.history_count[0]]
    i = int(np.flatnonzero(np.isclose(rows[:, 0], handover, rtol=0, atol=1e-9))[-1])
    return handover, rows[i, 1:8]


def test_flight_steers_out_of_plane(benchmark) -> None:
    """The check means something: guidance yaws (a command of several tenths of a degree out
    of the velocity's plane), and the flight ends on the benchmark's orbit."""
    config, plan, out = benchmark
    assert out.status[0] == flight.Status.OK
    assert abs(out.gstate[0, peg.GS_FC0]) > 0.0
    model = InertialFlight(config, plan)
    t, s = _kernel_handover(plan, out)
    model.gstate[peg.GS_NEXT] = t
    peg.update(t, tuple(s), model.params, model.gstate, 1.0e-3 + np.linalg.norm(
        model.forces(t, model.inertial(t, s))) / s[6], model.guide, model.planet)
    assert math.degrees(abs(model.gstate[peg.GS_FC0])) > 0.1


def test_yaw_flight_matches_inertial_cartesian_model(benchmark) -> None:
    config, plan, out = benchmark
    model = InertialFlight(config, plan)
    t_h, s_h = _kernel_handover(plan, out)
    t_cut, y_cut = model.fly(t_h, s_h)
    kernel = model.inertial(float(out.final_time[0]), out.final[0])
    assert t_cut == pytest.approx(float(out.final_time[0]), abs=1e-3)
    assert np.linalg.norm(y_cut[:3] - kernel[:3]) < TOL_POSITION_M
    assert np.linalg.norm(y_cut[3:6] - kernel[3:6]) < TOL_VELOCITY_MPS
    assert y_cut[6] == pytest.approx(kernel[6], abs=1e-3)


def test_the_check_sees_the_yaw(benchmark) -> None:
    """Flown without its out-of-plane component, the same guidance ends kilometres away: a
    wrong lateral term in the kernel could not pass the comparison above."""
    config, plan, out = benchmark
    model = InertialFlight(config, plan, yaw=False)
    t_h, s_h = _kernel_handover(plan, out)
    _, y_cut = model.fly(t_h, s_h)
    kernel = model.inertial(float(out.final_time[0]), out.final[0])
    assert np.linalg.norm(y_cut[:3] - kernel[:3]) > 100 * TOL_POSITION_M


@pytest.mark.parametrize("theta_deg, gamma_deg", [(30.0, 20.0), (-10.0, 5.0), (80.0, 85.0)])
def test_axis_in_the_plane_of_the_velocity(theta_deg: float, gamma_deg: float) -> None:
    """With the thrust's azimuth the velocity's (no yaw), the velocity-frame components are
    the in-plane law's (cos alpha, sin alpha, 0), alpha = theta - gamma: the 3-D equations
    fly an in-plane command as eq. (1) does; a yaw of chi - psi puts cos(theta) sin(chi - psi)
    across the plane."""
    theta, gamma, psi = math.radians(theta_deg), math.radians(gamma_deg), 0.3
    u = axis_in_velocity_frame(theta, psi, gamma, psi)
    alpha = theta - gamma
    assert u == pytest.approx((math.cos(alpha), math.sin(alpha), 0.0), abs=1e-15)
    u = axis_in_velocity_frame(theta, psi + 0.2, gamma, psi)
    assert u[2] == pytest.approx(math.cos(theta) * math.sin(0.2), abs=1e-15)
    assert math.fsum(c * c for c in u) == pytest.approx(1.0, abs=1e-14)
