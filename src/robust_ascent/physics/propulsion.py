"""Propulsion, eq. (3)-(6): thrust with back-pressure loss and the mass flow of eq. (1).

The kernel sees the engines that burn in a flight segment as two sums over engines,
k T'_vac and k A'_e, so eq. (3)-(4), T = k (T'_vac - p A'_e), is one multiply-add.
"""

from robust_ascent.physics.jit import inline_kernel

STANDARD_GRAVITY_MPS2 = 9.80665
"""g0 in Isp g0: the unit convention of specific impulse, not the local gravity."""


@inline_kernel
def thrust_n(thrust_vac_n: float, exit_area_m2: float, pressure_pa: float) -> float:
    """T = T_vac - p A_e (eq. 3-4, 6) for engines with total vacuum thrust and exit area."""
    return thrust_vac_n - pressure_pa * exit_area_m2


@inline_kernel
def mass_flow_kgps(thrust_vac_n: float, isp_vac_s: float) -> float:
    """|dm/dt| = T_vac / (Isp g0) (eq. 1, last line; eq. 5-6: Isp is the engine's)."""
    return thrust_vac_n / (isp_vac_s * STANDARD_GRAVITY_MPS2)
