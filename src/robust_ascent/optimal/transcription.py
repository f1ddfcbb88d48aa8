"""Multi-phase Legendre-Gauss-Radau collocation of the ascent (CasADi, IPOPT).

Each phase (robust_ascent.optimal.phases) is cut into mesh intervals; on each the state is a
polynomial of degree d through the interval's start and its d Radau points, and the equations of
motion (optimal.model) hold at the Radau points (Radau IIA collocation: Hairer and Wanner,
Solving Ordinary Differential Equations II, 1996, sec. IV.5; as a pseudospectral method,
Garg et al., Automatica 46, 2010). The thrust axis u is a control at the Radau points with
|u| = 1 (in the vertical rise it is the local vertical, not a control). The state is continuous
across phases except the mass, which drops by what separates. The NLP's unknowns are scaled:
lengths by the Earth's radius R, speeds by the circular speed sqrt(mu / R), times by R over that
speed, masses by the lift-off mass. Free times are the staging time t1 (where an event moves
with it) and the final time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from robust_ascent.optimal.model import STATE_SIZE, SymbolicModel
from robust_ascent.optimal.phases import PhasePlan


def radau_matrices(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """(tau, D): the points 0 and the Radau IIA points on [0, 1] (d + 1 values), and the
    (d + 1, d) matrix with x'(tau_j) = sum_r x(tau_r) D[r, j - 1] for the interpolating
    polynomial x of degree d (j = 1 ... d)."""
    tau = np.array([0.0, *ca.collocation_points(degree, "radau")])
    d = np.zeros((degree + 1, degree))
    for r in range(degree + 1):
        basis = np.poly1d([1.0])
        for s in range(degree + 1):
            if s != r:
                basis *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        slope = np.polyder(basis)
        for j in range(1, degree + 1):
            d[r, j - 1] = slope(tau[j])
    return tau, d


def point_fractions(widths: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Where a phase's state points lie, as fractions of it: each interval's start and Radau
    points but its last (the next interval's start), then the phase's end."""
    starts = np.concatenate([[0.0], np.cumsum(widths)[:-1]])
    d = tau.size - 1
    inner = (starts[:, None] + widths[:, None] * tau[None, :d]).ravel()
    return np.concatenate([inner, [1.0]])


def collocation_fractions(widths: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Where a phase's collocation (Radau) points lie, as fractions of it."""
    starts = np.concatenate([[0.0], np.cumsum(widths)[:-1]])
    return (starts[:, None] + widths[:, None] * tau[None, 1:]).ravel()


@dataclass(frozen=True)
class Scales:
    """Units of the NLP: length, speed, time, mass."""

    length_m: float
    speed_mps: float
    mass_kg: float

    @property
    def time_s(self) -> float:
        return self.length_m / self.speed_mps

    @property
    def state(self) -> np.ndarray:
        """The unit of each state component."""
        return np.array([self.length_m] * 3 + [self.speed_mps] * 3 + [self.mass_kg])


@dataclass(frozen=True)
class PathLimits:
    """Path constraints (None: none): |alpha| (rad), q (Pa), q |alpha| (Pa rad), the axial
    acceleration (g), each at every collocation point after the vertical rise."""

    alpha_max_rad: float | None = None
    q_max_pa: float | None = None
    q_alpha_max_parad: float | None = None
    axial_max_g: float | None = None


@dataclass
class Transcription:
    """The NLP of one mesh and how to read its solution."""

    nlp: dict[str, Any]
    lower_x: np.ndarray
    upper_x: np.ndarray
    lower_g: np.ndarray
    upper_g: np.ndarray
    layout: dict[str, Any] = field(default_factory=dict)


Target = Callable[[Any, Any, SymbolicModel, Any], tuple[list[Any], list[float], list[float]]]
"""target(r_m, v_mps, model, slack) -> (expressions, lower, upper): the final conditions,
scaled to order one; ``slack`` (None: none) is the dimensionless shortfall the target may take
(optimal.targets: of speed in circular speeds, of apogee radius in Earth radii)
a state target may take (the elastic form that finds the largest reachable speed)."""


class Collocation:
    """Builds the NLP of a phase plan on a mesh: ``mesh[k]`` the widths of phase k's
    intervals as fractions of the phase (summing to 1), each of polynomial degree ``degree``."""

    def __init__(self, model: SymbolicModel, plan: PhasePlan, initial_state: np.ndarray,
                 target: Target, limits: PathLimits, mesh: list[np.ndarray], degree: int = 3,
                 slack_bound: float | None = None, smoothing: float = 0.0) -> None:
        self.model = model
        self.plan = plan
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.target = target
        self.limits = limits
        self.mesh = [np.asarray(m, dtype=float) / float(np.sum(m)) for m in mesh]
        self.degree = int(degree)
        self.slack_bound = slack_bound
        self.smoothing = float(smoothing)
        radius = model.earth_radius_m
        self.scales = Scales(radius, math.sqrt(model.mu_m3ps2 / radius), plan.liftoff_mass_kg)
        self.tau, self.dmat = radau_matrices(self.degree)

    # -- symbolic pieces --------------------------------------------------------------------
    def _phase_functions(self, k: int) -> tuple[ca.Function, ca.Function]:
        """(rates, loads) of phase k on scaled arguments (``SymbolicModel.phase_functions``):
        rates(X, U) = dX/d(t / time unit)."""
        phase = self.plan.phases[k]
        return self.model.phase_functions(phase.propulsion, phase.vertical, self.scales.state,
                                          self.scales.time_s)

    def _differentiation(self, n: int) -> ca.DM:
        """The sparse (n d + 1, n d) matrix taking a phase's state points to the derivatives
        (per unit of interval time) at its collocation points."""
        d = self.degree
        m = np.zeros((n * d + 1, n * d))
        for i in range(n):
            m[i * d:i * d + d + 1, i * d:i * d + d] = self.dmat
        return ca.sparsify(ca.DM(m))

    def build(self) -> Transcription:
        s = self.scales
        plan = self.plan
        d = self.degree
        variables: list[Any] = []
        lower: list[np.ndarray] = []
        upper: list[np.ndarray] = []
        constraints: list[Any] = []
        g_lower: list[np.ndarray] = []
        g_upper: list[np.ndarray] = []
        layout: dict[str, Any] = {"phases": []}

        def add_variable(sym: Any, lo: Any, hi: Any) -> None:
            variables.append(ca.vec(sym))
            size = sym.numel()
            lower.append(np.broadcast_to(np.asarray(lo, dtype=float), (size,)).copy())
            upper.append(np.broadcast_to(np.asarray(hi, dtype=float), (size,)).copy())

        def add_constraint(expr: Any, lo: Any, hi: Any) -> None:
            e = ca.vec(expr)
            constraints.append(e)
            size = e.numel()
            g_lower.append(np.broadcast_to(np.asarray(lo, dtype=float), (size,)).copy())
            g_upper.append(np.broadcast_to(np.asarray(hi, dtype=float), (size,)).copy())

        t1 = None
        if plan.t1_bounds_s is not None:
            t1 = ca.MX.sym("t1")
            add_variable(t1, plan.t1_bounds_s[0] / s.time_s, plan.t1_bounds_s[1] / s.time_s)
        tf = ca.MX.sym("tf")
        add_variable(tf, 0.0, 2.0 * plan.max_final_time_s / s.time_s)
        slack = None
        if self.slack_bound is not None:
            slack = ca.MX.sym("target_slack")
            add_variable(slack, 0.0, self.slack_bound)

        def time_of(affine: Any) -> Any:
            if affine is None:
                return tf
            value = affine.constant / s.time_s
            return value + affine.per_t1 * t1 if affine.per_t1 != 0.0 and t1 is not None \
                else value

        start = 0.0
        previous_end = None
        previous_drop: Any = 0.0
        mass_floor = plan.final_dry_mass_kg / s.mass_kg
        for k, phase in enumerate(plan.phases):
            widths = self.mesh[k]
            n = widths.size
            end = time_of(phase.end_s)
            x = ca.MX.sym(f"X{k}", STATE_SIZE, n * d + 1)
            state_lo = np.array([-4.0] * 3 + [-4.0] * 3 + [mass_floor])
            state_hi = np.array([4.0] * 3 + [4.0] * 3 + [1.0])
            add_variable(x, np.tile(state_lo, n * d + 1), np.tile(state_hi, n * d + 1))
            u = ca.MX.sym(f"U{k}", 3, n * d)
            # the vertical rise's axis is the local vertical: its controls are fixed (IPOPT
            # takes fixed variables out of the problem)
            add_variable(u, 0.0 if phase.vertical else -1.0, 0.0 if phase.vertical else 1.0)
            if previous_end is None:
                add_constraint(x[:, 0] - ca.DM(self.initial_state / s.state), 0.0, 0.0)
            else:
                add_constraint(x[0:6, 0] - previous_end[0:6], 0.0, 0.0)
                add_constraint(x[6, 0] - (previous_end[6] - previous_drop), 0.0, 0.0)
            duration = end - start
            if isinstance(duration, ca.MX):
                add_constraint(duration, 1e-3 / s.time_s, np.inf)
            rates, loads = self._phase_functions(k)
            points = x[:, 1:]
            f = rates.map(n * d)(points, u)
            slopes = ca.mtimes(x, self._differentiation(n))
            step = ca.repmat(ca.DM(np.repeat(widths, d)).T, STATE_SIZE, 1)
            add_constraint(slopes - duration * (step * f), 0.0, 0.0)
            if not phase.vertical:
                add_constraint(ca.sum1(u * u), 1.0, 1.0)
                self._path_constraints(loads.map(n * d)(points, u), add_constraint)
            layout["phases"].append({"x": x, "u": u, "start": start, "end": end,
                                     "widths": widths})
            previous_end = x[:, -1]
            drop = phase.drop_kg
            previous_drop = ((drop.constant + drop.per_t1 * t1 * s.time_s)
                             if drop.per_t1 != 0.0 and t1 is not None
                             else drop.at(plan.t1_guess_s)) / s.mass_kg
            start = end
        final = previous_end
        assert final is not None
        r_f = final[0:3] * s.length_m
        v_f = final[3:6] * s.speed_mps
        expressions, lo, hi = self.target(r_f, v_f, self.model, slack)
        for e, a, b in zip(expressions, lo, hi, strict=True):
            add_constraint(e, a, b)
        objective = -final[6]
        if self.smoothing > 0.0:
            # a small price on the turn between neighbouring control points: on a state-
            # constrained arc (q at its limit) the axis is otherwise not unique from point to
            # point and IPOPT cycles (its cost: optimal.solve.LOAD_LIMIT_SMOOTHING)
            for entry, phase in zip(layout["phases"], plan.phases, strict=True):
                if entry["u"].shape[1] > 1 and not phase.vertical:
                    # sum |du|^2 / dt: the integral of the squared turn rate, the same price
                    # on every mesh (and a firmer hold on neighbours the finer the mesh)
                    gaps = np.diff(collocation_fractions(entry["widths"], self.tau))
                    turn = entry["u"][:, 1:] - entry["u"][:, :-1]
                    duration = entry["end"] - entry["start"]
                    objective = objective + self.smoothing / duration * ca.sum2(
                        ca.sum1(turn * turn) / ca.DM(gaps).T)
        if slack is not None:
            objective = objective + SLACK_WEIGHT * slack
        layout.update(t1=t1, tf=tf, slack=slack, final=final)
        nlp = {"x": ca.vertcat(*variables), "f": objective, "g": ca.vertcat(*constraints)}
        return Transcription(nlp, np.concatenate(lower), np.concatenate(upper),
                             np.concatenate(g_lower), np.concatenate(g_upper), layout)

    def _path_constraints(self, loads: Any, add: Callable[..., None]) -> None:
        lim = self.limits
        cos_alpha, q, alpha, axial = loads[0, :], loads[1, :], loads[2, :], loads[3, :]
        if lim.alpha_max_rad is not None:
            add(cos_alpha - math.cos(lim.alpha_max_rad), 0.0, np.inf)
        if lim.q_max_pa is not None:
            add(q / lim.q_max_pa, -np.inf, 1.0)
        if lim.q_alpha_max_parad is not None:
            add(q * alpha / lim.q_alpha_max_parad, -np.inf, 1.0)
        if lim.axial_max_g is not None:
            add(axial / lim.axial_max_g, -np.inf, 1.0)


SLACK_WEIGHT = 100.0
"""The price of a unit of target slack (a circular speed of speed, an Earth radius of apogee)
against a unit of scaled final mass: far above the true exchange rate (for speed about m_f / m_0
times the circular speed over Isp g0, below 1; for apogee less), so the slack is zero wherever
the target can be reached (an exact penalty)."""
