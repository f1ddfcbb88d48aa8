"""The paper's figures for ``ascent reproduce``: Figures 6-9 and the final altitude and
speed histograms (report.montecarlo), Figure 10 (final masses), Figures 11-15 (the designs'
histories), the closed-loop designs (fig16), the Sobol indices (fig17) and the optimal-control
bound (fig18), with each figure's caption for this run.

Speeds and flight-path angles are in the target's frame (``mission.target.velocity_frame``);
target lines are drawn and labelled from the configuration.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.report.dispersion import (
    LEGEND_SIZE,
    counts_text,
    outcomes_for,
    write_dispersion_figures,
)
from robust_ascent.report.guided_figures import bound_figure, guided_figure, sensitivity_figure
from robust_ascent.report.pyplot import pyplot
from robust_ascent.report.trajectory import FRAME_WORDS, in_target_frame
from robust_ascent.staging import staged_at_t1
from robust_ascent.studies.phrasing import km_text, tolerance_text, worst_miss_text
from robust_ascent.studies.results import (
    DESIGNS,
    PAPER_TABLE_3,
    Reproduction,
)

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
        "Figure 16 (beyond the paper): closed-loop designs, nominal final mass (from 0 t, "
        "values on the bars) and P(success) with its 95 % interval; dashed red: the "
        "probability the reserve and the payload capability are read at",
    "fig17_sensitivity.png":
        "Figure 17 (beyond the paper): Sobol total indices (values on the bars), basic design "
        "and closed-loop reliability optimum",
    "fig18_optimal_control.png":
        "Figure 18 (beyond the paper): the optimal-control bounds beside the closed-loop "
        "designs",
}
"""Every figure of the report, in its order, with its short caption (``figure_captions`` adds
what this run shows)."""


REPEATED = {"fig08_altitude_dispersion_robust.png": "fig06_altitude_dispersion_deterministic.png",
            "fig09_speed_dispersion_robust.png": "fig07_speed_dispersion_deterministic.png",
            "histogram_altitude_robust.png": "histogram_altitude_deterministic.png",
            "histogram_speed_robust.png": "histogram_speed_deterministic.png"}
"""The robust optimum's figures and the deterministic ones they repeat where the optima
coincide (the same design under the same samples draws the same figure)."""


def written_figures(rep: Reproduction) -> list[str]:
    """The figures (FIGURES) this run writes: Figures 16-17 where the closed-loop extension
    was run, Figure 18 where its optimal-control bound was solved, the robust optimum's
    where it is not the deterministic one."""
    bounded = rep.bound is not None and bool(rep.bound.bounds)
    return [name for name in FIGURES
            if (rep.guided is not None or not name.startswith(("fig16", "fig17")))
            and (bounded or not name.startswith("fig18"))
            and not (rep.optima_coincide and name in REPEATED)]


def figure_entries(rep: Reproduction) -> list[tuple[str | None, str]]:
    """The report's figures in order, (file, caption); a figure not drawn because it would
    repeat another is (None, a note saying which)."""
    captions = figure_captions(rep)
    written = set(written_figures(rep))
    entries: list[tuple[str | None, str]] = []
    for name in FIGURES:
        if name in written:
            entries.append((name, captions[name]))
        elif rep.optima_coincide and name in REPEATED:
            entries.append((None, captions[name]))
    return entries


def dispersion_title(name: str, same: bool) -> str:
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
    ("fig11_altitude.png", "altitude_m", "altitude h [km]", 1e-3, "Figure 11: altitude"),
    ("fig12_speed.png", "speed_mps", "{word} speed V [m/s]", 1.0, "Figure 12: {word} speed"),
    ("fig13_mass.png", "mass_kg", "mass m [t]", 1e-3, "Figure 13: mass"),
    ("fig14_pitch.png", "pitch_deg", "pitch angle θ [deg]", 1.0, "Figure 14: pitch angle"),
    ("fig15_flight_path_angle.png", "flight_path_angle_deg",
     "{word} flight-path angle γ [deg]", 1.0, "Figure 15: {word} flight-path angle"),
)


def trajectory_figures(rep: Reproduction) -> dict[str, Any]:
    """Figures 11-15 (file name -> matplotlib Figure, not saved): the designs' nominal
    histories, speed and flight-path angle in the target's frame, target lines drawn."""
    plt = pyplot()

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
        fig, ax = plt.subplots(figsize=(7, 5.6), layout="constrained")
        for label, table, style in tables:
            ax.plot(table["time_s"], table[key] * scale, label=label, **style)
        if key in goals:
            value, text = goals[key]
            ax.axhline(value, color="k", ls="--", lw=1, label=text)
        if key == "mass_kg":
            for name, burnout, _ in staged_at_t1(config.vehicle.elements):
                ax.axvline(burnout, color="C2", ls=":", lw=1,
                           label=f"{name} burnout, {burnout:.1f} s (jettisoned at t1)")
        ax.set_xlabel("time since lift-off [s]")
        ax.set_ylabel(ylabel.format(word=word))
        ax.set_title(title.format(word=word) + " of the designs against time"
                     + (f"\n({word} frame, the target's)" if "{" in ylabel else ""),
                     fontsize=10)
        ax.grid(alpha=0.3)
        fig.legend(fontsize=LEGEND_SIZE, loc="outside lower center", ncol=2)
        figures[filename] = fig
    return figures


def mass_figure(rep: Reproduction) -> Any:
    """Figure 10: final masses from zero, values on the bars; this run's designs, the paper's
    designs flown on this model and Table 3's values. A design that misses the target is
    drawn pale and hatched, its worst miss written in its bar: its mass is not mass in orbit.
    The legend sits below the axes, clear of the bars."""
    plt = pyplot()
    from matplotlib.patches import Patch  # deferred: as pyplot is

    same = rep.optima_coincide
    rows, paper_rows = rep.table3, rep.paper_table
    by = {r["design"]: r for r in rows}
    flown = {r["design"]: r for r in paper_rows}
    fig, ax = plt.subplots(figsize=(8, 5.6), layout="constrained")
    positions = np.arange(len(DESIGNS))
    width = 0.27
    series = [
        ("this run's designs", [by[d] for d in DESIGNS], "C0"),
        ("the paper's designs, flown on this model", [flown[d] for d in DESIGNS], "C1"),
        ("the paper's Table 3 values", None, "0.6"),
    ]
    top = 0.0
    for k, (label, flights, color) in enumerate(series):
        values = ([PAPER_TABLE_3[d]["final_mass_t"] for d in DESIGNS] if flights is None
                  else [r["final_mass_t"] for r in flights])
        heights = [np.nan if v is None else v for v in values]
        bars = ax.bar(positions + (k - 1) * width, heights, width, label=label, color=color,
                      edgecolor="white")
        for bar, row in zip(bars, flights if flights is not None else [None] * len(bars),
                            strict=True):
            if row is None:  # Table 3's printed values: nothing flown
                continue
            miss = worst_miss_text(row, rep)
            if miss is None or row["final_mass_t"] is None:
                continue
            bar.set_alpha(0.45)
            bar.set_hatch("//")
            bar.set_edgecolor("k")
            ax.text(bar.get_x() + bar.get_width() / 2, bar.get_height() / 2, miss,
                    rotation=90, ha="center", va="center", fontsize=8,
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.85, "pad": 1})
        ax.bar_label(bars, labels=["" if v is None else f"{v:.1f}" for v in values],
                     fontsize=9, padding=2)
        top = max([top, *(v for v in values if v is not None)])
    names = ["basic", "deterministic", "robust\n(= deterministic)" if same else "robust"]
    ax.set_xticks(positions, names)
    ax.set_ylabel("final mass [t]")
    ax.set_ylim(0, top * 1.12)
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor="white", edgecolor="k", hatch="//",
                         label="pale, hatched: misses the target (its mass is not mass in orbit)"))
    fig.legend(handles=handles, fontsize=9, loc="outside lower center", ncol=2)
    feasible_any = any(r["feasible"] for r in rows) or any(r["feasible"] for r in paper_rows)
    ax.set_title("Figure 10: final masses at the end of flight"
                 + ("" if feasible_any else "\n(no design reaches the target)"), fontsize=11)
    ax.grid(axis="y", alpha=0.3)
    return fig


def write_figures(rep: Reproduction, folder: Path) -> None:
    """The figures of the report (``written_figures``) as PNG files into ``folder``."""
    plt = pyplot()

    if rep.guided is not None:
        for filename, fig in (("fig16_guided_reliability.png", guided_figure(rep.guided)),
                              ("fig17_sensitivity.png", sensitivity_figure(rep.guided))):
            fig.savefig(folder / filename, dpi=120)
            plt.close(fig)
    if rep.bound is not None and rep.bound.bounds:
        fig = bound_figure(rep.bound)
        fig.savefig(folder / "fig18_optimal_control.png", dpi=120)
        plt.close(fig)
    same = rep.optima_coincide
    wanted = set(written_figures(rep))
    for name, first in (("basic", None), ("deterministic", 6), ("robust", 8)):
        files: dict[str, str | None] = {
            "altitude": None if first is None
            else f"fig{first:02d}_altitude_dispersion_{name}.png",
            "speed": None if first is None else f"fig{first + 1:02d}_speed_dispersion_{name}.png",
            "altitude_histogram": f"histogram_altitude_{name}.png",
            "speed_histogram": f"histogram_speed_{name}.png",
        }
        names = {kind: file if file in wanted else None for kind, file in files.items()}
        names.update({"propellant_histogram": None, "shortfall_histogram": None})
        if not any(names.values()):
            continue
        numbers = {} if first is None else {"altitude": f"Figure {first}",
                                            "speed": f"Figure {first + 1}"}
        write_dispersion_figures(rep.montecarlo[name], rep.config, folder,
                                 rep.drawn.get(name), names=names,
                                 title=dispersion_title(name, same), numbers=numbers)

    fig = mass_figure(rep)
    fig.savefig(folder / "fig10_final_masses.png", dpi=120)
    plt.close(fig)
    for filename, fig in trajectory_figures(rep).items():
        fig.savefig(folder / filename, dpi=120)
        plt.close(fig)


def figure_captions(rep: Reproduction) -> dict[str, str]:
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
    rows = rep.table3
    by = {r["design"]: r for r in rows}
    captions = dict(FIGURES)

    def dispersion(number: int, name: str, quantity: str, goal: str) -> str:
        if name == "robust" and same:
            return (f"Figure {number}: same as Figure {number - 2}: the robust optimum is the "
                    "deterministic one (both optimisations ended on the same design, flown "
                    "under the same samples), so this figure, which would repeat Figure "
                    f"{number - 2}, is not drawn.")
        drawn = len(rep.drawn[name].samples)
        kind = outcomes_for(rep.montecarlo[name], config)
        return (f"Figure {number}: {quantity} of {drawn} of the {mc.samples} dispersed "
                f"trajectories of the {dispersion_title(name, same)}, coloured by how they "
                f"ended (drawn: {counts_text(kind[:drawn])}; all samples: "
                f"{counts_text(kind)}; reached = within {tolerance_text(rep)}), its nominal "
                f"trajectory (red) and the target, {goal} (dashed black line).")

    captions["fig06_altitude_dispersion_deterministic.png"] = dispersion(
        6, "deterministic", "altitude", km)
    captions["fig07_speed_dispersion_deterministic.png"] = dispersion(
        7, "deterministic", f"{word} speed (the target's frame)", speed)
    captions["fig08_altitude_dispersion_robust.png"] = dispersion(8, "robust", "altitude", km)
    captions["fig09_speed_dispersion_robust.png"] = dispersion(
        9, "robust", f"{word} speed (the target's frame)", speed)
    for name in DESIGNS:
        design = dispersion_title(name, same)
        kind = outcomes_for(rep.montecarlo[name], config)
        ok = int(np.count_nonzero((kind == "reached") | (kind == "missed")))
        stacked = (f"stacked by outcome ({counts_text(kind)})" if ok == mc.samples else
                   f"stacked by outcome; the {mc.samples - ok} that did not fly to their end "
                   f"are not shown ({counts_text(kind)})")
        for stem, quantity, goal in (("altitude", "altitude", km),
                                     ("speed", f"{word} speed (the target's frame)", speed)):
            file = f"histogram_{stem}_{name}.png"
            if name == "robust" and same:
                captions[file] = (f"Final {quantity} of the robust optimum: same as the "
                                  "deterministic optimum's histogram (the same design under "
                                  "the same samples), not drawn again.")
            else:
                captions[file] = (f"Final {quantity} of the {ok} samples of the {design} that "
                                  f"flew to their end, {stacked}; dashed: the target, {goal}; "
                                  "red: the mean.")
    feasible = [r["design"] for r in rows if r["feasible"]]
    captions["fig10_final_masses.png"] = (
        "Figure 10: final masses (from 0 t, values on the bars) of this run's designs, of the "
        "paper's Table 3 designs flown on this model, and as Table 3 prints them. Pale, hatched "
        "bars miss the target beyond the tolerances, their worst miss written in the bar "
        "(their mass is not mass in orbit): "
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
    for name, burnout, dry in staged_at_t1(config.vehicle.elements):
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
    if rep.bound is not None and rep.bound.bounds:
        captions["fig18_optimal_control.png"] = (
            "Figure 18 (beyond the paper): pitch, |angle of attack| and dynamic pressure "
            "against time of the optimal control under each bound's limits (solid: "
            + "; ".join(b.label for b in rep.bound.bounds)
            + "; the second the closed-loop deterministic optimum's own peaks) and of the "
            "closed-loop designs' nominal flights (dashed); final masses in the "
            "legend. The angle of attack of the optima is left out while their velocity is "
            "within 5 deg of the vertical or below 10 m/s (it means little there).")
    return captions
