"""The closed-loop extension's figures for ``ascent reproduce``: Figure 16 (the closed-loop
designs' nominal final mass and P(success)) and Figure 17 (Sobol total indices). Mass axes
start at 0 and every bar carries its value; the P(success) panel draws the probability the
reserve and the payload capability are read at."""

from __future__ import annotations

from typing import Any

import numpy as np

from robust_ascent.report.pyplot import pyplot
from robust_ascent.studies.reliability import DEFAULT_PROBABILITY
from robust_ascent.studies.results import GUIDED_DESIGNS, BoundStudy, GuidedStudy

ATMOSPHERIC_S = 250.0
"""Figure 18's angle-of-attack and dynamic-pressure panels end here, s."""
VALUE_SIZE = 9
"""Font size (pt) of the values printed on the bars."""


def required_label(probability: float = DEFAULT_PROBABILITY) -> str:
    """The legend text of the required-probability line."""
    return (f"required P = {100 * probability:g} % (the reserve and payload capability are "
            "read at it)")


def guided_figure(guided: GuidedStudy) -> Any:
    """Figure 16: nominal final mass (from 0 t) and P(success) with its 95 % interval of each
    closed-loop design, values on the bars, the required probability drawn."""
    plt = pyplot()

    rows = guided.table
    fig, (left, right) = plt.subplots(1, 2, figsize=(8.5, 5.2), layout="constrained")
    x = np.arange(len(GUIDED_DESIGNS))
    masses = [r["final_mass_t"] for r in rows]
    bars = left.bar(x, masses, color="C0")
    left.bar_label(bars, labels=[f"{m:.2f} t" for m in masses], fontsize=VALUE_SIZE, padding=2)
    left.set_ylim(0, max(masses) * 1.15)
    left.set_ylabel("nominal final mass [t] (axis from 0)")
    left.set_title("Nominal final mass", fontsize=10)
    reach = np.array([100.0 * r["success_fraction"] for r in rows])
    errors = np.array([[100.0 * (r["success_fraction"] - r["success_ci95"][0]),
                        100.0 * (r["success_ci95"][1] - r["success_fraction"])] for r in rows]).T
    bars = right.bar(x, reach, yerr=errors, color="C2", capsize=4)
    right.bar_label(bars, labels=[f"{100 * r['success_fraction']:.1f} %\n"
                                  f"[{100 * r['success_ci95'][0]:.1f}, "
                                  f"{100 * r['success_ci95'][1]:.1f}]" for r in rows],
                    fontsize=VALUE_SIZE, label_type="center")
    right.axhline(100 * DEFAULT_PROBABILITY, color="C3", ls="--", lw=1.2,
                  label=required_label())
    right.set_ylabel("P(success) [%], bar: 95 % interval")
    right.set_ylim(0, 112)
    right.set_title(f"P(success) over {rows[0]['samples']} samples", fontsize=10)
    names = [f"{r['design']}\nt1 = {r['t1_s']:.2f} s\nθ1 = {r['theta1_deg']:.2f} deg"
             for r in rows]
    for ax in (left, right):
        ax.set_xticks(x, names, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle("Figure 16: closed-loop law, the deterministic, eq. (15) robust and "
                 "reliability optima", fontsize=11)
    fig.legend(fontsize=9, loc="outside lower center")
    return fig


SOBOL_OUTPUTS = (("basic", "altitude_m", "paper's law, basic design: h_f"),
                 ("reliability", "altitude_m", "closed loop, reliability optimum: h_f"),
                 ("reliability", "success", "closed loop, reliability optimum: success"),
                 ("reliability", "propellant_left_kg",
                  "closed loop, reliability optimum: propellant left"))
"""The bars of Figure 17: (which sensitivity run, output, legend text)."""


def sensitivity_figure(guided: GuidedStudy) -> Any:
    """Figure 17: Sobol total indices (with their confidence) of h_f of the basic design and of
    h_f, success and propellant left of the closed-loop reliability optimum, values on the
    bars."""
    plt = pyplot()

    names = list(guided.sensitivity["basic"].parameters)
    fig, ax = plt.subplots(figsize=(8.5, 5.6), layout="constrained")
    width = 0.8 / len(SOBOL_OUTPUTS)
    for k, (which, output, label) in enumerate(SOBOL_OUTPUTS):
        data = guided.sensitivity[which].outputs[output]
        values = [data["ST"][n] for n in names]
        bars = ax.bar(np.arange(len(names)) + (k - (len(SOBOL_OUTPUTS) - 1) / 2) * width,
                      values, width, yerr=[data["ST_conf"][n] for n in names], capsize=2,
                      label=label)
        for bar, value in zip(bars, values, strict=True):
            # at the foot of the bar: above its top the interval would cover it or the axis
            # clip it
            ax.text(bar.get_x() + bar.get_width() / 2, 0.02, f"{value:.2f}", rotation=90,
                    ha="center", va="bottom", fontsize=VALUE_SIZE - 1,
                    bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1})
    ax.set_xticks(np.arange(len(names)), names, fontsize=10)
    ax.set_ylabel("Sobol total index (bar: confidence)")
    ax.set_ylim(0, 1.25)
    ax.grid(axis="y", alpha=0.3)
    fig.legend(fontsize=9, loc="outside lower center", ncol=2)
    n = guided.sensitivity["basic"].base_samples
    ax.set_title(f"Figure 17: which uncertainty matters, the paper's law against\nclosed-loop "
                 f"guidance (Sobol total indices, N = {n})", fontsize=11)
    return fig


def bound_figure(bound: BoundStudy) -> Any:
    """Figure 18: the optimal-control bounds' pitch, angle of attack and dynamic pressure
    against time (solid) beside the closed-loop designs' nominal flights (dashed)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.4), layout="constrained")
    for k, b in enumerate(bound.bounds):
        t = b.history["time_s"]
        # alpha is measured from a velocity near the vertical (or at rest): left out there
        steep = ((b.history["relative_flight_path_angle_deg"] > 85.0)
                 | (b.history["relative_speed_mps"] < 10.0))
        label = f"optimum, {b.label}: {b.final_mass_kg / 1e3:,.2f} t"
        style = {"color": f"C{k}", "lw": 1.6}
        axes[0].plot(t, b.history["pitch_deg"], label=label, **style)
        axes[1].plot(t, np.where(steep, np.nan, b.history["angle_of_attack_deg"]), **style)
        axes[2].plot(t, b.history["dynamic_pressure_pa"] / 1e3, **style)
    rows = {r["design"]: r for r in bound.table}
    for k, (name, history) in enumerate(bound.histories.items()):
        h = history.as_table()
        style = {"color": f"C{k + len(bound.bounds)}", "lw": 1.0, "ls": "--"}
        mass = rows[name]["final_mass_kg"] / 1e3 if name in rows else float("nan")
        axes[0].plot(h["time_s"], h["pitch_deg"], label=f"closed loop, {name}: {mass:,.2f} t",
                     **style)
        axes[1].plot(h["time_s"], np.abs(h["angle_of_attack_deg"]), **style)
        axes[2].plot(h["time_s"], h["dynamic_pressure_pa"] / 1e3, **style)
    for ax, label in zip(axes, ("pitch above the horizontal [deg]", "|angle of attack| [deg]",
                                "dynamic pressure [kPa]"), strict=True):
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1:]:  # the atmospheric part of the flight, where the loads are
        ax.set_xlim(0, ATMOSPHERIC_S)
        top = max((np.nanmax(np.where(np.asarray(line.get_xdata()) <= ATMOSPHERIC_S,
                                      np.asarray(line.get_ydata(), dtype=float),
                                      np.nan), initial=0.0)
                   for line in ax.get_lines()), default=1.0)
        ax.set_ylim(0, 1.1 * top)
    fig.suptitle("Figure 18: the optimal control beside the guided designs (final masses in "
                 "the legend)", fontsize=11)
    fig.legend(fontsize=8, loc="outside lower center", ncol=3)
    return fig
