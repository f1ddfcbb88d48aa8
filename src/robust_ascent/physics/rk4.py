"""The classical fourth-order Runge-Kutta step of eq. (1).

The fixed-step method's step (``numerics.method = "rk4"``), and the adaptive method's on
guidance cycles (physics.flight); the event locator's trials are such steps when the step
being refined was one (physics.events.locate).
"""

from robust_ascent.physics.eom import derivatives
from robust_ascent.physics.jit import kernel

EVALUATIONS_PER_STEP = 4
"""Right-hand-side evaluations of an RK4 step."""


@kernel
def rk4_step(t, dt, s, rhs, law_state, tables):
    """One classical RK4 step of eq. (1) from state tuple ``s`` at time t over dt (rhs, law
    state, tables: physics.eom.derivatives's)."""
    k1 = derivatives(t, s, rhs, law_state, tables)
    h2 = 0.5 * dt
    s2 = (s[0] + h2 * k1[0], s[1] + h2 * k1[1], s[2] + h2 * k1[2], s[3] + h2 * k1[3],
          s[4] + h2 * k1[4], s[5] + h2 * k1[5], s[6] + h2 * k1[6])
    k2 = derivatives(t + h2, s2, rhs, law_state, tables)
    s3 = (s[0] + h2 * k2[0], s[1] + h2 * k2[1], s[2] + h2 * k2[2], s[3] + h2 * k2[3],
          s[4] + h2 * k2[4], s[5] + h2 * k2[5], s[6] + h2 * k2[6])
    k3 = derivatives(t + h2, s3, rhs, law_state, tables)
    s4 = (s[0] + dt * k3[0], s[1] + dt * k3[1], s[2] + dt * k3[2], s[3] + dt * k3[3],
          s[4] + dt * k3[4], s[5] + dt * k3[5], s[6] + dt * k3[6])
    k4 = derivatives(t + dt, s4, rhs, law_state, tables)
    w = dt / 6.0
    return (
        s[0] + w * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
        s[1] + w * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
        s[2] + w * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
        s[3] + w * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
        s[4] + w * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
        s[5] + w * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
        s[6] + w * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]),
    )
