"""Files and figures of an optimisation: result JSON, convergence history (CSV and figure)
and, for a Pareto run, the front (CSV and figure, with the eq. 15 weighted-sum optimum)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from robust_ascent.guidance import law_named
from robust_ascent.optimize.run import OptimizationResult
from robust_ascent.report.output import naming
from robust_ascent.report.pyplot import pyplot

HISTORY_COLUMNS = ("generation", "evaluations", "best_objective", "best_violation",
                   "feasible", "trajectories_per_second")


def _atomic_write(path: Path, text: str) -> None:
    partial = path.with_name(path.name + ".partial")
    with naming(path):  # a full disk names the result, not the temporary file
        try:
            partial.write_text(text)
            os.replace(partial, path)
        finally:
            partial.unlink(missing_ok=True)


def write_optimization_outputs(result: OptimizationResult, folder: Path) -> list[str]:
    """Write the result files into ``folder``; returns their names."""
    folder.mkdir(parents=True, exist_ok=True)
    written = ["result.json", "convergence.csv", "convergence.png"]
    _atomic_write(folder / "result.json", json.dumps(result.as_json(), indent=2) + "\n")
    rows = [",".join(HISTORY_COLUMNS)]
    rows += [",".join(str(row[c]) for c in HISTORY_COLUMNS) for row in result.history]
    _atomic_write(folder / "convergence.csv", "\n".join(rows) + "\n")
    _plot_convergence(result, folder / "convergence.png")
    if result.front is not None:
        names = law_named(result.extra.get("law", "paper")).design_names
        # ranked on the objectives as the run saw them (penalised when that is the
        # handling): the violation column says how far each design is from feasible
        lines = [",".join([*names, "final_mass_kg", "altitude_std_m", "mass_mean_kg",
                           "success_fraction", "violation", "feasible", "weighted_sum_best"])]
        best = result.weighted_sum_best
        for p in result.front:
            std = "" if p["altitude_std_m"] is None else f"{p['altitude_std_m']:.3f}"
            starred = best is not None and all(p[n] == best[n] for n in names)
            lines.append(",".join(f"{p[n]:.6f}" for n in names)
                         + f",{p['final_mass_kg']:.3f},{std},{p['mass_mean_kg']:.3f},"
                         f"{p['success_fraction']:.6f},{p['violation']:.6g},{p['feasible']},"
                         f"{starred}")
        _atomic_write(folder / "front.csv", "\n".join(lines) + "\n")
        _plot_front(result, folder / "front.png")
        written += ["front.csv", "front.png"]
    return written


def _plot_convergence(result: OptimizationResult, path: Path) -> None:
    _atomic_figure(convergence_figure(result), path)


def _atomic_figure(fig: Any, path: Path) -> None:
    """Write a figure to ``path`` whole or not at all, and close it."""
    plt = pyplot()
    with naming(path):
        fig.savefig(path.with_name(path.name + ".partial.png"), dpi=120)
    plt.close(fig)
    os.replace(path.with_name(path.name + ".partial.png"), path)


def convergence_figure(result: OptimizationResult) -> Any:
    """Best objective and smallest constraint violation per generation (a matplotlib Figure,
    not saved); each panel says what it shows in its own title, and the log axis reads in
    plain numbers."""
    plt = pyplot()
    from matplotlib.ticker import FuncFormatter, NullFormatter  # deferred: as pyplot is

    generations = [r["generation"] for r in result.history]
    fig, (ax, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, layout="constrained")
    label = result.extra.get("objective_label", "objective")
    if result.mode == "pareto":
        label = f"first objective of {label}"
    ax.plot(generations, [r["best_objective"] for r in result.history], "o-", ms=3)
    ax.set_ylabel("best objective")
    ax.set_title(f"{result.mode} optimisation, {result.algorithm}, seed {result.seed}: "
                 f"best {label}"
                 + ("" if result.extra.get("penalty") else
                    "\n(feasibility first: the objective may rise while the violation falls)"),
                 fontsize=10)
    violation = [max(r["best_violation"], 1e-6) for r in result.history]
    bottom.semilogy(generations, violation, "o-", ms=3, color="C3")
    plain = FuncFormatter(lambda value, _: f"{value:g}")  # '46', not '4.6x10^1'
    bottom.yaxis.set_major_formatter(plain)
    # minor ticks get labels only within two decades: over more they overlap into a smear
    bottom.yaxis.set_minor_formatter(plain if max(violation) <= 100 * min(violation)
                                     else NullFormatter())
    bottom.set_ylabel("smallest violation")
    bottom.set_title("smallest constraint violation (0 = feasible, drawn at 1e-6)", fontsize=10)
    bottom.set_xlabel("generation")
    for axis in (ax, bottom):
        axis.grid(alpha=0.3)
    fig.align_ylabels()
    return fig


def _plot_front(result: OptimizationResult, path: Path) -> None:
    _atomic_figure(front_figure(result), path)


def front_figure(result: OptimizationResult) -> Any:
    """A Pareto run's front (a matplotlib Figure, not saved): final mass against sigma(h_f),
    or for a law with a cut-off mean final mass against P(success); the eq. (15) pick
    starred."""
    plt = pyplot()

    if result.front is None or result.weighted_sum_best is None:
        raise ValueError("the front figure is of a pareto run: this run has no front")
    if result.extra.get("reliability"):
        return _reliability_front(result)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    shown = [p for p in result.front if p["altitude_std_m"] is not None]
    mass = [p["final_mass_kg"] / 1e3 for p in shown]
    sigma = [p["altitude_std_m"] / 1e3 for p in shown]
    _scatter_by_feasibility(ax, sigma, mass, [p["feasible"] for p in shown])
    w = result.weighted_sum_best
    if w["altitude_std_m"] is None:
        w = {**w, "altitude_std_m": float("nan")}
    ax.scatter([w["altitude_std_m"] / 1e3], [w["final_mass_kg"] / 1e3], marker="*", s=220,
               color="C3", label="eq. (15) weighted-sum optimum"
               + (" (penalised objectives)" if result.extra.get("penalty") else "")
               + ("" if w["feasible"] else ", infeasible"))
    ax.set_xlabel("σ(h_f) [km]")
    ax.set_ylabel("final mass m_f [t]")
    ax.set_title("Pareto front: final mass against the spread of the final altitude"
                 + ("\n(ranked on penalised objectives)" if result.extra.get("penalty") else ""),
                 fontsize=10)
    return _finish_front(fig, ax)


def _reliability_front(result: OptimizationResult) -> Any:
    """The front of a law with a cut-off: mean final mass against P(success)."""
    plt = pyplot()

    assert result.front is not None
    fig, ax = plt.subplots(figsize=(7, 4.5))
    reach = [100.0 * p["success_fraction"] for p in result.front]
    mass = [p["mass_mean_kg"] / 1e3 for p in result.front]
    _scatter_by_feasibility(ax, reach, mass, [p["feasible"] for p in result.front])
    ax.set_xlabel("P(success) over the samples [%]")
    ax.set_ylabel("mean final mass [t]")
    ax.set_title("Pareto front: mean final mass against the probability of reaching orbit",
                 fontsize=10)
    return _finish_front(fig, ax)


def _scatter_by_feasibility(ax: Any, x: list[float], y: list[float], feasible: list[bool],
                            ) -> None:
    """The non-dominated set, one legend entry per kind of point actually present."""
    for kind, colour, wanted in (("feasible", "C2", True), ("infeasible", "C0", False)):
        xs = [a for a, f in zip(x, feasible, strict=True) if f is wanted]
        ys = [b for b, f in zip(y, feasible, strict=True) if f is wanted]
        if xs:
            ax.scatter(xs, ys, c=colour, s=18, label=f"non-dominated set: {kind} ({len(xs)})")


def _finish_front(fig: Any, ax: Any) -> Any:
    """Grid and legend of a front figure."""
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig
