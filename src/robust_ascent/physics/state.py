"""The state of eq. (1) and what every trajectory of a batch shares.

State (SI, radians), a tuple of seven floats in the kernels: longitude lambda, latitude tau,
altitude h, Earth-relative speed V, flight-path angle gamma, heading psi (from east towards
north, as eq. 1's d(lambda)/dt = V cos(gamma) cos(psi) / (r cos(tau)) implies), mass m. The
indices below name its entries; event kinds (physics.events) and statuses (physics.flight)
live in namespaces of their own, so that no name here can be shadowed by one of theirs.
"""

from collections import namedtuple

from robust_ascent.physics.jit import inline_kernel

LONGITUDE = 0
LATITUDE = 1
ALTITUDE = 2
SPEED = 3
FLIGHT_PATH_ANGLE = 4
HEADING = 5
MASS = 6
STATE_SIZE = 7

# Layout of the environment vector ``Tables.env`` shared by every trajectory of a batch.
ENV_EARTH_RADIUS_M = 0
ENV_SURFACE_GRAVITY_MPS2 = 1
ENV_ROTATION_RATE_RADPS = 2
ENV_REFERENCE_AREA_M2 = 3
ENV_ATMOSPHERE_SPACING_M = 4
ENV_ALPHA_MAX_RAD = 5  # the attitude limits (physics.eom.flown_alpha_rad; inf: none)
ENV_ALPHA_MIN_Q_PA = 6
ENV_Q_ALPHA_MAX_PARAD = 7
ENV_SIZE = 8

Tables = namedtuple("Tables", ["env", "atm", "mach_grid", "mach_index", "alpha_grid_deg",
                               "alpha_index", "aero", "mach_cubic", "steering"])
"""What every trajectory of a batch shares: ``env`` (ENV_*), the US76 kernel table
(physics.atmosphere) and the aerodynamic table, its fields flat (numba's parallel loops take
no bundle nested in a bundle): the Mach and alpha (deg) grids with their index tables
(physics.aerodynamics.bracket_index), the (4, n_mach, n_alpha) coefficient array ``aero``
(C_D, C_L, dC_D/dM, dC_L/dM) and whether Mach is interpolated by cubic Hermite (else
linearly), and the steering table of the tabulated law (physics.guidance.STEER_*: one row
per interval of time; a row of zeros for the other laws). A kernel takes each array out once
and hands the arrays on one by one."""

Planet = namedtuple("Planet", ["radius_m", "rotation_rate_radps", "mu_m3ps2"])
"""The Earth as events and guidance see it: radius, rotation rate and mu = g0 r0^2 (eq. 11)."""


@inline_kernel
def planet_of(env):
    """The Planet bundle of an environment vector."""
    radius = env[ENV_EARTH_RADIUS_M]
    return Planet(radius, env[ENV_ROTATION_RATE_RADPS],
                  env[ENV_SURFACE_GRAVITY_MPS2] * radius * radius)
