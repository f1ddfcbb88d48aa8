"""The main job: the paper's study end to end (basic design, deterministic and robust optima,
Monte Carlo of all three under the same samples), as ``ascent reproduce``."""

from __future__ import annotations

import datetime
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numba
import numpy
import scipy
import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from robust_ascent.config import with_law
from robust_ascent.config.io import (
    describe_validation_error,
    printable,
    read_toml,
    reject_non_finite,
)
from robust_ascent.config.models import Config
from robust_ascent.errors import ArgumentError, ConfigError, RobustAscentError
from robust_ascent.guidance import law_of
from robust_ascent.optimize import Study, optimize
from robust_ascent.optimize.run import OptimizationResult
from robust_ascent.optimize.study import Algorithm, Robust
from robust_ascent.simulate import SimulationResult, simulate
from robust_ascent.studies.bound import run_bound_study
from robust_ascent.studies.guided import run_guided_study
from robust_ascent.studies.montecarlo import (
    DrawnHistories,
    MonteCarloResult,
    drawn_histories,
    run_montecarlo,
)
from robust_ascent.studies.results import (
    DESIGNS,
    DRAWN_DESIGNS,
    PAPER_TABLE_3,
    Reproduction,
    Settings,
)
from robust_ascent.studies.tables import paper_design_table, table_3
from robust_ascent.studies.verdicts import claims
from robust_ascent.version import __version__

QUICK_ALGORITHM = {"population": 12, "generations": 6}
QUICK_ROBUST_SAMPLES = 10
QUICK_MC_SAMPLES = 200
MAX_SAMPLES = 10_000_000

WARMUP_STAGE = "numba warm-up (compile, or load the cached kernels)"


def effective_study(study: Study, settings: Settings) -> Study:
    """The study flown: the given one, or its --quick reduction, with the run's seed."""
    study = study.model_copy(update={"seed": settings.seed})
    if settings.quick:
        study = study.model_copy(update={
            "algorithm": Algorithm(**{**study.algorithm.model_dump(), **QUICK_ALGORITHM}),
            "robust": Robust(**{**study.robust.model_dump(), "samples": QUICK_ROBUST_SAMPLES}),
        })
    return study


def paper_design(name: str) -> tuple[float, float, float]:
    """x = [t1, tf, theta1] of the paper's Table 3 design ``name`` (basic, deterministic,
    robust)."""
    row = PAPER_TABLE_3[name]
    return (row["t1_s"], row["tf_s"], row["theta1_deg"])


def library_versions() -> dict[str, str]:
    """Versions of robust-ascent, Python and the numerical libraries, and the machine."""
    return {"robust-ascent": __version__, "python": platform.python_version(),
            "numpy": numpy.__version__, "numba": numba.__version__, "scipy": scipy.__version__,
            "matplotlib": metadata.version("matplotlib"),  # installed, not imported
            "machine": f"{platform.platform()}, {os.cpu_count()} CPUs"}


DEFAULT_SAMPLES = 1000
"""The Monte Carlo samples of a reproduction (QUICK_MC_SAMPLES with ``quick``)."""


def reproduction_settings(samples: int | None = None, seed: int | None = None,
                          quick: bool = False) -> Settings:
    """The run's Settings (``samples`` None: DEFAULT_SAMPLES, or QUICK_MC_SAMPLES when
    ``quick``; ``seed`` None: 0), checked: ArgumentError naming the argument."""
    count = samples if samples is not None else (QUICK_MC_SAMPLES if quick else DEFAULT_SAMPLES)
    seed = 0 if seed is None else seed
    if not 2 <= count <= MAX_SAMPLES:
        raise ArgumentError("samples", f"{count}: must be within 2-{MAX_SAMPLES:,}")
    if not 0 <= seed < 2**63:
        raise ArgumentError("seed", f"{seed}: must be a non-negative integer below 2^63")
    return Settings(samples=count, seed=seed, quick=quick)


def run_reproduction(
    config: Config,
    study: Study,
    settings: Settings,
    stage: Callable[[str], None] | None = None,
    advance: Callable[[str, int, int], None] | None = None,
    command_line: Sequence[str] | None = None,
) -> Reproduction:
    """Fly the basic design, optimise (deterministic, robust), Monte Carlo all three; fly the
    paper's Table 3 designs under the same samples; draw the tables and the verdicts. The
    Monte Carlo stage of each of DRAWN_DESIGNS also flies the histories its figures draw.
    Where CasADi is installed, the closed-loop designs' optimal-control bound follows
    (studies.bound).

    ``stage(name)`` is called as each stage starts, ``advance(name, done, total)`` as it
    progresses (generations of an optimisation, samples of a Monte Carlo run).
    ``command_line`` is what the report says was run (default: ``sys.argv``).
    """
    begin = time.perf_counter()
    started = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    argv = tuple(sys.argv if command_line is None else command_line)
    if config.guidance.law != "paper":
        raise ConfigError(f"reproduce is the paper's study of eq. (2): guidance.law is "
                          f"'{config.guidance.law}'; set it to \"paper\" (ascent optimize and "
                          "ascent montecarlo fly the other laws)")
    study = effective_study(study, settings)
    samples = settings.samples
    seconds: dict[str, float] = {}

    def timed(name: str, work: Callable[[], Any]) -> Any:
        if stage is not None:
            stage(name)
        tick = time.perf_counter()
        value = work()
        seconds[name] = time.perf_counter() - tick
        return value

    designs = {"basic": tuple(float(v) for v in law_of(config).basic_design(config))}
    optimizations = {}

    # The first flights compile the kernels (or load numba's cache): timed apart, so that
    # the stages below measure the work itself.
    if stage is not None:
        stage(WARMUP_STAGE)
    tick = time.perf_counter()
    simulate(config, [designs["basic"]], history=True)
    simulate(config, [designs["basic"]])
    guided_config = with_law(config, "closed-loop")
    simulate(guided_config, [law_of(guided_config).basic_design(guided_config)])
    warmup_s = time.perf_counter() - tick

    generations = study.algorithm.generations

    def optimise(mode: str) -> Callable[[], OptimizationResult]:
        label = f"{mode} optimisation"

        def on_generation(row: dict[str, Any]) -> None:
            if advance is not None:
                advance(label, row["generation"], generations)

        return lambda: optimize(config, study, mode, "ga", progress=on_generation)

    drawn: dict[str, DrawnHistories] = {}

    def disperse(name: str, design: Sequence[float], label: str
                 ) -> Callable[[], MonteCarloResult]:
        def on_samples(done: int, total: int) -> None:
            if advance is not None:
                advance(label, done, total)

        def work() -> MonteCarloResult:
            mc = run_montecarlo(config, design, samples=samples, seed=settings.seed,
                                progress=on_samples)
            if name in DRAWN_DESIGNS:  # the histories Figures 6-9 draw, in the same stage
                drawn[name] = drawn_histories(mc, config)
            return mc

        return work

    for mode in ("deterministic", "robust"):
        result = timed(f"{mode} optimisation", optimise(mode))
        if result.interrupted:
            raise KeyboardInterrupt
        optimizations[mode] = result
        b = result.best
        designs[mode] = (b["t1_s"], b["tf_s"], b["theta1_deg"])
    nominal = timed("nominal flights with histories", lambda: {
        name: simulate(config, [x], history=True) for name, x in designs.items()})
    montecarlo = {}
    for name in DESIGNS:
        label = f"Monte Carlo, {name}"
        montecarlo[name] = timed(label, disperse(name, designs[name], label))
    guided = run_guided_study(config, study, samples, settings.seed, settings.quick, timed,
                              advance)
    bound = run_bound_study(config, guided, settings.quick, timed)

    # The paper's own Table 3 designs on this model, under the same samples: separates what
    # the model changes from what the optimisers change.
    paper_designs: dict[str, tuple[float, ...]] = {}
    paper_nominal: dict[str, SimulationResult] = {}
    paper_montecarlo: dict[str, MonteCarloResult] = {}
    paper_errors: dict[str, str] = {}

    def fly_paper_designs() -> None:
        for name in DESIGNS:
            x = paper_design(name)
            try:
                paper_nominal[name] = simulate(config, [x], history=True)
                paper_montecarlo[name] = run_montecarlo(config, x, samples=samples,
                                                        seed=settings.seed)
            except RobustAscentError as exc:  # another vehicle may not fly them
                paper_nominal.pop(name, None)
                paper_errors[name] = str(exc)
                continue
            paper_designs[name] = x

    timed("paper's Table 3 designs, nominal and Monte Carlo", fly_paper_designs)
    rep = Reproduction(config=config, study=study, settings=settings, designs=designs,
                       nominal=nominal, optimizations=optimizations, montecarlo=montecarlo,
                       stage_seconds=seconds, guided=guided, bound=bound,
                       paper_designs=paper_designs,
                       paper_nominal=paper_nominal, paper_montecarlo=paper_montecarlo,
                       paper_errors=paper_errors, drawn=drawn, warmup_s=warmup_s,
                       command_line=argv,
                       started_utc=started, versions=library_versions())
    # the tables, then the verdicts that read them
    rep.table3 = table_3(rep)
    rep.paper_table = paper_design_table(rep)
    rep.claims = claims(rep)
    rep.wall_time_s = time.perf_counter() - begin
    return rep


def run_file_text(config: Config, study: Study, settings: Settings) -> str:
    """run.toml: the full configuration, study and settings, so that ``--from`` repeats it."""
    data = {
        "reproduce": {"samples": settings.samples, "seed": settings.seed,
                      "quick": settings.quick, "robust_ascent_version": __version__},
        "config": config.toml_data(),
        "study": study.model_dump(mode="json", exclude_none=True),
    }
    header = ("# robust-ascent reproduction run: `ascent reproduce --from run.toml` repeats it\n"
              "# exactly (same model, study, samples and seed).\n")
    return header + tomli_w.dumps(data)


class _RunSettings(BaseModel):
    """[reproduce] of run.toml, as strict as a config file: no strings for numbers, no
    fractions for counts, booleans only true or false."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

    samples: int = Field(ge=2, le=MAX_SAMPLES)
    seed: int = Field(ge=0, le=2**63 - 1)
    quick: bool
    robust_ascent_version: str | None = None


def load_run_file(path: str | Path) -> tuple[Config, Study, Settings]:
    """Model, study and settings of a run.toml, validated as strictly as their own files."""
    file = Path(path)
    source = f"run file {printable(str(file))}"
    data = read_toml(file, source)
    missing = [k for k in ("reproduce", "config", "study") if k not in data]
    if missing:
        raise ConfigError(f"{source}: not a run file (missing {', '.join(missing)})")
    if not all(isinstance(data[k], dict) for k in ("reproduce", "config", "study")):
        raise ConfigError(f"{source}: reproduce, config and study must be tables")
    reject_non_finite(data, source)
    numerics = data["config"].get("numerics")
    if isinstance(numerics, dict):
        # run files written before numerics.method existed were flown with fixed-step RK4
        numerics.setdefault("method", "rk4")
    parsed: dict[str, Any] = {}
    for table, model in (("config", Config), ("study", Study), ("reproduce", _RunSettings)):
        try:
            parsed[table] = model.model_validate(data[table])
        except ValidationError as exc:
            raise ConfigError(f"{source}: [{table}] "
                              f"{describe_validation_error(exc, model=model)}") \
                from None
    config, study, run = parsed["config"], parsed["study"], parsed["reproduce"]
    settings = Settings(samples=run.samples, seed=run.seed, quick=run.quick)
    return config, study, settings
