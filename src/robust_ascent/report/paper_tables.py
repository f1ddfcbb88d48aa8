"""The study's tables as files: Table 3 (table3.md, .csv, .json), the paper's own Table 3
designs flown on this model (table3_paper_designs.*) and the closed-loop designs
(table_guided.*), from the rows the study drew (studies.tables), with the Markdown the report
shows them in. A dash marks a value that does not exist.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

from robust_ascent.config.models import Config, Tolerances
from robust_ascent.studies.phrasing import km_text, number_text
from robust_ascent.studies.reliability import DEFAULT_PROBABILITY
from robust_ascent.studies.results import BoundStudy, Reproduction

PAPER_DESIGN_TABLE = "table3_paper_designs"
"""File stem of the paper's designs flown on this model."""


def mean_dev_label(config: Config) -> str:
    """Label of the mean absolute deviation of h_f from the target altitude, with its unit."""
    return f"mean abs(h_f - {km_text(config)}) (km)"


def reached_label(tolerances: Tolerances) -> str:
    """The label of the row that says whether a design reached the target, with the
    tolerances it was judged by."""
    return (f"reached the target (within {tolerances.altitude_m:g} m, "
            f"{tolerances.speed_mps:g} m/s, {tolerances.flight_path_angle_deg:g} deg)")


def table_columns(config: Config, tolerances: Tolerances
                  ) -> list[tuple[str, str, str | None, str]]:
    """Rows of Table 3: label (with its unit), key, the paper's key, format."""
    return [
        ("t1 (s)", "t1_s", "paper_t1_s", ".2f"),
        ("tf (s)", "tf_s", "paper_tf_s", ".2f"),
        ("theta1 (deg)", "theta1_deg", "paper_theta1_deg", ".2f"),
        ("final mass (t)", "final_mass_t", "paper_final_mass_t", ".2f"),
        ("miss h (m)", "miss_altitude_m", None, "+.0f"),
        ("miss V (m/s)", "miss_speed_mps", None, "+.1f"),
        ("miss gamma (deg)", "miss_flight_path_angle_deg", None, "+.3f"),
        ("sigma(h_f) (km)", "altitude_std_km", None, ".2f"),
        (mean_dev_label(config), "mean_abs_altitude_dev_km", "paper_mean_abs_altitude_dev_km",
         ".2f"),
        ("sigma(V_f) (m/s)", "speed_std_mps", None, ".1f"),
        (reached_label(tolerances), "feasible", None, ""),
    ]


def table3_markdown(rows: list[dict[str, Any]], config: Config, tolerances: Tolerances,
                    aligned: bool = False) -> str:
    """Table 3 as Markdown; ``aligned`` left-aligns the labels and right-aligns the numbers
    (the report's copy; table3.md keeps the plain rule)."""
    head = "| quantity (unit) | " if aligned else "| quantity | "
    head += " | ".join(f"{r['design']} (this run) | {r['design']} (paper)" for r in rows) + " |"
    rule = ("|:---|" + "---:|---:|" * len(rows)) if aligned else ("|---|" + "---|---|" * len(rows))
    lines = [head, rule]
    for label, key, paper_key, fmt in table_columns(config, tolerances):
        cells = []
        for r in rows:
            value = r[key]
            cells.append(("yes" if value else "no") if fmt == "" else number_text(value, fmt))
            paper = r.get(paper_key) if paper_key else None
            cells.append("—" if paper is None else (f"about {paper:g}" if "dev" in key
                                                    else format(paper, fmt)))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def paper_design_markdown(rows: list[dict[str, Any]], config: Config,
                          tolerances: Tolerances) -> str:
    """The paper's designs flown on this model: one column per design."""
    head = "| quantity (unit) | " + " | ".join(
        f"paper's {r['design']} design" for r in rows) + " |"
    lines = [head, "|:---|" + "---:|" * len(rows)]
    entries: list[tuple[str, Any]] = [
        ("t1 (s)", lambda r: f"{r['t1_s']:.2f}"),
        ("tf (s)", lambda r: f"{r['tf_s']:.2f}"),
        ("theta1 (deg)", lambda r: f"{r['theta1_deg']:.2f}"),
        ("status on this model", lambda r: r["status"]),
        ("final mass, this model (t)", lambda r: number_text(r["final_mass_t"], ".2f")),
        ("final mass, Table 3 (t)", lambda r: f"{r['paper_final_mass_t']:.2f}"),
        ("miss h (m)", lambda r: number_text(r["miss_altitude_m"], "+.0f")),
        ("miss V (m/s)", lambda r: number_text(r["miss_speed_mps"], "+.1f")),
        ("miss gamma (deg)", lambda r: number_text(r["miss_flight_path_angle_deg"], "+.3f")),
        ("sigma(h_f) (km)", lambda r: number_text(r["altitude_std_km"], ".2f")),
        (mean_dev_label(config) + ", this model",
         lambda r: number_text(r["mean_abs_altitude_dev_km"], ".2f")),
        (mean_dev_label(config) + ", paper",
         lambda r: "—" if r["paper_mean_abs_altitude_dev_km"] is None
         else f"about {r['paper_mean_abs_altitude_dev_km']:g}"),
        ("sigma(V_f) (m/s)", lambda r: number_text(r["speed_std_mps"], ".1f")),
        (reached_label(tolerances), lambda r: "yes" if r["feasible"] else "no"),
    ]
    for label, cell in entries:
        lines.append(f"| {label} | " + " | ".join(cell(r) for r in rows) + " |")
    return "\n".join(lines)


def guided_markdown(rows: list[dict[str, Any]]) -> str:
    """The closed-loop designs: one row per design, P(success) with its 95 % interval."""
    def kg(value: float | None) -> str:
        return "—" if value is None else f"{value:,.0f}"

    lines = ["| design | t1 (s) | theta1 (deg) | final mass (t) | P(success) [95 %] | "
             f"propellant left, mean / {100 * (1 - DEFAULT_PROBABILITY):.3g} % (kg) | "
             "FPR (kg) | payload capability (kg) | "
             "sigma(h_f) of those reaching (m) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        low, high = r["success_ci95"]
        fpr = kg(r["fpr_kg"]) + (" (at least)" if r["fpr_is_lower_bound"] else "")
        std = r["altitude_std_reached_m"]
        lines.append(
            f"| {r['design']} | {r['t1_s']:.2f} | {r['theta1_deg']:.2f} | "
            f"{r['final_mass_t']:.2f} | {r['success_fraction']:.1%} [{low:.1%}, {high:.1%}] | "
            f"{kg(r['propellant_left_mean_kg'])} / {kg(r['propellant_left_p00135_kg'])} | "
            f"{fpr} | "
            + ("out of reach" if r["payload_capability_kg"] is None
               else f"{r['payload_capability_kg']:+,.0f}") + " | "
            + ("—" if std is None else f"{std:.3f}") + " |")
    return "\n".join(lines)


def bound_markdown(bound: BoundStudy) -> str:
    """The optimal-control bounds (one line each) and the closed-loop designs' gaps to them:
    one row per design, its peak loads, and per bound the gap (bound less design, kg)."""
    lines = ["| bound | limits | status | final mass (kg) | to within (kg) | solve (s) |",
             "|---|---|---|---|---|---|"]
    for b in bound.bounds:
        label = b.label.replace("|", "\\|")  # a pipe would end the cell
        lines.append(f"| {b.name} | {label} | {b.status} | {b.final_mass_kg:,.1f} | "
                     f"{b.mass_tolerance_kg:g} | {b.solve_s:.1f} |")
    lines.append("")
    head = (r"| design | final mass (kg) | max q (kPa) | max q\|alpha\| (kPa deg) | "
            r"max \|alpha\| (deg) | " + " | ".join(f"gap to {b.name} (kg)" for b in bound.bounds)
            + " |")
    lines += [head, "|---|---|---|---|---|" + "---|" * len(bound.bounds)]
    for r in bound.table:
        gaps = " | ".join(f"{r[f'gap_{b.name}_kg']:+,.1f}"
                          + ("" if r[f"within_{b.name}"] else " (beyond its limits)")
                          + ("" if b.status == "optimal" else f" (bound {b.status})")
                          for b in bound.bounds)
        lines.append(f"| {r['design']}{'' if r['reached'] else ' (misses the target)'} | "
                     f"{r['final_mass_kg']:,.1f} | {r['max_dynamic_pressure_kpa']:.2f} | "
                     f"{r['max_q_alpha_kpa_deg']:.1f} | {r['max_alpha_deg']:.2f} | {gaps} |")
    return "\n".join(lines)


def _write_rows(rows: list[dict[str, Any]], folder: Path, stem: str, markdown: str) -> None:
    """stem.md (``markdown``), stem.json and stem.csv (one row per design) of a table."""
    (folder / f"{stem}.md").write_text(markdown + "\n")
    (folder / f"{stem}.json").write_text(json.dumps(rows, indent=2) + "\n")
    with (folder / f"{stem}.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_tables(rep: Reproduction, folder: Path) -> None:
    """table_guided.* (where the closed-loop extension was run), table_bound.* (where its
    optimal-control bound was solved), table3.* and
    table3_paper_designs.* into ``folder``."""
    if rep.guided is not None:
        rows = rep.guided.table
        (folder / "table_guided.md").write_text(guided_markdown(rows) + "\n")
        (folder / "table_guided.json").write_text(json.dumps(rows, indent=2) + "\n")
        with (folder / "table_guided.csv").open("w", newline="") as handle:
            flat = [{**r, "success_ci95": " ".join(f"{v:.6f}" for v in r["success_ci95"])}
                    for r in rows]
            writer = csv.DictWriter(handle, fieldnames=list(flat[0]))
            writer.writeheader()
            writer.writerows(flat)
    if rep.bound is not None and rep.bound.table:
        _write_rows(rep.bound.table, folder, "table_bound", bound_markdown(rep.bound))
    tolerances = rep.study.constraints.tolerances
    _write_rows(rep.table3, folder, "table3", table3_markdown(rep.table3, rep.config, tolerances))
    _write_rows(rep.paper_table, folder, PAPER_DESIGN_TABLE,
                paper_design_markdown(rep.paper_table, rep.config, tolerances))
