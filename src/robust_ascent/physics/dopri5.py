"""One step of the embedded Runge-Kutta pair of Dormand and Prince, 5(4), with its error.

J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta formulae", J. Comput. Appl.
Math. 6 (1980) 19-26 (the pair RK5(4)7M); the tableau as printed in Hairer, Norsett and
Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Springer 1993, sec. II.5,
Table 5.2. Seven stages c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1); the fifth-order solution
y1 = y0 + h sum b_i k_i propagates (local extrapolation), the embedded fourth-order one
gives the error estimate e = h sum (b_i - b*_i) k_i. The last stage is evaluated at
(t + h, y1) (first same as last, FSAL): an accepted step hands it to the next step as its
first stage, so a step costs six evaluations of eq. (1) where the right-hand side does not
change between steps.

Error norm (HNW I, sec. II.4, eq. 4.11): err = sqrt(mean_i (e_i / sc_i)^2) with
sc_i = tol (floor_i + max(|y0_i|, |y1_i|)); ERROR_FLOOR gives each state component the size
below which its error is measured absolutely. A step is accepted when err <= 1
(physics.step_control chooses the next step).

Dense output (HNW I, sec. II.6, the continuous extension of order 4 of Dormand and Prince's
pair, in the form of Hairer's DOPRI5 code): between y0 and y1,
y(t + theta h) = y0 + theta (dy + (1 - theta) (g + theta (dy - h k7 - g + (1 - theta) q)))
with dy = y1 - y0, g = h k1 - dy and q = h sum d_i k_i; the history records it between
steps (``dense_state``), at no cost in evaluations.

The coefficients are exact rationals; tests/physics/test_dopri5.py checks them against the
order conditions (order 5 for b, 4 for b*) in exact arithmetic.
"""

import math

from robust_ascent.physics.eom import derivatives
from robust_ascent.physics.jit import inline_kernel, kernel
from robust_ascent.physics.state import STATE_SIZE

C2 = 1.0 / 5.0
C3 = 3.0 / 10.0
C4 = 4.0 / 5.0
C5 = 8.0 / 9.0
A21 = 1.0 / 5.0
A31 = 3.0 / 40.0
A32 = 9.0 / 40.0
A41 = 44.0 / 45.0
A42 = -56.0 / 15.0
A43 = 32.0 / 9.0
A51 = 19372.0 / 6561.0
A52 = -25360.0 / 2187.0
A53 = 64448.0 / 6561.0
A54 = -212.0 / 729.0
A61 = 9017.0 / 3168.0
A62 = -355.0 / 33.0
A63 = 46732.0 / 5247.0
A64 = 49.0 / 176.0
A65 = -5103.0 / 18656.0
# fifth-order weights (b2 = 0); also the last stage's row a_7j (FSAL)
B1 = 35.0 / 384.0
B3 = 500.0 / 1113.0
B4 = 125.0 / 192.0
B5 = -2187.0 / 6784.0
B6 = 11.0 / 84.0
# b - b*, the embedded fourth-order weights b* = (5179/57600, 0, 7571/16695, 393/640,
# -92097/339200, 187/2100, 1/40) subtracted
E1 = 71.0 / 57600.0
E3 = -71.0 / 16695.0
E4 = 71.0 / 1920.0
E5 = -17253.0 / 339200.0
E6 = 22.0 / 525.0
E7 = -1.0 / 40.0

# dense output weights d_i (d2 = 0)
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0

ERROR_FLOOR = (1.0, 1.0, 1.0e4, 1.0e2, 1.0, 30.0, 1.0e3)
"""Per state component (lambda rad, tau rad, h m, V m/s, gamma rad, psi rad, m kg): the
magnitude below which its error is held to tol x floor rather than tol x |y|. The heading's
floor is 30 rad: its error is weighed lightly (measured over 30 designs at tol = 1e-7: 7 %
fewer evaluations, final heading still within 9e-4 deg of the reference, RK4 at 2 s 1e-2
deg), since with mu = 0 the heading feeds back into h, V and gamma only through the small
Coriolis and centrifugal terms."""

EVALUATIONS_PER_STEP = 6
"""Right-hand-side evaluations of a step whose first stage is known (FSAL)."""


@inline_kernel
def _combine1(s, dt, w1, k1):
    """s + dt (w1 k1 + ... + wn kn), component by component of the state, the terms summed
    in order (as the tableau's rows are written). One function per number of terms,
    written out: a generic loop over tuples of stages, inlined at every use, took the first
    compile some seconds."""
    return (s[0] + dt * (w1 * k1[0]),
            s[1] + dt * (w1 * k1[1]),
            s[2] + dt * (w1 * k1[2]),
            s[3] + dt * (w1 * k1[3]),
            s[4] + dt * (w1 * k1[4]),
            s[5] + dt * (w1 * k1[5]),
            s[6] + dt * (w1 * k1[6]))


@inline_kernel
def _combine2(s, dt, w1, w2, k1, k2):
    """``_combine1`` with 2 terms."""
    return (s[0] + dt * (w1 * k1[0] + w2 * k2[0]),
            s[1] + dt * (w1 * k1[1] + w2 * k2[1]),
            s[2] + dt * (w1 * k1[2] + w2 * k2[2]),
            s[3] + dt * (w1 * k1[3] + w2 * k2[3]),
            s[4] + dt * (w1 * k1[4] + w2 * k2[4]),
            s[5] + dt * (w1 * k1[5] + w2 * k2[5]),
            s[6] + dt * (w1 * k1[6] + w2 * k2[6]))


@inline_kernel
def _combine3(s, dt, w1, w2, w3, k1, k2, k3):
    """``_combine1`` with 3 terms."""
    return (s[0] + dt * (w1 * k1[0] + w2 * k2[0] + w3 * k3[0]),
            s[1] + dt * (w1 * k1[1] + w2 * k2[1] + w3 * k3[1]),
            s[2] + dt * (w1 * k1[2] + w2 * k2[2] + w3 * k3[2]),
            s[3] + dt * (w1 * k1[3] + w2 * k2[3] + w3 * k3[3]),
            s[4] + dt * (w1 * k1[4] + w2 * k2[4] + w3 * k3[4]),
            s[5] + dt * (w1 * k1[5] + w2 * k2[5] + w3 * k3[5]),
            s[6] + dt * (w1 * k1[6] + w2 * k2[6] + w3 * k3[6]))


@inline_kernel
def _combine4(s, dt, w1, w2, w3, w4, k1, k2, k3, k4):
    """``_combine1`` with 4 terms."""
    return (s[0] + dt * (w1 * k1[0] + w2 * k2[0] + w3 * k3[0] + w4 * k4[0]),
            s[1] + dt * (w1 * k1[1] + w2 * k2[1] + w3 * k3[1] + w4 * k4[1]),
            s[2] + dt * (w1 * k1[2] + w2 * k2[2] + w3 * k3[2] + w4 * k4[2]),
            s[3] + dt * (w1 * k1[3] + w2 * k2[3] + w3 * k3[3] + w4 * k4[3]),
            s[4] + dt * (w1 * k1[4] + w2 * k2[4] + w3 * k3[4] + w4 * k4[4]),
            s[5] + dt * (w1 * k1[5] + w2 * k2[5] + w3 * k3[5] + w4 * k4[5]),
            s[6] + dt * (w1 * k1[6] + w2 * k2[6] + w3 * k3[6] + w4 * k4[6]))


@inline_kernel
def _combine5(s, dt, w1, w2, w3, w4, w5, k1, k2, k3, k4, k5):
    """``_combine1`` with 5 terms."""
    return (s[0] + dt * (w1 * k1[0] + w2 * k2[0] + w3 * k3[0] + w4 * k4[0] + w5 * k5[0]),
            s[1] + dt * (w1 * k1[1] + w2 * k2[1] + w3 * k3[1] + w4 * k4[1] + w5 * k5[1]),
            s[2] + dt * (w1 * k1[2] + w2 * k2[2] + w3 * k3[2] + w4 * k4[2] + w5 * k5[2]),
            s[3] + dt * (w1 * k1[3] + w2 * k2[3] + w3 * k3[3] + w4 * k4[3] + w5 * k5[3]),
            s[4] + dt * (w1 * k1[4] + w2 * k2[4] + w3 * k3[4] + w4 * k4[4] + w5 * k5[4]),
            s[5] + dt * (w1 * k1[5] + w2 * k2[5] + w3 * k3[5] + w4 * k4[5] + w5 * k5[5]),
            s[6] + dt * (w1 * k1[6] + w2 * k2[6] + w3 * k3[6] + w4 * k4[6] + w5 * k5[6]))


@inline_kernel
def error_norm(s, new, dt, stages, tolerance):
    """HNW's RMS norm of the embedded error estimate dt sum (b_i - b*_i) k_i, in units of the
    tolerance; ``stages`` = (k1, k3, k4, k5, k6, k7) (b2 = b*2 = 0)."""
    k1, k3, k4, k5, k6, k7 = stages
    total = 0.0
    for j in range(STATE_SIZE):
        e = dt * (E1 * k1[j] + E3 * k3[j] + E4 * k4[j] + E5 * k5[j] + E6 * k6[j] + E7 * k7[j])
        scale = tolerance * (ERROR_FLOOR[j] + max(abs(s[j]), abs(new[j])))
        total += (e / scale) * (e / scale)
    return math.sqrt(total / STATE_SIZE)


@kernel
def dopri5_step(t, dt, s, k1, rhs, law_state, tables, tolerance):
    """(y1, k7, err, q): one Dormand-Prince 5(4) step of eq. (1) over dt from state tuple
    ``s`` at time t, whose first stage k1 = f(t, s) is given (rhs, law state, tables:
    physics.eom.derivatives's); k7 = f(t + dt, y1) is the next step's first stage
    (FSAL), err the error norm at ``tolerance`` (accept when <= 1) and q the dense output's last
    term (``dense_state``)."""
    k2 = derivatives(t + C2 * dt, _combine1(s, dt, A21, k1), rhs, law_state, tables)
    k3 = derivatives(t + C3 * dt, _combine2(s, dt, A31, A32, k1, k2), rhs, law_state,
                     tables)
    k4 = derivatives(t + C4 * dt, _combine3(s, dt, A41, A42, A43, k1, k2, k3), rhs,
                     law_state, tables)
    k5 = derivatives(t + C5 * dt, _combine4(s, dt, A51, A52, A53, A54, k1, k2, k3, k4), rhs,
                     law_state, tables)
    k6 = derivatives(t + dt, _combine5(s, dt, A61, A62, A63, A64, A65, k1, k2, k3, k4, k5),
                     rhs, law_state, tables)
    new = _combine5(s, dt, B1, B3, B4, B5, B6, k1, k3, k4, k5, k6)
    k7 = derivatives(t + dt, new, rhs, law_state, tables)
    zero = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    q = _combine5(zero, dt, D1, D3, D4, D5, D6, k1, k3, k4, k5, k6)
    q = (q[0] + dt * D7 * k7[0], q[1] + dt * D7 * k7[1], q[2] + dt * D7 * k7[2],
         q[3] + dt * D7 * k7[3], q[4] + dt * D7 * k7[4], q[5] + dt * D7 * k7[5],
         q[6] + dt * D7 * k7[6])
    return new, k7, error_norm(s, new, dt, (k1, k3, k4, k5, k6, k7), tolerance), q


@inline_kernel
def _dense(theta, y0, y1, f0, f1, dt, q):
    dy = y1 - y0
    g = dt * f0 - dy
    rest = 1.0 - theta
    return y0 + theta * (dy + rest * (g + theta * (dy - dt * f1 - g + rest * q)))


@inline_kernel
def dense_state(theta, s, new, k1, k7, dt, q):
    """The state at t + theta dt (0 <= theta <= 1) by the dense output of the step from s to
    ``new`` (first and last stages k1, k7, last term q)."""
    return (_dense(theta, s[0], new[0], k1[0], k7[0], dt, q[0]),
            _dense(theta, s[1], new[1], k1[1], k7[1], dt, q[1]),
            _dense(theta, s[2], new[2], k1[2], k7[2], dt, q[2]),
            _dense(theta, s[3], new[3], k1[3], k7[3], dt, q[3]),
            _dense(theta, s[4], new[4], k1[4], k7[4], dt, q[4]),
            _dense(theta, s[5], new[5], k1[5], k7[5], dt, q[5]),
            _dense(theta, s[6], new[6], k1[6], k7[6], dt, q[6]))
