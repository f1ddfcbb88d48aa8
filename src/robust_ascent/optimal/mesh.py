"""Mesh refinement of the collocation: split the intervals where the solution is least exact.

After a solve, each interval's state polynomial is checked between its points: at the
midpoints of consecutive collocation points the polynomial's slope is compared with the
equations of motion there (the control taken between its neighbours), a residual that vanishes
where the polynomial solves the dynamics (the collocation error estimate of Betts, Practical
Methods for Optimal Control and Estimation Using Nonlinear Programming, 2nd ed., 2010,
sec. 4.7.2, evaluated at midpoints instead of by quadrature), and the path limits are checked
there too. The intervals whose residual is at least ``SPLIT_FRACTION`` of the worst, and those
where a limit is exceeded between points, are halved. A state limit (q at its maximum) is met
at the collocation points and can be exceeded between them, and only a finer mesh there
closes the gap; the dynamics are smooth elsewhere and keep their intervals.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from robust_ascent.optimal.transcription import Collocation, Transcription

SPLIT_FRACTION = 0.1
"""Intervals with a residual at least this fraction of the largest are halved."""
LIMIT_SLACK = 1e-3
"""A path limit exceeded by more than this fraction between points halves the interval."""


def _lagrange(tau: np.ndarray, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(values, slopes): the Lagrange basis of the nodes ``tau`` and its derivative at ``at``,
    each (len(tau), len(at))."""
    values = np.zeros((tau.size, at.size))
    slopes = np.zeros((tau.size, at.size))
    for r in range(tau.size):
        basis = np.poly1d([1.0])
        for s in range(tau.size):
            if s != r:
                basis *= np.poly1d([1.0, -tau[s]]) / (tau[r] - tau[s])
        values[r] = basis(at)
        slopes[r] = np.polyder(basis)(at)
    return values, slopes


def interval_errors(col: Collocation, tr: Transcription, solution: np.ndarray
                    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(residual, limit exceeded) of every interval of every phase."""
    layout = tr.layout
    phases = layout["phases"]
    outputs: list[Any] = []
    for p in phases:
        outputs += [p["x"], p["u"], ca.DM(p["start"]) if isinstance(p["start"], float)
                    else p["start"], ca.DM(p["end"]) if isinstance(p["end"], float) else p["end"]]
    values = ca.Function("mesh_read", [tr.nlp["x"]], outputs)(solution)
    d = col.degree
    tau = col.tau
    mid = 0.5 * (tau[:-1] + tau[1:])
    basis, slope = _lagrange(tau, mid)
    residuals: list[np.ndarray] = []
    exceeded: list[np.ndarray] = []
    for k, p in enumerate(phases):
        x = np.asarray(values[4 * k])
        u = np.asarray(values[4 * k + 1])
        duration = float(values[4 * k + 3]) - float(values[4 * k + 2])
        widths = p["widths"]
        n = widths.size
        points_x = []
        points_u = []
        points_slope = []
        for i in range(n):
            xi = x[:, i * d:i * d + d + 1]
            ui = u[:, i * d:i * d + d]
            points_x.append(xi @ basis)
            points_slope.append(xi @ slope / widths[i])
            # the control between two collocation points (before the first: the first's)
            left = np.concatenate([ui[:, :1], ui[:, :-1]], axis=1)
            between = left + ui
            points_u.append(between / np.maximum(np.linalg.norm(between, axis=0), 1e-12))
        xm = np.concatenate(points_x, axis=1)
        um = np.concatenate(points_u, axis=1)
        slope_m = np.concatenate(points_slope, axis=1)
        rates, loads = col._phase_functions(k)
        f = np.asarray(rates.map(n * d)(xm, um))
        residual = np.abs(slope_m - duration * f).max(axis=0).reshape(n, d).max(axis=1)
        residuals.append(residual)
        over = np.zeros(n, dtype=bool)
        if not col.plan.phases[k].vertical:
            load = np.asarray(loads.map(n * d)(xm, um))
            over = np.asarray(_exceeds(col, load).reshape(n, d).any(axis=1))
        exceeded.append(over)
    return residuals, exceeded


def _exceeds(col: Collocation, load: np.ndarray) -> np.ndarray:
    lim = col.limits
    _, q, alpha, axial = load
    bad = np.zeros(q.shape, dtype=bool)
    slack = 1.0 + LIMIT_SLACK
    if lim.alpha_max_rad is not None:
        bad |= alpha > lim.alpha_max_rad * slack
    if lim.q_max_pa is not None:
        bad |= q > lim.q_max_pa * slack
    if lim.q_alpha_max_parad is not None:
        bad |= q * alpha > lim.q_alpha_max_parad * slack
    if lim.axial_max_g is not None:
        bad |= axial > lim.axial_max_g * slack
    return bad


def refine(col: Collocation, tr: Transcription, solution: np.ndarray) -> list[np.ndarray]:
    """The next mesh: the least exact intervals halved (module docstring)."""
    residuals, exceeded = interval_errors(col, tr, solution)
    worst = max(float(np.max(r)) for r in residuals)
    mesh = []
    for widths, residual, over in zip(col.mesh, residuals, exceeded, strict=True):
        split = (residual >= SPLIT_FRACTION * worst) | over
        new = []
        for w, s in zip(widths, split, strict=True):
            new += [0.5 * w, 0.5 * w] if s else [w]
        mesh.append(np.array(new))
    return mesh
