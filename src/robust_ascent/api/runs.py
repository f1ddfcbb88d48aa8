"""The studies of the ``ascent`` commands as Python functions: each takes a configuration
(a Config, a packaged vehicle's name, a file's path or TOML text) and plain keyword
options, and returns a result object (api.results).

The numbers are the commands': the same seed gives the same samples bit for bit, whatever
the executor or the number of workers, as on the command line. Errors are raised as the
library's ConfigError, DesignError and ArgumentError, with the one-line messages the
commands print (naming arguments, not flags).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from robust_ascent.api.progress import Progress, Reporter
from robust_ascent.api.results import (
    MonteCarloRun,
    OptimalRun,
    OptimizationRun,
    ReproductionRun,
    SensitivityRun,
    SimulationRun,
)
from robust_ascent.config import Config, load_config, with_law
from robust_ascent.config.messages import describe_validation_error
from robust_ascent.config.models import Tolerances
from robust_ascent.errors import ArgumentError, ConfigError, DesignError
from robust_ascent.guidance import LAWS, law_of
from robust_ascent.optimize import Study, load_study
from robust_ascent.optimize import optimize as run_optimization
from robust_ascent.optimize.checkpoint import load_checkpoint
from robust_ascent.simulate import simulate as simulate_designs
from robust_ascent.studies.montecarlo import DEFAULT_CHUNK, run_montecarlo
from robust_ascent.studies.reliability import DEFAULT_PROBABILITY
from robust_ascent.studies.reproduce import reproduction_settings, run_reproduction
from robust_ascent.studies.sensitivity import run_sensitivity

ConfigLike = Config | str | Path
"""A configuration, a packaged vehicle's name ("delta-iii"), a TOML file's path, or TOML
text (a string with a line break): what load_config takes."""
DesignLike = Sequence[float] | Mapping[str, float] | None
"""A design: the law's variables in its order, or by name ({"t1_s": 150.0, ...}); None
for the law's basic design."""


def as_config(config: ConfigLike | None, law: str | None = None) -> Config:
    """The Config of ``config`` (None: the packaged default), with ``law`` flown instead of
    its own where given."""
    cfg = config if isinstance(config, Config) else load_config(config)
    if law is not None:
        if law not in LAWS:
            raise ArgumentError("law", f"{law!r}: choose one of {', '.join(LAWS)}")
        cfg = with_law(cfg, law)
    return cfg


def as_design(config: Config, design: DesignLike) -> tuple[float, ...]:
    """The design as a row of the configuration's law's variables (DesignLike)."""
    law = law_of(config)
    if design is None:
        return tuple(float(v) for v in law.basic_design(config))
    if isinstance(design, Mapping):
        names = law.design_names
        if set(design) != set(names):
            raise DesignError(f"design: law '{law.name}' takes {', '.join(names)}, each once "
                              f"(given: {', '.join(map(str, design)) or 'none'})")
        design = [design[name] for name in names]
    values = tuple(float(v) for v in design)
    if len(values) != len(law.design_names):
        raise DesignError(f"design: law '{law.name}' takes {len(law.design_names)} numbers "
                          f"({', '.join(law.design_names)}), not {len(values)}")
    return values


def simulate(
    config: ConfigLike | None = None,
    designs: DesignLike | Sequence[Sequence[float]] = None,
    *,
    law: str | None = None,
    history: bool = False,
    outputs: Sequence[str] | str | None = None,
    step_s: float | None = None,
    tolerances: Tolerances | None = None,
    threads: int | None = None,
) -> SimulationRun:
    """Fly designs on the nominal vehicle (``ascent simulate``): one design (in the law's
    order or by name; None: the law's basic design) or rows of them. ``history`` keeps each
    flight's time history (for ``plot`` and ``save``); ``outputs`` names derived outputs
    (robust_ascent.derived); ``step_s`` flies fixed-step RK4 at that step."""
    cfg = as_config(config, law)
    rows: Any = designs
    if designs is None or isinstance(designs, Mapping) or np.ndim(
            np.asarray(designs, dtype=object)) <= 1:
        # one design (a row, by name, or the basic one), not rows of them
        rows = [as_design(cfg, designs)]  # type: ignore[arg-type]
    result = simulate_designs(cfg, rows, history=history, outputs=outputs, step_s=step_s,
                              tolerances=tolerances, threads=threads)
    return SimulationRun(cfg, result)


def montecarlo(
    config: ConfigLike | None = None,
    design: DesignLike = None,
    *,
    samples: int = 1000,
    sampler: str = "mc",
    seed: int = 0,
    law: str | None = None,
    executor: str = "threads",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    stop_ci_width_m: float | None = None,
    tolerances: Tolerances | Mapping[str, float] | None = None,
    probability: float = DEFAULT_PROBABILITY,
    payload_search: bool = False,
    keep: str | Path | None = None,
    outputs: Sequence[str] | str | None = None,
    progress: Progress = True,
) -> MonteCarloRun:
    """Fly ``design`` under ``samples`` dispersions of the configuration's uncertainty model
    (``ascent montecarlo``): the paper's Fig. 4 and eq. (13)-(14), and P(success) with its
    Wilson interval, the reserve at ``probability`` and, with ``payload_search``, the payload
    capability there.

    ``sampler`` is "mc", "lhs" or "sobol"; ``executor`` "threads", "processes" or "dask"
    (``scheduler``: a Dask scheduler's address); ``tolerances`` what counts as reaching the
    target (default the mission's). ``keep``: a folder that holds finished chunks, so that
    the same call after an interruption flies only what is missing (studies.montecarlo).
    ``outputs`` names derived per-sample outputs ("all", or of robust_ascent.derived.OUTPUTS:
    "max_axial_acceleration", "staging", ...), in ``to_dataframe()`` and samples.npz.
    """
    cfg = as_config(config, law)
    x = as_design(cfg, design)
    if isinstance(tolerances, Mapping):
        try:
            tolerances = Tolerances.model_validate(dict(tolerances))
        except ValidationError as exc:
            raise ConfigError(f"tolerances: {describe_validation_error(exc)}") from None
    with Reporter(progress, "trajectories", "Monte Carlo", samples) as update:
        mc = run_montecarlo(cfg, x, samples=samples, sampler=sampler, seed=seed,
                            executor=executor, workers=workers, scheduler=scheduler,
                            chunk_size=chunk_size, stop_ci_width_m=stop_ci_width_m,
                            tolerances=tolerances, probability=probability,
                            payload_search=payload_search, keep=keep, progress=update,
                            outputs=outputs)
    return MonteCarloRun(cfg, mc)


def sensitivity(
    config: ConfigLike | None = None,
    design: DesignLike = None,
    *,
    samples: int = 1024,
    seed: int = 0,
    law: str | None = None,
    executor: str = "threads",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk_size: int = 10_000,
    progress: Progress = True,
) -> SensitivityRun:
    """Sobol indices of the final state and mass (and, for a law with a cut-off, of success
    and the propellant left) over the uncertain parameters (``ascent sensitivity``):
    Saltelli's base ``samples`` N, a power of 2; N (d + 2) flights."""
    cfg = as_config(config, law)
    x = as_design(cfg, design)
    with Reporter(progress, "trajectories", "Sobol indices") as update:
        result = run_sensitivity(cfg, x, samples=samples, seed=seed, executor=executor,
                                 workers=workers, scheduler=scheduler, chunk_size=chunk_size,
                                 progress=update)
    return SensitivityRun(cfg, result)


def optimize(
    config: ConfigLike | None = None,
    study: Study | str | Path | None = None,
    *,
    mode: str = "deterministic",
    algorithm: str | None = None,
    law: str | None = None,
    generations: int | None = None,
    population: int | None = None,
    samples: int | None = None,
    seed: int | None = None,
    constraints: str | None = None,
    polish: bool = False,
    out: str | Path | None = None,
    resume: str | Path | None = None,
    progress: Progress = True,
) -> OptimizationRun:
    """Optimise the law's design (``ascent optimize``): ``mode`` "deterministic" (max final
    mass on target), "robust" (eq. 15 over ``samples`` dispersions) or "pareto" (NSGA-II);
    ``algorithm`` "ga" (the paper's), "de" or "nsga2" (default: nsga2 for pareto, else ga).
    ``study`` is a Study or a study file (default: the packaged one); ``generations``,
    ``population``, ``samples``, ``seed`` and ``constraints`` (the handling) override it.
    ``out`` keeps a checkpoint there each generation; ``resume`` (such a folder) goes on with
    the run kept there, with its own configuration and settings, and ends with the result of
    an uninterrupted run."""
    if resume is not None:
        state, _ = load_checkpoint(Path(resume))  # the run's own configuration and study
        with Reporter(progress, "generations", "optimisation",
                      state["study"].algorithm.generations) as update:
            result = run_optimization(resume=resume, out=out, polish=polish, progress=update)
        return OptimizationRun(state["config"], state["study"], result)
    cfg = as_config(config, law)
    the_study = study if isinstance(study, Study) else load_study(study)
    the_study = study_overridden(the_study, generations=generations, population=population,
                                 samples=samples, seed=seed, constraints=constraints)
    algorithm = algorithm or ("nsga2" if mode == "pareto" else "ga")
    with Reporter(progress, "generations", "optimisation",
                  the_study.algorithm.generations) as update:
        result = run_optimization(cfg, the_study, mode, algorithm, out=out, polish=polish,
                                  progress=update)
    return OptimizationRun(cfg, the_study, result)


def study_overridden(study: Study, *, generations: int | None = None,
                     population: int | None = None, samples: int | None = None,
                     seed: int | None = None, constraints: str | None = None) -> Study:
    """The study with the settings given (None: the study's own), validated: ConfigError
    ``study: FIELD: ...`` (``optimize`` and ``ascent optimize``'s flags)."""
    data = study.model_dump()
    for table, key, value in (("algorithm", "generations", generations),
                              ("algorithm", "population", population),
                              ("robust", "samples", samples), (None, "seed", seed),
                              ("constraints", "handling", constraints)):
        if value is not None:
            (data if table is None else data[table])[key] = value
    try:
        return type(study).model_validate(data, strict=False)
    except ValidationError as exc:
        raise ConfigError(f"study: {describe_validation_error(exc)}") from None


def reproduce(
    config: ConfigLike | None = None,
    *,
    samples: int | None = None,
    seed: int = 0,
    quick: bool = False,
    study: Study | str | Path | None = None,
    progress: Progress = True,
) -> ReproductionRun:
    """The paper's study on ``config`` (``ascent reproduce``): the basic design, the
    deterministic and robust optima, their Monte Carlo runs under ``samples`` dispersions
    (1000, or 200 with ``quick``, which also shortens the optimisations), the closed-loop
    extension and, with CasADi, the optimal-control bound. ``save(folder)`` writes the
    report."""
    cfg = as_config(config)
    the_study = study if isinstance(study, Study) else load_study(study)
    settings = reproduction_settings(samples, seed, quick)
    with Reporter(progress, "stages", "reproduction") as update:
        rep = run_reproduction(cfg, the_study, settings, advance=update,
                               command_line=("robust_ascent.reproduce",))
    return ReproductionRun(rep, the_study)


OPTIMAL_LIMITS = ("max_alpha_deg", "max_dynamic_pressure_kpa", "max_q_alpha_kpa_deg",
                  "max_axial_g", "intervals", "mass_tolerance_kg")
"""The ``optimal`` table's settings ``optimal()`` takes as keywords."""


def optimal(
    config: ConfigLike | None = None,
    *,
    law: str | None = None,
    progress: Progress = True,
    **limits: float | int | None,
) -> OptimalRun:
    """The optimal ascent by direct collocation (``ascent optimal``; CasADi and IPOPT, the
    ``optimal`` extra): the upper bound on final mass every guided design is measured
    against, replayed open loop in the kernel (``summary["replay"]``). Keywords among
    OPTIMAL_LIMITS (``max_dynamic_pressure_kpa=45.0``, ...) set the config's ``optimal``
    table for this solve."""
    if importlib.util.find_spec("casadi") is None:
        raise ConfigError("optimal needs CasADi: pip install 'robust-ascent[optimal]'")
    unknown = sorted(set(limits) - set(OPTIMAL_LIMITS))
    if unknown:
        raise ArgumentError(unknown[0], f"is not a setting of optimal(): it takes "
                            f"{', '.join(OPTIMAL_LIMITS)}")
    cfg = as_config(config, law)
    given = {f"optimal.{name}": value for name, value in limits.items() if value is not None}
    for name, value in limits.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ArgumentError(name, f"{value}: give a finite number")
    if given:
        cfg = cfg.replace(given)
    with Reporter(progress, "messages", "optimal control") as update:
        return solve_optimal_run(cfg, update)


def solve_optimal_run(config: Config, progress: Any = None) -> OptimalRun:
    """Solve, tabulate and replay the optimum of ``config`` as it is (``optimal`` and
    ``ascent optimal``); ``progress(message)`` hears each mesh's line."""
    # deferred: the optimal-control modules load CasADi, an optional extra
    from robust_ascent.optimal.output import history, replay, summary
    from robust_ascent.optimal.solve import solve_optimal  # deferred: CasADi

    result = solve_optimal(config, progress=progress)
    table = history(result)
    data = summary(result, config, table)
    replayed, data["replay"] = replay(config, result, table)
    return OptimalRun(config, data, table, replayed, result.status)
