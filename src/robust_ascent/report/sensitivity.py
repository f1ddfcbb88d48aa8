"""Files and the bar chart of ``ascent sensitivity``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.report.pyplot import pyplot
from robust_ascent.studies.sensitivity import SensitivityResult

LABELS = {"altitude_m": "h_f", "speed_mps": "V_f (target's frame)",
          "flight_path_angle_deg": "gamma_f (target's frame)", "mass_kg": "m_f",
          "success": "success", "propellant_left_kg": "propellant left"}
"""Panel titles; speed and flight-path angle are in the frame of the velocity target."""


def write_sensitivity_outputs(result: SensitivityResult, folder: Path) -> None:
    """sensitivity.json and sensitivity.png (S1 and ST with their intervals, per output)."""
    (folder / "sensitivity.json").write_text(json.dumps(result.as_json(), indent=2) + "\n")
    plot_indices(result, folder / "sensitivity.png")


def plot_indices(result: SensitivityResult, path: Path) -> None:
    """sensitivity.png: ``indices_figure``."""
    plt = pyplot()
    fig = indices_figure(result)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def indices_figure(result: SensitivityResult) -> Any:
    """S1 and ST with their 95 % intervals, a panel per output (a matplotlib Figure, not
    saved)."""
    plt = pyplot()

    outputs = list(result.outputs)
    names = list(result.parameters)
    fig, axes = plt.subplots(1, len(outputs), figsize=(2.6 * len(outputs) + 1, 3.8),
                             sharey=True, squeeze=False)
    x = np.arange(len(names))
    for ax, output in zip(axes[0], outputs, strict=True):
        data = result.outputs[output]
        for offset, key, color in ((-0.18, "S1", "tab:blue"), (0.18, "ST", "tab:orange")):
            values = [data[key][n] for n in names]
            errors = [data[f"{key}_conf"][n] for n in names]
            ax.bar(x + offset, values, 0.36, yerr=errors, color=color, capsize=2,
                   label="first order" if key == "S1" else "total")
        frame = result.extra.get("velocity_frame")
        label = LABELS.get(output, output)
        ax.set_title(label.replace("target's frame", frame) if frame else label, fontsize=9)
        ax.set_xticks(x, names, rotation=35, ha="right", fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("Sobol index")
    axes[0][0].legend(fontsize=8)
    design = ", ".join(f"{k} = {v:g}" for k, v in result.design.items())
    fig.suptitle(f"Sobol indices, {result.law}: {design}; N = {result.base_samples} "
                 f"({result.trajectories:,} flights, seed {result.seed})", fontsize=9)
    fig.tight_layout()
    return fig
