"""The study's verdicts: each claim of the paper (and the closed-loop one) against what this
run measured, whether it holds, and why where it does not.

Each verdict is a dict: ``claim`` (what the paper says), ``measured`` (this run's numbers),
``holds`` (bool) and ``why`` (the reason, from this run's configuration and results; empty
where nothing needs saying). The rows they read are those of studies.tables.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.staging import nominal_last_stop_s
from robust_ascent.studies.phrasing import (
    km_text,
    mass_text,
    misses_text,
    number_text,
    tolerance_text,
)
from robust_ascent.studies.results import PAPER_TABLE_3, Reproduction

SPREAD_CUT_FACTOR = 5.0
"""sigma(h_f) of the deterministic optimum over that of the robust one from which 'about an
order of magnitude' holds."""


def spread_ratio(top: float | None, bottom: float | None) -> float:
    """top / bottom of two spreads; NaN where either design has none (all its samples
    failed), inf where only the bottom one is zero."""
    if top is None or bottom is None:
        return float("nan")  # a design whose samples all failed has no spread
    return top / bottom if bottom else float(np.inf)


def claims(rep: Reproduction) -> list[dict[str, Any]]:
    """The paper's claims and what this run measured for each, from ``rep.table3`` and
    ``rep.paper_table`` (studies.tables; filled first)."""
    rows = rep.table3
    by = {r["design"]: r for r in rows}
    det, rob, basic = by["deterministic"], by["robust"], by["basic"]
    km = km_text(rep.config)
    ratio = spread_ratio(det["altitude_std_km"], rob["altitude_std_km"])
    dev_ratio = spread_ratio(det["mean_abs_altitude_dev_km"], rob["mean_abs_altitude_dev_km"])
    same = rep.optima_coincide
    infeasible = [r["design"] for r in rows if not r["feasible"]]
    why_spread = (
        "No design the optimisers evaluated meets the target within the tolerances"
        + (" (the flight-path angle above all: eq. (2) ends at theta = 0 while the path still "
           "climbs)" if gamma_misses_everywhere(rep, rows) else "")
        + ", so feasibility-first ranking follows the constraint violation and the objectives, "
        "sigma_f included, barely steer the search"
        + ("; here both optimisations ended on the same design" if same else "")
        + ". " + spread_reason(rep)
    ) if not (det["feasible"] or rob["feasible"]) else spread_reason(rep)
    p_det, p_rob, p_basic = (PAPER_TABLE_3[n] for n in ("deterministic", "robust", "basic"))
    flown_masses = paper_masses_text(rep)
    mass_why = ("With fixed propellant loads the final mass is the dry mass still attached "
                "plus the propellant left at the end of flight. " + paper_mass_reason(rep)
                + f" Flown on this model the paper's own designs end with {flown_masses}."
                + (" The two optima coincide here, so the strict ordering cannot hold."
                   if same else ""))
    more_mass_why = ""
    if infeasible:
        missing = "; ".join(f"{r['design']} {misses_text(r)}" for r in rows
                            if r["design"] in ("basic", "deterministic") and not r["feasible"])
        if missing:
            more_mass_why = (
                "Caveat: " + ("both designs miss" if not (basic["feasible"] or det["feasible"])
                              else "a design misses")
                + f" the target (misses h, V, γ: {missing}; tolerances {tolerance_text(rep)}), "
                "so the extra mass is not extra mass delivered to the target orbit.")
    spread_holds = ratio >= SPREAD_CUT_FACTOR

    def run_mass(row: dict[str, Any]) -> str:
        left = rep.nominal[row["design"]].propellant_left_kg
        return mass_text(row, rep, None if left is None else float(left[0]))

    return [
        {
            "claim": "The robust design cuts the spread of the final altitude by about an order "
                     "of magnitude (mean deviation about "
                     f"{p_det['mean_abs_altitude_dev_km']:g} km down to about "
                     f"{p_rob['mean_abs_altitude_dev_km']:g} km).",
            "measured": f"sigma(h_f) {number_text(det['altitude_std_km'], '.2f')} km -> "
                        f"{number_text(rob['altitude_std_km'], '.2f')} km (x{ratio:.2f}); mean "
                        f"|h_f - {km}| {number_text(det['mean_abs_altitude_dev_km'], '.2f')} "
                        f"km -> {number_text(rob['mean_abs_altitude_dev_km'], '.2f')} km "
                        f"(x{dev_ratio:.2f}).",
            "holds": bool(spread_holds),
            "why": "" if spread_holds else why_spread,
        },
        {
            "claim": "The robust design's final mass lies between the basic and the "
                     f"deterministic designs' (Table 3: {p_basic['final_mass_t']:g} < "
                     f"{p_rob['final_mass_t']:g} < {p_det['final_mass_t']:g} t).",
            "measured": f"basic {run_mass(basic)}, robust {run_mass(rob)}, deterministic "
                        f"{run_mass(det)}.",
            "holds": bool(basic["final_mass_t"] < rob["final_mass_t"] < det["final_mass_t"]),
            "why": mass_why,
        },
        {
            "claim": "The deterministic optimum carries more mass than the basic pitch program.",
            "measured": f"{run_mass(det)} against {run_mass(basic)}.",
            "holds": bool(det["final_mass_t"] > basic["final_mass_t"]),
            "why": more_mass_why,
        },
    ]


def paper_left_kg(rep: Reproduction, name: str) -> float | None:
    """Propellant (kg) aboard at the end of the nominal flight of the paper's ``name`` design
    on this model; None where it was not flown."""
    result = rep.paper_nominal.get(name)
    if result is None or result.propellant_left_kg is None:
        return None
    return float(result.propellant_left_kg[0])


def paper_masses_text(rep: Reproduction) -> str:
    """The final masses of the paper's designs flown on this model, each that misses the
    target flagged with its worst miss (phrasing.mass_text)."""
    return ", ".join(f"{r['design']} {mass_text(r, rep, paper_left_kg(rep, r['design']))}"
                     for r in rep.paper_table)


def model_gap(rep: Reproduction) -> str:
    """What the gap between Table 3's masses and the paper's designs flown here says, read
    from the designs that reach the target only: a design that misses it delivers its mass
    to no orbit, so its mass gap says nothing about the model's mass in orbit."""
    printed = ", ".join(f"{r['paper_final_mass_t']:g} t" for r in rep.paper_table)
    text = (f"The paper's own Table 3 designs flown on this model end with "
            f"{paper_masses_text(rep)} (Table 3: {printed}).")
    reached = [r for r in rep.paper_table if r["feasible"]]
    if reached:
        gaps = ", ".join(f"{r['design']} {r['final_mass_t'] - r['paper_final_mass_t']:+.2f} t"
                         for r in reached)
        text += (f" Of those that reach the target, the gap to Table 3 ({gaps}, this model "
                 "minus Table 3) is the model's: the same design flown on another model.")
        missed = [r["design"] for r in rep.paper_table if not r["feasible"]]
        if missed:
            many = len(missed) > 1
            text += (f" The {', '.join(missed)} design{'s miss' if many else ' misses'} the "
                     f"target here, so {'their masses are' if many else 'its mass is'} not "
                     "compared.")
    else:
        text += (" None of them reaches the target on this model, so none of these masses is "
                 "mass in orbit and no gap to Table 3's masses can be read as the model's.")
    return text


def gamma_misses_everywhere(rep: Reproduction, rows: list[dict[str, Any]]) -> bool:
    """Whether every design of ``rows`` misses the final flight-path angle beyond the
    study's tolerance."""
    tol = rep.study.constraints.tolerances.flight_path_angle_deg
    return all(abs(r["miss_flight_path_angle_deg"]) > tol for r in rows)


def spread_reason(rep: Reproduction, lead: str = "The spread itself") -> str:
    """What dominates the spread of h_f, from this run's Sobol indices where there are any."""
    if rep.guided is None:
        return f"{lead} comes from the uncertainties, whatever the design."
    sobol = rep.guided.sensitivity["basic"]
    name = sobol.dominant("altitude_m")
    total = sobol.outputs["altitude_m"]["ST"][name]
    text = (f"{lead} is dominated by the {name} error (Sobol total index "
            f"{total:.2f} for h_f of the basic design)")
    if "thrust" in name and rep.config.uncertainty.thrust_changes == "mass_flow":
        text += (", which at fixed propellant loads and Isp moves the burnout times whatever "
                 "the pitch program")
    return text + " (docs/model.md)."


def last_engine_stop(config: Config, t1_s: float) -> float:
    """Time (s) at which the vehicle's last engine stops for a design with this t1."""
    return float(nominal_last_stop_s(config.vehicle.elements, np.array([t1_s]))[0])


def paper_mass_reason(rep: Reproduction) -> str:
    """Why Table 3's deterministic final mass is, or is not, within this vehicle's reach."""
    det = PAPER_TABLE_3["deterministic"]
    stop = last_engine_stop(rep.config, det["t1_s"])
    if det["tf_s"] > stop:
        return (f"Table 3's {det['final_mass_t']:g} t for tf = {det['tf_s']:g} s (after this "
                f"vehicle's last engine stops, at {stop:.2f} s) cannot come from this "
                "vehicle's propellant loads.")
    return (f"Table 3's {det['final_mass_t']:g} t for tf = {det['tf_s']:g} s is what the "
            "paper's vehicle kept; this vehicle's loads give the masses below.")


def guided_claim(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The paper's qualitative claim, read for a guided vehicle: the robust design gives up a
    little mass for a much more reliable flight (``rows``: studies.tables.guided_table)."""
    by = {r["design"]: r for r in rows}
    det, rel, rob = by["deterministic"], by["reliability"], by["robust"]
    given_up = (det["final_mass_t"] - rel["final_mass_t"]) * 1e3
    gained = rel["success_fraction"] - det["success_fraction"]
    separated = rel["success_ci95"][0] > det["success_ci95"][1]
    holds = given_up >= 0.0 and gained > 0.0 and separated
    same = abs(det["t1_s"] - rob["t1_s"]) < 1e-9 and abs(det["theta1_deg"]
                                                        - rob["theta1_deg"]) < 1e-9
    return {
        "claim": "On the closed-loop law the robust design gives up a little mass for a much "
                 "more reliable flight.",
        "measured": f"reliability optimum {rel['final_mass_t']:.2f} t against "
                    f"{det['final_mass_t']:.2f} t ({given_up:+.0f} kg given up), P(success) "
                    f"{rel['success_fraction']:.1%} against {det['success_fraction']:.1%} "
                    f"({gained:+.1%}) over {det['samples']} samples; eq. (15)'s robust optimum "
                    + ("is the deterministic one." if same else
                       f"is t1 = {rob['t1_s']:.2f} s, theta1 = {rob['theta1_deg']:.2f} deg."),
        "holds": bool(holds),
        "why": "Guided flights that reach the target do so within centimetres, so eq. (15)'s "
               "sigma_f term has almost nothing to trade; the probability of reaching orbit "
               "does"
               + (f": its optimum (t1 = {rel['t1_s']:.2f} s against {det['t1_s']:.2f} s) "
                  "keeps the booster until it has burnt out also when its thrust is low."
                  if holds else
                  ", but at this run's settings the reliability optimum does not beat the "
                  "deterministic one beyond the sampling noise (the intervals overlap; a "
                  "--quick run has few samples per design)."),
    }
