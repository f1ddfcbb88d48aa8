"""Artifacts of ``ascent reproduce``: Table 3 (Markdown, CSV, JSON), the paper's own Table 3
designs flown on this model (table3_paper_designs.*), the paper's Figures 6-15 with the final
altitude and speed histograms, and a self-contained report (report.md and report.html with
embedded figures).

Every number in the report's prose comes from the run (its configuration, study and
results), so another vehicle or target gets a true text. Speeds and flight-path angles are in
the target's frame (``mission.target.velocity_frame``) throughout; a miss is achieved minus
target.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import re
import shlex
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.report.montecarlo import write_dispersion_figures
from robust_ascent.studies.phrasing import (
    km_text,
    misses_text,
    number_text,
    target_text,
    tolerance_text,
)
from robust_ascent.studies.reliability import DEFAULT_PROBABILITY
from robust_ascent.studies.reproduce import WARMUP_STAGE, run_file_text
from robust_ascent.studies.results import (
    DESIGNS,
    GUIDED_DESIGNS,
    PAPER_TABLE_3,
    GuidedStudy,
    Reproduction,
)
from robust_ascent.studies.verdicts import gamma_misses_everywhere, spread_reason

PAPER_TITLE = ("Robust Optimum Trajectory Design of a Satellite Launch Vehicle in the Presence "
               "of Uncertainties")
PAPER_CITATION = (f"\"{PAPER_TITLE}\", Journal of Aerospace Technology and Management "
                  "(J. Aerosp. Technol. Manag., published on SciELO Brazil)")
"""The paper as this repository knows it (title and journal)."""

FIGURES = {
    "fig06_altitude_dispersion_deterministic.png":
        "Figure 6: altitude under the uncertainties, deterministic optimum",
    "fig07_speed_dispersion_deterministic.png":
        "Figure 7: speed under the uncertainties, deterministic optimum",
    "fig08_altitude_dispersion_robust.png":
        "Figure 8: altitude under the uncertainties, robust optimum",
    "fig09_speed_dispersion_robust.png":
        "Figure 9: speed under the uncertainties, robust optimum",
    "histogram_altitude_basic.png": "Final altitude of the samples, basic design",
    "histogram_speed_basic.png": "Final speed of the samples, basic design",
    "histogram_altitude_deterministic.png": "Final altitude of the samples, deterministic optimum",
    "histogram_speed_deterministic.png": "Final speed of the samples, deterministic optimum",
    "histogram_altitude_robust.png": "Final altitude of the samples, robust optimum",
    "histogram_speed_robust.png": "Final speed of the samples, robust optimum",
    "fig10_final_masses.png": "Figure 10: final masses of the three designs",
    "fig11_altitude.png": "Figure 11: altitude of the three designs",
    "fig12_speed.png": "Figure 12: speed of the three designs",
    "fig13_mass.png": "Figure 13: mass of the three designs",
    "fig14_pitch.png": "Figure 14: pitch angle of the three designs",
    "fig15_flight_path_angle.png": "Figure 15: flight-path angle of the three designs",
    "fig16_guided_reliability.png":
        "Beyond the paper: closed-loop designs, nominal final mass and P(success)",
    "fig17_sensitivity.png":
        "Beyond the paper: Sobol total indices, basic design and closed-loop reliability optimum",
}
"""Every figure of the report, in its order, with its short caption (``figure_captions`` adds
what this run shows)."""

FRAME_WORDS = {"inertial": "inertial", "relative": "Earth-relative"}
PAPER_DESIGN_TABLE = "table3_paper_designs"


# --- writing -----------------------------------------------------------------------------


def write_reproduction(rep: Reproduction, folder: Path, original_study: Any,
                       destination: str | Path | None = None) -> None:
    """Write every artifact into ``folder``. ``destination`` is where the folder will be
    (``--out``), for the repeat command the report prints; by default it is read from the
    run's command line."""
    tick = time.perf_counter()
    rows = rep.table3
    paper_rows = rep.paper_table
    checks = rep.all_claims
    guided_rows = None
    if rep.guided is not None:
        guided_rows = rep.guided.table
        _write_guided(rep.guided, guided_rows, folder)
    _write_table(rows, rep.config, folder)
    _write_paper_design_table(paper_rows, rep.config, folder)
    (folder / "claims.json").write_text(json.dumps(checks, indent=2) + "\n")
    _figures(rep, rows, paper_rows, folder)
    (folder / "run.toml").write_text(run_file_text(rep.config, original_study, rep.settings))
    written_s = time.perf_counter() - tick
    sections = _report_sections(rep, rows, paper_rows, checks, destination, written_s)
    if rep.guided is not None and guided_rows is not None:
        at = next(i for i, (kind, _) in enumerate(sections) if kind == "figures") - 1
        sections[at:at] = [("h2", "Beyond the paper: guidance that reaches orbit"),
                           ("p", GUIDED_TEXT), ("table_md", _guided_markdown(guided_rows)),
                           ("p", _sobol_text(rep.guided))]
    (folder / "report.md").write_text(_markdown(sections))
    (folder / "report.html").write_text(_html(sections, folder, _title(rep)))


def _mean_dev_label(config: Config) -> str:
    return f"mean abs(h_f - {km_text(config)}) (km)"


def table_columns(config: Config) -> list[tuple[str, str, str | None, str]]:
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
        (_mean_dev_label(config), "mean_abs_altitude_dev_km", "paper_mean_abs_altitude_dev_km",
         ".2f"),
        ("sigma(V_f) (m/s)", "speed_std_mps", None, ".1f"),
        ("feasible", "feasible", None, ""),
    ]


def _markdown_table(rows: list[dict[str, Any]], config: Config, aligned: bool = False) -> str:
    """Table 3 as Markdown; ``aligned`` left-aligns the labels and right-aligns the numbers
    (the report's copy; table3.md keeps the plain rule)."""
    head = "| quantity (unit) | " if aligned else "| quantity | "
    head += " | ".join(f"{r['design']} (this run) | {r['design']} (paper)" for r in rows) + " |"
    rule = ("|:---|" + "---:|---:|" * len(rows)) if aligned else ("|---|" + "---|---|" * len(rows))
    lines = [head, rule]
    for label, key, paper_key, fmt in table_columns(config):
        cells = []
        for r in rows:
            value = r[key]
            cells.append(("yes" if value else "no") if fmt == "" else number_text(value, fmt))
            paper = r.get(paper_key) if paper_key else None
            cells.append("—" if paper is None else (f"about {paper:g}" if "dev" in key
                                                    else format(paper, fmt)))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _paper_design_markdown(rows: list[dict[str, Any]], config: Config) -> str:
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
        (_mean_dev_label(config) + ", this model",
         lambda r: number_text(r["mean_abs_altitude_dev_km"], ".2f")),
        (_mean_dev_label(config) + ", paper",
         lambda r: "—" if r["paper_mean_abs_altitude_dev_km"] is None
         else f"about {r['paper_mean_abs_altitude_dev_km']:g}"),
        ("sigma(V_f) (m/s)", lambda r: number_text(r["speed_std_mps"], ".1f")),
        ("feasible", lambda r: "yes" if r["feasible"] else "no"),
    ]
    for label, cell in entries:
        lines.append(f"| {label} | " + " | ".join(cell(r) for r in rows) + " |")
    return "\n".join(lines)


def _write_rows(rows: list[dict[str, Any]], folder: Path, stem: str, markdown: str) -> None:
    (folder / f"{stem}.md").write_text(markdown + "\n")
    (folder / f"{stem}.json").write_text(json.dumps(rows, indent=2) + "\n")
    with (folder / f"{stem}.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _write_table(rows: list[dict[str, Any]], config: Config, folder: Path) -> None:
    _write_rows(rows, folder, "table3", _markdown_table(rows, config))


def _write_paper_design_table(rows: list[dict[str, Any]], config: Config, folder: Path) -> None:
    _write_rows(rows, folder, PAPER_DESIGN_TABLE, _paper_design_markdown(rows, config))


# --- figures -----------------------------------------------------------------------------


def _booster_burnouts(config: Config) -> list[tuple[str, float, float]]:
    """(name, burnout time s, dry mass kg) of the elements that separate at t1 and ignite at a
    known time: eq. (3)-(6) carry them, burnt out, until t1."""
    found = []
    for element in config.vehicle.elements:
        if element.separation != "t1" or element.ignites_after is not None:
            continue
        ignition = 0.0 if element.ignition == "liftoff" else float(element.ignition)
        found.append((element.name, ignition + element.propellant_mass_kg
                      / element.mass_flow_kgps, element.dry_mass_kg))
    return found


def _dispersion_title(name: str, same: bool) -> str:
    if name == "robust" and same:
        return "robust optimum (= the deterministic optimum)"
    return "basic design" if name == "basic" else f"{name} optimum"


def _design_lines(rep: Reproduction) -> list[tuple[str, Any, dict[str, Any]]]:
    """(legend label, nominal result, plot style) of every trajectory on Figures 11-15: this
    run's designs (one line where the optima coincide) and the paper's designs flown here."""
    same = rep.optima_coincide
    lines: list[tuple[str, Any, dict[str, Any]]] = [
        ("basic", rep.nominal["basic"], {"color": "0.45", "ls": ":", "lw": 1.8})]
    if same:
        lines.append(("deterministic = robust optimum (same design)", rep.nominal["deterministic"],
                      {"color": "C0", "ls": "-", "lw": 1.8}))
    else:
        lines.append(("deterministic optimum", rep.nominal["deterministic"],
                      {"color": "C0", "ls": "-", "lw": 1.8}))
        lines.append(("robust optimum", rep.nominal["robust"],
                      {"color": "C3", "ls": "--", "lw": 1.8}))
    for name, color in (("basic", "0.7"), ("deterministic", "C9"), ("robust", "C1")):
        if name not in rep.paper_designs:
            continue
        if name == "basic" and np.allclose(rep.paper_designs[name], rep.designs["basic"]):
            continue  # the configured basic design is the paper's
        lines.append((f"paper's {name} design, flown on this model", rep.paper_nominal[name],
                      {"color": color, "ls": "-.", "lw": 1.1}))
    return lines


TRAJECTORY_FIGURES = (
    ("fig11_altitude.png", "altitude_m", "altitude h [km]", 1e-3, "Altitude"),
    ("fig12_speed.png", "speed_mps", "{word} speed V [m/s]", 1.0, "{Word} speed"),
    ("fig13_mass.png", "mass_kg", "mass m [t]", 1e-3, "Mass"),
    ("fig14_pitch.png", "pitch_deg", "pitch angle θ [deg]", 1.0, "Pitch angle"),
    ("fig15_flight_path_angle.png", "flight_path_angle_deg",
     "{word} flight-path angle γ [deg]", 1.0, "{Word} flight-path angle"),
)


def trajectory_figures(rep: Reproduction) -> dict[str, Any]:
    """Figures 11-15 (file name -> matplotlib Figure, not saved): the designs' nominal
    histories, speed and flight-path angle in the target's frame, target lines drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from robust_ascent.report.trajectory import in_target_frame

    config = rep.config
    target = config.target
    word = FRAME_WORDS[target.velocity_frame]
    goals = {"altitude_m": (target.altitude_m * 1e-3, f"target, {km_text(config)}"),
             "speed_mps": (target.speed_mps, f"target, {target.speed_mps:g} m/s"),
             "flight_path_angle_deg": (target.flight_path_angle_deg,
                                       f"target, γ = {target.flight_path_angle_deg:g} deg")}
    tables = []
    for label, result, style in _design_lines(rep):
        assert result.histories is not None
        history = result.histories[0]
        table = {**history.as_table(), **in_target_frame(history, config)}
        tables.append((label, table, style))
    figures = {}
    for filename, key, ylabel, scale, title in TRAJECTORY_FIGURES:
        fig, ax = plt.subplots(figsize=(7, 4.8))
        for label, table, style in tables:
            ax.plot(table["time_s"], table[key] * scale, label=label, **style)
        if key in goals:
            value, text = goals[key]
            ax.axhline(value, color="k", ls="--", lw=1, label=text)
        if key == "mass_kg":
            for name, burnout, _ in _booster_burnouts(config):
                ax.axvline(burnout, color="C2", ls=":", lw=1,
                           label=f"{name} burnout, {burnout:.1f} s (jettisoned at t1)")
        ax.set_xlabel("time since lift-off [s]")
        ax.set_ylabel(ylabel.format(word=word))
        ax.set_title(title.format(Word=word.capitalize()) + " of the designs against time"
                     + (f" ({word} frame, the target's)" if "{" in ylabel else ""), fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        figures[filename] = fig
    return figures


def mass_figure(rep: Reproduction, rows: list[dict[str, Any]],
                paper_rows: list[dict[str, Any]]) -> Any:
    """Figure 10: final masses from zero, values on the bars; this run's designs, the paper's
    designs flown on this model and Table 3's values; designs that miss the target hatched."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    same = rep.optima_coincide
    by = {r["design"]: r for r in rows}
    flown = {r["design"]: r for r in paper_rows}
    fig, ax = plt.subplots(figsize=(8, 4.8))
    positions = np.arange(len(DESIGNS))
    width = 0.27
    series = [
        ("this run's designs", [by[d]["final_mass_t"] for d in DESIGNS],
         [by[d]["feasible"] for d in DESIGNS], "C0"),
        ("the paper's designs, flown on this model",
         [flown[d]["final_mass_t"] for d in DESIGNS], [flown[d]["feasible"] for d in DESIGNS],
         "C1"),
        ("the paper's Table 3 values", [PAPER_TABLE_3[d]["final_mass_t"] for d in DESIGNS],
         [True] * len(DESIGNS), "0.6"),
    ]
    top = 0.0
    for k, (label, values, feasible, color) in enumerate(series):
        heights = [np.nan if v is None else v for v in values]
        bars = ax.bar(positions + (k - 1) * width, heights, width, label=label, color=color,
                      hatch=None, edgecolor="white")
        for bar, ok in zip(bars, feasible, strict=True):
            if not ok and k < 2:
                bar.set_hatch("//")
                bar.set_edgecolor("k")
        ax.bar_label(bars, labels=["" if v is None else f"{v:.1f}" for v in values],
                     fontsize=7, padding=2)
        top = max([top, *(v for v in values if v is not None)])
    names = ["basic", "deterministic", "robust\n(= deterministic)" if same else "robust"]
    ax.set_xticks(positions, names)
    ax.set_ylabel("final mass [t]")
    ax.set_ylim(0, top * 1.18)
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor="white", edgecolor="k", hatch="//",
                         label="hatched: misses the target (not feasible)"))
    ax.legend(handles=handles, fontsize=7, loc="lower right")
    feasible_any = any(r["feasible"] for r in rows) or any(r["feasible"] for r in paper_rows)
    ax.set_title("Final masses at the end of flight"
                 + ("" if feasible_any else " (no design reaches the target)"), fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def _figures(rep: Reproduction, table: list[dict[str, Any]], paper_rows: list[dict[str, Any]],
             folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    same = rep.optima_coincide
    for name, first in (("basic", None), ("deterministic", 6), ("robust", 8)):
        names: dict[str, str | None] = {
            "altitude": None if first is None
            else f"fig{first:02d}_altitude_dispersion_{name}.png",
            "speed": None if first is None else f"fig{first + 1:02d}_speed_dispersion_{name}.png",
            "altitude_histogram": f"histogram_altitude_{name}.png",
            "speed_histogram": f"histogram_speed_{name}.png",
        }
        write_dispersion_figures(rep.montecarlo[name], rep.config, folder,
                                 rep.drawn.get(name), names=names,
                                 title=_dispersion_title(name, same))

    fig = mass_figure(rep, table, paper_rows)
    fig.savefig(folder / "fig10_final_masses.png", dpi=120)
    plt.close(fig)
    for filename, fig in trajectory_figures(rep).items():
        fig.savefig(folder / filename, dpi=120)
        plt.close(fig)


def figure_captions(rep: Reproduction, rows: list[dict[str, Any]]) -> dict[str, str]:
    """Each figure's caption for this run: what it shows, the frame, the target lines, and
    where the deterministic and robust optima coincide."""
    config = rep.config
    target = config.target
    frame = target.velocity_frame
    word = FRAME_WORDS[frame]
    same = rep.optima_coincide
    mc = rep.montecarlo["basic"]
    km = km_text(config)
    speed = f"{target.speed_mps:g} m/s"
    by = {r["design"]: r for r in rows}
    captions = dict(FIGURES)

    def dispersion(number: int, name: str, quantity: str, goal: str) -> str:
        drawn = len(rep.drawn[name].samples)
        text = (f"Figure {number}: {quantity} of {drawn} of the {mc.samples} dispersed "
                f"trajectories (grey) of the {_dispersion_title(name, same)}, its nominal "
                f"trajectory (red) and the target, {goal} (dashed black line).")
        if name == "robust" and same:
            text += (f" The robust optimum is the deterministic one, so this figure repeats "
                     f"Figure {number - 2}.")
        return text

    captions["fig06_altitude_dispersion_deterministic.png"] = dispersion(
        6, "deterministic", "altitude", km)
    captions["fig07_speed_dispersion_deterministic.png"] = dispersion(
        7, "deterministic", f"{word} speed (the target's frame)", speed)
    captions["fig08_altitude_dispersion_robust.png"] = dispersion(8, "robust", "altitude", km)
    captions["fig09_speed_dispersion_robust.png"] = dispersion(
        9, "robust", f"{word} speed (the target's frame)", speed)
    for name in DESIGNS:
        design = _dispersion_title(name, same)
        ok = mc.samples - rep.montecarlo[name].summary["failed"]
        captions[f"histogram_altitude_{name}.png"] = (
            f"Final altitude of the {ok} samples of the {design} that end ok; dashed: the "
            f"target, {km}; red: the mean.")
        captions[f"histogram_speed_{name}.png"] = (
            f"Final {word} speed (the target's frame) of the {ok} samples of the {design} that "
            f"end ok; dashed: the target, {speed}; red: the mean.")
    feasible = [r["design"] for r in rows if r["feasible"]]
    captions["fig10_final_masses.png"] = (
        "Figure 10: final masses (from 0 t, values on the bars) of this run's designs, of the "
        "paper's Table 3 designs flown on this model, and as Table 3 prints them. Hatched bars "
        "miss the target beyond the tolerances: "
        + ("none of this run's designs is feasible, so more mass here is not more mass in "
           "orbit." if not feasible else f"feasible: {', '.join(feasible)}.")
        + (" The deterministic and robust optima are the same design." if same else ""))
    lines = ("Lines: this run's basic design"
             + (", the deterministic = robust optimum (the two optimisations ended on the same "
                "design, one line)" if same else ", the deterministic and robust optima")
             + ", and the paper's deterministic and robust designs flown on this model "
               "(dash-dot).")
    captions["fig11_altitude.png"] = (f"Figure 11: altitude against time; dashed black: the "
                                      f"target, {km}. " + lines)
    captions["fig12_speed.png"] = (f"Figure 12: {word} speed (the target's frame) against "
                                   f"time; dashed black: the target, {speed}. " + lines)
    mass = "Figure 13: mass against time. " + lines
    named = {"basic": "basic design",
             "deterministic": "deterministic = robust optimum" if same else "deterministic optimum",
             "robust": "robust optimum"}
    for name, burnout, dry in _booster_burnouts(config):
        late = [f"the {named[d]} (t1 = {by[d]['t1_s']:.2f} s)" for d in DESIGNS
                if by[d]["t1_s"] > burnout + 1e-6 and not (d == "robust" and same)]
        late += [f"the paper's {d} design (t1 = {x[0]:.2f} s)"
                 for d, x in rep.paper_designs.items() if x[0] > burnout + 1e-6]
        carriers = (", ".join(late[:-1]) + " and " + late[-1]) if len(late) > 1 else "".join(
            late)
        mass += (f" The {name} burns out at {burnout:.1f} s (dotted green) but, as in the "
                 f"paper's eq. (3)-(6), is jettisoned at t1, not at its burnout")
        mass += (f": {carriers} carry its empty {dry / 1e3:.1f} t from its burnout to "
                 "t1 (only the other engines burn meanwhile), and the mass drops at t1."
                 if late else f": the mass drops by its empty {dry / 1e3:.1f} t at t1.")
    captions["fig13_mass.png"] = mass
    captions["fig14_pitch.png"] = ("Figure 14: pitch angle θ of eq. (2) against time, from the "
                                   "local horizontal. " + lines)
    captions["fig15_flight_path_angle.png"] = (
        f"Figure 15: {word} flight-path angle (the target's frame) against time; dashed black: "
        f"the target, γ = {target.flight_path_angle_deg:g} deg. " + lines)
    return captions


# --- the report --------------------------------------------------------------------------


def _title(rep: Reproduction) -> str:
    title = "Robust optimum ascent trajectory: reproduction of the paper's study"
    if rep.settings.quick:
        title += " (quick run: not the paper's settings)"
    return title


def _out_folder(command_line: Sequence[str]) -> str | None:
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
    folder = str(destination) if destination is not None else _out_folder(rep.command_line)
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


def _uncertainty_text(config: Config) -> str:
    parts = []
    for p in config.uncertainty.parameters:
        parts.append(f"{p.name} {p.percent:g} % ({p.percent_is.replace('sigma', '-sigma')}, "
                     f"{p.distribution.replace('_', ' ')})")
    return "; ".join(parts)


def _summary(rep: Reproduction, rows: list[dict[str, Any]], paper_rows: list[dict[str, Any]],
             checks: list[dict[str, Any]]) -> list[str]:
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
    for c in checks:
        verdict = "holds" if c["holds"] else "does not hold"
        caveat = " (both designs miss the target)" if c["why"].startswith("Caveat") else ""
        items.append(f"The paper's claim \"{c['claim']}\" **{verdict}** here{caveat}. "
                     f"Measured: {c['measured']}")
    masses = ", ".join(f"{r['design']} {number_text(r['final_mass_t'], '.2f')} t"
                       for r in paper_rows)
    printed = ", ".join(f"{r['paper_final_mass_t']:g} t" for r in paper_rows)
    items.append(
        f"The paper's own Table 3 designs flown on this model end with {masses} (Table 3: "
        f"{printed}): that gap is the model's. The gap between the paper's designs and this "
        "run's optima, on the same model and samples, is the optimisers' (the table \"The "
        "paper's designs flown on this model\").")
    return items


def _run_items(rep: Reproduction, destination: str | Path | None) -> list[str]:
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


def _wall_time_table(rep: Reproduction, written_s: float) -> str:
    lines = ["| stage | wall time (s) |", "|:---|---:|",
             f"| {WARMUP_STAGE} | {rep.warmup_s:.1f} |"]
    lines += [f"| {name} | {seconds:.1f} |" for name, seconds in rep.stage_seconds.items()]
    lines.append(f"| figures, tables and report files | {written_s:.1f} |")
    lines.append(f"| total | {rep.wall_time_s + written_s:.1f} |")
    return "\n".join(lines)


def _model_choices(rep: Reproduction, rows: list[dict[str, Any]],
                   paper_rows: list[dict[str, Any]]) -> list[str]:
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
        f"{by['basic']['final_mass_t']:.2f} t, not Table 3's "
        f"{PAPER_TABLE_3['basic']['final_mass_t']:g} t; flown on this model the paper's "
        "deterministic design ends at "
        f"{number_text(flown['deterministic']['final_mass_t'], '.2f')} t, "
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


def _report_sections(rep: Reproduction, rows: list[dict[str, Any]],
                     paper_rows: list[dict[str, Any]], checks: list[dict[str, Any]],
                     destination: str | Path | None = None, written_s: float = 0.0
                     ) -> list[tuple[str, Any]]:
    s = rep.study
    mc = rep.montecarlo["basic"]
    settings = rep.settings
    config = rep.config
    same = rep.optima_coincide
    frame = config.target.velocity_frame
    table_caption = (
        f"Table 3: this run's designs beside the paper's. Units are in the first column. "
        f"A miss is achieved − target (target {target_text(config)}; speed and flight-path "
        f"angle in the {frame} frame, the target's); feasible means every miss within "
        f"{tolerance_text(rep)}. sigma and the mean deviation are over {mc.samples} Monte "
        f"Carlo samples ({mc.sampler}, seed {mc.seed}); the paper's columns give what its "
        "Table 3 prints (— where it prints nothing).")
    infeasible = [r["design"] for r in rows if not r["feasible"]]
    if same:
        table_caption += (" The deterministic and robust optima coincide in this run (the same "
                          "design), so their columns are identical"
                          + ("; neither meets the target." if {"deterministic", "robust"}
                             <= set(infeasible) else "."))
    if infeasible:
        table_caption += (f" Not feasible: {', '.join(infeasible)}; a larger final mass of a "
                          "design that misses the target is not more mass in orbit.")
    paper_caption = (
        "The paper's own Table 3 designs (x = [t1, tf, theta1] as printed) flown on this "
        f"model, nominal and under the same {mc.samples} Monte Carlo samples as the designs "
        "above; miss = achieved − target as in Table 3. Beside Table 3's printed values these "
        "columns show what the model changes; beside this run's optima, what the optimisers "
        f"change. Also in {PAPER_DESIGN_TABLE}.md, .csv and .json.")
    sections: list[tuple[str, Any]] = [
        ("h1", _title(rep)),
        ("p", f"This report reproduces the study of {PAPER_CITATION} on robust-ascent's model "
              "of its vehicle: the basic pitch program, the deterministic optimum (maximum "
              "final mass) and the robust optimum (eq. 15), each flown under the same Monte "
              "Carlo samples of the configured uncertainties (the paper's Table 1 by default), "
              "and the paper's own Table 3 designs flown on the same model and samples."),
        ("h2", "Summary"),
        ("ul", _summary(rep, rows, paper_rows, checks)),
        ("h2", "What was run"),
        ("ul", _run_items(rep, destination)),
        ("h2", "Settings"),
        ("ul", [
            f"GA: binary, population {s.algorithm.population}, {s.algorithm.generations} "
            f"generations, crossover {s.algorithm.crossover_probability}, mutation "
            f"{s.algorithm.mutation_probability}, seed {s.seed}"
            + (" (--quick reduction)" if settings.quick else ""),
            f"robust objective k1/m_f + k2 sigma_f with k1 = {s.robust.k1:g}, "
            f"k2 = {s.robust.k2:g} (m_f in t, sigma_f in m), {s.robust.samples} common samples "
            "per design",
            f"constraints: {s.constraints.handling}, tolerances "
            f"{s.constraints.tolerances.altitude_m:g} m, {s.constraints.tolerances.speed_mps:g} "
            f"m/s, {s.constraints.tolerances.flight_path_angle_deg:g} deg; velocity target "
            f"{frame}",
            f"Monte Carlo: {mc.samples} samples ({mc.sampler}, seed {mc.seed}) for every design, "
            f"the paper's designs included; uncertainties: {_uncertainty_text(config)}",
        ]),
        ("p", "Wall time per stage (the numba warm-up, the first flights that compile the "
              "kernels or load them from numba's cache, is measured apart):"),
        ("table_md", _wall_time_table(rep, written_s)),
        ("h2", "Table 3"),
        ("p", table_caption),
        ("table_md", _markdown_table(rows, config, aligned=True)),
        ("h2", "The paper's designs flown on this model"),
        ("p", paper_caption),
        ("table_md", _paper_design_markdown(paper_rows, config)),
        ("h2", "The paper's claims against this run"),
        ("claims", checks),
        ("h2", "Figures"),
        ("figures", [(name, caption) for name, caption in figure_captions(rep, rows).items()
                     if rep.guided is not None or not name.startswith(("fig16", "fig17"))]),
        ("h2", "Model choices and why results differ"),
        ("ul", _model_choices(rep, rows, paper_rows)),
    ]
    return sections


def _plain(text: str) -> str:
    """Markdown-ish text without its marks (for alt texts)."""
    return text.replace("**", "").replace("`", "")


def _markdown(sections: list[tuple[str, Any]]) -> str:
    out = []
    for kind, content in sections:
        if kind == "h1":
            out.append(f"# {content}\n")
        elif kind == "h2":
            out.append(f"## {content}\n")
        elif kind == "p":
            out.append(f"{content}\n")
        elif kind == "ul":
            out.append("\n".join(f"- {item}" for item in content) + "\n")
        elif kind == "table_md":
            out.append(content + "\n")
        elif kind == "claims":
            for c in content:
                verdict = "holds" if c["holds"] else "does not hold"
                out.append(f"- **{c['claim']}** Measured: {c['measured']} This claim "
                           f"**{verdict}**. {c['why']}".rstrip())
            out.append("")
        elif kind == "figures":
            out.append("\n".join(f"![{_plain(caption)}]({name})\n\n*{caption}*\n"
                                 for name, caption in content))
    return "\n".join(out)


_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*(.+?)\*\*")


def inline_html(text: str) -> str:
    """Markdown-ish inline text as HTML: escaped first, then `x` as <code> and **x** as <b>."""
    escaped = html.escape(text, quote=False)
    return _BOLD.sub(r"<b>\1</b>", _CODE.sub(r"<code>\1</code>", escaped))


STYLE = (
    "body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;"
    "line-height:1.4}"
    ".table-scroll{overflow-x:auto;max-width:100%;margin:1em 0}"
    "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.2em .5em;"
    "text-align:right;white-space:nowrap}"
    "th:first-child,td:first-child{text-align:left;white-space:normal;min-width:8em}"
    "code{background:#f3f3f3;padding:0 .2em;overflow-wrap:anywhere}"
    "img{max-width:100%;height:auto}figure{margin:1.5em 0}"
    "figcaption{font-size:.9em;color:#333}tbody th{font-weight:normal}"
)


def _html(sections: list[tuple[str, Any]], folder: Path, title: str) -> str:
    body = []
    for kind, content in sections:
        if kind in ("h1", "h2"):
            body.append(f"<{kind}>{inline_html(content)}</{kind}>")
        elif kind == "p":
            body.append(f"<p>{inline_html(content)}</p>")
        elif kind == "ul":
            body.append("<ul>" + "".join(f"<li>{inline_html(i)}</li>" for i in content)
                        + "</ul>")
        elif kind == "table_md":
            body.append(_html_markdown_table(content))
        elif kind == "claims":
            items = []
            for c in content:
                verdict = "holds" if c["holds"] else "does not hold"
                items.append(f"<li><b>{inline_html(c['claim'])}</b> Measured: "
                             f"{inline_html(c['measured'])} This claim <b>{verdict}</b>. "
                             f"{inline_html(c['why'])}</li>")
            body.append("<ul>" + "".join(items) + "</ul>")
        elif kind == "figures":
            for name, caption in content:
                path = folder / name
                if not path.exists():
                    continue
                data = base64.b64encode(path.read_bytes()).decode()
                body.append(f'<figure><img alt="{html.escape(_plain(caption))}" '
                            f'src="data:image/png;base64,{data}"><figcaption>'
                            f"{inline_html(caption)}</figcaption></figure>")
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")


def _html_markdown_table(text: str) -> str:
    """A Markdown table (header, rule, rows) as HTML, in a horizontally scrolling box."""
    buffer = io.StringIO()
    lines = text.splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    buffer.write("<div class='table-scroll'><table><thead><tr>"
                 + "".join(f"<th scope='col'>{inline_html(h)}</th>" for h in header)
                 + "</tr></thead><tbody>")
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        buffer.write("<tr>" + "".join(
            (f"<th scope='row'>{inline_html(c)}</th>" if i == 0 else
             f"<td>{inline_html(c)}</td>") for i, c in enumerate(cells)) + "</tr>")
    buffer.write("</tbody></table></div>")
    return buffer.getvalue()


GUIDED_TEXT = (
    "The paper's method applied to the closed-loop law (eq. (2)'s first arc, then explicit "
    "guidance with cut-off on the target): the deterministic and eq. (15) robust optima with "
    "the same GA settings, and the reliability optimum (maximise P(success) over the same "
    "common samples). Each is flown under this run's Monte Carlo samples; success is ending "
    "ok within the study's tolerances. The reserve is the propellant left at cut-off (none "
    "for a depleted flight); the flight performance reserve and the payload capability are "
    f"at {100 * DEFAULT_PROBABILITY:g} %.")


def _guided_markdown(rows: list[dict[str, Any]]) -> str:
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


def _sobol_text(guided: GuidedStudy) -> str:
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


def _write_guided(guided: GuidedStudy, rows: list[dict[str, Any]], folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (folder / "table_guided.md").write_text(_guided_markdown(rows) + "\n")
    (folder / "table_guided.json").write_text(json.dumps(rows, indent=2) + "\n")
    with (folder / "table_guided.csv").open("w", newline="") as handle:
        flat = [{**r, "success_ci95": " ".join(f"{v:.6f}" for v in r["success_ci95"])}
                for r in rows]
        writer = csv.DictWriter(handle, fieldnames=list(flat[0]))
        writer.writeheader()
        writer.writerows(flat)
    sobol = {name: result.as_json() for name, result in guided.sensitivity.items()}
    (folder / "sensitivity.json").write_text(json.dumps(sobol, indent=2) + "\n")

    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 4))
    x = np.arange(len(GUIDED_DESIGNS))
    left.bar(x, [r["final_mass_t"] for r in rows], color="C0")
    left.set_ylim(min(r["final_mass_t"] for r in rows) - 1.0,
                  max(r["final_mass_t"] for r in rows) + 0.5)
    left.set_ylabel("nominal final mass [t]")
    reach = np.array([100.0 * r["success_fraction"] for r in rows])
    errors = np.array([[100.0 * (r["success_fraction"] - r["success_ci95"][0]),
                        100.0 * (r["success_ci95"][1] - r["success_fraction"])] for r in rows]).T
    right.bar(x, reach, yerr=errors, color="C2", capsize=4)
    right.set_ylabel("P(success) [%], 95 % interval")
    right.set_ylim(0, 100)
    for ax in (left, right):
        ax.set_xticks(x, list(GUIDED_DESIGNS))
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle("Closed-loop law: the deterministic, eq. (15) and reliability optima")
    fig.tight_layout()
    fig.savefig(folder / "fig16_guided_reliability.png", dpi=120)
    plt.close(fig)

    outputs = [("basic", "altitude_m", "basic, h_f"),
               ("reliability", "altitude_m", "guided, h_f"),
               ("reliability", "success", "guided, success"),
               ("reliability", "propellant_left_kg", "guided, propellant left")]
    names = list(guided.sensitivity["basic"].parameters)
    fig, ax = plt.subplots(figsize=(9, 4))
    width = 0.8 / len(outputs)
    for k, (which, output, label) in enumerate(outputs):
        data = guided.sensitivity[which].outputs[output]
        ax.bar(np.arange(len(names)) + (k - 1.5) * width, [data["ST"][n] for n in names],
               width, yerr=[data["ST_conf"][n] for n in names], capsize=2, label=label)
    ax.set_xticks(np.arange(len(names)), names)
    ax.set_ylabel("Sobol total index")
    ax.set_ylim(0, 1.1)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Which uncertainty matters: the paper's law against closed-loop guidance")
    fig.tight_layout()
    fig.savefig(folder / "fig17_sensitivity.png", dpi=120)
    plt.close(fig)
