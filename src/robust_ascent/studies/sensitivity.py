"""Global sensitivity: Sobol first-order and total indices of each uncertain parameter.

Sampling and estimation are SALib's (Herman and Usher, "SALib: an open-source Python library
for sensitivity analysis", JOSS 2017): Saltelli's scheme on a scrambled Sobol sequence
(``SALib.sample.sobol``, N (d + 2) points without second-order terms, deterministic for the
seed) and the Saltelli/Jansen estimators with bootstrap confidence intervals
(``SALib.analyze.sobol``; Saltelli et al., "Variance based sensitivity analysis of model
output", Comput. Phys. Commun. 181, 2010). The points are drawn on the unit cube and mapped
through each parameter's inverse CDF (``uncertainty.factors_from_uniform``), so the indices
are those of the configured distributions. Flights run through the Monte Carlo executors.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robust_ascent.config.models import Config, Tolerances
from robust_ascent.data.aero_tables import load_aero_table
from robust_ascent.errors import ArgumentError, ConfigError
from robust_ascent.executors import make_executor
from robust_ascent.guidance import law_of
from robust_ascent.jsonable import strict_json
from robust_ascent.simulate import simulate
from robust_ascent.studies.montecarlo import FlownChunks, fly_samples
from robust_ascent.uncertainty import dimensions, dispersed_inputs, factors_from_uniform

MAX_BASE_SAMPLES = 1 << 20
BOOTSTRAP_RESAMPLES = 100


def saltelli_uniforms(n_dims: int, base_samples: int, seed: int) -> np.ndarray:
    """Saltelli's points on [0, 1)^d: base_samples (d + 2) rows (no second-order terms)."""
    # deferred: SALib loads only for a sensitivity run
    from SALib.sample import sobol as sobol_sample

    problem = {"num_vars": n_dims, "names": [f"x{i}" for i in range(n_dims)],
               "bounds": [[0.0, 1.0]] * n_dims}
    return np.asarray(sobol_sample.sample(problem, base_samples, calc_second_order=False,
                                          seed=seed))


def sobol_indices(names: Sequence[str], values: np.ndarray, seed: int) -> dict[str, Any]:
    """S1, ST and their 95 % bootstrap half-widths of one output over Saltelli's points."""
    # deferred: SALib loads only for a sensitivity run
    from SALib.analyze import sobol as sobol_analyze

    problem = {"num_vars": len(names), "names": list(names),
               "bounds": [[0.0, 1.0]] * len(names)}
    y = np.asarray(values, dtype=float)
    if np.nanstd(y) == 0.0:  # a constant output has no variance to apportion
        zero = dict.fromkeys(names, 0.0)
        return {"S1": zero, "S1_conf": zero, "ST": zero, "ST_conf": zero, "variance": 0.0}
    # SALib reads a seed of 0 as "no seed" (``if seed:``) and then draws its bootstrap from
    # numpy's global generator; seed + 1 keeps the intervals reproducible for seed 0 too
    with warnings.catch_warnings():
        # an output that does not vary (all samples equal) gets NaN indices; SALib also warns
        warnings.filterwarnings("ignore", message="Constant values encountered")
        result = sobol_analyze.analyze(problem, y, calc_second_order=False,
                                       num_resamples=BOOTSTRAP_RESAMPLES, seed=seed + 1)
    out: dict[str, Any] = {key: {n: float(v) for n, v in zip(names, result[key], strict=True)}
                           for key in ("S1", "S1_conf", "ST", "ST_conf")}
    out["variance"] = float(np.var(y))
    return out


WIDE_INTERVAL = 0.25
"""A 95 % half-width (a quarter of the indices' range, 0 to 1) above which the indices say
little (N = 256 on the paper's vehicle: +-0.17 to 0.23; N = 8: up to +-1)."""
NOISE_FLOOR = 0.01
"""How far an index may stray past a bound it cannot cross (S1 <= ST, S >= 0) before the
result says so: the estimators' own rounding at large N is far below it."""


@dataclass(frozen=True)
class SensitivityResult:
    """Sobol indices of each output; ``as_json()`` is ``ascent sensitivity --json``."""

    law: str
    design: dict[str, float]
    parameters: tuple[str, ...]
    base_samples: int
    trajectories: int
    seed: int
    outputs: dict[str, dict[str, Any]]
    wall_time_s: float
    failed: int
    extra: dict[str, Any] = field(default_factory=dict)

    def dominant(self, output: str) -> str:
        """The parameter with the largest total index for ``output``."""
        total = self.outputs[output]["ST"]
        return max(total, key=lambda n: total[n])

    def dominance_resolved(self, output: str) -> bool:
        """True when the dominant parameter's total index exceeds every other's beyond their
        95 % intervals (ST - conf of the first above ST + conf of each other)."""
        data = self.outputs[output]
        total, conf = data["ST"], data["ST_conf"]
        first = self.dominant(output)
        return all(total[first] - conf[first] > total[n] + conf[n] for n in total if n != first)

    def warnings(self, output: str) -> list[str]:
        """What makes ``output``'s indices unreliable: intervals too wide to rank with,
        first-order indices above total ones or negative (impossible but for sampling
        noise), a dominant parameter not told apart from the next. Empty when none."""
        data = self.outputs[output]
        found = []
        widest = max(max(data["S1_conf"].values()), max(data["ST_conf"].values()))
        if widest > WIDE_INTERVAL:
            found.append(f"95 % intervals up to +-{widest:.2f}: the indices are not known "
                         f"to better than that at N = {self.base_samples}")
        above = [n for n in self.parameters
                 if data["S1"][n] > data["ST"][n] + NOISE_FLOOR]
        if above:
            found.append(f"first-order above total index for {', '.join(above)} "
                         "(sampling noise)")
        negative = [n for n in self.parameters
                    if min(data["S1"][n], data["ST"][n]) < -NOISE_FLOOR]
        if negative:
            found.append(f"negative index for {', '.join(negative)} (sampling noise)")
        if not self.dominance_resolved(output):
            found.append(f"{self.dominant(output)} is not told apart from the next parameter "
                         "within the 95 % intervals")
        return found

    def as_json(self) -> dict[str, Any]:

        return strict_json({
            "law": self.law, "design": self.design, "parameters": list(self.parameters),
            "samples": self.base_samples, "trajectories": self.trajectories,
            "seed": self.seed, "failed": self.failed, "wall_time_s": self.wall_time_s,
            "dominant": {name: self.dominant(name) for name in self.outputs},
            "dominance_resolved": {name: self.dominance_resolved(name)
                                   for name in self.outputs},
            "warnings": {name: self.warnings(name) for name in self.outputs},
            "outputs": self.outputs})


def run_sensitivity(
    config: Config,
    design: Sequence[float] | None = None,
    *,
    samples: int = 1024,
    seed: int = 0,
    executor: str = "threads",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk_size: int = 10_000,
    tolerances: Tolerances | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SensitivityResult:
    """Sobol indices of the final altitude, speed and flight-path angle (target frame), mass
    and, for a law with a cut-off, the success indicator and the propellant left.

    ``samples`` is Saltelli's base N (a power of 2 keeps the Sobol sequence balanced); the
    run flies N (d + 2) trajectories. Outputs of flights that crash, stall or diverge are
    replaced by the mean of the others (their count is ``failed``), so that the estimators
    see a complete sample.
    """
    if not 2 <= samples <= MAX_BASE_SAMPLES:
        raise ArgumentError("samples", f"{samples}: must be within 2-{MAX_BASE_SAMPLES:,}")
    if samples & (samples - 1):
        raise ArgumentError("samples", f"{samples}: give a power of 2 (Saltelli's points come "
                          "from a Sobol sequence, balanced only at powers of 2)")
    if seed < 0:
        raise ArgumentError("seed", f"{seed}: must be a non-negative integer")
    if chunk_size < 1:
        raise ArgumentError("chunk_size", f"{chunk_size}: must be at least 1")
    law = law_of(config)
    answer = law.flight(law.basic_design(config) if design is None else design, config)
    row = answer.designs
    dims = dimensions(config)
    if not dims:
        raise ConfigError("the configuration has no uncertain parameters")
    names = tuple(d.parameter.name if d.parameter.shared else d.label for d in dims)
    factors = factors_from_uniform(config, saltelli_uniforms(len(dims), samples, seed))
    aero_table = load_aero_table(config.vehicle.aerodynamics.table)
    design_tuple = tuple(float(v) for v in row[0])
    total = len(factors)

    def chunks() -> Iterator[tuple[Any, ...]]:
        for a in range(0, total, chunk_size):
            yield (config, design_tuple, factors[a:a + chunk_size], aero_table)

    begin = time.perf_counter()
    chunks_flown = FlownChunks()
    with make_executor(executor, workers, scheduler) as pool:
        for chunk in pool.map_ordered(fly_samples, chunks()):
            chunks_flown.add(chunk)
            if progress is not None:
                progress(chunks_flown.count, total)
    result, left = chunks_flown.result(config, law, design_tuple)
    target = config.target
    frame = target.velocity_frame
    flown = result.completed | result.depleted
    outputs = {
        "altitude_m": result.altitude_m,
        "speed_mps": result.speed_in(frame),
        "flight_path_angle_deg": result.flight_path_angle_in(frame),
        "mass_kg": result.mass_kg,
    }
    if answer.has_cutoff:  # reliability outputs
        outputs["success"] = result.reached(
            config.target, tolerances or config.mission.tolerances).astype(float)
        outputs["propellant_left_kg"] = left
    indices = {}
    for name, values in outputs.items():
        y = np.where(flown, values, np.nan)
        fill = float(np.nanmean(y)) if np.any(np.isfinite(y)) else 0.0
        y = np.where(np.isfinite(y), y, fill)
        indices[name] = sobol_indices(names, y, seed)
    return SensitivityResult(
        law=law.name, design=law.design_dict(row[0]), parameters=names,
        base_samples=samples, trajectories=total, seed=seed, outputs=indices,
        wall_time_s=time.perf_counter() - begin, failed=int(np.count_nonzero(~flown)))


def one_at_a_time_spread(config: Config, design: Sequence[float], parameter: int,
                         sigmas: float = 1.0) -> dict[str, float]:
    """Change of each output when one parameter moves from -sigmas to +sigmas (the others
    nominal): a screening check of the Sobol ranking."""
    law = law_of(config)
    row = law.as_designs(design)
    dims = dimensions(config)
    z = math.erf(sigmas / math.sqrt(2.0)) * 0.5
    u = np.full((2, len(dims)), 0.5)
    u[:, parameter] = [0.5 - z, 0.5 + z]
    inputs = dispersed_inputs(config, factors_from_uniform(config, u))
    result = simulate(config, np.repeat(row, 2, axis=0), elements=inputs.elements,
                      aero_scale=inputs.aero_scale)
    frame = config.target.velocity_frame
    return {"altitude_m": float(np.ptp(result.altitude_m)),
            "speed_mps": float(np.ptp(result.speed_in(frame))),
            "mass_kg": float(np.ptp(result.mass_kg))}
