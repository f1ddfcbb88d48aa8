"""A batched pattern search: the polish after a GA or DE run (``--polish``).

Generating set search (Kolda, Lewis and Torczon, "Optimization by direct search: new
perspectives on some classical and modern methods", SIAM Review 45(3), 2003): from the
current design, trial points a step along each coordinate, both ways, are flown together with
as many trial points a random step away (seeded, so a run repeats); the best trial point that
ranks better than the current design replaces it and doubles the steps (up to the first
ones), and the steps halve when none does; once they are small the search restarts from the
best design with the first steps, until a restart gains nothing or the budget is spent. It
needs only comparisons, so (violation, objective) rank lexicographically, as the GA ranks
them, with no penalty weight; and every trial point of an iteration is flown in one batch,
which keeps every thread of the kernel busy where Nelder-Mead flies one design at a time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

INITIAL_STEP = 0.02
"""First step, as a fraction of each variable's range."""
SMALLEST_STEP = 1e-5
"""The search ends once every step is below this fraction of its range."""


@dataclass(frozen=True)
class PatternResult:
    design: np.ndarray
    evaluations: int
    iterations: int
    improved: bool
    interrupted: bool = False  # Ctrl-C: the best design so far


def pattern_search(rank: Callable[[np.ndarray], Sequence[tuple[float, float]]],
                   start: np.ndarray, lower: np.ndarray, upper: np.ndarray, *,
                   seed: int, max_evaluations: int) -> PatternResult:
    """Minimise the rank keys that ``rank`` gives each row of a batch of designs, from
    ``start``, within [lower, upper], flying at most ``max_evaluations`` designs. Ctrl-C
    ends it with the best design so far (``interrupted``)."""
    span = np.where(upper > lower, upper - lower, 1.0)
    x = np.clip(np.asarray(start, dtype=float), lower, upper)
    n = x.size
    rng = np.random.default_rng(seed)
    best = rank(x[None, :])[0]
    evaluations, iterations, improved = 1, 0, False
    per_iteration = 4 * n
    try:
        while evaluations + per_iteration <= max_evaluations:
            step = INITIAL_STEP * span  # a restart from the best design, until one gains nothing
            gained = False
            while np.any(step > SMALLEST_STEP * span) and (
                    evaluations + per_iteration <= max_evaluations):
                iterations += 1
                axes = np.vstack([np.diag(step), -np.diag(step)])
                random = rng.standard_normal((2 * n, n)) * step
                trials = np.clip(x + np.vstack([axes, random]), lower, upper)
                keys = rank(trials)
                evaluations += len(trials)
                k = min(range(len(keys)), key=keys.__getitem__)
                if keys[k] < best:
                    x, best, improved, gained = trials[k], keys[k], True, True
                    step = np.minimum(2.0 * step, INITIAL_STEP * span)
                else:
                    step = 0.5 * step
            if not gained:
                break
    except KeyboardInterrupt:
        return PatternResult(x, evaluations, iterations, improved, interrupted=True)
    return PatternResult(x, evaluations, iterations, improved)
