"""State events: their kinds, their conditions, and the one root finder that locates them.

An event is a kind and a value; its condition g(state) is positive before the event and
reaches zero at it (docs/extending.md shows how a kind is added):
- HOLD_RELEASE: g = gamma - value (the heading hold ends when gamma falls to value);
- SPEED_INERTIAL / SPEED_RELATIVE: g = value - speed (cut-off at a target speed);
- ENERGY: g = value - (v^2 / 2 - mu / r), inertial (cut-off at a target orbital energy).
The kinds are their own namespace (``Event``), apart from the state's indices.

``locate`` finds where the condition reaches zero inside a step by the Illinois variant of
regula falsi on the step length (Dowell and Jarratt, "A modified regula falsi method for
computing the root of an equation", BIT 11, 1971: when the same end of the bracket moves
twice running, the other end's value is halved, so the bracket closes from both sides and
the iteration does not stall as plain regula falsi does on a convex condition). Each trial is
a step of the same method from the step's start, so the located state is the integrator's
own; an adaptive step's first trial is the root on its dense output, found the same way at
no evaluation of eq. (1). It stops when |g| falls below the kind's tolerance or after its
number of trials: the hold release four (then gamma typically within 2e-7 rad of the hold
angle in an RK4 step, 4e-5 rad after a hard pitch-over straight from the vertical rise, and
within 1e-10 rad in an adaptive step, whose first trial is the root on the dense output),
a cut-off within CUTOFF_RELATIVE_TOLERANCE of its condition's value.
"""

import math
from collections import namedtuple
from enum import IntEnum

from robust_ascent.physics import state
from robust_ascent.physics.dopri5 import EVALUATIONS_PER_STEP as DOPRI5_EVALUATIONS
from robust_ascent.physics.dopri5 import dense_state, dopri5_step
from robust_ascent.physics.eom import inertial_speed_mps
from robust_ascent.physics.jit import inline_kernel, kernel
from robust_ascent.physics.rk4 import EVALUATIONS_PER_STEP as RK4_EVALUATIONS
from robust_ascent.physics.rk4 import rk4_step


class Event(IntEnum):
    """Kinds of state event (the kernels compare them as integers)."""

    NONE = 0
    HOLD_RELEASE = 1
    SPEED_INERTIAL = 2
    SPEED_RELATIVE = 3
    ENERGY = 4


HOLD_ITERATIONS = 4
HOLD_TOLERANCE = 1e-12
CUTOFF_ITERATIONS = 60
CUTOFF_RELATIVE_TOLERANCE = 1e-9
"""Cut-offs stop within 1e-9 of their condition's value (relative): 8 um/s at 7.8 km/s."""
DENSE_ROOT_ITERATIONS = 20
"""Regula falsi iterations on an adaptive step's dense output, for the first trial."""

Step = namedtuple("Step", ["t", "dt", "start", "k1", "end", "k_end", "q", "classical"])
"""A step from state ``start`` at time t over dt to ``end``: its first and last stages k1 and
k_end and dense-output term q (Dormand-Prince), and whether it was an RK4 step."""
Crossing = namedtuple("Crossing", ["kind", "value", "g_start", "g_end"])
"""An event met inside a step: its kind and value, and its condition at the step's start
(> 0) and end (<= 0)."""


@inline_kernel
def condition(kind, value, s, planet):
    """g(state) of event ``kind`` with ``value`` (planet: physics.state.Planet): positive
    before the event, zero at it."""
    if kind == Event.HOLD_RELEASE:
        return s[state.FLIGHT_PATH_ANGLE] - value
    if kind == Event.SPEED_RELATIVE:
        return value - s[state.SPEED]
    v = inertial_speed_mps(s, planet.radius_m, planet.rotation_rate_radps)
    if kind == Event.SPEED_INERTIAL:
        return value - v
    if kind == Event.ENERGY:
        return value - (0.5 * v * v - planet.mu_m3ps2 / (planet.radius_m + s[state.ALTITUDE]))
    return math.inf


@inline_kernel
def _limits(kind, value):
    """(trials, |g| that counts as met) of event ``kind``."""
    if kind == Event.HOLD_RELEASE:
        return HOLD_ITERATIONS, HOLD_TOLERANCE
    # relative to the value, or to 1 where the value is near zero
    return CUTOFF_ITERATIONS, CUTOFF_RELATIVE_TOLERANCE * max(abs(value), 1.0)


@inline_kernel
def _secant(lo, hi, f_lo, f_hi):
    """Where the chord through (lo, f_lo > 0) and (hi, f_hi <= 0) crosses zero."""
    return lo + (hi - lo) * f_lo / (f_lo - f_hi)


@inline_kernel
def _narrow(bracket, x, f):
    """The Illinois bracket (lo, hi, f_lo, f_hi, last moved end: +1 lo, -1 hi, 0 none) after a
    trial at x with condition f."""
    lo, hi, f_lo, f_hi, moved = bracket
    if f > 0.0:
        return x, hi, f, f_hi * 0.5 if moved == 1 else f_hi, 1
    return lo, x, f_lo * 0.5 if moved == -1 else f_lo, f, -1


@kernel
def _dense_root(crossing, step, planet, limit):
    """The step length at which the condition reaches zero on the step's dense output:
    Illinois regula falsi on theta in [0, 1]."""
    kind = crossing.kind
    value = crossing.value
    bracket = (0.0, 1.0, crossing.g_start, crossing.g_end, 0)
    theta = 1.0
    for _ in range(DENSE_ROOT_ITERATIONS):
        theta = _secant(bracket[0], bracket[1], bracket[2], bracket[3])
        inside = dense_state(theta, step.start, step.end, step.k1, step.k_end, step.dt, step.q)
        f = condition(kind, value, inside, planet)
        bracket = _narrow(bracket, theta, f)
        if abs(f) < limit:
            break
    return theta * step.dt


@kernel
def locate(crossing, step, rhs, law_state, tables, tolerance, planet):
    """(tau, state, k_end, q, evaluations) where the ``crossing`` event's condition reaches
    zero inside ``step``: regula falsi on the step length tau, each trial a step of the step's
    method from its start (rhs, law state, tables: physics.eom.derivatives's; tolerance: the
    adaptive method's). k_end and q are the last trial's, for its dense output;
    evaluations counts the right-hand-side evaluations of the trials."""
    kind = crossing.kind
    value = crossing.value
    iterations, limit = _limits(kind, value)
    bracket = (0.0, step.dt, crossing.g_start, crossing.g_end, 0)
    trial = step.end
    k_end = step.k_end
    q = step.q
    if step.classical:
        tau = _secant(0.0, step.dt, crossing.g_start, crossing.g_end)
    else:
        tau = _dense_root(crossing, step, planet, limit)
    evaluations = 0
    for n in range(iterations):
        if n > 0:
            tau = _secant(bracket[0], bracket[1], bracket[2], bracket[3])
        if step.classical:
            trial = rk4_step(step.t, tau, step.start, rhs, law_state, tables)
            evaluations += RK4_EVALUATIONS
        else:
            trial, k_end, _, q = dopri5_step(step.t, tau, step.start, step.k1, rhs, law_state,
                                             tables, tolerance)
            evaluations += DOPRI5_EVALUATIONS
        f = condition(kind, value, trial, planet)
        bracket = _narrow(bracket, tau, f)
        if abs(f) < limit:
            break
    return tau, trial, k_end, q, evaluations
