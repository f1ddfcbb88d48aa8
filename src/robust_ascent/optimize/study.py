"""The study configuration (TOML): what to optimise and how; defaults are the paper's.

Bounds x_L = [100, 300, 20], x_U = [200, 400, 30] (eq. 16); GA population 50, 100
generations, crossover probability 0.8, mutation probability 0.05; robust weights k1 = 1e3,
k2 = 1e-4 with m_f in tonnes and sigma_f in metres (the units that make the two terms
comparable; docs/model.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from robust_ascent.config.io import describe_validation_error, printable, read_toml
from robust_ascent.config.models import Tolerances
from robust_ascent.errors import ConfigError

if TYPE_CHECKING:
    from robust_ascent.config.models import Config
    from robust_ascent.guidance import GuidanceLaw


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


class Bounds(_Strict):
    """Lower and upper bounds of the design vector, in the order of the guidance law's design
    names; for the paper's law x = [t1_s, tf_s, theta1_deg] with the paper's bounds (eq. 16).
    Without a bounds table each law's default bounds apply (robust_ascent.guidance)."""

    lower: tuple[float, ...] = Field((100.0, 300.0, 20.0), strict=False, min_length=1)
    upper: tuple[float, ...] = Field((200.0, 400.0, 30.0), strict=False, min_length=1)

    @model_validator(mode="after")
    def _ordered(self) -> Bounds:
        if len(self.lower) != len(self.upper):
            raise ValueError(f"lower has {len(self.lower)} values, upper {len(self.upper)}: "
                             "give one pair per design variable")
        for i, (lo, hi) in enumerate(zip(self.lower, self.upper, strict=True)):
            if not lo < hi:
                raise ValueError(f"lower[{i}] = {lo:g} >= upper[{i}] = {hi:g}: "
                                 "did you swap the bounds?")
        return self


class Constraints(_Strict):
    """'feasibility' ranks feasible designs first, infeasible ones by their summed normalised
    violation (Deb's rules, pymoo's constraint handling); 'penalty' adds
    penalty_weight x sum((miss_i / tolerance_i)^2) to the objective, like the paper."""

    handling: Literal["feasibility", "penalty"] = "feasibility"
    tolerances: Tolerances = Tolerances()
    penalty_weight: float = Field(1.0, gt=0, le=1e6)
    min_success_probability: float | None = Field(
        None, gt=0, lt=1, description="chance constraint of reliability-based design: "
        "P(success) over the samples >= this (robust and pareto modes)")
    max_dynamic_pressure_kpa: float | None = Field(
        None, gt=0, le=1e4, description="load constraint: the nominal flight's largest q "
        "at most this, kPa")
    max_q_alpha_kpa_deg: float | None = Field(
        None, gt=0, le=1e6, description="load constraint: the nominal flight's largest "
        "q |alpha| at most this, kPa deg")
    max_attitude_rate_dps: float | None = Field(
        None, gt=0, le=1e3, description="attitude constraint: the nominal flight's largest "
        "pitch rate at most this, deg/s (its open-loop arc's, and guidance's)")

    def load_limits(self) -> tuple[tuple[int, float], ...]:
        """(column of Evaluation.nominal_loads, limit) of each load constraint set."""
        limits = (self.max_dynamic_pressure_kpa, self.max_q_alpha_kpa_deg,
                  self.max_attitude_rate_dps)
        return tuple((j, limit) for j, limit in enumerate(limits) if limit is not None)


SIGMA_QUANTITIES = ("altitude_m", "speed_mps", "flight_path_angle_deg", "mass_kg",
                    "propellant_left_kg")


class Robust(_Strict):
    """The robust objective. 'eq15' (the paper's): minimise k1 / m_f + k2 sigma_f, m_f in
    tonnes, sigma_f the spread of ``sigma_of`` (the final altitude in metres by default);
    'mass_margin': maximise mean(m_f) - mass_sigmas sigma(m_f) over the samples, in tonnes;
    'success': maximise P(success) (ok within the tolerances), then the mean mass."""

    objective: Literal["eq15", "mass_margin", "success"] = "eq15"
    sigma_of: Literal["altitude_m", "speed_mps", "flight_path_angle_deg", "mass_kg",
                      "propellant_left_kg"] = "altitude_m"
    mass_sigmas: float = Field(3.0, ge=0, le=10)
    k1: float = Field(1e3, ge=0, le=1e12)
    k2: float = Field(1e-4, ge=0, le=1e12)
    samples: int = Field(100, ge=2, le=100_000)
    sampler: Literal["mc", "lhs", "sobol"] = "mc"
    common_random_numbers: bool = Field(
        True, description="one sample set for every design of the run (the objective is then "
        "a deterministic function); false redraws the samples each generation")


class Algorithm(_Strict):
    """GA settings. The binary GA: bits_per_variable bits per design variable, two-point
    crossover with probability crossover_probability, bit-flip mutation of every bit of
    every offspring with probability mutation_probability, binary tournament selection, and
    (mu + lambda) survival, so the best design is never lost."""

    population: int = Field(50, ge=4, le=10_000)
    generations: int = Field(100, ge=1, le=100_000)
    crossover_probability: float = Field(0.8, ge=0, le=1)
    mutation_probability: float = Field(0.05, ge=0, le=1)
    bits_per_variable: int = Field(16, ge=4, le=30)
    polish_evaluations: int = Field(
        2000, ge=10, le=1_000_000, description="designs the polish after the run (--polish: a "
        "batched pattern search) flies at most, each with the study's samples")


class Study(_Strict):
    bounds: Bounds | None = None
    constraints: Constraints = Constraints()
    robust: Robust = Robust()
    algorithm: Algorithm = Algorithm()
    mass_statistic: Literal["nominal", "mean"] = Field(
        "nominal", description="m_f of the nominal vehicle, or its mean over the samples")
    seed: int = Field(0, ge=0, description="random seed of the GA and of the uncertainty "
                      "samples: the same seed gives the same run")


def study_bounds(study: Study, law: GuidanceLaw) -> tuple[np.ndarray, np.ndarray]:
    """The study's bounds, or the law's defaults where the study gives none."""
    lower, upper = ((study.bounds.lower, study.bounds.upper) if study.bounds is not None
                    else law.default_bounds())
    return np.array(lower, dtype=float), np.array(upper, dtype=float)


def check_bounds_fly(study: Study, config: Config, law: GuidanceLaw,
                     source: str = "study") -> None:
    """Every design within the bounds must be one the law can fly; else a one-line error."""
    if not law.variables:
        raise ConfigError(f"{source}: law '{law.name}' has no design variables to optimise; "
                          "fly it with simulate or montecarlo, or choose another law")
    lower, upper = study_bounds(study, law)
    problem = law.check_bounds(tuple(lower), tuple(upper), config)
    if problem is not None:
        raise ConfigError(f"{source}: {problem}")


def load_study(path: str | Path | None = None) -> Study:
    """A study file, or the defaults (the paper's) for ``None``; one-line ConfigError."""
    if path is None:
        return Study()
    file = Path(path)
    data = read_toml(file, f"study file {file}")
    try:
        return Study.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{printable(str(file))}: "
                          f"{describe_validation_error(exc, 'ascent study show', model=Study)}") \
            from None
