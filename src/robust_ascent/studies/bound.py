"""The optimal-control bound of the closed-loop designs (part of ``ascent reproduce`` where
CasADi, the extra ``robust-ascent[optimal]``, is installed).

The optimum of the same vehicle and target (optimal.solve: direct collocation of eq. (1)
over the kernel's tables) under two load envelopes: |alpha| <= ALPHA_LIMIT_DEG, and the
closed-loop deterministic optimum's own peak q and q |alpha| (what that design flies, so
that its gap is the price of its law alone). Each guided design's gap is the bound's final
mass less the design's nominal final mass; a design whose peak loads exceed a bound's limits
is marked, its gap not comparable.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable
from functools import partial
from typing import Any

from robust_ascent.config import with_law
from robust_ascent.config.models import Config
from robust_ascent.errors import RobustAscentError
from robust_ascent.simulate import TrajectoryHistory, simulate
from robust_ascent.studies.results import GUIDED_DESIGNS, Bound, BoundStudy, GuidedStudy

ALPHA_LIMIT_DEG = 8.0
"""The first envelope's angle-of-attack limit, deg (a common structural limit of the
atmospheric ascent; the closed-loop designs fly a little above it)."""
ENVELOPE_MASS_TOLERANCE_KG = 2.0
"""The state-constrained q arc moves by about a kilogram a refinement (docs/model.md,
"Optimal control"): the envelope's bound is solved to this."""
QUICK_INTERVALS = 20
QUICK_MASS_TOLERANCE_KG = 20.0
"""--quick: a coarse mesh and a loose tolerance (seconds, not a minute)."""
LOAD_MARGIN = 1e-6
"""A design's peak within this fraction above a limit is within it (the envelope's limits are
the closed-loop optimum's own peaks)."""
SKIPPED = ("the optimal-control bound needs CasADi: pip install 'robust-ascent[optimal]' "
           "and run again")


def casadi_available() -> bool:
    return importlib.util.find_spec("casadi") is not None


def _bound_config(config: Config, limits: dict[str, float], quick: bool,
                  tolerance_kg: float) -> Config:
    update: dict[str, Any] = {"max_alpha_deg": None, "max_dynamic_pressure_kpa": None,
                              "max_q_alpha_kpa_deg": None, **limits,
                              "mass_tolerance_kg": tolerance_kg}
    if quick:
        update.update(intervals=QUICK_INTERVALS,
                      mass_tolerance_kg=max(tolerance_kg, QUICK_MASS_TOLERANCE_KG))
    optimal = type(config.optimal).model_validate({**config.optimal.model_dump(), **update})
    return config.model_copy(update={"optimal": optimal})


def _peaks(loads: Any) -> dict[str, float]:
    return {"max_dynamic_pressure_kpa": float(loads.max_dynamic_pressure_pa[0]) / 1e3,
            "max_q_alpha_kpa_deg": float(loads.max_q_alpha_kpa_deg[0]),
            "max_alpha_deg": float(loads.max_angle_of_attack_deg[0])}


def _envelope_limits(peaks: dict[str, float]) -> dict[str, float]:
    """A flight's own peak q and q |alpha| as the bound's limits (its load envelope)."""
    return {"max_dynamic_pressure_kpa": peaks["max_dynamic_pressure_kpa"],
            "max_q_alpha_kpa_deg": peaks["max_q_alpha_kpa_deg"]}


def _envelope_tolerance_kg(config: Config) -> float:
    return max(config.optimal.mass_tolerance_kg, ENVELOPE_MASS_TOLERANCE_KG)


def run_bound_study(config: Config, guided: GuidedStudy, quick: bool,
                    timed: Callable[[str, Callable[[], Any]], Any]) -> BoundStudy:
    """Solve the two bounds and measure each guided design's gap to them; an empty study
    that says why where CasADi is not installed or a solve cannot start."""
    if not casadi_available():
        return BoundStudy(skipped=SKIPPED)
    from robust_ascent.optimal.output import history  # deferred: loads CasADi
    from robust_ascent.optimal.solve import solve_optimal

    guided_config = with_law(config, "closed-loop")
    histories: dict[str, TrajectoryHistory] = {}
    peaks: dict[str, dict[str, float]] = {}
    for name in GUIDED_DESIGNS:
        flown = simulate(guided_config, [guided.designs[name]], history=True)
        assert flown.histories is not None and flown.loads is not None
        histories[name] = flown.histories[0]
        peaks[name] = _peaks(flown.loads)
    envelope = peaks["deterministic"]
    plans = [
        ("alpha", f"|alpha| <= {ALPHA_LIMIT_DEG:g} deg", {"max_alpha_deg": ALPHA_LIMIT_DEG},
         config.optimal.mass_tolerance_kg),
        ("envelope", f"q <= {envelope['max_dynamic_pressure_kpa']:.2f} kPa, q|alpha| <= "
                     f"{envelope['max_q_alpha_kpa_deg']:.1f} kPa deg",
         _envelope_limits(envelope), _envelope_tolerance_kg(config)),
    ]
    bounds: list[Bound] = []
    for name, label, limits, tolerance in plans:
        bound_config = _bound_config(config, limits, quick, tolerance)
        tick = time.perf_counter()
        try:
            result = timed(f"optimal-control bound, {name}", partial(solve_optimal,
                                                                      bound_config))
        except RobustAscentError as exc:  # the bounds solved so far stand
            study = BoundStudy(bounds=bounds, histories=histories,
                               skipped=f"the {name} bound: {exc}")
            study.table = bound_table(guided, bounds, peaks) if bounds else []
            return study
        if result.status == "interrupted":
            raise KeyboardInterrupt
        bounds.append(Bound(name=name, label=label, limits=limits, status=result.status,
                            message=result.message, final_mass_kg=result.final_mass_kg,
                            mass_tolerance_kg=bound_config.optimal.mass_tolerance_kg,
                            solve_s=time.perf_counter() - tick, history=history(result)))
    study = BoundStudy(bounds=bounds, histories=histories)
    study.table = bound_table(guided, bounds, peaks)
    return study


def _within(peaks: dict[str, float], limits: dict[str, float]) -> bool:
    return all(peaks[name] <= value * (1.0 + LOAD_MARGIN) for name, value in
               (("max_alpha_deg", limits.get("max_alpha_deg")),
                ("max_dynamic_pressure_kpa", limits.get("max_dynamic_pressure_kpa")),
                ("max_q_alpha_kpa_deg", limits.get("max_q_alpha_kpa_deg")))
               if value is not None)


def bound_table(guided: GuidedStudy, bounds: list[Bound],
                peaks: dict[str, dict[str, float]]) -> list[dict[str, Any]]:
    """One row per guided design: its nominal final mass and peak loads, and for each bound
    the gap (bound less design, kg) and whether the design keeps the bound's limits."""
    rows = []
    for name in GUIDED_DESIGNS:
        nominal = guided.montecarlo[name].nominal
        mass = float(nominal.mass_kg[0])
        row: dict[str, Any] = {"design": name, "final_mass_kg": mass,
                               "reached": bool(nominal.reached()[0]), **peaks[name]}
        for bound in bounds:
            row[f"gap_{bound.name}_kg"] = bound.final_mass_kg - mass
            row[f"within_{bound.name}"] = _within(peaks[name], bound.limits)
        rows.append(row)
    return rows


def design_bound(config: Config, design: Any) -> dict[str, Any]:
    """The optimum under a design's own peak q and q |alpha| (its nominal flight under the
    configuration's law), and the design's gap to it: what ``ascent optimize --bound``
    states. CasADi must be installed (``casadi_available``)."""
    from robust_ascent.optimal.solve import solve_optimal  # deferred: loads CasADi

    flown = simulate(config, [design])
    assert flown.loads is not None
    limits = _envelope_limits(_peaks(flown.loads))
    tick = time.perf_counter()
    result = solve_optimal(_bound_config(config, limits, False, _envelope_tolerance_kg(config)))
    mass = float(flown.mass_kg[0])
    return {"limits": limits, "status": result.status, "message": result.message,
            "final_mass_kg": result.final_mass_kg, "solve_s": time.perf_counter() - tick,
            "design_final_mass_kg": mass, "design_reached": bool(flown.reached()[0]),
            "gap_kg": result.final_mass_kg - mass}
