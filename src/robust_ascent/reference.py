"""Reference path: the plan ``simulate()`` would fly, flown by the same driver with the
adaptive Dormand-Prince 5(4) stepper at a tight tolerance, to measure the discretisation error
of the configured numerics.

The same segments, guidance cycles and state events, located by the same root finder: only
the step control differs, so a comparison with it shows the stepper's error alone. Guidance
cycles are flown with Dormand-Prince steps too (no RK4 step on a cycle), and the tolerance
is REFERENCE_TOLERANCE: measured against scipy's DOP853 at rtol 1e-11 walking the plan on its
own (tests/scipy_reference.py, tests/test_reference.py), the two agree to about a millimetre.
A trajectory takes a few milliseconds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.physics import flight
from robust_ascent.physics.state import MASS
from robust_ascent.plan import ElementArrays, FlightPlan, compile_plan, run_kernel
from robust_ascent.simulate import SimulationResult, terminal_result

REFERENCE_TOLERANCE = 1e-12
"""Relative error per step of the reference flight (the default numerics use 1e-7)."""
REFERENCE_MAX_STEP_S = 5.0


def reference_plan(plan: FlightPlan, tolerance: float = REFERENCE_TOLERANCE) -> FlightPlan:
    """``plan`` with the reference numerics: Dormand-Prince at ``tolerance``, every step
    under its error control."""
    numerics = plan.numerics._replace(method=flight.DOPRI5, tolerance=float(tolerance),
                                      max_step_s=REFERENCE_MAX_STEP_S, cycle_rk4_max_s=0.0)
    return replace(plan, numerics=numerics)


def reference_outputs(plan: FlightPlan, tolerance: float = REFERENCE_TOLERANCE
                      ) -> flight.Outputs:
    """The kernel's outputs for ``plan`` flown with the reference numerics."""
    return run_kernel(reference_plan(plan, tolerance))


def simulate_reference(
    config: Config,
    designs: object,
    *,
    elements: ElementArrays | None = None,
    aero_scale: np.ndarray | None = None,
    tolerance: float = REFERENCE_TOLERANCE,
) -> SimulationResult:
    """Terminal states of ``designs`` (as ``simulate()`` takes them) by the reference path."""
    plan = compile_plan(config, designs, elements=elements, aero_scale=aero_scale)
    out = reference_outputs(plan, tolerance)
    left = plan.propellant_left_kg(out.final_time, out.final[:, MASS])
    return terminal_result(plan.designs, out.final, out.final_time, out.status, config,
                           law=plan.law, propellant_left_kg=left)
