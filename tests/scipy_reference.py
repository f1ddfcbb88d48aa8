"""An independent check of the package's reference path (robust_ascent.reference): the same
flight plan walked in Python and integrated by scipy's adaptive DOP853 at tight tolerance
(slow: about a second per trajectory).

The package's reference flies the kernel's own driver with Dormand-Prince 5(4) at a tight
tolerance; this one shares only the right-hand side (eq. 1), the guidance update and the
event conditions with it: it walks the segments itself, runs the closed-loop guidance at every
cycle boundary and locates the state events (heading-hold release, cut-off) with solve_ivp's
event finder. tests/test_reference.py holds the two together, so that the reference cannot
share an error of the driver or of the Dormand-Prince stepper.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from robust_ascent.config.models import Config
from robust_ascent.physics import flight, peg
from robust_ascent.physics.eom import Rhs, derivatives, sensed_acceleration_mps2
from robust_ascent.physics.events import Event, condition
from robust_ascent.physics.state import planet_of
from robust_ascent.physics.step_control import before
from robust_ascent.plan import ElementArrays, FlightPlan, compile_plan
from robust_ascent.simulate import SimulationResult, terminal_result

RTOL = 1e-11
ATOL = np.array([1e-13, 1e-13, 1e-7, 1e-9, 1e-13, 1e-13, 1e-7])


def simulate_scipy(
    config: Config,
    designs: object,
    *,
    elements: ElementArrays | None = None,
    aero_scale: np.ndarray | None = None,
    rtol: float = RTOL,
) -> SimulationResult:
    """Terminal states by adaptive integration of the plan ``simulate()`` would fly."""
    plan = compile_plan(config, designs, elements=elements, aero_scale=aero_scale)
    final = np.empty((plan.size, 7))
    final_time = np.empty(plan.size)
    status = np.empty(plan.size, dtype=np.int64)
    for i in range(plan.size):
        final[i], final_time[i], status[i] = fly_scipy(plan, i, rtol)
    left = plan.propellant_left_kg(final_time, final[:, 6])
    return terminal_result(plan.designs, final, final_time, status, config, law=plan.law,
                           propellant_left_kg=left)


def fly_scipy(plan: FlightPlan, i: int, rtol: float = RTOL) -> tuple[np.ndarray, float, int]:
    """(final state, final time, status) of trajectory i of ``plan``."""
    traj, seg, burns, tables = plan.trajectories, plan.segments, plan.burns, plan.tables
    planet = planet_of(tables.env)
    law = int(traj.law[i])
    params = traj.params[i]
    cd_scale, cl_scale = (float(v) for v in traj.aero_scale[i])
    cut_kind = int(traj.cutoff[i, flight.CUTOFF_KIND])
    cut_value = float(traj.cutoff[i, flight.CUTOFF_VALUE])
    cut_armed_at = float(traj.cutoff[i, flight.CUTOFF_ARMED_AT])
    closed_loop = plan.law.closed_loop
    gstate = np.zeros(peg.GS_SIZE)
    guide = peg.Guide(burns.end[i], burns.exhaust_speed[i], burns.tau_start[i], peg.scratch())
    if closed_loop:
        gstate[peg.GS_NEXT] = params[peg.CL_HANDOVER]
    state = traj.initial[i].copy()
    t = 0.0
    holding = True
    hold = plan.numerics.hold_gamma_rad
    for k in range(seg.end.shape[1]):
        tb = float(seg.end[i, k])
        vertical = bool(seg.vertical[i, k])
        thrust_vac, exit_area, mdot = (float(seg.thrust_vac[i, k]), float(seg.exit_area[i, k]),
                                       float(seg.mdot[i, k]))
        segment_start = t
        while before(t, tb):
            te = tb
            rhs = Rhs(thrust_vac, exit_area, mdot, vertical, holding, law, cd_scale, cl_scale,
                      math.inf, 0.0, math.inf, segment_start)
            if closed_loop and not vertical:
                if not before(t, gstate[peg.GS_NEXT]):
                    steering = (*params[:peg.CL_STEERING_SIZE], *gstate[:peg.GS_COMMAND_SIZE])
                    accel = sensed_acceleration_mps2(t, tuple(state), rhs, steering, tables)
                    peg.update(t, tuple(state), params, gstate, accel, guide, planet)
                te = min(tb, gstate[peg.GS_NEXT])
            watch = cut_kind != Event.NONE and not vertical
            armed = watch and not before(t, cut_armed_at)
            if armed and condition(cut_kind, cut_value, tuple(state), planet) <= 0.0:
                return state, t, flight.Status.OK
            if watch and not armed:
                te = min(te, cut_armed_at)
            found = [_ground]
            if holding and not vertical:
                found.append(_condition(Event.HOLD_RELEASE, hold, planet))
            if armed:
                found.append(_condition(cut_kind, cut_value, planet))
            # physics.guidance.law_state: what the command reads of the row and of the state
            steering = (*params[:peg.CL_STEERING_SIZE], *gstate[:peg.GS_COMMAND_SIZE])
            sol = solve_ivp(_rhs(rhs, steering, tables), (t, te), state, method="DOP853",
                            rtol=rtol, atol=ATOL, events=found)
            state = sol.y[:, -1].copy()
            t = float(sol.t[-1]) if sol.status == 1 else te
            if sol.status == -1 or not np.all(np.isfinite(state)):
                return state, t, flight.Status.DIVERGED
            if sol.status == 1:
                if sol.t_events[0].size:
                    return state, t, flight.Status.CRASHED
                if holding and not vertical and sol.t_events[1].size:
                    holding = False
                else:
                    return state, t, flight.Status.OK  # cut-off
        state[6] -= seg.mass_drop[i, k]
    status = flight.Status.DEPLETED if cut_kind != Event.NONE else flight.Status.OK
    return state, t, status


def _rhs(rhs: Rhs, steering: tuple, tables: Any) -> Callable[[float, np.ndarray], np.ndarray]:
    def derivative(time: float, y: np.ndarray) -> np.ndarray:
        return np.array(derivatives(time, tuple(y), rhs, steering, tables)[:7])

    return derivative


def _ground(t: float, y: np.ndarray) -> float:
    return y[2] + 1e-6  # just below the pad, so lift-off from h = 0 is not an event


_ground.terminal = True  # type: ignore[attr-defined]
_ground.direction = -1  # type: ignore[attr-defined]


def _condition(kind: int, value: float, planet: Any):
    """A terminal solve_ivp event for events.condition (falling through zero)."""
    def event(t: float, y: np.ndarray) -> float:
        return condition(kind, value, tuple(y), planet)

    event.terminal = True  # type: ignore[attr-defined]
    event.direction = -1  # type: ignore[attr-defined]
    return event
