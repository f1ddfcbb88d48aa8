"""Figures of a Monte Carlo run, like the paper's Figures 6-9: h(t) and V(t) of the drawn
samples over the nominal, histograms of the final altitude and speed, and, for a law with a
cut-off, of the propellant left and of the speed shortfall of the depleted flights.

Every figure tells the samples apart by how they ended (``OUTCOMES``: reached the target,
missed it, ran out of propellant, failed otherwise), with the counts in its legend, and
names the law and the design in its title. A final quantity that guidance pins (its spread
below ``PINNED_FRACTION`` of the study's tolerance) is shown as its miss in a unit where the
numbers read plainly, and the title says it is pinned; no axis carries an offset.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.config.models import Config, Tolerances
from robust_ascent.report.output import naming
from robust_ascent.report.pyplot import pyplot
from robust_ascent.report.trajectory import FRAME_WORDS, in_target_frame
from robust_ascent.studies.montecarlo import DrawnHistories, MonteCarloResult, quantities

OUTCOMES = (
    ("reached", "reached the target", "C2"),
    ("missed", "flew to its end, missed the target", "0.55"),
    ("depleted", "ran out of propellant (depleted)", "C1"),
    ("failed", "crashed, stalled or diverged", "C4"),
)
"""How a sample ended (key, legend words, colour), in drawing order."""
PINNED_FRACTION = 1e-3
"""A final quantity whose spread over the completed flights is below this fraction of the study's
tolerance on it is pinned (by guidance): its histogram would show rounding noise."""
UNBURNT_RELEVANT_KG = 100.0
"""Propellant left (kg) above which a propellant histogram says something (a law without a
cut-off burns its loads to a residual)."""
TITLE_WIDTH = 70
"""Characters per title line: a title wider than the figure is clipped."""
LEGEND_SIZE = 9
"""Legend font size (pt): legible when the figure is scaled to a 600 px page."""

DEFAULT_FIGURE_NAMES: dict[str, str | None] = {
    "altitude": "dispersion_altitude.png",
    "speed": "dispersion_speed.png",
    "altitude_histogram": "histogram_altitude.png",
    "speed_histogram": "histogram_speed.png",
    "propellant_histogram": "histogram_propellant_left.png",
    "shortfall_histogram": "histogram_shortfall.png",
}
"""The figure files of ``ascent montecarlo`` by kind; the last two only where relevant."""

_UNITS = {"altitude_m": (("m", 1.0), ("mm", 1e-3), ("µm", 1e-6), ("nm", 1e-9)),
          "speed_mps": (("m/s", 1.0), ("mm/s", 1e-3), ("µm/s", 1e-6), ("nm/s", 1e-9))}


def outcomes_for(mc: MonteCarloResult, config: Config) -> np.ndarray:
    """(N,) how each sample of ``mc`` ended, a key of OUTCOMES; 'reached' means flying to
    its end of flight within the run's tolerances (those of its summary) of ``config``'s target."""
    result = mc.result
    tolerances = Tolerances(**mc.summary["success"]["tolerances"])
    kind = np.full(result.size, "failed", dtype=object)
    kind[result.completed] = "missed"
    kind[result.reached(config.target, tolerances)] = "reached"
    kind[result.depleted] = "depleted"
    return kind


def counts_text(kind: np.ndarray, always: bool = True) -> str:
    """'12 reached, 8 missed, 3 depleted': the outcomes that occur, and reached and missed
    ``always``."""
    parts = [f"{int(np.count_nonzero(kind == key))} {key}" for key, *_ in OUTCOMES
             if (always and key in ("reached", "missed")) or np.any(kind == key)]
    return ", ".join(parts)


def _title(text: str, label: str) -> str:
    """A figure title wrapped to the figure's width."""
    lines = [*textwrap.wrap(text, TITLE_WIDTH), *textwrap.wrap(label, TITLE_WIDTH)]
    return "\n".join(lines)


def write_dispersion_figures(mc: MonteCarloResult, config: Config, folder: Path,
                             drawn: DrawnHistories | None,
                             names: dict[str, str | None] | None = None,
                             title: str = "", numbers: dict[str, str] | None = None) -> None:
    """The figures of ``dispersion_figures`` as PNG files in ``folder``. ``names`` picks the
    files (kind -> name; None leaves that figure out); without ``drawn`` only the histograms
    can be asked for. ``numbers`` gives a kind's figure number for its title ("Figure 6")."""
    plt = pyplot()

    chosen = {**DEFAULT_FIGURE_NAMES, **(names or {})}
    figures = dispersion_figures(mc, config, drawn, title,
                                 kinds=[k for k, name in chosen.items() if name is not None],
                                 numbers=numbers)
    for kind, fig in figures.items():
        name = chosen[kind]
        assert name is not None
        with naming(folder / name):  # a full disk's error names no file by itself
            fig.savefig(folder / name, dpi=120)
        plt.close(fig)


def dispersion_figures(mc: MonteCarloResult, config: Config, drawn: DrawnHistories | None,
                       title: str = "", kinds: list[str] | None = None,
                       numbers: dict[str, str] | None = None) -> dict[str, Any]:
    """The matplotlib figures (kind -> Figure, not saved) of DEFAULT_FIGURE_NAMES' kinds
    among ``kinds`` (all by default): "altitude", "speed" (against time, of the ``drawn``
    histories), "altitude_histogram", "speed_histogram" and, where relevant,
    "propellant_histogram" (propellant left aboard: a law with a cut-off) and
    "shortfall_histogram" (the depleted flights' speed short of the target)."""
    kinds = list(DEFAULT_FIGURE_NAMES) if kinds is None else kinds
    numbers = numbers or {}
    label = (f"{mc.law.name} law, {title + ': ' if title else ''}"
             f"{mc.law.describe_design(mc.design)}; {mc.samples} samples ({mc.sampler}, "
             f"seed {mc.seed})")
    kind = outcomes_for(mc, config)
    figures: dict[str, Any] = {}
    timed = [k for k in ("altitude", "speed") if k in kinds]
    if timed:
        if drawn is None:
            raise ValueError(f"{', '.join(timed)} against time need the drawn histories "
                             "(studies.montecarlo.drawn_histories)")
        for which in timed:
            figures[which] = _against_time(mc, config, drawn, which, kind, label,
                                           numbers.get(which, ""))
    for histogram in ("altitude_histogram", "speed_histogram"):
        if histogram in kinds:
            figures[histogram] = _final_histogram(mc, config, histogram, kind, label,
                                                  numbers.get(histogram, ""))
    left = mc.propellant_left_kg
    if "propellant_histogram" in kinds and left is not None and (
            np.any(kind == "depleted") or np.nanmax(left, initial=0.0) > UNBURNT_RELEVANT_KG):
        figures["propellant_histogram"] = _propellant_histogram(mc, kind, label)
    if "shortfall_histogram" in kinds and np.any(kind == "depleted"):
        figures["shortfall_histogram"] = _shortfall_histogram(mc, config, kind, label)
    return figures


def _numbered(number: str, text: str) -> str:
    return f"{number}: {text}" if number else text


def _against_time(mc: MonteCarloResult, config: Config, drawn: DrawnHistories, which: str,
                  kind: np.ndarray, label: str, number: str) -> Any:
    """h(t) or V(t) of the drawn samples, coloured by outcome, over the nominal."""
    plt = pyplot()

    target = config.target
    word = FRAME_WORDS[target.velocity_frame]
    key, ylabel, scale, goal, goal_text = (
        ("altitude_m", "altitude h [km]", 1e-3, target.altitude_m * 1e-3,
         f"target, {target.altitude_m / 1e3:g} km") if which == "altitude" else
        ("speed_mps", f"{word} speed V [m/s]", 1.0, target.speed_mps,
         f"target, {target.speed_mps:g} m/s"))
    count = len(drawn.samples)
    drawn_kind = kind[:count]  # the drawn histories are samples 0, 1, ... of the run
    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    for outcome, words, colour in OUTCOMES:
        chosen = [h for h, k in zip(drawn.samples, drawn_kind, strict=True) if k == outcome]
        for history in chosen:
            table = in_target_frame(history, config)
            ax.plot(table["time_s"], table[key] * scale, color=colour, lw=0.6, alpha=0.55)
        if chosen:
            ax.plot([], [], color=colour, lw=1.5,
                    label=f"{words}: {len(chosen)} drawn "
                          f"({int(np.count_nonzero(kind == outcome))} of {mc.samples} in all)")
    table = in_target_frame(drawn.nominal, config)
    ax.plot(table["time_s"], table[key] * scale, color="C3", lw=2, label="nominal")
    ax.axhline(goal, color="k", ls="--", lw=1, label=goal_text)
    ax.set_xlabel("time since lift-off [s]")
    ax.set_ylabel(ylabel)
    what = "Altitude" if which == "altitude" else f"{word.capitalize()} speed"
    ax.set_title(_title(_numbered(number, f"{what} of {count} of {mc.samples} dispersed "
                                  "trajectories"), label), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=LEGEND_SIZE, loc="lower right")
    return fig


def _plain_axes(ax: Any) -> None:
    """Tick labels as plain numbers: no offset ('1e-6+7.8e3'), no scientific notation."""
    for axis in (ax.xaxis, ax.yaxis):
        formatter = axis.get_major_formatter()
        if hasattr(formatter, "set_useOffset"):
            formatter.set_useOffset(False)
            formatter.set_scientific(False)


def _miss_unit(key: str, misses: np.ndarray) -> tuple[str, float]:
    """The largest unit of ``key``'s miss in which the largest |miss| is at least 1 (the
    smallest unit where none is)."""
    largest = float(np.max(np.abs(misses), initial=0.0))
    for unit, size in _UNITS[key]:
        if largest >= size:
            return unit, size
    return _UNITS[key][-1]


def _bins(data: np.ndarray) -> int:
    return min(60, max(10, int(np.sqrt(max(data.size, 1)))))


def _final_histogram(mc: MonteCarloResult, config: Config, which: str, kind: np.ndarray,
                     label: str, number: str) -> Any:
    """The final altitude or speed of the samples that flew to their end (reached and missed
    stacked); a pinned quantity as its miss in a plain unit."""
    plt = pyplot()

    target = config.target
    word = FRAME_WORDS[target.velocity_frame]
    key = "altitude_m" if which == "altitude_histogram" else "speed_mps"
    values = quantities(config, mc.result)[key][0]
    goal = target.altitude_m if key == "altitude_m" else target.speed_mps
    tolerances = mc.summary["success"]["tolerances"]
    ok = (kind == "reached") | (kind == "missed")
    data = values[ok]
    spread = float(np.ptp(data)) if data.size else 0.0
    pinned = data.size > 1 and spread < PINNED_FRACTION * tolerances[key]
    quantity = "altitude" if key == "altitude_m" else f"{word} speed"
    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    if pinned:
        unit, size = _miss_unit(key, data - goal)
        shift, scale = goal, 1.0 / size
        xlabel = f"miss of the final {quantity}, achieved − target [{unit}]"
        goal_text = "target (miss 0)"
    else:
        unit = "km" if key == "altitude_m" else "m/s"
        shift, scale = 0.0, (1e-3 if key == "altitude_m" else 1.0)
        xlabel = f"final {quantity} [{unit}]"
        goal_text = (f"target, {target.altitude_m / 1e3:g} km" if key == "altitude_m"
                     else f"target, {target.speed_mps:g} m/s")
    stacks = [((values[kind == k] - shift) * scale, f"{words}: "
               f"{int(np.count_nonzero(kind == k))}", colour)
              for k, words, colour in OUTCOMES[:2] if np.any(kind == k)]
    if stacks:
        ax.hist([s[0] for s in stacks], bins=_bins(data), stacked=True,
                color=[s[2] for s in stacks], label=[s[1] for s in stacks], alpha=0.85)
    ax.axvline((goal - shift) * scale, color="k", ls="--", label=goal_text)
    if data.size:
        mean = float(np.mean(data))
        ax.axvline((mean - shift) * scale, color="C3",
                   label=f"mean, {(mean - shift) * scale:.{1 if not pinned else 3}f} {unit}"
                   + (" from the target" if pinned else ""))
    left_out = int(np.count_nonzero(~ok))
    head = f"Final {quantity} of the {int(np.count_nonzero(ok))} of {mc.samples} flights " \
           "that flew to their end"
    if pinned:
        head += (f": pinned by guidance, all within {np.max(np.abs(data - goal)) / size:.3g} "
                 f"{unit} of the target (tolerance {tolerances[key]:g} "
                 f"{'m' if key == 'altitude_m' else 'm/s'})")
    if left_out:
        head += f"; not shown: {counts_text(kind[~ok], always=False)}"
    ax.set_title(_title(_numbered(number, head), label), fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("samples")
    _plain_axes(ax)
    ax.legend(fontsize=LEGEND_SIZE)
    return fig


def _propellant_histogram(mc: MonteCarloResult, kind: np.ndarray, label: str) -> Any:
    """Propellant left aboard at the end of flight (t): the completed flights by outcome, the
    depleted ones (none left) as their own bar at 0."""
    plt = pyplot()

    assert mc.propellant_left_kg is not None
    left = mc.propellant_left_kg / 1e3
    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    stacks = [(left[kind == k], f"{words}: {int(np.count_nonzero(kind == k))}", colour)
              for k, words, colour in OUTCOMES[:3] if np.any(kind == k)]
    flown = (kind != "failed")
    ax.hist([s[0] for s in stacks], bins=_bins(left[flown]), stacked=True,
            color=[s[2] for s in stacks], label=[s[1] for s in stacks], alpha=0.85)
    ax.set_xlabel("propellant left aboard at the end of flight [t]")
    ax.set_ylabel("samples")
    ax.set_title(_title(f"Propellant left of the {int(np.count_nonzero(flown))} of "
                        f"{mc.samples} flights that flew to their end or ran dry (a depleted "
                        "flight "
                        "has none left)", label), fontsize=10)
    _plain_axes(ax)
    ax.legend(fontsize=LEGEND_SIZE)
    return fig


def _shortfall_histogram(mc: MonteCarloResult, config: Config, kind: np.ndarray,
                         label: str) -> Any:
    """How far short of the target speed the depleted flights ended (m/s)."""
    plt = pyplot()

    target = config.target
    word = FRAME_WORDS[target.velocity_frame]
    speed = quantities(config, mc.result)["speed_mps"][0]
    short = target.speed_mps - speed[kind == "depleted"]
    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    ax.hist(short, bins=_bins(short), color="C1", alpha=0.85,
            label=f"depleted flights: {short.size}")
    ax.axvline(float(np.mean(short)), color="C3",
               label=f"mean shortfall, {float(np.mean(short)):.1f} m/s")
    ax.set_xlabel(f"{word} speed short of the target at depletion, target − achieved [m/s]")
    ax.set_ylabel("samples")
    ax.set_title(_title(f"Speed shortfall of the {short.size} of {mc.samples} flights that ran "
                        "out of propellant before the cut-off", label), fontsize=10)
    _plain_axes(ax)
    ax.legend(fontsize=LEGEND_SIZE)
    return fig
