"""The phases of an optimal ascent, from the vehicle's own staging events (eq. 3-6).

A phase is an interval in which the burning engines do not change: it ends at the vertical
rise's end, an ignition, a burnout or a separation, where separated elements drop their dry
mass and any propellant left. The events come from robust_ascent.staging, the same rules the
flight plan follows. An event time is either fixed (a burnout, a separation at a set time) or
moves with the staging time t1 of eq. (2) (an element with ``separation = "t1"``, and what it
ignites), so every event time and mass drop is affine in t1: t = c + k t1, k = 0 or 1. The
optimal control takes t1 free within bounds and keeps the order of the events; the last phase
ends at a free final time, at most when its propellant runs out. Pure numpy: no CasADi here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.errors import ConfigError
from robust_ascent.optimal.model import Propulsion
from robust_ascent.plan import ElementArrays
from robust_ascent.staging import EVENT_EPS_S, element_events

PROBE_S = 1e-3
"""t1 is moved by this much to see which events follow it."""


@dataclass(frozen=True)
class Affine:
    """A time (s) or mass (kg) c + k t1 of the staging time t1."""

    constant: float
    per_t1: float = 0.0

    def at(self, t1_s: float) -> float:
        return self.constant + self.per_t1 * t1_s


@dataclass(frozen=True)
class Phase:
    """One phase: its burning engines, whether it is the vertical rise, its end (None: the
    free final time) and the mass dropped at its end (kg)."""

    propulsion: Propulsion
    vertical: bool
    end_s: Affine | None
    drop_kg: Affine
    burning: tuple[str, ...]
    """Names of the burning elements, for reports."""


@dataclass(frozen=True)
class PhasePlan:
    """The phases in order, the staging time's bounds (None: no event moves with t1), the
    final mass's floor (the dry mass still attached, kg) and the lift-off mass."""

    phases: tuple[Phase, ...]
    t1_bounds_s: tuple[float, float] | None
    t1_guess_s: float
    final_dry_mass_kg: float
    liftoff_mass_kg: float
    max_final_time_s: float

    def boundaries(self, t1_s: float, tf_s: float) -> np.ndarray:
        """Phase boundary times [0, end_1, ..., tf] at a staging time and final time."""
        ends = [p.end_s.at(t1_s) if p.end_s is not None else tf_s for p in self.phases]
        return np.array([0.0, *ends])


def phase_plan(config: Config, t1_s: float, t1_bounds_s: tuple[float, float],
               vertical_rise: bool = True) -> PhasePlan:
    """The phases of the configured vehicle with the first staging at ``t1_s`` (the guess;
    the event order at it is kept over ``t1_bounds_s``, narrowed here to keep it). Without
    ``vertical_rise`` the first phase's axis is free from lift-off."""
    elements = config.vehicle.elements
    el = ElementArrays.nominal(config, 2)
    # an element that leaves at t1 is best dropped no later than its burnout (carried past
    # it, it is dead weight): a guess beyond it starts just before it
    for e, element in enumerate(elements):
        if element.separation == "t1" and element.ignites_after is None:
            ignition = 0.0 if element.ignition == "liftoff" else float(element.ignition)
            burnout = ignition + el.propellant_mass_kg[0, e] / el.mass_flow_kgps[0, e]
            t1_s = min(t1_s, burnout - 10.0 * PROBE_S)
    t1 = np.array([t1_s, t1_s + PROBE_S])
    ign, burn, sep = element_events(elements, el.propellant_mass_kg, el.mass_flow_kgps, t1)
    off = np.minimum(burn, sep)
    finite_off = np.where(np.isfinite(off), off, 0.0)
    last = np.max(finite_off, axis=1)
    # without the vertical rise its end still cuts a short first phase: a fine mesh at
    # lift-off, where the vehicle starts at rest (the Delta III benchmark lands in a poorer
    # local optimum, 287 kg lower, with the first phase 75 s long)
    t0 = config.mission.vertical_rise_s
    if t0 >= last[0]:
        raise ConfigError(f"mission.vertical_rise_s = {t0:g} s outlasts every burn "
                          f"({last[0]:g} s): shorten it")
    events = [np.full(2, t0)]
    for e in range(len(elements)):
        for times in (ign[:, e], np.where(burn[:, e] < sep[:, e], burn[:, e], np.inf), sep[:, e]):
            if np.all(np.isfinite(times)) and 0.0 < times[0] < last[0] - EVENT_EPS_S:
                events.append(times)
    times = np.array(sorted({tuple(np.round(t, 12)) for t in events}, key=lambda t: t[0]))
    slopes = np.rint((times[:, 1] - times[:, 0]) / PROBE_S)
    if np.any(np.diff(times[:, 1]) <= 0.0):
        raise ConfigError("two staging events swap order when t1 moves: set "
                          "mission.basic_design.t1_s (or guidance.design) away from them")
    ends = [*times[:, 0], last[0]]
    end_slopes = [*slopes, 0.0]
    phases: list[Phase] = []
    start = 0.0
    for k, end in enumerate(ends):
        mid = 0.5 * (start + end)
        burning = (ign[0] <= mid) & (mid < off[0])
        propulsion = Propulsion(float(np.sum(el.thrust_vac_n[0] * burning)),
                                float(np.sum(el.exit_area_m2[0] * burning)),
                                float(np.sum(el.mass_flow_kgps[0] * burning)))
        is_last = k == len(ends) - 1
        drop = Affine(0.0)
        if not is_last:
            leaving = np.abs(sep[0] - end) < 1e-9
            burned = el.mass_flow_kgps * np.clip(np.minimum(sep, burn) - ign, 0.0, None)
            left = el.dry_mass_kg + np.clip(el.propellant_mass_kg - burned, 0.0, None)
            drops = np.sum(np.where(leaving, left, 0.0), axis=1)
            drop = Affine(float(drops[0] - (drops[1] - drops[0]) / PROBE_S * t1_s),
                          float((drops[1] - drops[0]) / PROBE_S))
        phase = Phase(propulsion, bool(vertical_rise and end <= t0 + EVENT_EPS_S),
                      None if is_last else Affine(float(end - end_slopes[k] * t1_s),
                                                  float(end_slopes[k])),
                      drop, tuple(e.name for e, b in zip(elements, burning, strict=True) if b))
        previous = phases[-1] if phases else None
        if (previous is not None and previous.drop_kg == Affine(0.0)
                and previous.propulsion == phase.propulsion
                and previous.vertical == phase.vertical and k > 1):
            phases[-1] = Phase(phase.propulsion, phase.vertical, phase.end_s, phase.drop_kg,
                               phase.burning)
        else:
            phases.append(phase)
        start = end
    attached = sep[0] >= last[0] - EVENT_EPS_S
    final_dry = float(el.payload_mass_kg[0] + np.sum(el.dry_mass_kg[0] * attached))
    moving = any(p.end_s is not None and p.end_s.per_t1 != 0.0 for p in phases)
    bounds = None
    if moving:
        low, high = t1_bounds_s
        fixed = [p.end_s.constant for p in phases if p.end_s is not None
                 and p.end_s.per_t1 == 0.0]
        below = [t for t in fixed if t < t1_s]
        above = [t for t in fixed if t > t1_s]
        # the elements that leave at t1 must not have burnt out before it
        for e, element in enumerate(elements):
            if element.separation == "t1":
                above.append(float(burn[0, e]))
        low = max([low, *below])
        high = min([high, *above])
        if not low < high:
            raise ConfigError(f"the staging time t1 has no room between its events "
                              f"({low:g} to {high:g} s): widen its bounds")
        bounds = (low, high)
    return PhasePlan(tuple(phases), bounds, float(t1_s), final_dry,
                     float(el.liftoff_mass_kg[0]), float(last[0]))
