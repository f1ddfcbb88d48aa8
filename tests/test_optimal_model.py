"""Agreement of the optimal control's symbolic model (optimal.model: inertial Cartesian, CasADi)
with the kernel (physics.eom: eq. (1) in spherical coordinates, numba).

One open-loop control flies through both: the paper's basic design (eq. 2), from the kernel's
state 30 s after lift-off (past the vertical rise and the heading hold, which are conventions
of the spherical form) to the end of the burn, across the booster's separation. The symbolic
model is integrated by CVODES at tolerance 1e-12, the kernel by Dormand-Prince at 1e-11, so
both integrators' errors are below a centimetre; what remains is the two models' difference:
the rounded corners of the symbolic tables (at most 3.9e-4 in C_L and 1.6e-6 relative in
density, next to the table nodes only). With the corners sharp (rounded within 1e-5 deg)
the two agree to 1.7 mm and 6e-6 m/s: the equations and the tables are the same. The
required agreement, 2 m and 0.02 m/s after 335 s of flight, is the issue's; the measured one
is 0.81 m and 2.9e-3 m/s. Each error below (a sign, a constant, in either model) moves the
final state by five times the tolerance or more.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

from robust_ascent.config import load_config  # noqa: E402
from robust_ascent.optimal.model import (  # noqa: E402
    Propulsion,
    SymbolicModel,
    inertial_from_earth_fixed,
)
from robust_ascent.physics.orbit import local_frame  # noqa: E402
from robust_ascent.plan import compile_plan  # noqa: E402
from robust_ascent.simulate import fly  # noqa: E402

DESIGN = (153.54, 365.49, 25.34)  # the paper's basic design (Table 3)
START_S = 30.0
TOL_POSITION_M = 2.0
TOL_VELOCITY_MPS = 0.02


def _config(**earth):
    config = load_config()
    numerics = config.numerics.model_copy(update={"method": "dopri5", "tolerance": 1e-11,
                                                  "max_step_s": 2.0})
    update = {"numerics": numerics}
    if earth:
        update["earth"] = config.earth.model_copy(update=earth)
    return config.model_copy(update=update)


def _pitch_rad(t, t0: float) -> object:
    """Eq. (2), written out again: vertical to t0, quadratic to theta1 at t1, linear to 0 at
    tf (continued past it)."""
    t1, tf, theta1_deg = DESIGN
    theta1 = math.radians(theta1_deg)
    first = (0.5 * math.pi - theta1) / (t1 - t0) ** 2 * (t1 - t) ** 2 + theta1
    second = theta1 + theta1 / (tf - t1) * (t1 - t)
    return ca.if_else(t <= t1, first, second)


def _kernel_flight(config):
    plan = compile_plan(config, [DESIGN])
    result = fly(plan, config, history=True)
    return plan, result.histories[0].as_table()


def _inertial(config, table, i: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Row i of a kernel history as inertial position, velocity (frame of lift-off), mass."""
    lon = np.radians(table["longitude_deg"][i])
    lat = np.radians(table["latitude_deg"][i])
    east, north, up = (np.asarray(v).ravel() for v in local_frame(np.array([lon]),
                                                                   np.array([lat])))
    gamma = math.radians(table["flight_path_angle_deg"][i])
    psi = math.radians(90.0 - table["heading_deg"][i])
    along = math.cos(psi) * east + math.sin(psi) * north
    v_rel = table["speed_mps"][i] * (math.cos(gamma) * along + math.sin(gamma) * up)
    radius = config.earth.radius_m + table["altitude_m"][i]
    omega = config.earth.rotation_rate_radps
    r, v = inertial_from_earth_fixed(radius * up, v_rel, omega * table["time_s"][i], omega)
    return r, v, float(table["mass_kg"][i])


def _symbolic_flight(model: SymbolicModel, plan, state: np.ndarray, t_start: float,
                     t_end: float) -> np.ndarray:
    """Integrate the symbolic model under eq. (2)'s pitch from ``state`` at t_start to t_end,
    segment by segment as the plan's (mass drops at separations)."""
    segments = plan.segments
    t0 = float(segments.end[0, np.flatnonzero(segments.vertical[0])[-1]])
    x = ca.MX.sym("x", 7)
    t = ca.MX.sym("t")
    r, v = x[0:3], x[3:6]
    up = r / ca.norm_2(r)
    v_rel = model.relative_velocity(r, v)
    horizontal = v_rel - ca.dot(v_rel, up) * up
    horizontal = horizontal / ca.norm_2(horizontal)
    theta = _pitch_rad(t, t0)
    u = ca.cos(theta) * horizontal + ca.sin(theta) * up
    y = np.asarray(state, dtype=float).copy()
    start = 0.0
    for k in range(segments.end.shape[1]):
        end = float(segments.end[0, k])
        a, b = max(start, t_start), min(end, t_end)
        if b > a + 1e-9 and segments.thrust_vac[0, k] > 0.0:
            propulsion = Propulsion(float(segments.thrust_vac[0, k]),
                                    float(segments.exit_area[0, k]), float(segments.mdot[0, k]))
            rates = model.rates(x, u, propulsion)
            ode = {"x": ca.vertcat(x, t), "ode": ca.vertcat(rates, 1.0)}
            step = ca.integrator("step", "cvodes", ode, 0.0, b - a,
                                 {"abstol": 1e-9, "reltol": 1e-12, "max_num_steps": 200000})
            y = np.asarray(step(x0=np.concatenate([y, [a]]))["xf"]).ravel()[:7]
        if end >= t_start and end < t_end:
            y[6] -= float(segments.mass_drop[0, k])
        start = end
        if start >= t_end:
            break
    return y


def _miss(config, model: SymbolicModel | None = None) -> tuple[float, float]:
    """(position miss m, velocity miss m/s) at the end of the burn between the kernel
    flight of ``config`` and the symbolic model (of the default configuration's tables
    unless given)."""
    _, table = _kernel_flight(config)
    times = table["time_s"]
    i0 = int(np.searchsorted(times, START_S))
    i1 = times.size - 1
    r0, v0, m0 = _inertial(config, table, i0)
    r1, v1, _ = _inertial(config, table, i1)
    reference_plan = compile_plan(_config(), [DESIGN])
    model = model or SymbolicModel(reference_plan.tables)
    y = _symbolic_flight(model, reference_plan, np.concatenate([r0, v0, [m0]]),
                         float(times[i0]), float(times[i1]))
    return float(np.linalg.norm(y[0:3] - r1)), float(np.linalg.norm(y[3:6] - v1))


@pytest.fixture(scope="module")
def agreement():
    return _miss(_config())


def test_symbolic_model_agrees_with_kernel(agreement) -> None:
    position, velocity = agreement
    assert position < TOL_POSITION_M, f"{position:.3f} m"
    assert velocity < TOL_VELOCITY_MPS, f"{velocity:.5f} m/s"


class _LiftSignFlipped(SymbolicModel):
    """A symbolic model with the lift turned the wrong way (a sign error)."""

    def coefficients(self, mach, alpha_rad):
        cd, cl = super().coefficients(mach, alpha_rad)
        return cd, -cl


@pytest.mark.parametrize("error", ["symbolic lift sign", "symbolic drag constant",
                                   "kernel gravity constant", "kernel rotation constant"])
def test_agreement_catches_an_error(error: str) -> None:
    """An error in either model, far smaller than a real transcription slip, fails the
    agreement by a wide margin: the test can fail."""
    tables = compile_plan(_config(), [DESIGN]).tables
    config = _config()
    model = None
    if error == "symbolic lift sign":
        model = _LiftSignFlipped(tables)
    elif error == "symbolic drag constant":
        model = SymbolicModel(tables, cd_scale=1.001)  # 0.1 % on C_D
    elif error == "kernel gravity constant":
        config = _config(surface_gravity_mps2=9.80665 * (1.0 + 1e-4))
    else:
        config = _config(rotation_rate_radps=7.2921159e-5 * (1.0 + 1e-3))
    position, velocity = _miss(config, model)
    assert position > 5.0 * TOL_POSITION_M or velocity > 5.0 * TOL_VELOCITY_MPS, \
        f"{error}: only {position:.3f} m, {velocity:.5f} m/s"
