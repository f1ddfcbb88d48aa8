"""The paper's figures for ``ascent reproduce``: Figures 6-9 and the final altitude and
speed histograms (report.montecarlo), Figure 10 (final masses), Figures 11-15 (the designs'
histories), the closed-loop designs (fig16) and the Sobol indices (fig17), with each
figure's caption for this run.

Speeds and flight-path angles are in the target's frame (``mission.target.velocity_frame``);
target lines are drawn and labelled from the configuration.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.report.montecarlo import write_dispersion_figures
from robust_ascent.report.pyplot import pyplot
from robust_ascent.report.trajectory import FRAME_WORDS, in_target_frame
from robust_ascent.staging import staged_at_t1
from robust_ascent.studies.phrasing import km_text
from robust_ascent.studies.results import (
    DESIGNS,
    GUIDED_DESIGNS,
    PAPER_TABLE_3,
    GuidedStudy,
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
        "Beyond the paper: closed-loop designs, nominal final mass and P(success)",
    "fig17_sensitivity.png":
        "Beyond the paper: Sobol total indices, basic design and closed-loop reliability optimum",
}
"""Every figure of the report, in its order, with its short caption (``figure_captions`` adds
what this run shows)."""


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
        fig, ax = plt.subplots(figsize=(7, 4.8))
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
        ax.set_title(title.format(Word=word.capitalize()) + " of the designs against time"
                     + (f" ({word} frame, the target's)" if "{" in ylabel else ""), fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        figures[filename] = fig
    return figures


def mass_figure(rep: Reproduction) -> Any:
    """Figure 10: final masses from zero, values on the bars; this run's designs, the paper's
    designs flown on this model and Table 3's values; designs that miss the target hatched."""
    plt = pyplot()
    from matplotlib.patches import Patch  # deferred: as pyplot is

    same = rep.optima_coincide
    rows, paper_rows = rep.table3, rep.paper_table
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


def write_figures(rep: Reproduction, folder: Path) -> None:
    """Every figure of the report (FIGURES) as PNG files into ``folder``."""
    plt = pyplot()

    if rep.guided is not None:
        for filename, fig in (("fig16_guided_reliability.png", guided_figure(rep.guided)),
                              ("fig17_sensitivity.png", sensitivity_figure(rep.guided))):
            fig.savefig(folder / filename, dpi=120)
            plt.close(fig)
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
                                 title=dispersion_title(name, same))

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
        drawn = len(rep.drawn[name].samples)
        text = (f"Figure {number}: {quantity} of {drawn} of the {mc.samples} dispersed "
                f"trajectories (grey) of the {dispersion_title(name, same)}, its nominal "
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
        design = dispersion_title(name, same)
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
    return captions



def guided_figure(guided: GuidedStudy) -> Any:
    """fig16: nominal final mass and P(success) with its 95 % interval of each closed-loop
    design."""
    plt = pyplot()

    rows = guided.table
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
    return fig


def sensitivity_figure(guided: GuidedStudy) -> Any:
    """fig17: Sobol total indices (with their confidence) of h_f of the basic design and of
    h_f, success and propellant left of the closed-loop reliability optimum."""
    plt = pyplot()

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
    return fig
