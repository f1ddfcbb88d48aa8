"""What the paper's study produces: the result objects of ``ascent reproduce`` and of its
closed-loop extension, and the designs the paper names (its Table 3).

The lowest module of the reproduction: studies.tables, studies.verdicts, studies.guided and
studies.reproduce build on it; it imports none of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.optimize import Study
from robust_ascent.optimize.run import OptimizationResult
from robust_ascent.simulate import SimulationResult, TrajectoryHistory
from robust_ascent.studies.montecarlo import DrawnHistories, MonteCarloResult
from robust_ascent.studies.sensitivity import SensitivityResult

PAPER_TABLE_3 = {
    "basic": {"t1_s": 153.54, "tf_s": 365.49, "theta1_deg": 25.34, "final_mass_t": 162.0},
    "deterministic": {"t1_s": 143.15, "tf_s": 379.84, "theta1_deg": 29.85,
                      "final_mass_t": 177.5, "mean_abs_altitude_dev_km": 14.0},
    "robust": {"t1_s": 170.0, "tf_s": 330.0, "theta1_deg": 23.27, "final_mass_t": 169.0,
               "mean_abs_altitude_dev_km": 1.0},
}
"""The paper's Table 3 as it prints it: x = [t1, tf, theta1], final mass, mean deviation."""
DESIGNS = ("basic", "deterministic", "robust")
DRAWN_DESIGNS = ("deterministic", "robust")
"""The designs whose dispersed trajectories are drawn against time (Figures 6-9)."""
GUIDED_DESIGNS = ("deterministic", "robust", "reliability")
"""deterministic: max m_f; robust: eq. (15); reliability: max P(success) (all closed loop)."""


@dataclass(frozen=True)
class Settings:
    """What a reproduction run needs besides the model; written to run.toml."""

    samples: int = 1000
    seed: int = 0
    quick: bool = False


@dataclass
class GuidedStudy:
    """The closed-loop extension: its optima, their Monte Carlo runs, the Sobol indices of the
    paper's basic design ("basic") and of the reliability optimum ("reliability"), and what
    ``studies.tables.guided_table`` and ``studies.verdicts.guided_claim`` make of them."""

    designs: dict[str, tuple[float, ...]]
    optimizations: dict[str, OptimizationResult]
    montecarlo: dict[str, MonteCarloResult]
    sensitivity: dict[str, SensitivityResult]
    table: list[dict[str, Any]] = field(default_factory=list)  # one row per GUIDED_DESIGNS
    claim: dict[str, Any] = field(default_factory=dict)  # claim, measured, holds, why


@dataclass
class Bound:
    """One bound: its name and limits, the solve's status, final mass and time, and the
    optimum's history (optimal.output.HISTORY_COLUMNS)."""

    name: str
    label: str
    limits: dict[str, float]
    status: str
    message: str
    final_mass_kg: float
    mass_tolerance_kg: float
    solve_s: float
    history: dict[str, np.ndarray] = field(repr=False)


@dataclass
class BoundStudy:
    """The bounds, the guided designs' nominal histories and the gap table (one row per
    guided design); ``skipped`` says why there is none."""

    bounds: list[Bound] = field(default_factory=list)
    histories: dict[str, TrajectoryHistory] = field(default_factory=dict)
    table: list[dict[str, Any]] = field(default_factory=list)
    skipped: str | None = None


@dataclass
class Reproduction:
    """Everything a reproduction run measured and concluded; ``report.reproduce`` writes it
    out.

    ``paper_*`` hold the paper's own Table 3 designs (PAPER_TABLE_3) flown on this model under
    the same Monte Carlo samples as the optimisers' designs; a design this configuration
    cannot fly has no entry (``paper_errors`` says why). ``drawn`` holds the nominal and first
    sample histories of each of DRAWN_DESIGNS (studies.montecarlo.drawn_histories).
    ``warmup_s`` is the first flights' wall time (numba compiles the kernels or loads them
    from its cache), kept out of ``stage_seconds``.
    ``command_line``, ``started_utc`` and ``versions`` say what was run. ``table3``,
    ``paper_table`` and ``claims`` are the rows of Table 3 and of the paper's designs and the
    verdicts on the paper's claims (studies.tables, studies.verdicts), drawn at the end of
    the run.
    """

    config: Config
    study: Study
    settings: Settings
    designs: dict[str, tuple[float, ...]]
    nominal: dict[str, SimulationResult]
    optimizations: dict[str, OptimizationResult]
    montecarlo: dict[str, MonteCarloResult]
    stage_seconds: dict[str, float] = field(default_factory=dict)
    wall_time_s: float = 0.0
    guided: GuidedStudy | None = None  # the closed-loop extension (studies.guided)
    bound: BoundStudy | None = None  # its optimal-control bound (studies.bound)
    paper_designs: dict[str, tuple[float, ...]] = field(default_factory=dict)
    paper_nominal: dict[str, SimulationResult] = field(default_factory=dict)
    paper_montecarlo: dict[str, MonteCarloResult] = field(default_factory=dict)
    paper_errors: dict[str, str] = field(default_factory=dict)
    drawn: dict[str, DrawnHistories] = field(default_factory=dict)
    warmup_s: float = 0.0
    command_line: tuple[str, ...] = ()
    started_utc: str = ""
    versions: dict[str, str] = field(default_factory=dict)
    table3: list[dict[str, Any]] = field(default_factory=list)
    paper_table: list[dict[str, Any]] = field(default_factory=list)
    claims: list[dict[str, Any]] = field(default_factory=list)

    @property
    def optima_coincide(self) -> bool:
        """Whether the deterministic and robust optimisations ended on the same design."""
        return bool(np.allclose(self.designs["deterministic"], self.designs["robust"]))

    @property
    def all_claims(self) -> list[dict[str, Any]]:
        """The paper's claims, then the closed-loop one where the extension was run."""
        return [*self.claims, *([self.guided.claim] if self.guided is not None else [])]
