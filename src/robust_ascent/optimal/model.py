"""The ascent model of eq. (1) a second time, symbolically (CasADi), in inertial Cartesian form.

The optimal-control transcription (robust_ascent.optimal.transcription) needs the model as an
expression it can differentiate; it is written here from Newton's law, not from the kernel's
spherical equations, so that the agreement test between the two (tests/test_optimal_model.py)
checks both. The state is x = (r, v, m): position and velocity in an Earth-centred inertial
frame (z along the rotation axis, m and m/s) and mass (kg). With u the unit thrust axis,

    dr/dt = v
    dv/dt = -mu r / |r|^3 + (T u + D + L) / m,      mu = g0 r0^2 (eq. 11)
    dm/dt = -mdot                                    (eq. 1, last line; eq. 5-6)

T = T_vac - p(h) A_e (eq. 3-4, 6); with v_rel = v - omega x r the velocity through the air,
q = rho |v_rel|^2 / 2, the drag D = -q S C_D v_rel / |v_rel| and the lift L = q S C_L n, n the
unit normal to v_rel in the plane of v_rel and u, on u's side (eq. 7-10): the 3-D form of the
kernel's in-plane thrust, drag and lift (the velocity roll angle of eq. (1) is zero). The
angle of attack is the angle between u and v_rel, alpha >= 0, C_L odd and C_D even in it.

The tables are the kernel's own (physics.state.Tables) with the kernel's interpolants, written
out symbolically: the atmosphere linear on its grid in T, ln p, ln rho and a (held below 0 m,
T and a held and ln p, ln rho extrapolated above the last row), the aerodynamic coefficients
cubic Hermite in Mach through the node slopes of the table (C1; linear where the table says so)
and linear in alpha, Mach clamped to the table and alpha extrapolated past its last node
(physics.atmosphere, physics.aerodynamics). Two regularisations keep the expressions smooth
where the model is singular, both far below what a flight notices: |v_rel| is
sqrt(|v_rel|^2 + (1e-3 m/s)^2), so the drag is smooth through rest at lift-off, and the sine of
alpha is sqrt(|u x v_hat|^2 + 1e-8) (the lift's direction at alpha = 0, where C_L = 0, and
C_D's corner there). The alpha and altitude interpolants' corners are rounded
(``rounded_linear``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from robust_ascent.physics.orbit import inertial_velocity, to_inertial
from robust_ascent.physics.state import (
    ENV_ATMOSPHERE_SPACING_M,
    ENV_EARTH_RADIUS_M,
    ENV_REFERENCE_AREA_M2,
    ENV_ROTATION_RATE_RADPS,
    ENV_SURFACE_GRAVITY_MPS2,
    Tables,
)

SPEED_FLOOR_MPS = 1e-3
"""|v_rel| is regularised as sqrt(|v_rel|^2 + floor^2): smooth drag through rest."""
SINE_FLOOR = 1e-4
"""sin(alpha) is regularised as sqrt(|u x v_hat|^2 + floor^2): the lift's direction at 0, and
C_D's corner at alpha = 0 (even in alpha, linear in |alpha| there) rounded within 0.006 deg."""
ALTITUDE_ROUNDING_M = 10.0
"""The atmosphere table's corners (its rows, every 250 m for US76) are rounded within this:
ln rho moves by under 1e-6 there."""
ALPHA_ROUNDING_RAD = math.radians(0.1)
"""The linear-in-alpha interpolant's corners at the table's nodes are rounded within this
(quadratically): an NLP needs continuous derivatives, and an optimum that sits on a corner
makes IPOPT cycle. At a node the coefficient moves by a quarter of this times the jump in
slope (at most 3.9e-4 in C_L for the packaged table); elsewhere it is the kernel's. Wider
corners converge faster and agree worse with the kernel (tests/test_optimal_model.py: 0.25 deg
misses the kernel's flight by 5.3 m, 0.1 deg by 0.8 m)."""
STATE_SIZE = 7
"""(r_x, r_y, r_z, v_x, v_y, v_z, m)."""

Symbolic = Any
"""A CasADi expression (SX or MX) or a number."""


@dataclass(frozen=True)
class Propulsion:
    """The burning engines of a phase: summed vacuum thrust (N), exit area (m^2), mass flow
    (kg/s), eq. (3)-(6)."""

    thrust_vac_n: float
    exit_area_m2: float
    mass_flow_kgps: float


class SymbolicModel:
    """Eq. (1) in inertial Cartesian form over a plan's tables (``physics.state.Tables``);
    ``cd_scale`` and ``cl_scale`` scale the coefficients as a dispersed trajectory's do."""

    def __init__(self, tables: Tables, cd_scale: float = 1.0, cl_scale: float = 1.0) -> None:
        env = np.asarray(tables.env, dtype=float)
        self.earth_radius_m = float(env[ENV_EARTH_RADIUS_M])
        self.surface_gravity_mps2 = float(env[ENV_SURFACE_GRAVITY_MPS2])
        self.rotation_rate_radps = float(env[ENV_ROTATION_RATE_RADPS])
        self.reference_area_m2 = float(env[ENV_REFERENCE_AREA_M2])
        self.mu_m3ps2 = self.surface_gravity_mps2 * self.earth_radius_m ** 2
        self.circular_speed_mps = math.sqrt(self.mu_m3ps2 / self.earth_radius_m)
        self.cd_scale = float(cd_scale)
        self.cl_scale = float(cl_scale)
        self._atmosphere_columns(np.asarray(tables.atm, dtype=float),
                                 float(env[ENV_ATMOSPHERE_SPACING_M]))
        self._aero_table(tables)

    # -- atmosphere (physics.atmosphere) -------------------------------------------------
    def _atmosphere_columns(self, table: np.ndarray, spacing_m: float) -> None:
        """The kernel's table, linear between its rows with the corners rounded within
        ``ALTITUDE_ROUNDING_M`` of each (``rounded_linear``): a q limit rides along the
        density, and a jump in its slope at every row makes IPOPT cycle. Above the table the
        kernel holds T and a and extends ln p and ln rho along the last interval: a row at
        1e8 m carries that line."""
        altitude = np.arange(table.shape[0]) * spacing_m
        top = float(altitude[-1])
        far = max(10.0 * top, 1e8)  # beyond any ascent: ln rho is extended, not held
        slope = (table[-1] - table[-2]) / spacing_m
        beyond = table[-1] + slope * (far - top)
        beyond[0], beyond[3] = table[-1, 0], table[-1, 3]
        altitude = np.append(altitude, far)
        rows = np.vstack([table, beyond])
        self._atmosphere_range = (0.0, far)
        self._atm = rounded_linear("atmosphere", altitude, rows,
                                   min(ALTITUDE_ROUNDING_M, 0.25 * spacing_m))

    def atmosphere(self, altitude_m: Symbolic) -> tuple[Symbolic, Symbolic, Symbolic, Symbolic]:
        """(temperature K, pressure Pa, density kg/m^3, speed of sound m/s) at altitude
        (held below 0 m, as the kernel does)."""
        h = ca.fmin(ca.fmax(altitude_m, self._atmosphere_range[0]), self._atmosphere_range[1])
        a = self._atm(h)
        return a[0], ca.exp(a[1]), ca.exp(a[2]), a[3]

    # -- aerodynamics (physics.aerodynamics, eq. 10) -------------------------------------
    def _aero_table(self, tables: Tables) -> None:
        """The kernel's interpolant as one tensor-product B-spline (de Boor's form, which
        CasADi evaluates and differentiates): a cubic Hermite piece on [M_i, M_i+1] is the
        Bezier curve with control values y_i, y_i + h y'_i / 3, y_i+1 - h y'_i+1 / 3, y_i+1
        (h the interval), so the C1 piecewise cubic is the cubic B-spline on double interior
        knots with those control values, and on triple knots each piece stands alone (de Boor,
        A Practical Guide to Splines, 1978, ch. IX), which holds linear pieces too; linear in
        alpha is the degree-1 B-spline on the alpha nodes, its corners rounded
        (``ALPHA_ROUNDING_RAD``, ``rounded_linear``). Past the last
        alpha node the kernel extrapolates linearly: a node at 180 deg carries the
        extrapolated values, so the spline's last interval is that line."""
        mach = np.asarray(tables.mach_grid, dtype=float)
        alpha = np.radians(np.asarray(tables.alpha_grid_deg, dtype=float))
        aero = np.asarray(tables.aero, dtype=float)
        self.mach_grid = mach
        self.alpha_grid_rad = alpha
        self.mach_cubic = bool(tables.mach_cubic)
        if alpha.size == 1:  # constant in alpha: a second, equal column
            alpha = np.array([alpha[0], alpha[0] + 1.0])
            aero = np.concatenate([aero, aero], axis=2)
        if mach.size == 1:
            mach = np.array([mach[0], mach[0] + 1.0])
            aero = np.concatenate([aero, aero], axis=1)
            aero[2:] = 0.0
        last = math.pi if alpha[-1] < math.pi else alpha[-1] + 1.0
        slope = (aero[..., -1] - aero[..., -2]) / (alpha[-1] - alpha[-2])
        aero = np.concatenate([aero, (aero[..., -1] + slope * (last - alpha[-1]))[..., None]],
                              axis=2)
        alpha = np.append(alpha, last)
        width = np.diff(mach)[:, None]
        controls = []
        for value, slope_index in ((0, 2), (1, 3)):
            y = aero[value]
            if self.mach_cubic:
                dy = aero[slope_index]
                inner = (y[:-1] + dy[:-1] * width / 3.0, y[1:] - dy[1:] * width / 3.0)
            else:  # a straight piece: its control values a third and two thirds along
                inner = (y[:-1] + (y[1:] - y[:-1]) / 3.0, y[1:] - (y[1:] - y[:-1]) / 3.0)
            rows = [y[0]]
            for i in range(mach.size - 1):
                rows += [inner[0][i], inner[1][i], y[i + 1]]
            controls.append(np.array(rows))  # (3 n_intervals + 1, n_alpha)
        # round the corners of the piecewise-linear alpha interpolant: a quadratic B-spline on
        # knots alpha_j -+ delta reproduces the line between them (its control values are
        # the line's at the knots' Greville abscissae) and bends within delta of a node
        delta = min(ALPHA_ROUNDING_RAD, 0.25 * float(np.min(np.diff(alpha))))
        inner_knots = [a + side * delta for a in alpha[1:-1] for side in (-1.0, 1.0)]
        alpha_knots = [alpha[0]] * 3 + inner_knots + [alpha[-1]] * 3
        greville = 0.5 * (np.array(alpha_knots[1:-2]) + np.array(alpha_knots[2:-1]))
        controls = [np.stack([np.interp(greville, alpha, row) for row in c]) for c in controls]
        # CasADi's order: outputs fastest, then the first argument (Mach), then alpha
        coefficients = np.stack(controls, axis=-1).transpose(1, 0, 2).ravel()
        # triple interior knots: each interval its own Bezier piece (C0 at the knots; the
        # Hermite control values make it C1 where the table is)
        mach_knots = [mach[0]] * 4 + [m for m in mach[1:-1] for _ in range(3)] + [mach[-1]] * 4
        self._mach_range = (float(mach[0]), float(mach[-1]))
        self._alpha_top = float(alpha[-1])
        self._spline = ca.Function.bspline("aero", [mach_knots, alpha_knots],
                                           coefficients.tolist(), [3, 2], 2)

    def coefficients(self, mach: Symbolic, alpha_rad: Symbolic) -> tuple[Symbolic, Symbolic]:
        """(C_D, C_L) at Mach and angle of attack 0 <= alpha <= 180 deg (eq. 10), scaled by
        the trajectory's factors; Mach is clamped to the table as in the kernel. The spline
        evaluates on MX expressions (``rates_function`` composes the rest in SX)."""
        m = ca.fmin(ca.fmax(mach, self._mach_range[0]), self._mach_range[1])
        a = ca.fmin(ca.fmax(alpha_rad, 0.0), self._alpha_top)
        c = self._spline(ca.vertcat(m, a))
        return c[0] * self.cd_scale, c[1] * self.cl_scale

    # -- eq. (1) ----------------------------------------------------------------------------
    def relative_velocity(self, r: Symbolic, v: Symbolic) -> Symbolic:
        """v_rel = v - omega x r, the velocity through the air (m/s)."""
        w = self.rotation_rate_radps
        return v - ca.vertcat(-w * r[1], w * r[0], 0.0)

    def flight_conditions(self, x: Symbolic, u: Symbolic,
                          air: tuple[Symbolic, Symbolic, Symbolic] | None = None
                          ) -> dict[str, Symbolic]:
        """What the forces need at state x with thrust axis u: altitude, the atmosphere
        (pressure, density, sound speed; from the table unless ``air`` gives them), v_rel and
        its regularised speed, q, Mach, alpha and its (regularised) sine."""
        r, v = x[0:3], x[3:6]
        radius = ca.norm_2(r)
        altitude = radius - self.earth_radius_m
        if air is None:
            _, pressure, density, sound = self.atmosphere(altitude)
        else:
            pressure, density, sound = air
        v_rel = self.relative_velocity(r, v)
        speed = ca.sqrt(ca.sumsqr(v_rel) + SPEED_FLOOR_MPS ** 2)
        v_hat = v_rel / speed
        cos_alpha = ca.dot(u, v_hat)
        sin_alpha = ca.sqrt(ca.sumsqr(ca.cross(u, v_hat)) + SINE_FLOOR ** 2)
        return dict(radius=radius, altitude=altitude, pressure=pressure, density=density,
                    sound=sound, v_rel=v_rel, speed=speed, v_hat=v_hat,
                    q=0.5 * density * speed * speed, mach=speed / sound,
                    cos_alpha=cos_alpha, sin_alpha=sin_alpha,
                    alpha=ca.atan2(sin_alpha, cos_alpha))

    def forces_n(self, x: Symbolic, u: Symbolic, propulsion: Propulsion,
                 coefficients: tuple[Symbolic, Symbolic] | None = None,
                 air: tuple[Symbolic, Symbolic, Symbolic] | None = None) -> Symbolic:
        """Thrust + drag + lift (N, inertial components) at state x, thrust axis u; the
        coefficients (C_D, C_L) and the air (p, rho, a) from the tables unless given."""
        c = self.flight_conditions(x, u, air)
        cd, cl = coefficients if coefficients is not None else self.coefficients(
            c["mach"], c["alpha"])
        qs = c["q"] * self.reference_area_m2
        normal = (u - c["cos_alpha"] * c["v_hat"]) / c["sin_alpha"]
        thrust = propulsion.thrust_vac_n - c["pressure"] * propulsion.exit_area_m2
        return thrust * u - qs * cd * c["v_hat"] + qs * cl * normal

    def rates(self, x: Symbolic, u: Symbolic, propulsion: Propulsion,
              coefficients: tuple[Symbolic, Symbolic] | None = None,
              air: tuple[Symbolic, Symbolic, Symbolic] | None = None) -> Symbolic:
        """dx/dt at state x = (r, v, m) with unit thrust axis u (eq. 1, 11)."""
        r, v, m = x[0:3], x[3:6], x[6]
        radius = ca.norm_2(r)
        gravity = -self.mu_m3ps2 * r / radius ** 3
        accel = gravity + self.forces_n(x, u, propulsion, coefficients, air) / m
        return ca.vertcat(v, accel, -propulsion.mass_flow_kgps)

    def axial_acceleration_g(self, x: Symbolic, u: Symbolic, propulsion: Propulsion,
                             coefficients: tuple[Symbolic, Symbolic] | None = None,
                             air: tuple[Symbolic, Symbolic, Symbolic] | None = None
                             ) -> Symbolic:
        """The sensed acceleration along the thrust axis, in standard g."""
        return (ca.dot(self.forces_n(x, u, propulsion, coefficients, air), u) / x[6]
                / 9.80665)

    def phase_functions(self, propulsion: Propulsion, vertical: bool,
                        state_unit: np.ndarray | None = None, time_unit_s: float = 1.0
                        ) -> tuple[ca.Function, ca.Function]:
        """(rates, loads) as CasADi functions of (x, u), x in units of ``state_unit`` and
        time in ``time_unit_s`` (SI by default): rates(x, u) = dx/dt, loads(x, u) =
        [cos alpha, q Pa, alpha rad, axial acceleration g]. With ``vertical`` the axis is the
        local vertical whatever u is. The arithmetic is SX and only the table look-up MX:
        fast to evaluate and differentiate."""
        unit = ca.DM(np.ones(STATE_SIZE) if state_unit is None else state_unit)
        xs = ca.SX.sym("x", STATE_SIZE)
        us = ca.SX.sym("u", 3)
        air_s = ca.SX.sym("air", 3)
        cs = ca.SX.sym("c", 2)
        x = xs * unit
        u = local_vertical(x[0:3]) if vertical else us
        air = (air_s[0], air_s[1], air_s[2])
        c = self.flight_conditions(x, u, air)
        # the speed and alpha need no air: the look-ups come between the two SX halves
        pre = ca.Function("pre", [xs, us], [ca.vertcat(c["altitude"], c["speed"], c["alpha"])])
        coefficients = (cs[0], cs[1])
        rates = self.rates(x, u, propulsion, coefficients, air) * time_unit_s / unit
        loads = ca.vertcat(c["cos_alpha"], c["q"], c["alpha"],
                           self.axial_acceleration_g(x, u, propulsion, coefficients, air))
        post = ca.Function("post", [xs, us, air_s, cs], [rates, loads])
        xm = ca.MX.sym("x", STATE_SIZE)
        um = ca.MX.sym("u", 3)
        geometry = pre(xm, um)
        _, pressure, density, sound = self.atmosphere(geometry[0])
        cd, cl = self.coefficients(geometry[1] / sound, geometry[2])
        out = post(xm, um, ca.vertcat(pressure, density, sound), ca.vertcat(cd, cl))
        return (ca.Function("rates", [xm, um], [out[0]]),
                ca.Function("loads", [xm, um], [out[1]]))


def rounded_linear(name: str, grid: np.ndarray, values: np.ndarray, delta: float
                   ) -> ca.Function:
    """The linear interpolant of ``values`` (rows on ``grid``, one output per column) with
    its corners rounded: the quadratic B-spline on knots grid_j -+ delta (ends triple) whose
    control values are the interpolant's at the knots' Greville abscissae. It equals the
    linear interpolant outside delta of the interior nodes (a B-spline reproduces lines) and
    is C1 everywhere (de Boor, A Practical Guide to Splines, 1978, ch. IX and XI)."""
    grid = np.asarray(grid, dtype=float)
    values = np.asarray(values, dtype=float).reshape(grid.size, -1)
    inner = [g + side * delta for g in grid[1:-1] for side in (-1.0, 1.0)]
    knots = np.array([grid[0]] * 3 + inner + [grid[-1]] * 3)
    greville = 0.5 * (knots[1:-2] + knots[2:-1])
    controls = np.stack([np.interp(greville, grid, values[:, k])
                         for k in range(values.shape[1])], axis=-1)
    return ca.Function.bspline(name, [knots.tolist()], controls.ravel().tolist(), [2],
                               values.shape[1])


def local_vertical(r: Symbolic) -> Symbolic:
    """The unit vector up, r / |r|."""
    return r / ca.norm_2(r)


def inertial_from_earth_fixed(position_m: np.ndarray, velocity_rel_mps: np.ndarray,
                              angle_rad: Any, rotation_rate_radps: float
                              ) -> tuple[np.ndarray, np.ndarray]:
    """Earth-fixed positions and Earth-relative velocities ((3,) or (N, 3)) as inertial ones,
    the inertial frame turned by ``angle_rad`` about z from the Earth-fixed one
    (physics.orbit's ``inertial_velocity`` and ``to_inertial``)."""
    position = np.asarray(position_m, dtype=float)
    velocity = inertial_velocity(position, np.asarray(velocity_rel_mps, dtype=float),
                                 rotation_rate_radps)
    return to_inertial(position, velocity, np.asarray(angle_rad, dtype=float))
