"""The prose of the reproduction report, every number from the run (its configuration,
study and results), so that another vehicle or target gets a true text: the summary, what was
run and how to repeat it, the wall times, the model choices, the closed-loop extension.

Each function gives Markdown: a paragraph, the items of a list or a table
(report.document puts them in order).
"""

from __future__ import annotations

import math
import shlex
from collections.abc import Sequence
from pathlib import Path

from robust_ascent.config.models import Config
from robust_ascent.report.trajectory import FRAME_WORDS
from robust_ascent.studies.phrasing import (
    km_text,
    mass_text,
    misses_text,
    target_text,
    tolerance_text,
)
from robust_ascent.studies.reliability import DEFAULT_PROBABILITY
from robust_ascent.studies.reproduce import WARMUP_STAGE
from robust_ascent.studies.results import PAPER_TABLE_3, BoundStudy, GuidedStudy, Reproduction
from robust_ascent.studies.verdicts import (
    gamma_misses_everywhere,
    model_gap,
    paper_left_kg,
    spread_reason,
)

PAPER_TITLE = ("Robust Optimum Trajectory Design of a Satellite Launch Vehicle in the Presence "
               "of Uncertainties")
PAPER_CITATION = (f"\"{PAPER_TITLE}\", Journal of Aerospace Technology and Management "
                  "(J. Aerosp. Technol. Manag., published on SciELO Brazil)")
"""The paper as this repository knows it (title and journal)."""


def title(rep: Reproduction) -> str:
    """The report's title; a --quick run says it is not the paper's settings."""
    text = "Robust optimum ascent trajectory: reproduction of the paper's study"
    if rep.settings.quick:
        text += " (quick run: not the paper's settings)"
    return text


def out_folder(command_line: Sequence[str]) -> str | None:
    """The --out folder of an ``ascent reproduce`` command line (its default where absent);
    None if the line is not such a command."""
    args = list(command_line[1:])
    if "reproduce" not in args:
        return None
    folder = "results"  # the command's default
    for i, arg in enumerate(args):
        if arg == "--out" and i + 1 < len(args):
            folder = args[i + 1]
        elif arg.startswith("--out="):
            folder = arg.removeprefix("--out=")
    return folder


def repeat_command(rep: Reproduction, destination: str | Path | None = None) -> str | None:
    """The command that repeats this run exactly from its run.toml into a new folder, with
    paths as the run was started (None where neither ``destination`` nor the command line
    says where the run was written)."""
    folder = str(destination) if destination is not None else out_folder(rep.command_line)
    if folder is None:
        return None
    program = rep.command_line[0] if rep.command_line else "ascent"
    if Path(program).name != "ascent":
        program = "ascent"
    where = Path(folder)
    # '.', '/' or '..' have no name of their own to derive the repeat folder's from
    again = (where.with_name(where.name + "-repeat") if where.name not in ("", "..")
             else where / "repeat")
    return shlex.join([program, "reproduce", "--from", str(where / "run.toml"), "--out",
                       str(again)])


def uncertainty_text(config: Config) -> str:
    """The configured uncertainties: name, percent, what the percent is, distribution."""
    parts = []
    for p in config.uncertainty.parameters:
        parts.append(f"{p.name} {p.percent:g} % ({p.percent_is.replace('sigma', '-sigma')}, "
                     f"{p.distribution.replace('_', ' ')})")
    return "; ".join(parts)


def summary_items(rep: Reproduction) -> list[str]:
    """The Summary: a --quick warning, the feasible designs, whether the optima coincide,
    each verdict, and where the gaps to the paper come from."""
    rows, paper_rows = rep.table3, rep.paper_table
    items = []
    s = rep.study
    mc = rep.montecarlo["basic"]
    if rep.settings.quick:
        items.append(
            f"**Quick run: not the paper's settings.** GA population {s.algorithm.population}, "
            f"{s.algorithm.generations} generations, {s.robust.samples} robust samples per "
            f"design, {mc.samples} Monte Carlo samples per design: a smoke test of the "
            "pipeline; its numbers are not the paper's study (run `ascent reproduce` without "
            "`--quick` for that).")
    feasible = [r["design"] for r in rows if r["feasible"]]
    feasible_paper = [r["design"] for r in paper_rows if r["feasible"]]
    items.append(
        f"**Feasible designs** (all three misses within the study's tolerances, "
        f"{tolerance_text(rep)}; miss = achieved − target, target {target_text(rep.config)}): "
        + (f"{', '.join(feasible)} of this run's designs" if feasible
           else "**none** of this run's designs")
        + "; " + (f"{', '.join(feasible_paper)} of the paper's designs flown on this model."
                  if feasible_paper else "**none** of the paper's designs flown on this model.")
        + " Misses h, V, γ: " + "; ".join(f"{r['design']} {misses_text(r)}" for r in rows)
        + " (this run); " + "; ".join(f"{r['design']} {misses_text(r)}" for r in paper_rows)
        + " (the paper's designs).")
    det, rob = rep.optimizations["deterministic"].best, rep.optimizations["robust"].best
    x = rep.designs["deterministic"]
    if rep.optima_coincide:
        text = (f"**The deterministic and robust optima coincide**: both optimisations ended on "
                f"the same design (t1 = {x[0]:.2f} s, tf = {x[1]:.2f} s, theta1 = {x[2]:.2f} "
                "deg), so every comparison of the two below (Table 3, Figures 6-15) compares a "
                "design with itself.")
        if not (det["feasible"] or rob["feasible"]):
            text += (" The optimisers found no design of the paper's pitch law that meets the "
                     "target, so feasibility-first ranking followed the constraint violation "
                     "and neither the final mass nor sigma_f steered the search.")
        items.append(text)
    else:
        y = rep.designs["robust"]
        items.append(
            f"The deterministic and robust optima differ: t1, tf, theta1 = {x[0]:.2f} s, "
            f"{x[1]:.2f} s, {x[2]:.2f} deg against {y[0]:.2f} s, {y[1]:.2f} s, {y[2]:.2f} deg"
            + ("" if det["feasible"] or rob["feasible"] else
               "; neither meets the target, so both follow the constraint violation") + ".")
    for c in rep.all_claims:
        verdict = "holds" if c["holds"] else "does not hold"
        caveat = " (both designs miss the target)" if c["why"].startswith("Caveat") else ""
        items.append(f"The paper's claim \"{c['claim']}\" **{verdict}** here{caveat}. "
                     f"Measured: {c['measured']}")
    items.append(
        model_gap(rep) + " Between the paper's designs and this run's optima, on the same "
        "model and samples, the differences are the optimisers' (the table \"The paper's "
        "designs flown on this model\").")
    return items


def run_items(rep: Reproduction, destination: str | Path | None) -> list[str]:
    """What was run: the command, versions, machine, and the command that repeats it."""
    versions = rep.versions
    libs = ", ".join(f"{k} {v}" for k, v in versions.items() if k not in ("machine",
                                                                          "robust-ascent"))
    items = [
        f"command: `{shlex.join(rep.command_line)}`" if rep.command_line else
        "command: not recorded (called as a library)",
        f"robust-ascent {versions.get('robust-ascent', '?')}, started {rep.started_utc} (UTC)",
        f"libraries: {libs}",
        f"machine: {versions.get('machine', '?')}",
    ]
    again = repeat_command(rep, destination)
    if again is not None:
        items.append(f"repeat it exactly (from the directory it was started in): `{again}`; "
                     "from anywhere: `ascent reproduce --from FOLDER/run.toml --out "
                     "OTHER_FOLDER`, FOLDER being the folder that holds this report")
    else:
        items.append("repeat it exactly: `ascent reproduce --from FOLDER/run.toml --out "
                     "OTHER_FOLDER`, FOLDER being the folder that holds this report")
    return items


def wall_time_table(rep: Reproduction, written_s: float) -> str:
    """Wall time (s) per stage as a Markdown table, the numba warm-up apart; ``written_s``
    is the time taken to write the files."""
    lines = ["| stage | wall time (s) |", "|:---|---:|",
             f"| {WARMUP_STAGE} | {rep.warmup_s:.1f} |"]
    lines += [f"| {name} | {seconds:.1f} |" for name, seconds in rep.stage_seconds.items()]
    lines.append(f"| figures, tables and report files | {written_s:.1f} |")
    lines.append(f"| total | {rep.wall_time_s + written_s:.1f} |")
    return "\n".join(lines)


def model_choices(rep: Reproduction) -> list[str]:
    """Model choices and why results differ: what the paper does not give and this run
    assumes, the frame of V_f, the final flight-path angle, what drives the spread."""
    rows, paper_rows = rep.table3, rep.paper_table
    config = rep.config
    target = config.target
    vehicle = config.vehicle
    by = {r["design"]: r for r in rows}
    flown = {r["design"]: r for r in paper_rows}
    exits = ", ".join(f"{e.name} {e.nozzle_exit_area_per_engine_m2:g} m^2"
                      for e in vehicle.elements)
    loads = ", ".join(f"{e.name} {e.propellant_mass_kg / 1e3:.1f} t" for e in vehicle.elements)
    items = [
        "The paper gives no aerodynamic data, nozzle exit area, reference area, vertical rise "
        f"time or propellant loads; this run uses the aerodynamic table "
        f"`{vehicle.aerodynamics.table}`, nozzle exit areas per engine of {exits}, a "
        f"reference area of {vehicle.aerodynamics.reference_area_m2:g} m^2, a vertical rise "
        f"t0 = {config.mission.vertical_rise_s:g} s and propellant loads of {loads} "
        "(docs/model.md).",
        f"Propellant loads are fixed, so the basic design ends at "
        f"{mass_text(by['basic'], rep)}, not Table 3's "
        f"{PAPER_TABLE_3['basic']['final_mass_t']:g} t; flown on this model the paper's "
        "deterministic design ends at "
        f"{mass_text(flown['deterministic'], rep, paper_left_kg(rep, 'deterministic'))}, "
        f"not {PAPER_TABLE_3['deterministic']['final_mass_t']:g} t.",
    ]
    r = config.earth.radius_m + target.altitude_m
    circular = math.sqrt(config.mu_m3ps2 / r)
    basic = rep.nominal["basic"]
    items.append(
        f"V_f = {target.speed_mps:g} m/s is read in the {FRAME_WORDS[target.velocity_frame]} "
        f"frame (`mission.target.velocity_frame`); the circular orbital speed at {km_text(config)} "
        f"is {circular:.0f} m/s (inertial). The basic design ends at "
        f"{float(basic.inertial_speed_mps[0]):.1f} m/s inertial, "
        f"{float(basic.speed_mps[0]):.1f} m/s Earth-relative.")
    tol = rep.study.constraints.tolerances.flight_path_angle_deg
    if gamma_misses_everywhere(rep, rows):
        angles = ", ".join(f"{r['design']} {r['miss_flight_path_angle_deg']:+.2f} deg"
                           for r in rows)
        items.append(
            f"No design flown here meets γ_f = {target.flight_path_angle_deg:g} deg within "
            f"{tol:g} deg (misses: {angles}): the pitch program of eq. (2) reaches θ = 0 at tf "
            "while the path still climbs. The optimisers therefore minimise the constraint "
            "violation.")
    sigmas = {p.percent_is for p in config.uncertainty.parameters}
    spread = spread_reason(rep, "The spread of the final altitude")
    if sigmas == {"1sigma"}:
        spread += (" The uncertainties are read as 1-sigma errors; read as 3-sigma, each "
                   "factor's spread, and so nearly that of h_f, would shrink threefold for "
                   "every design alike.")
    items.append(spread)
    return items


GUIDED_TEXT = (
    "The paper's method applied to the closed-loop law (eq. (2)'s first arc, then explicit "
    "guidance with cut-off on the target): the deterministic and eq. (15) robust optima with "
    "the same GA settings, and the reliability optimum (maximise P(success) over the same "
    "common samples). Each is flown under this run's Monte Carlo samples; success is ending "
    "ok within the study's tolerances. The reserve is the propellant left at cut-off (none "
    "for a depleted flight); the flight performance reserve and the payload capability are "
    f"at {100 * DEFAULT_PROBABILITY:g} %.")


def bound_text(bound: BoundStudy) -> str:
    """What the optimal-control bound is and what its gaps say (or why it was not solved)."""
    if bound.skipped is not None and not bound.bounds:
        return f"Not solved in this run: {bound.skipped}."
    text = ("The best any guidance could fly: the optimal control of the same vehicle, model "
            "and target (ascent optimal: direct collocation of eq. (1) over the same tables, "
            "thrust direction and staging time free), under the load limits of each bound. "
            "A gap is the bound's final mass less the design's nominal one: what the design's "
            "law leaves on the table. The second bound holds the closed-loop deterministic "
            "optimum's own peak loads, so its gap to that design is the price of the law "
            "alone; a design beyond a bound's limits is marked, its gap not comparable.")
    unsettled = [b.name for b in bound.bounds if b.status != "optimal"]
    if unsettled:
        text += (" Not converged: " + ", ".join(
            f"{b.name} ({b.status}: {b.message})" for b in bound.bounds
            if b.name in unsettled) + "; its mass is the last mesh's.")
    if bound.skipped is not None:
        text += f" Not solved: {bound.skipped}."
    return text


def sobol_text(guided: GuidedStudy) -> str:
    """The Sobol total indices of the closed-loop extension, largest first."""
    basic = guided.sensitivity["basic"]
    reliable = guided.sensitivity["reliability"]
    parts = []
    for label, result, outputs in (("basic design (paper's law)", basic, ("altitude_m",)),
                                   ("closed-loop reliability optimum", reliable,
                                    ("altitude_m", "success", "propellant_left_kg"))):
        for output in outputs:
            total = result.outputs[output]["ST"]
            ranked = ", ".join(f"{n} {total[n]:.2f}" for n in sorted(
                total, key=lambda n: -total[n]))
            parts.append(f"{label}, {output}: {ranked}")
    return ("Sobol total indices (N = " + str(basic.base_samples) + "): " + "; ".join(parts)
            + ".")
