"""The result objects of the Python API: what a study measured, as the command's JSON
(``summary``), as a pandas DataFrame (``to_dataframe()``), as matplotlib figures (``plot()``)
and as the files the command's ``--out`` writes (``save(folder)``).

A figure is returned closed to pyplot, so that a notebook shows it once (as the cell's value)
and a script that makes many holds no figures open; ``fig.savefig`` writes it.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.config import Config
from robust_ascent.config.io import config_to_toml
from robust_ascent.errors import ArgumentError, ConfigError
from robust_ascent.guidance import law_named
from robust_ascent.optimize import Study
from robust_ascent.optimize.checkpoint import CHECKPOINT, CHECKPOINT_ARRAYS
from robust_ascent.optimize.run import OptimizationResult
from robust_ascent.report.dispersion import DEFAULT_FIGURE_NAMES, dispersion_figures
from robust_ascent.report.guided_figures import bound_figure, guided_figure, sensitivity_figure
from robust_ascent.report.montecarlo import (
    SAMPLE_FORMATS,
    require_parquet,
    samples_frame,
    write_montecarlo_outputs,
)
from robust_ascent.report.optimal import optimum_figure, plot_optimum
from robust_ascent.report.optimize import (
    convergence_figure,
    front_figure,
    write_optimization_outputs,
)
from robust_ascent.report.output import OutputFolder, check_output_folder
from robust_ascent.report.paper_figures import mass_figure
from robust_ascent.report.pyplot import pyplot
from robust_ascent.report.reproduce import write_reproduction
from robust_ascent.report.sensitivity import indices_figure, write_sensitivity_outputs
from robust_ascent.report.trajectory import history_figure, plot_history, write_history_csv
from robust_ascent.simulate import SimulationResult, TrajectoryHistory
from robust_ascent.studies.montecarlo import DrawnHistories, MonteCarloResult, drawn_histories
from robust_ascent.studies.results import Reproduction
from robust_ascent.studies.sensitivity import SensitivityResult


def _closed(fig: Any) -> Any:
    pyplot().close(fig)
    return fig


def _saved(folder: str | Path, overwrite: bool, write: Callable[[Path], Any],
           allow: tuple[str, ...] = ()) -> list[str]:
    """Stage ``write(scratch)`` into ``folder``, all or nothing (report.output): the names
    written. A folder that holds results is refused unless ``overwrite`` (the files of
    ``allow`` aside)."""
    check_output_folder(folder, overwrite=overwrite, label="folder",
                        overwrite_hint="pass overwrite=True", allow=allow)
    staged = OutputFolder(folder, overwrite=overwrite, allow=allow)
    try:
        with staged as scratch:
            write(scratch)
    except OSError as exc:
        raise ConfigError(f"folder {folder}: cannot write there ({exc.strerror or exc}); "
                          "nothing was written") from None
    return staged.written


def _one_of(kind: str, kinds: list[str] | tuple[str, ...], what: str) -> None:
    if kind not in kinds:
        raise ArgumentError("kind", f"{kind!r}: {what} has {', '.join(map(repr, kinds))}")


@dataclass
class SimulationRun:
    """Flights of designs on the nominal vehicle ([simulate][robust_ascent.api.simulate]):
    ``result`` is the SimulationResult, whose arrays (``altitude_m``, ``status``,
    ``histories``, ``derived``, ...) read through this object too."""

    config: Config
    result: SimulationResult

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name in ("config", "result"):
            raise AttributeError(name)
        return getattr(self.result, name)

    @property
    def summary(self) -> dict[str, Any] | list[dict[str, Any]]:
        """``ascent simulate --json`` of the flight (a list of them for several designs)."""
        found = [self.result.summary(i) for i in range(self.result.size)]
        return found[0] if len(found) == 1 else found

    def to_dataframe(self) -> Any:
        """One row per design: its variables, status, final state, orbit, loads, outputs."""
        return self.result.to_dataframe()

    def _history(self, i: int) -> TrajectoryHistory:
        if self.result.histories is None:
            raise ArgumentError("history", "False: the flight kept no history to draw or "
                                "write: simulate with history=True")
        return self.result.histories[i]

    def plot(self, i: int = 0) -> Any:
        """history.png's figure of design i: h, V, gamma, m and theta against time (needs
        ``history=True``)."""
        return _closed(history_figure(self._history(i), self._title(i), self.config))

    def _title(self, i: int) -> str:
        law = self.result.law
        return f"{law.name}: {law.describe_design(self.result.designs[i])}"

    def save(self, folder: str | Path, *, overwrite: bool = False, i: int = 0) -> list[str]:
        """Write what ``ascent simulate --out folder`` writes for design i (history.csv,
        history.png, summary.json; needs ``history=True``); the names written."""
        history = self._history(i)

        def write(scratch: Path) -> None:
            write_history_csv(history, scratch / "history.csv", self.config)
            plot_history(history, scratch / "history.png", self._title(i), self.config)
            (scratch / "summary.json").write_text(json.dumps(self.result.summary(i),
                                                             indent=2) + "\n")

        return _saved(folder, overwrite, write)


@dataclass
class MonteCarloRun:
    """A Monte Carlo run ([montecarlo][robust_ascent.api.montecarlo]): ``summary`` is
    ``ascent montecarlo --json``; ``result`` holds every sample
    (studies.montecarlo.MonteCarloResult)."""

    config: Config
    result: MonteCarloResult
    _drawn: DrawnHistories | None = field(default=None, repr=False)

    @property
    def summary(self) -> dict[str, Any]:
        """The run's summary: ``ascent montecarlo --json`` (summary.json)."""
        return self.result.summary

    @property
    def success_probability(self) -> float:
        """The fraction of samples that flew to their end within the tolerances of every
        target (its Wilson 95 % interval: ``summary["success"]["ci95"]``)."""
        return float(self.summary["success"]["fraction"])

    def to_dataframe(self) -> Any:
        """One row per sample: its factors (``factor_<label>``), final state, status, verdict
        (``reached``, misses of the target), guidance and load diagnostics, as samples.npz
        holds them."""
        return samples_frame(self.result, self.config)

    def drawn(self) -> DrawnHistories:
        """The nominal history and those of the first samples (at most 200), flown again
        with the run's own factors: what the figures against time draw."""
        if self._drawn is None:
            self._drawn = drawn_histories(self.result, self.config)
        return self._drawn

    def plot(self, kind: str = "altitude_histogram") -> Any:
        """One figure of ``ascent montecarlo --out`` (a matplotlib Figure): ``kind`` one of
        "altitude", "speed" (against time), "altitude_histogram", "speed_histogram",
        "propellant_histogram", "shortfall_histogram" (the last two where the run has them)."""
        _one_of(kind, list(DEFAULT_FIGURE_NAMES), "a Monte Carlo run")
        drawn = self.drawn() if kind in ("altitude", "speed") else None
        figures = dispersion_figures(self.result, self.config, drawn, kinds=[kind])
        if kind not in figures:
            raise ArgumentError("kind", f"{kind!r}: this run has no such figure (no flight "
                                "ran dry, nor is propellant left worth drawing)")
        return _closed(figures[kind])

    def save(self, folder: str | Path, *, overwrite: bool = False,
             samples_format: str = "npz") -> list[str]:
        """Write what ``ascent montecarlo --out folder`` writes (samples.npz, or
        samples.parquet with ``samples_format="parquet"``, summaries and figures); the
        names written. For the same run the files are the command's, byte for byte."""
        if samples_format not in SAMPLE_FORMATS:
            raise ArgumentError("samples_format", f"{samples_format!r}: choose one of "
                                f"{', '.join(SAMPLE_FORMATS)}")
        if samples_format == "parquet":
            require_parquet('samples_format="parquet"')
        drawn = self.drawn()
        return _saved(folder, overwrite, lambda scratch: write_montecarlo_outputs(
            self.result, self.config, scratch, drawn, samples_format))


@dataclass
class SensitivityRun:
    """Sobol indices ([sensitivity][robust_ascent.api.sensitivity]): ``summary`` is
    ``ascent sensitivity --json``; ``result`` is studies.sensitivity.SensitivityResult."""

    config: Config
    result: SensitivityResult

    @property
    def summary(self) -> dict[str, Any]:
        """The indices and their intervals: ``ascent sensitivity --json``."""
        return self.result.as_json()

    def to_dataframe(self) -> Any:
        """One row per (output, parameter): first-order and total indices (S1, ST) and the
        half-widths of their 95 % intervals."""
        import pandas as pd  # deferred: only frames need pandas

        rows = [{"output": output, "parameter": name,
                 **{key: data[key][name] for key in ("S1", "S1_conf", "ST", "ST_conf")}}
                for output, data in self.result.outputs.items()
                for name in self.result.parameters]
        return pd.DataFrame(rows)

    def plot(self) -> Any:
        """sensitivity.png's figure: S1 and ST per output, with their intervals."""
        return _closed(indices_figure(self.result))

    def save(self, folder: str | Path, *, overwrite: bool = False) -> list[str]:
        """Write what ``ascent sensitivity --out folder`` writes; the names written."""
        return _saved(folder, overwrite,
                      lambda scratch: write_sensitivity_outputs(self.result, scratch))


@dataclass
class OptimizationRun:
    """An optimisation ([optimize][robust_ascent.api.optimize]): ``summary`` is ``ascent optimize
    --json``; ``design`` the best design in the law's order."""

    config: Config
    study: Study
    result: OptimizationResult

    @property
    def summary(self) -> dict[str, Any]:
        """The run's result: ``ascent optimize --json`` (result.json)."""
        return self.result.as_json()

    @property
    def best(self) -> dict[str, Any]:
        """The best design's record: its variables by name, final mass, spread, violation."""
        return self.result.best

    @property
    def design(self) -> tuple[float, ...]:
        """The best design's variables in the law's order (what ``montecarlo`` takes)."""
        names = _law_names(self.result)
        return tuple(float(self.result.best[name]) for name in names)

    def to_dataframe(self, kind: str = "history") -> Any:
        """``"history"``: one row per generation (convergence.csv); ``"front"``: one row per
        non-dominated design of a pareto run (front.csv)."""
        import pandas as pd  # deferred: only frames need pandas

        _one_of(kind, ("history", "front"), "an optimisation")
        if kind == "front":
            if self.result.front is None:
                raise ArgumentError("kind", "'front': this run is not a pareto run")
            return pd.DataFrame(self.result.front)
        return pd.DataFrame(self.result.history)

    def plot(self, kind: str = "convergence") -> Any:
        """convergence.png's figure, or (``kind="front"``) front.png's of a pareto run."""
        _one_of(kind, ("convergence", "front"), "an optimisation")
        if kind == "front":
            if self.result.front is None:
                raise ArgumentError("kind", "'front': this run is not a pareto run")
            return _closed(front_figure(self.result))
        return _closed(convergence_figure(self.result))

    def save(self, folder: str | Path, *, overwrite: bool = False) -> list[str]:
        """Write the result files ``ascent optimize --out folder`` writes (its checkpoint
        aside: ``optimize(..., out=folder)`` keeps one as it runs); the names written."""
        return _saved(folder, overwrite,
                      lambda scratch: write_optimization_outputs(self.result, scratch),
                      allow=(CHECKPOINT, CHECKPOINT_ARRAYS))


def _law_names(result: OptimizationResult) -> tuple[str, ...]:
    return law_named(result.extra.get("law", "paper")).design_names


@dataclass
class ReproductionRun:
    """The paper's study ([reproduce][robust_ascent.api.reproduce]): ``table3`` its Table 3 rows,
    ``claims`` the verdicts on the paper's claims; ``reproduction`` holds everything."""

    reproduction: Reproduction
    study: Study

    @property
    def config(self) -> Config:
        """The configuration the study flew."""
        return self.reproduction.config

    @property
    def table3(self) -> list[dict[str, Any]]:
        """The rows of the paper's Table 3 as this run measured them (table3.csv)."""
        return self.reproduction.table3

    @property
    def claims(self) -> list[dict[str, Any]]:
        """The verdicts on the paper's claims (claims.json)."""
        return self.reproduction.all_claims

    @property
    def summary(self) -> dict[str, Any]:
        """Table 3, the claims and the stages' wall times (claims.json and more)."""
        rep = self.reproduction
        return json.loads(json.dumps({
            "table3": rep.table3, "claims": rep.all_claims, "designs": rep.designs,
            "stage_seconds": rep.stage_seconds, "wall_time_s": rep.wall_time_s},
            default=float))

    def to_dataframe(self) -> Any:
        """Table 3: one row per design."""
        import pandas as pd  # deferred: only frames need pandas

        return pd.DataFrame(self.table3)

    FIGURES = ("final_masses", "guided", "sensitivity", "bound")
    """The kinds ``plot`` draws."""

    def plot(self, kind: str = "final_masses") -> Any:
        """A figure of the report: "final_masses" (Figure 10), "guided" (16), "sensitivity"
        (17), "bound" (18, where the bound was solved)."""
        rep = self.reproduction
        _one_of(kind, self.FIGURES, "a reproduction")
        if kind == "final_masses":
            return _closed(mass_figure(rep))
        if kind == "bound":
            if rep.bound is None or not rep.bound.bounds:
                raise ArgumentError("kind", "'bound': no optimal-control bound was solved "
                                    "(it needs CasADi: pip install 'robust-ascent[optimal]')")
            return _closed(bound_figure(rep.bound))
        if rep.guided is None:
            raise ArgumentError("kind", f"{kind!r}: the closed-loop study was not run")
        return _closed(guided_figure(rep.guided) if kind == "guided"
                       else sensitivity_figure(rep.guided))

    def save(self, folder: str | Path, *, overwrite: bool = False) -> list[str]:
        """Write what ``ascent reproduce --out folder`` writes (report, tables, figures,
        run.toml); the names written."""
        return _saved(folder, overwrite, lambda scratch: write_reproduction(
            self.reproduction, scratch, self.study, folder))


@dataclass
class OptimalRun:
    """An optimal-control solve ([optimal][robust_ascent.api.optimal]): ``summary`` is
    ``ascent optimal --json`` (with the replay's entry), ``history`` the optimum's time
    history, ``replayed`` the configuration that flies it with the tabulated law (None when it
    was not made)."""

    config: Config
    summary: dict[str, Any]
    history: dict[str, np.ndarray]
    replayed: Config | None
    status: str

    @property
    def final_mass_kg(self) -> float:
        """The optimum's final mass, kg."""
        return float(self.summary["final_mass_kg"])

    def to_dataframe(self) -> Any:
        """The optimum's time history (history.csv)."""
        import pandas as pd  # deferred: only frames need pandas

        return pd.DataFrame(self.history)

    def plot(self) -> Any:
        """optimal.png's figure: altitude, speed, pitch, yaw, angle of attack and q."""
        return _closed(optimum_figure(self.history, self._title()))

    def _title(self) -> str:
        return f"{self.config.vehicle.name}: optimal ascent, {self.final_mass_kg:,.1f} kg"

    def write(self, folder: Path) -> None:
        """The files of ``ascent optimal --out`` into ``folder`` (as it is)."""
        # deferred: the optimal-control modules load CasADi, an optional extra
        from robust_ascent.optimal.output import REPLAY_FILE, write_history_csv

        (folder / "optimal.json").write_text(json.dumps(self.summary, indent=2) + "\n")
        write_history_csv(self.history, folder / "history.csv")
        plot_optimum(self.history, folder / "optimal.png", self._title())
        if self.replayed is not None:
            (folder / REPLAY_FILE).write_text(config_to_toml(self.replayed))

    def save(self, folder: str | Path, *, overwrite: bool = False) -> list[str]:
        """Write what ``ascent optimal --out folder`` writes (optimal.json, history.csv,
        optimal.png, replay.toml); the names written."""
        return _saved(folder, overwrite, self.write)
