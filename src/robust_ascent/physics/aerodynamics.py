"""Aerodynamic coefficients and forces, eq. (7)-(10), from a rectilinear (Mach, alpha) table.

The table array ``aero`` has shape (4, n_mach, n_alpha): C_D, C_L, dC_D/dM, dC_L/dM at the
nodes. Between Mach nodes the coefficients follow the cubic Hermite curve through the node
values and slopes (PCHIP slopes by default, see robust_ascent.data.aero_tables), which is C1:
a piecewise-linear table has a kink at every Mach node, and each kink the fixed-step RK4
crosses costs it its fourth order (docs/model.md, "Aerodynamic interpolation"). With
``mach_cubic`` false the interpolation is linear in Mach. It is always linear in alpha.

C_D is even and C_L odd in alpha (axisymmetric body), so the table holds alpha >= 0 only.
Mach outside the table is clamped to its edges (dynamic pressure is small beyond the packaged
table's M = 10). Beyond the table's largest |alpha| the coefficients are extrapolated
linearly with the last alpha interval's slope: the source data are a normal-force slope, so
C_N grows linearly with alpha there, while clamping would freeze lift and drag. Designs in the
paper's bounds reach |alpha| of about 15 deg at a few kPa of dynamic pressure.

The integrator's look-up (``aero_coefficients_indexed``) finds the bracketing interval in O(1):
an index table on a uniform grid no coarser than the smallest node interval
(:func:`bracket_index`) gives the interval of the cell, and at most a step or two corrects it.
It returns the same interval as the binary search of ``aero_coefficients``, so the two give
bitwise the same coefficients.
"""

import math

import numpy as np

from robust_ascent.physics.jit import inline_kernel, kernel

CD = 0
CL = 1
CD_DMACH = 2
CL_DMACH = 3
MAX_INDEX_CELLS = 100_000
"""Index tables hold at most this many cells (a finer grid only costs correction steps)."""



@inline_kernel
def _bracket(grid: np.ndarray, x: float) -> tuple[int, float]:
    """Index i and weight w with x = (1 - w) grid[i] + w grid[i + 1], clamped to the grid."""
    n = grid.shape[0]
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if grid[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@inline_kernel
def _bracket_extrapolating(grid: np.ndarray, x: float) -> tuple[int, float]:
    """As _bracket for x >= grid[0], but beyond the last node w > 1 (linear extrapolation)."""
    n = grid.shape[0]
    if x >= grid[n - 1]:
        return n - 2, (x - grid[n - 2]) / (grid[n - 1] - grid[n - 2])
    return _bracket(grid, x)


def bracket_index(grid: np.ndarray) -> np.ndarray:
    """The index table of ``bracket_indexed``: index[c] is the interval of ``grid`` holding
    x = grid[0] + c / cells_per_unit, cells_per_unit = (len(index) - 1) / (grid[-1] - grid[0]),
    on cells no longer than the smallest interval (at most MAX_INDEX_CELLS)."""
    grid = np.asarray(grid, dtype=np.float64)
    span = float(grid[-1] - grid[0])
    cells = min(MAX_INDEX_CELLS, math.ceil(span / float(np.min(np.diff(grid)))) + 1)
    per_unit = cells / span
    x = grid[0] + np.arange(cells + 1) / per_unit
    index = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    return np.ascontiguousarray(index, dtype=np.int64)


@inline_kernel
def bracket_indexed(grid: np.ndarray, index: np.ndarray, x: float) -> tuple[int, float]:
    """As ``_bracket`` (the same interval, hence bitwise the same weight) in O(1): the index
    table (``bracket_index``) gives the interval of x's cell, corrected by a step where a node
    lies in the cell."""
    n = grid.shape[0]
    if not x > grid[0]:  # also NaN: int(NaN) would index far outside the table
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    cells_per_unit = (index.shape[0] - 1) / (grid[n - 1] - grid[0])  # bracket_index's
    cell = min(int((x - grid[0]) * cells_per_unit), index.shape[0] - 1)
    i = index[cell]
    while i > 0 and grid[i] > x:
        i -= 1
    while i < n - 2 and grid[i + 1] <= x:
        i += 1
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


@inline_kernel
def _bracket_indexed_extrapolating(grid: np.ndarray, index: np.ndarray, x: float
                                   ) -> tuple[int, float]:
    """As _bracket_extrapolating, by ``bracket_indexed``."""
    n = grid.shape[0]
    if x >= grid[n - 1]:
        return n - 2, (x - grid[n - 2]) / (grid[n - 1] - grid[n - 2])
    return bracket_indexed(grid, index, x)


@inline_kernel
def _interpolate(i: int, w: float, j: int, wa: float, alpha_rad: float, mach_grid: np.ndarray,
                 aero: np.ndarray, mach_cubic: bool) -> tuple[float, float]:
    """(C_D, C_L) in the table cell (i, j) at weights w (Mach) and wa (alpha)."""
    if mach_cubic:
        # cubic Hermite basis on [M_i, M_i+1]; slopes scale with the interval width
        dm = mach_grid[i + 1] - mach_grid[i]
        w2 = w * w
        w3 = w2 * w
        h00 = 2.0 * w3 - 3.0 * w2 + 1.0
        h01 = 3.0 * w2 - 2.0 * w3
        h10 = (w3 - 2.0 * w2 + w) * dm
        h11 = (w3 - w2) * dm
    else:
        h00 = 1.0 - w
        h01 = w
        h10 = 0.0
        h11 = 0.0
    cd_j = (h00 * aero[CD, i, j] + h01 * aero[CD, i + 1, j]
            + h10 * aero[CD_DMACH, i, j] + h11 * aero[CD_DMACH, i + 1, j])
    cd_k = (h00 * aero[CD, i, j + 1] + h01 * aero[CD, i + 1, j + 1]
            + h10 * aero[CD_DMACH, i, j + 1] + h11 * aero[CD_DMACH, i + 1, j + 1])
    cl_j = (h00 * aero[CL, i, j] + h01 * aero[CL, i + 1, j]
            + h10 * aero[CL_DMACH, i, j] + h11 * aero[CL_DMACH, i + 1, j])
    cl_k = (h00 * aero[CL, i, j + 1] + h01 * aero[CL, i + 1, j + 1]
            + h10 * aero[CL_DMACH, i, j + 1] + h11 * aero[CL_DMACH, i + 1, j + 1])
    cd = cd_j + wa * (cd_k - cd_j)
    cl = cl_j + wa * (cl_k - cl_j)
    if alpha_rad < 0.0:
        cl = -cl
    return cd, cl


@kernel
def aero_coefficients(
    mach: float,
    alpha_rad: float,
    mach_grid: np.ndarray,
    alpha_grid_deg: np.ndarray,
    aero: np.ndarray,
    mach_cubic: bool,
) -> tuple[float, float]:
    """(C_D, C_L) at Mach number and angle of attack (eq. 10), by binary search."""
    alpha_deg = abs(alpha_rad) * 57.29577951308232
    i, w = _bracket(mach_grid, mach)
    j, wa = _bracket_extrapolating(alpha_grid_deg, alpha_deg)
    return _interpolate(i, w, j, wa, alpha_rad, mach_grid, aero, mach_cubic)


@inline_kernel
def aero_coefficients_indexed(mach: float, alpha_rad: float, mach_grid: np.ndarray,
                              mach_index: np.ndarray, alpha_grid_deg: np.ndarray,
                              alpha_index: np.ndarray, aero: np.ndarray, mach_cubic: bool
                              ) -> tuple[float, float]:
    """``aero_coefficients`` with O(1) look-ups (index tables of ``bracket_index``): bitwise
    the same values. The arrays come one by one, not in a bundle: an array taken out of a
    bundle inside an inlined function is counted up and down (atomically) on every call."""
    alpha_deg = abs(alpha_rad) * 57.29577951308232
    i, w = bracket_indexed(mach_grid, mach_index, mach)
    j, wa = _bracket_indexed_extrapolating(alpha_grid_deg, alpha_index, alpha_deg)
    return _interpolate(i, w, j, wa, alpha_rad, mach_grid, aero, mach_cubic)


@inline_kernel
def drag_lift_n(
    density_kgpm3: float, speed_mps: float, reference_area_m2: float, cd: float, cl: float
) -> tuple[float, float]:
    """D = q S_b C_D and L = q S_b C_L with q = rho V^2 / 2 (eq. 7-8)."""
    qs = 0.5 * density_kgpm3 * speed_mps * speed_mps * reference_area_m2
    return qs * cd, qs * cl
