"""How a flight is cut into steps: the fixed-step rule and the adaptive step-size control.

Fixed steps (RK4): a span of length L between two boundaries (events, guidance cycles) is
flown in n = ceil(L / step - 1e-6) equal steps (at least one), so that steps end exactly on
every boundary and are never longer than the step. The kernel and the history sizing
(``step_counts``) use the same rule.

Adaptive steps (Dormand-Prince): the next step from this step's error norm.

The standard controller of Hairer, Norsett and Wanner (*Solving Ordinary Differential
Equations I*, 2nd ed., 1993, sec. II.4, eq. 4.13): h_new = h min(FAC_MAX, max(FAC_MIN,
SAFETY err^(-1/q))) with q = 5, the order of the propagated solution of a 5(4) pair; after a
rejection the next step may not grow (HNW I, sec. II.4). Its stabilised "PI" form (an extra
factor err_prev^0.04, Gustafsson, Lundh and Soderlind, BIT 28, 1988) was measured here and
not kept: over 30 designs it took 6 % more evaluations for the same errors.

``fit_step`` makes steps end exactly on a boundary (events, guidance cycles): a step that
would reach or cross it is shortened to it, and one that would leave less than a step before
it halves what is left, so that no sliver of a step remains.
"""

import math

import numpy as np

from robust_ascent.physics.jit import inline_kernel

BOUNDARY_EPS = 1e-9
"""Two times closer than BOUNDARY_EPS (1 + t) are the same boundary."""

SAFETY = 0.9
FAC_MIN = 0.2
FAC_MAX = 10.0
EXPONENT = 0.2  # 1/q
MIN_STEP_S = 1e-3
"""A step this short is accepted whatever its error (the state check then judges the
flight); no step is proposed below it."""
INITIAL_STEP_S = 1.0
"""The first step tried at lift-off."""


@inline_kernel
def fit_step(proposed_s: float, span_s: float) -> float:
    """The step to take towards a boundary ``span_s`` away, given the proposed step."""
    if proposed_s >= span_s:
        return span_s
    if 2.0 * proposed_s > span_s:
        return 0.5 * span_s
    return proposed_s


@inline_kernel
def accepted_factor(err: float, after_reject: bool) -> float:
    """Growth factor of the next step after an accepted step with error norm ``err``."""
    factor = FAC_MAX if err <= 0.0 else min(FAC_MAX, max(FAC_MIN, SAFETY * err ** -EXPONENT))
    return min(factor, 1.0) if after_reject else factor


@inline_kernel
def rejected_factor(err: float) -> float:
    """Shrink factor of the retried step after a rejection (err > 1, or not finite)."""
    if not math.isfinite(err):
        return FAC_MIN
    return max(FAC_MIN, SAFETY * err ** -EXPONENT)


@inline_kernel
def step_count(span_s: float, step_s: float) -> int:
    """Number of equal RK4 steps that fly a span of ``span_s`` seconds."""
    return max(math.ceil(span_s / step_s - 1e-6), 1)


@inline_kernel
def before(t_s: float, boundary_s: float) -> bool:
    """True while t has not reached the boundary (within BOUNDARY_EPS)."""
    return boundary_s - t_s > BOUNDARY_EPS * (1.0 + boundary_s)


def step_counts(spans_s: np.ndarray, step_s: float) -> np.ndarray:
    """``step_count`` over an array of spans (zero-length spans take no step)."""
    spans = np.asarray(spans_s, dtype=float)
    counts = np.maximum(np.ceil(spans / step_s - 1e-6), 1.0)
    return np.where(spans > 0.0, counts, 0.0).astype(np.int64)
