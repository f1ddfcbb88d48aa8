"""The Dormand-Prince 5(4) pair: its tableau against the order conditions in exact arithmetic,
its dense output, and the faster right-hand side it calls against eq. (1)'s reference form."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from robust_ascent.physics import dopri5, peg
from robust_ascent.physics.eom import Rhs, derivatives
from robust_ascent.plan import compile_plan

import eom_oracle


def _row(text: str) -> list[Fraction]:
    return [Fraction(x) for x in text.split()]


C = _row("0 1/5 3/10 4/5 8/9 1 1")
A = [_row(r) for r in (
    "",
    "1/5",
    "3/40 9/40",
    "44/45 -56/15 32/9",
    "19372/6561 -25360/2187 64448/6561 -212/729",
    "9017/3168 -355/33 46732/5247 49/176 -5103/18656",
    "35/384 0 500/1113 125/192 -2187/6784 11/84",
)]
B = [*A[6], Fraction(0)]
B_STAR = _row("5179/57600 0 7571/16695 393/640 -92097/339200 187/2100 1/40")
D = _row("-12715105075/11282082432 0 87487479700/32700410799 -10690763975/1880347072 "
         "701980252875/199316789632 -1453857185/822651844 69997945/29380423")


def _a(i: int, j: int) -> Fraction:
    return A[i][j] if j < len(A[i]) else Fraction(0)


def _conditions(b: list[Fraction], order: int) -> list[tuple[Fraction, Fraction]]:
    """(sum, expected) of every order condition (rooted tree) up to ``order``."""
    n = 7
    ac = [sum(_a(i, j) * C[j] for j in range(n)) for i in range(n)]
    ac2 = [sum(_a(i, j) * C[j] ** 2 for j in range(n)) for i in range(n)]
    aac = [sum(_a(i, j) * ac[j] for j in range(n)) for i in range(n)]
    rows = {
        1: [(sum(b), Fraction(1))],
        2: [(sum(b[i] * C[i] for i in range(n)), Fraction(1, 2))],
        3: [(sum(b[i] * C[i] ** 2 for i in range(n)), Fraction(1, 3)),
            (sum(b[i] * ac[i] for i in range(n)), Fraction(1, 6))],
        4: [(sum(b[i] * C[i] ** 3 for i in range(n)), Fraction(1, 4)),
            (sum(b[i] * C[i] * ac[i] for i in range(n)), Fraction(1, 8)),
            (sum(b[i] * ac2[i] for i in range(n)), Fraction(1, 12)),
            (sum(b[i] * aac[i] for i in range(n)), Fraction(1, 24))],
        5: [(sum(b[i] * C[i] ** 4 for i in range(n)), Fraction(1, 5)),
            (sum(b[i] * C[i] ** 2 * ac[i] for i in range(n)), Fraction(1, 10)),
            (sum(b[i] * ac[i] ** 2 for i in range(n)), Fraction(1, 20)),
            (sum(b[i] * C[i] * ac2[i] for i in range(n)), Fraction(1, 15)),
            (sum(b[i] * sum(_a(i, j) * C[j] ** 3 for j in range(n)) for i in range(n)),
             Fraction(1, 20)),
            (sum(b[i] * C[i] * aac[i] for i in range(n)), Fraction(1, 30)),
            (sum(b[i] * sum(_a(i, j) * C[j] * ac[j] for j in range(n)) for i in range(n)),
             Fraction(1, 40)),
            (sum(b[i] * sum(_a(i, j) * ac2[j] for j in range(n)) for i in range(n)),
             Fraction(1, 60)),
            (sum(b[i] * sum(_a(i, j) * aac[j] for j in range(n)) for i in range(n)),
             Fraction(1, 120))],
    }
    return [row for k in range(1, order + 1) for row in rows[k]]


def test_rows_sum_to_the_nodes():
    for i in range(1, 7):
        assert sum(A[i]) == C[i]


def test_fifth_order_solution_meets_all_17_conditions():
    conditions = _conditions(B, 5)
    assert len(conditions) == 17
    assert all(total == expected for total, expected in conditions)


def test_embedded_solution_is_fourth_order_not_fifth():
    assert all(total == expected for total, expected in _conditions(B_STAR, 4))
    assert any(total != expected for total, expected in _conditions(B_STAR, 5))


def test_module_constants_are_the_rationals():
    exact = [float(x) for row in A[1:6] for x in row]
    module = [dopri5.A21, dopri5.A31, dopri5.A32, dopri5.A41, dopri5.A42, dopri5.A43,
              dopri5.A51, dopri5.A52, dopri5.A53, dopri5.A54, dopri5.A61, dopri5.A62,
              dopri5.A63, dopri5.A64, dopri5.A65]
    assert exact == module
    errors = [B[i] - B_STAR[i] for i in range(7)]
    assert errors[1] == 0
    pairs = [(C[1:5], (dopri5.C2, dopri5.C3, dopri5.C4, dopri5.C5)),
             ([B[i] for i in (0, 2, 3, 4, 5)],
              (dopri5.B1, dopri5.B3, dopri5.B4, dopri5.B5, dopri5.B6)),
             ([errors[i] for i in (0, 2, 3, 4, 5, 6)],
              (dopri5.E1, dopri5.E3, dopri5.E4, dopri5.E5, dopri5.E6, dopri5.E7)),
             ([D[i] for i in (0, 2, 3, 4, 5, 6)],
              (dopri5.D1, dopri5.D3, dopri5.D4, dopri5.D5, dopri5.D6, dopri5.D7))]
    for rationals, floats in pairs:
        assert [float(x) for x in rationals] == list(floats)


def _dense_weights(theta: Fraction) -> list[Fraction]:
    """b_i(theta) of the dense output, expanded from dopri5's formula:
    theta dy + theta (1 - theta) g + theta^2 (1 - theta) (2 dy - h k1 - h k7)
    + theta^2 (1 - theta)^2 q, with dy = h sum b_i k_i, g = h k1 - dy, q = h sum d_i k_i."""
    rest = 1 - theta
    weights = []
    for i in range(7):
        first, last = Fraction(int(i == 0)), Fraction(int(i == 6))
        weights.append(theta * B[i] + theta * rest * (first - B[i])
                       + theta ** 2 * rest * (2 * B[i] - first - last)
                       + theta ** 2 * rest ** 2 * D[i])
    return weights


@pytest.mark.parametrize("theta", _row("1/7 1/3 1/2 5/8 9/10"))
def test_dense_output_is_fourth_order_at_every_theta(theta):
    """The continuous extension meets the order conditions up to 4 with theta^k scaling:
    sum b_i(theta) Phi_i(t) = theta^rho(t) / gamma(t) for each tree t (HNW I, sec. II.6)."""
    b = _dense_weights(theta)
    for k, (total, expected) in enumerate(_conditions(b, 4)):
        power = (1, 2, 3, 3, 4, 4, 4, 4)[k]
        assert total == expected * theta ** power, k
    assert _dense_weights(Fraction(1)) == B
    assert _dense_weights(Fraction(0)) == [Fraction(0)] * 7


def test_dense_output_interpolates_a_known_solution():
    """On y' = (cos t, -y sin t, ...) the dense state between two steps is within a
    fourth-order error of the exact solution, and exact at the ends."""
    exact = np.array([math.sin(0.3), math.exp(math.cos(0.3))])
    s = (exact[0], exact[1], 0.0, 0.0, 0.0, 0.0, 0.0)

    def f(t, y):
        return (math.cos(t), -y[1] * math.sin(t), 0.0, 0.0, 0.0, 0.0, 0.0)

    for dt, limit in ((0.4, 2e-5), (0.2, 1e-6)):
        t = 0.3
        k = [f(t, s)]
        for i in range(1, 7):
            y = tuple(s[j] + dt * sum(float(_a(i, m)) * k[m][j] for m in range(i))
                      for j in range(7))
            k.append(f(t + float(C[i]) * dt, y))
        new = tuple(s[j] + dt * sum(float(B[m]) * k[m][j] for m in range(7)) for j in range(7))
        q = tuple(dt * sum(float(D[m]) * k[m][j] for m in range(7)) for j in range(7))
        for theta in (0.0, 0.25, 0.5, 0.75, 1.0):
            y = dopri5.dense_state(theta, s, new, k[0], k[6], dt, q)
            tt = t + theta * dt
            assert abs(y[0] - math.sin(tt)) < limit
            assert abs(y[1] - math.exp(math.cos(tt))) < limit
        assert dopri5.dense_state(1.0, s, new, k[0], k[6], dt, q)[:2] == new[:2]


FLOOR = np.array([1e-6, 1e-6, 1.0, 1.0, 1e-4, 1e-4, 1.0, 1e-3])  # rad/s, m/s, m/s2, kg/s, rad
LIMITS = ((math.inf, 0.0, math.inf),  # none; then |alpha| <= 4 deg above 2 kPa, q alpha 60 kPa deg
          (math.radians(4.0), 2000.0, 1000.0 * math.radians(60.0)))
"""The attitude limits (Rhs.alpha_max_rad, alpha_min_q_pa, q_alpha_max_parad) the right-hand
side is checked with: the random states put them in force in about half the draws."""


@pytest.mark.parametrize("law", ["paper", "linear-tangent", "closed-loop"])
def test_right_hand_side_agrees_with_eq1_as_printed(config, law):
    """physics.eom.derivatives (shared reciprocals, O(1) aerodynamic look-up) against eq. (1)
    written term by term (tests/eom_oracle.py) over random states, vertical, holding and free:
    within 1e-13 relative, or 1e-13 of the size of the terms of a rate that cancel (gamma's:
    gravity against lift and centrifugal, about 1e-4 rad/s); with and without the attitude
    limits (the oracle clips alpha its own way)."""
    from robust_ascent.config import with_law

    cfg = with_law(config, law)
    x = {"paper": [153.54, 365.49, 25.34], "linear-tangent": [160.0, 330.0, 26.0, -7.0],
         "closed-loop": [153.55, 27.06]}[law]
    plan = compile_plan(cfg, [x])
    rng = np.random.default_rng(3)
    params = plan.trajectories.params[0]
    gstate = np.zeros(peg.GS_SIZE)
    seg = plan.segments
    for _ in range(400):
        state = (rng.uniform(-1.5, -1.2), rng.uniform(0.4, 0.6), rng.uniform(0.0, 3e5),
                 rng.uniform(5.0, 8000.0), rng.uniform(-0.3, 1.56), rng.uniform(-0.5, 0.5),
                 rng.uniform(1.6e5, 1.6e6))
        k = rng.integers(seg.end.shape[1])
        t = rng.uniform(0.0, 400.0)
        cases = [(vertical, holding, limits)
                 for vertical, holding in ((True, True), (False, True), (False, False))
                 for limits in LIMITS]
        for vertical, holding, limits in cases:
            rhs = Rhs(seg.thrust_vac[0, k], seg.exit_area[0, k], seg.mdot[0, k], vertical,
                      holding, int(plan.trajectories.law[0]), 1.1, 0.9, *limits, 0.0)
            steering = (*params[:peg.CL_STEERING_SIZE], *gstate[:peg.GS_COMMAND_SIZE])
            ref = np.array(eom_oracle.derivatives(t, state, rhs, steering, plan.tables))
            fast = np.array(derivatives(t, state, rhs, steering, plan.tables))
            scale = np.maximum(np.abs(ref), FLOOR)
            assert np.all(np.abs(fast - ref) <= 1e-13 * scale), (state, vertical, holding,
                                                                limits)
