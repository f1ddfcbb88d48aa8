"""Monte Carlo dispersion analysis (the paper's Fig. 4): fly one design under N samples of
the uncertainty model, and summarise the terminal states (eq. 13-14 and more).

A run given a ``keep`` folder stores each chunk as it finishes (studies.chunks.ChunkStore:
one ``.npz`` of plain arrays a chunk, written atomically, and ``run.json`` naming the run),
so that a run cut short by Ctrl-C, a kill or a full disk loses at most the chunks in flight;
the same run given the same folder again flies only the chunks missing there. A chunk's
samples are drawn from the seed and the chunk's place alone, so a resumed run gives the
numbers of an uninterrupted one, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from robust_ascent import derived
from robust_ascent.config.models import Config, Tolerances
from robust_ascent.data.aero_tables import AeroTable, load_aero_table
from robust_ascent.errors import ArgumentError
from robust_ascent.executors import make_executor
from robust_ascent.guidance import GuidanceLaw, law_of
from robust_ascent.jsonable import strict_json
from robust_ascent.physics.state import ALTITUDE, MASS
from robust_ascent.plan import compile_plan, run_kernel, with_derived
from robust_ascent.simulate import (
    COMPLETED,
    COMPLETED_NAMES,
    GuidanceDiagnostics,
    LoadDiagnostics,
    SimulationResult,
    TrajectoryHistory,
    simulate,
    terminal_result,
)
from robust_ascent.studies.chunks import Chunk, ChunkStore, run_identity
from robust_ascent.studies.reliability import (
    DEFAULT_CONFIDENCE,
    DEFAULT_PROBABILITY,
    reserve_statistics,
    samples_for_confidence,
    search_payload_capability,
    wilson_interval,
)
from robust_ascent.uncertainty import SAMPLERS, dimensions, dispersed_inputs, sample_factors

DEFAULT_CHUNK = 10_000
MAX_SAMPLES = 20_000_000
STOP_CHECK_EVERY = 1000
PERCENTILES = (5, 50, 95)
MAX_DRAWN_TRAJECTORIES = 200
"""Sample trajectories a dispersion figure draws at most (the paper's Figures 6-9)."""


@dataclass(frozen=True)
class MonteCarloResult:
    """Terminal states of every sample, their factors, the nominal flight and the summary."""

    design: tuple[float, ...]  # in the order of law.design_names
    samples: int
    sampler: str
    seed: int
    executor: str
    workers: int
    factors: np.ndarray  # (N, d)
    factor_labels: tuple[str, ...]
    result: SimulationResult
    nominal: SimulationResult
    clipped_samples: int
    wall_time_s: float
    stopped_early: bool
    summary: dict[str, Any] = field(default_factory=dict)
    propellant_left_kg: np.ndarray | None = None  # (N,) aboard at the end of flight
    tolerances: Tolerances = field(default_factory=Tolerances)  # what "reached" allows
    reached: np.ndarray | None = None  # (N,) bool: completed within the tolerances
    misses: np.ndarray | None = None  # (N, 3): h_f - h* (m), V_f - V* (m/s), gamma_f - gamma*
    # (deg), speed and angle in the target's velocity frame (SimulationResult.target_misses)

    @property
    def law(self) -> GuidanceLaw:
        return self.result.law

    @property
    def failed(self) -> int:
        return int(np.count_nonzero(~self.result.completed))


@dataclass(frozen=True)
class DrawnHistories:
    """Time histories of a Monte Carlo run, for figures like the paper's 6-9: the nominal
    flight and the first samples (at most MAX_DRAWN_TRAJECTORIES), flown again with the run's
    own factors."""

    nominal: TrajectoryHistory
    samples: tuple[TrajectoryHistory, ...]  # of samples 0, 1, ... of the run


def drawn_histories(mc: MonteCarloResult, config: Config,
                    limit: int = MAX_DRAWN_TRAJECTORIES) -> DrawnHistories:
    """The nominal history and those of the first ``limit`` samples of ``mc`` (flown with
    ``config``, the run's configuration, and the run's factors: the same flights)."""
    n = min(mc.samples, limit)
    inputs = dispersed_inputs(config, mc.factors[:n])
    again = simulate(config, np.repeat([mc.design], n, axis=0), elements=inputs.elements,
                     aero_scale=inputs.aero_scale, history=True)
    nominal = simulate(config, [mc.design], history=True)
    assert again.histories is not None and nominal.histories is not None
    return DrawnHistories(nominal=nominal.histories[0], samples=again.histories)


def factor_names(config: Config) -> list[str]:
    """Each factor's name as a column's: the uncertain parameter's name, with its target and
    element where it is not shared ('thrust_thrust_0' for thrust[0])."""
    names = []
    for d in dimensions(config):
        text = d.parameter.name if d.parameter.shared else d.label
        names.append(re.sub(r"[^0-9a-zA-Z]+", "_", text).strip("_").lower())
    return names


def fly_samples(config: Config, design: tuple[float, ...], factors: np.ndarray,
                aero_table: AeroTable, outputs: tuple[str, ...] = (), *,
                threads: int | None = None) -> Chunk:
    """Fly one chunk of samples: (final states (n, 7), final times, status codes, propellant
    left aboard, guidance diagnostics (n, 5), loads (n, 6), the derived ``outputs`` (n, m):
    see studies.chunks.Chunk).

    A top-level function so that worker processes and Dask workers can run it. It receives the
    chunk's factors and the aerodynamic table itself, so a remote worker needs no files.
    """
    inputs = dispersed_inputs(config, factors)
    designs = np.repeat(law_of(config).as_designs(design), len(factors), axis=0)
    plan = compile_plan(config, designs, elements=inputs.elements, aero_scale=inputs.aero_scale,
                        aero_table=aero_table)
    if derived.needs_kernel(outputs):
        plan = with_derived(plan)
    out = run_kernel(plan, threads=threads)
    return (out.final, out.final_time, out.status,
            plan.propellant_left_kg(out.final_time, out.final[:, MASS]),
            GuidanceDiagnostics.from_state(out.gstate).columns(),
            LoadDiagnostics.from_outputs(out.loads, out.gstate, plan.law.closed_loop).columns(),
            derived.columns(outputs, config, plan, out))



class FlownChunks:
    """The chunks of a dispersed run in sample order, as ``fly_samples`` returns them."""

    def __init__(self) -> None:
        self._chunks: list[Chunk] = []
        self.count = 0

    def add(self, chunk: Chunk) -> None:
        self._chunks.append(chunk)
        self.count += len(chunk[2])

    def _joined(self, column: int, n: int | None) -> np.ndarray:
        return np.concatenate([chunk[column] for chunk in self._chunks])[:n]

    def altitude_m(self, n: int) -> np.ndarray:
        return self._joined(0, n)[:, ALTITUDE]

    def status(self, n: int) -> np.ndarray:
        return self._joined(2, n)

    def result(self, config: Config, law: GuidanceLaw, design: Sequence[float],
               n: int | None = None, outputs: tuple[str, ...] = (),
               ) -> tuple[SimulationResult, np.ndarray]:
        """The terminal result of the first n samples (all by default), with a guided law's
        cycle diagnostics and the derived ``outputs``, and their propellant left aboard."""
        final, final_time, status, left, guidance, loads, values = (self._joined(k, n)
                                                                    for k in range(7))
        designs = np.repeat(law.as_designs(design), len(status), axis=0)
        diagnostics = GuidanceDiagnostics.from_columns(guidance) if law.closed_loop else None
        table = derived.as_table(outputs, config, values) if outputs else None
        return terminal_result(designs, final, final_time, status, config, law=law,
                               guidance=diagnostics, loads=LoadDiagnostics.from_columns(loads),
                               derived=table), left


def stop_checkpoints(samples: int) -> list[int]:
    """Sample counts at which the optional stop rule looks: every 1000 samples up to 20 000,
    then every 1000 x floor(n / 10 000) (about every 10 %), all below ``samples``.
    They depend on nothing but the count, so a stop is the same for any chunk size."""
    points, n = [], STOP_CHECK_EVERY
    while n < samples:
        points.append(n)
        n += STOP_CHECK_EVERY * max(1, n // 10_000)
    return points


def run_montecarlo(
    config: Config,
    design: Sequence[float] | None = None,
    *,
    samples: int = 1000,
    sampler: str = "mc",
    seed: int = 0,
    executor: str = "threads",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk_size: int = DEFAULT_CHUNK,
    stop_ci_width_m: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    tolerances: Tolerances | None = None,
    probability: float = DEFAULT_PROBABILITY,
    payload_search: bool = False,
    keep: str | Path | None = None,
    outputs: Sequence[str] | str | None = None,
) -> MonteCarloResult:
    """Fly ``design`` (default: the law's basic design) under ``samples`` dispersions.

    The design is a row of the configuration's guidance law's variables. A sample succeeds
    when it flies to its end within ``tolerances`` (default: the mission's) of
    every target; the summary gives the fraction with its Wilson 95 % interval, and the
    reserve at ``probability``. ``payload_search`` adds the payload capability at that
    probability, found on the same samples (robust_ascent.studies.reliability). ``outputs``
    names derived per-sample outputs (robust_ascent.derived) for ``result.derived``.

    Samples run in chunks of ``chunk_size`` on the chosen executor. With ``stop_ci_width_m``
    the run ends at the first of ``stop_checkpoints`` where the 95 % interval of sigma(h_f)
    is narrower than that width, the same point whatever the chunk size or executor.
    ``progress(done, total)`` is called as chunks complete.

    ``keep``: a folder where each chunk is stored as it finishes (ChunkStore). Given the
    folder of an earlier run with the same settings, the chunks found there are not flown
    again; a folder of another run is refused (ConfigError). The result is the same, bit for
    bit, however often the run was stopped and resumed, and on whichever executor; the
    caller removes the folder (ChunkStore.remove) once the results are safe.
    """
    law = law_of(config)
    design = tuple(float(v) for v in (law.basic_design(config) if design is None
                                      else law.as_designs(design)[0]))
    _check_settings(samples, sampler, seed, chunk_size, stop_ci_width_m)
    names = derived.check_outputs(outputs)
    if not 0.0 < probability < 1.0:
        raise ArgumentError("probability", f"{probability}: must lie strictly between 0 and 1")
    tolerances = tolerances or config.mission.tolerances
    nominal = simulate(config, [design])  # validates the design before any work
    aero_table = load_aero_table(config.vehicle.aerodynamics.table)
    lhs = sample_factors(config, "lhs", seed, 0, samples, samples) if sampler == "lhs" else None
    spans = [(a, min(a + chunk_size, samples)) for a in range(0, samples, chunk_size)]
    store: ChunkStore | None = None
    if keep is not None:
        store = ChunkStore(keep, run_identity(
            config, design, aero_table, samples=samples, sampler=sampler, seed=seed,
            chunk_size=chunk_size, stop_ci_width_m=stop_ci_width_m, tolerances=tolerances,
            probability=probability, payload_search=payload_search, outputs=names), config)
    stored = store.open(spans) if store is not None else {}

    missing = [(a, b) for a, b in spans if a not in stored]  # not kept by an earlier run

    def chunks() -> Iterator[tuple[Any, ...]]:
        for a, b in missing:
            factors = lhs[a:b] if lhs is not None else sample_factors(config, sampler, seed, a, b)
            yield (config, design, factors, aero_table, names)

    checkpoints = deque(stop_checkpoints(samples) if stop_ci_width_m is not None else [])
    begin = time.perf_counter()
    flown = FlownChunks()
    stop_at: int | None = None
    with make_executor(executor, workers, scheduler) as pool:
        flying = pool.map_ordered(fly_samples, chunks())
        try:
            for a, _ in spans:
                chunk = stored.pop(a, None)
                if chunk is None:
                    chunk = next(flying)
                    if store is not None:
                        store.save(a, chunk)
                flown.add(chunk)
                done = flown.count
                if progress is not None:
                    progress(done, samples)
                while checkpoints and checkpoints[0] <= done and stop_ci_width_m is not None:
                    point = checkpoints.popleft()
                    h = flown.altitude_m(point)
                    ok = np.isin(flown.status(point), COMPLETED)
                    low, high = std_confidence_interval(h[ok])
                    if high - low < stop_ci_width_m:
                        stop_at = point
                        break
                if stop_at is not None:
                    break
        finally:
            # an early stop or an error: the executor drops the chunks still in flight
            getattr(flying, "close", lambda: None)()
        name, used_workers = pool.name, pool.workers
    wall = time.perf_counter() - begin
    n = stop_at if stop_at is not None else flown.count
    result, left = flown.result(config, law, design, n, names)
    factors = lhs if lhs is not None else sample_factors(config, sampler, seed, 0, n)
    inputs = dispersed_inputs(config, factors[:n])
    mc = MonteCarloResult(
        design=design,
        samples=n, sampler=sampler, seed=seed, executor=name, workers=used_workers,
        factors=factors[:n], factor_labels=tuple(d.label for d in dimensions(config)),
        result=result, nominal=nominal,
        clipped_samples=inputs.clipped,
        wall_time_s=wall, stopped_early=stop_at is not None,
        propellant_left_kg=left, tolerances=tolerances,
        reached=result.reached(config.target, tolerances),
        misses=result.target_misses(config.target),
    )
    summary = summarize(mc, config, tolerances, probability)
    if payload_search:
        capability = search_payload_capability(config, design, factors[:n], tolerances,
                                               probability, threads=workers)
        summary["payload_capability_kg"] = (capability.payload_kg
                                            if math.isfinite(capability.payload_kg) else None)
        summary["payload_capability"] = strict_json(capability.as_json())
    return dataclasses.replace(mc, summary=summary)


def _check_settings(samples: int, sampler: str, seed: int, chunk_size: int,
                    stop_ci_width_m: float | None) -> None:
    if not 2 <= samples <= MAX_SAMPLES:
        raise ArgumentError("samples", f"{samples}: must be within 2-{MAX_SAMPLES:,} (every "
                          "result is kept in memory, about 0.4 kB a sample)")
    if sampler not in SAMPLERS:
        raise ArgumentError("sampler", f"{sampler}: choose one of {', '.join(SAMPLERS)}")
    if seed < 0:
        raise ArgumentError("seed", f"{seed}: must be a non-negative integer")
    if chunk_size < 1:
        raise ArgumentError("chunk_size", f"{chunk_size}: must be at least 1")
    if stop_ci_width_m is not None:
        if not (stop_ci_width_m > 0 and math.isfinite(stop_ci_width_m)):
            raise ArgumentError("stop_ci_width_m",
                                f"{stop_ci_width_m}: must be a positive number")
        if sampler == "lhs":
            raise ArgumentError("stop_ci_width_m", "needs {sampler} mc or sobol: a Latin "
                                "hypercube is only balanced over all its samples", ("sampler",))


def std_confidence_interval(values: np.ndarray, level: float = 0.95) -> tuple[float, float]:
    """Interval for the standard deviation of eq. (14), robust to non-normal data.

    Large-sample interval on ln(s^2) with the sample kurtosis k:
    se(ln s^2) = sqrt((k - (n - 3) / (n - 1)) / n); for normal data (k = 3) it reduces to the
    familiar sqrt(2 / n). The altitude dispersions here are skewed, so the chi-square interval,
    which assumes normality, would be too narrow.
    """
    x = np.asarray(values, dtype=float)
    n = x.size
    if n < 4:
        return (math.nan, math.nan)
    centred = x - x.mean()
    var = float(np.mean(centred**2))
    if var == 0.0:
        return (0.0, 0.0)
    kurtosis = float(np.mean(centred**4)) / var**2
    se = math.sqrt(max(kurtosis - (n - 3) / (n - 1), 1e-12) / n)
    z = float(stats.norm.ppf(0.5 + level / 2))
    s = math.sqrt(var)
    return (s * math.exp(-z * se / 2), s * math.exp(z * se / 2))


def quantities(
    config: Config, result: SimulationResult
) -> dict[str, tuple[np.ndarray, float | np.ndarray | None]]:
    """Terminal quantities and their targets; speed and flight-path angle in the target frame.
    An orbit target's perigee and apogee are its own; where its injection point is free, the
    targets of h, V and gamma are the orbit's state at each flight's injection point
    (``SimulationResult.aim``, one per trajectory)."""
    target = config.target
    frame = target.velocity_frame
    orbit = config.mission.target.orbit
    if orbit is not None:
        r_p, r_a = orbit.radii_m(config.earth.radius_m)
        perigee_km, apogee_km = ((r_p - config.earth.radius_m) / 1e3,
                                 (r_a - config.earth.radius_m) / 1e3)
    else:
        perigee_km = apogee_km = target.altitude_m / 1e3
    aim = result.aim
    goals: tuple[float | np.ndarray, ...] = (
        (target.altitude_m, target.speed_mps, target.flight_path_angle_deg) if aim is None
        else (aim[:, 0], aim[:, 1], aim[:, 2]))
    return {
        "altitude_m": (result.altitude_m, goals[0]),
        "speed_mps": (result.speed_in(frame), goals[1]),
        "flight_path_angle_deg": (result.flight_path_angle_in(frame), goals[2]),
        "mass_kg": (result.mass_kg, None),
        "perigee_altitude_km": (result.perigee_altitude_km, perigee_km),
        "apogee_altitude_km": (result.apogee_altitude_km, apogee_km),
    }


def _where(goal: float | np.ndarray | None, mask: np.ndarray) -> float | np.ndarray | None:
    """A quantity's target for the samples of ``mask`` (one per sample, or one for all)."""
    return goal[mask] if isinstance(goal, np.ndarray) else goal


def describe(values: np.ndarray, target: float | np.ndarray | None) -> dict[str, Any]:
    """mean, std (eq. 13-14, population), mean |x - target|, p05/p50/p95, min, max; the
    target is one value, or one per value."""
    x = np.asarray(values, dtype=float)
    finite = np.isfinite(x)
    target = _where(target, finite)
    x = x[finite]
    if x.size == 0:
        keys = ("mean", "std", "mean_abs_dev_from_target", "p05", "p50", "p95", "min", "max")
        return dict.fromkeys(keys)
    p05, p50, p95 = np.percentile(x, PERCENTILES)
    return {
        "mean": float(x.mean()),
        "std": float(x.std()),
        "mean_abs_dev_from_target": None if target is None else float(np.mean(np.abs(x - target))),
        "p05": float(p05),
        "p50": float(p50),
        "p95": float(p95),
        "min": float(x.min()),
        "max": float(x.max()),
    }


def summarize(mc: MonteCarloResult, config: Config,
              tolerances: Tolerances | None = None,
              probability: float = DEFAULT_PROBABILITY) -> dict[str, Any]:
    """The JSON summary of ``ascent montecarlo``; statistics over the samples that flew to
    their end of flight (``SimulationResult.completed``).

    ``success`` counts the samples that completed within ``tolerances`` of the targets, with
    the Wilson 95 % interval; ``reached`` gives the statistics over those samples alone;
    ``reserve`` the propellant left and the flight performance reserve at ``probability``
    (robust_ascent.studies.reliability).
    """
    tolerances = tolerances or config.mission.tolerances
    ok = mc.result.completed
    reached = mc.result.reached(config.target, tolerances)
    count = int(np.count_nonzero(reached))
    statuses = dict(sorted(mc.result.status_counts().items()))
    summary: dict[str, Any] = {
        "samples": mc.samples,
        "seed": mc.seed,
        "sampler": mc.sampler,
        "failed": int(np.count_nonzero(~ok)),
        "failed_by_status": {name: n for name, n in statuses.items()
                             if name not in COMPLETED_NAMES},
        "status": statuses,
        "law": mc.law.name,
        "design": mc.law.design_dict(mc.design),
        "velocity_frame": config.target.velocity_frame,
        "success": {"fraction": count / mc.samples,
                    "ci95": list(wilson_interval(count, mc.samples)),
                    "count": count,
                    "tolerances": tolerances.model_dump(),
                    "plane": mc.result.plane_misses is not None},
        "executor": mc.executor,
        "workers": mc.workers,
        "wall_time_s": mc.wall_time_s,
        "stopped_early": mc.stopped_early,
        "clipped_samples": mc.clipped_samples,
    }
    for name, (values, target) in quantities(config, mc.result).items():
        summary[name] = describe(values[ok], _where(target, ok))
    low, high = std_confidence_interval(mc.result.altitude_m[ok])
    summary["altitude_m"]["std_ci95"] = [low, high]
    if mc.propellant_left_kg is not None:
        summary["propellant_left_kg"] = describe(mc.propellant_left_kg[ok], None)
        flown = ok | mc.result.depleted  # a depleted flight has 0 left
        nominal_left = mc.nominal.propellant_left_kg
        summary["reserve"] = reserve_statistics(
            mc.propellant_left_kg[flown],
            float(nominal_left[0]) if nominal_left is not None else math.nan, probability)
    summary["samples_for_confidence"] = {
        "probability": probability, "confidence": DEFAULT_CONFIDENCE,
        "samples_with_no_failure": samples_for_confidence(probability, DEFAULT_CONFIDENCE)}
    summary["reached"] = {name: describe(values[reached], _where(target, reached))
                          for name, (values, target) in quantities(config, mc.result).items()
                          if name in ("altitude_m", "speed_mps", "flight_path_angle_deg")}
    depleted = mc.result.depleted
    if np.any(depleted):
        # the shortfall of the flights that ran dry before their cut-off
        summary["depleted"] = {name: describe(values[depleted], _where(target, depleted))
                               for name, (values, target) in quantities(config, mc.result).items()
                               if name in ("altitude_m", "speed_mps", "flight_path_angle_deg")}
    if mc.propellant_left_kg is not None:
        summary["reached"]["propellant_left_kg"] = describe(mc.propellant_left_kg[reached],
                                                            None)
    if mc.result.guidance is not None:
        summary["guidance"] = guidance_summary(mc.result.guidance)
    if mc.result.loads is not None:
        summary["loads"] = loads_summary(mc.result.loads, ok)
    if mc.result.derived:  # the derived outputs asked for, over the flights that ended
        summary["outputs"] = {name: describe(values[ok], None)
                              for name, values in mc.result.derived.items()}
    return strict_json(summary)


def loads_summary(loads: LoadDiagnostics, flown: np.ndarray) -> dict[str, Any]:
    """The largest loads and attitude motion over the samples that flew to their end of
    flight: each diagnostic's mean, 99th percentile and largest value."""
    out: dict[str, Any] = {}
    for name in LoadDiagnostics.NAMES:
        values = getattr(loads, name)[flown]
        out[name] = ({"mean": float(np.mean(values)), "p99": float(np.percentile(values, 99)),
                      "max": float(np.max(values))} if values.size else None)
    return out


def guidance_summary(diagnostics: GuidanceDiagnostics) -> dict[str, Any]:
    """How the guidance cycles went over the samples: how many flights had a clipped or an
    unconverged cycle, and the cycles' counts."""
    return {
        "flights_with_clipped_cycles": int(np.count_nonzero(diagnostics.clipped_cycles)),
        "flights_with_unconverged_cycles": int(np.count_nonzero(
            diagnostics.unconverged_cycles)),
        "cycles_mean": float(np.mean(diagnostics.cycles)) if diagnostics.cycles.size else None,
        "clipped_cycles_max": int(np.max(diagnostics.clipped_cycles, initial=0)),
        "unconverged_cycles_max": int(np.max(diagnostics.unconverged_cycles, initial=0)),
        "flights_with_held_cycles": int(np.count_nonzero(diagnostics.held_cycles)),
        "held_cycles_max": int(np.max(diagnostics.held_cycles, initial=0)),
    }

