"""Inverse-square gravity over a spherical Earth, eq. (11)."""

from robust_ascent.physics.jit import inline_kernel


@inline_kernel
def gravity_mps2(radius_m: float, surface_gravity_mps2: float, earth_radius_m: float) -> float:
    """g = g0 (r0 / r)^2 (eq. 11); ``radius_m`` is r, the distance from Earth's centre."""
    # r0 (1 / r): the reciprocal is the one eq. (1)'s right-hand side shares (physics.eom)
    ratio = earth_radius_m * (1.0 / radius_m)
    return surface_gravity_mps2 * ratio * ratio
