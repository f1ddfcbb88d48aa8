"""Aerodynamic table look-up (eq. 7-10): nodes, symmetry, smoothness, clamping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robust_ascent.data.aero_tables import load_aero_table
from robust_ascent.physics.aerodynamics import (
    MAX_INDEX_CELLS,
    _bracket,
    aero_coefficients,
    aero_coefficients_indexed,
    bracket_index,
    bracket_indexed,
)

TABLE = load_aero_table("atlas_slv3c")
KERNEL = TABLE.kernel_array()


def coefficients(mach, alpha_deg, cubic=True):
    return aero_coefficients(mach, math.radians(alpha_deg), TABLE.mach, TABLE.alpha_deg, KERNEL,
                             cubic)


def test_published_axial_force_at_zero_alpha():
    """C_D(M, 0) = C_A(M) of the Atlas table (Table 5-1) at its own Mach nodes, exactly."""
    for mach, ca in [(0.0, 0.373), (0.9, 0.481), (1.1, 0.773), (2.0, 0.459), (10.0, 0.289)]:
        assert coefficients(mach, 0.0) == pytest.approx((ca, 0.0), abs=1e-12)


def test_normal_force_slope_converted_to_wind_axes():
    """At M = 2, alpha = 4 deg: C_N = 0.0785 x 4 (Table 5-2), C_A = 0.459 -> C_L, C_D."""
    a = math.radians(4.0)
    cn, ca = 0.0785 * 4.0, 0.459
    expected = (cn * math.sin(a) + ca * math.cos(a), cn * math.cos(a) - ca * math.sin(a))
    assert coefficients(2.0, 4.0) == pytest.approx(expected, abs=2e-6)  # CSV has 6 decimals


def test_drag_even_lift_odd_in_alpha():
    for mach in (0.5, 1.02, 3.3):
        cd_p, cl_p = coefficients(mach, 3.3)
        cd_m, cl_m = coefficients(mach, -3.3)
        assert cd_m == cd_p and cl_m == -cl_p


@pytest.mark.parametrize("cubic", [True, False])
def test_interpolation_stays_within_neighbouring_nodes(cubic):
    """PCHIP is monotone between nodes: no overshoot beyond the bracketing table values."""
    machs = np.linspace(0.0, 10.0, 2001)
    for j, alpha in enumerate(TABLE.alpha_deg):
        cd = np.array([coefficients(m, alpha, cubic)[0] for m in machs])
        i = np.clip(np.searchsorted(TABLE.mach, machs, side="right") - 1, 0, len(TABLE.mach) - 2)
        low = np.minimum(TABLE.cd[i, j], TABLE.cd[i + 1, j]) - 1e-12
        high = np.maximum(TABLE.cd[i, j], TABLE.cd[i + 1, j]) + 1e-12
        assert np.all((cd >= low) & (cd <= high))


def test_cubic_is_c1_across_mach_nodes():
    """The slope is continuous at interior nodes (the reason for PCHIP, docs/model.md)."""
    eps = 1e-7
    for mach in TABLE.mach[1:-1]:
        left = (coefficients(mach, 2.0)[0] - coefficients(mach - eps, 2.0)[0]) / eps
        right = (coefficients(mach + eps, 2.0)[0] - coefficients(mach, 2.0)[0]) / eps
        assert left == pytest.approx(right, abs=1e-4 * (1 + abs(left)))


def test_clamped_in_mach_extrapolated_in_alpha_outside_the_table():
    """Mach is clamped at the table's edge; beyond alpha = 8 deg the last alpha interval's
    slope continues (docs/model.md): C(16) = C(8) + 8 (C(8) - C(7))."""
    assert coefficients(25.0, 0.0) == coefficients(10.0, 0.0)
    for mach in (0.5, 2.0, 6.0):
        c7, c8 = np.array(coefficients(mach, 7.0)), np.array(coefficients(mach, 8.0))
        assert np.allclose(coefficients(mach, 16.0), c8 + 8.0 * (c8 - c7), rtol=0, atol=1e-12)
        cd_m, cl_m = coefficients(mach, -16.0)
        assert (cd_m, -cl_m) == coefficients(mach, 16.0)


@pytest.mark.parametrize("cubic", [True, False])
def test_indexed_look_up_is_bitwise_the_binary_search(cubic):
    """The kernel's O(1) look-up (index tables) gives exactly the binary search's values, at
    random points, on every node, just beside them and outside the table."""
    table = TABLE.kernel_fields(cubic)
    rng = np.random.default_rng(5)
    nodes = np.concatenate([TABLE.mach, np.nextafter(TABLE.mach, -np.inf),
                            np.nextafter(TABLE.mach, np.inf)])
    machs = np.concatenate([rng.uniform(-0.5, 11.0, 3000), nodes])
    alphas = np.concatenate([rng.uniform(-16.0, 16.0, 3000), np.resize(
        np.concatenate([TABLE.alpha_deg, -TABLE.alpha_deg, TABLE.alpha_deg + 1e-13]),
        nodes.size)])
    for mach, alpha in zip(machs, alphas, strict=True):
        a = math.radians(alpha)
        fast = aero_coefficients_indexed(mach, a, table["mach_grid"], table["mach_index"],
                                         table["alpha_grid_deg"], table["alpha_index"],
                                         table["aero"], cubic)
        assert fast == aero_coefficients(mach, a, TABLE.mach, TABLE.alpha_deg, KERNEL, cubic)


def test_index_table_of_an_uneven_grid():
    """On a grid whose intervals differ by 1e4 the indexed bracket still finds the binary
    search's interval (at most MAX_INDEX_CELLS cells, corrected by steps)."""
    grid = np.array([0.0, 1e-4, 0.5, 0.50001, 3.0, 1000.0])
    index = bracket_index(grid)
    assert index.size <= MAX_INDEX_CELLS + 1
    for x in np.concatenate([np.linspace(-1.0, 1001.0, 5001), grid,
                             np.nextafter(grid, np.inf), np.nextafter(grid, -np.inf)]):
        assert bracket_indexed(grid, index, x) == _bracket(grid, x)


def test_the_o1_look_up_takes_nan_without_leaving_the_table():
    # int(NaN) is the most negative integer: unguarded, the index table was read far out of
    # bounds (a segmentation fault in a flight whose state had gone non-finite)
    from robust_ascent.physics.aerodynamics import bracket_index, bracket_indexed

    grid = np.array([0.0, 0.5, 1.2, 3.0])
    index = bracket_index(grid)
    assert bracket_indexed(grid, index, math.nan) == (0, 0.0)
    for x in (-1.0, 0.0, 0.7, 1.2, 2.9, 3.0, 9.0):  # finite values: as the binary search
        i, w = bracket_indexed(grid, index, x)
        assert 0 <= i <= 2 and 0.0 <= w <= 1.0
