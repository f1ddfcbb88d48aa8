"""Monte Carlo dispersion analysis (the paper's Fig. 4): fly one design under N samples of
the uncertainty model, and summarise the terminal states (eq. 13-14 and more).

A run given a ``keep`` folder stores each chunk as it finishes (ChunkStore: one ``.npz`` of
plain arrays a chunk, written atomically, and ``run.json`` naming the run), so that a run cut
short by Ctrl-C, a kill or a full disk loses at most the chunks in flight; the same run given
the same folder again flies only the chunks missing there. A chunk's samples are drawn from
the seed and the chunk's place alone, so a resumed run gives the numbers of an uninterrupted
one, bit for bit.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError
from scipy import stats

from robust_ascent.config import config_to_toml, parse_config
from robust_ascent.config.models import Config, Tolerances
from robust_ascent.data.aero_tables import AeroTable, load_aero_table
from robust_ascent.errors import ConfigError, RobustAscentError
from robust_ascent.executors import make_executor
from robust_ascent.guidance import GuidanceLaw, law_of
from robust_ascent.interrupts import sigint_deferred
from robust_ascent.jsonable import strict_json
from robust_ascent.physics.flight import Status
from robust_ascent.physics.state import ALTITUDE, MASS
from robust_ascent.plan import compile_plan, run_kernel
from robust_ascent.simulate import SimulationResult, TrajectoryHistory, simulate, terminal_result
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
RUN_FILE = "run.json"
"""The manifest of a folder of kept chunks: the run's identity and settings."""
CHUNK_FORMAT = 1
CHUNK_ARRAYS = ("final", "final_time", "status", "propellant_left_kg")
"""The arrays of a kept chunk, in the order fly_samples returns them."""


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
    reached: np.ndarray | None = None  # (N,) bool: ended ok within the tolerances
    misses: np.ndarray | None = None  # (N, 3): h_f - h* (m), V_f - V* (m/s), gamma_f - gamma*
    # (deg), speed and angle in the target's velocity frame (SimulationResult.target_misses)

    @property
    def law(self) -> GuidanceLaw:
        return self.result.law

    @property
    def failed(self) -> int:
        return int(np.count_nonzero(~self.result.ok))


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


def fly_samples(config: Config, design: tuple[float, ...], factors: np.ndarray,
                aero_table: AeroTable, *, threads: int | None = None,
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fly one chunk of samples: (final states (n, 7), final times, status codes, propellant
    left aboard).

    A top-level function so that worker processes and Dask workers can run it. It receives the
    chunk's factors and the aerodynamic table itself, so a remote worker needs no files.
    """
    inputs = dispersed_inputs(config, factors)
    designs = np.repeat(law_of(config).as_designs(design), len(factors), axis=0)
    plan = compile_plan(config, designs, elements=inputs.elements, aero_scale=inputs.aero_scale,
                        aero_table=aero_table)
    out = run_kernel(plan, threads=threads)
    return (out.final, out.final_time, out.status,
            plan.propellant_left_kg(out.final_time, out.final[:, MASS]))


Chunk = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class ChunkWriteError(RobustAscentError):
    """A finished chunk could not be stored (a full disk, a read-only folder): the chunks
    stored before it are kept, and the run can go on from them once the cause is gone."""

    def __init__(self, path: Path, reason: str, kept_samples: int, folder: Path) -> None:
        self.path, self.reason, self.kept_samples, self.folder = path, reason, kept_samples, folder
        super().__init__(f"cannot write {path} ({reason}): the {kept_samples} samples finished "
                         f"before it are kept in {folder}; free space, then run again with "
                         "the same folder to fly only the missing samples")


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _tool_version() -> str:
    try:
        return metadata.version("robust-ascent")
    except metadata.PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


def run_identity(config: Config, design: Sequence[float], aero_table: AeroTable, *,
                 samples: int, sampler: str, seed: int, chunk_size: int,
                 stop_ci_width_m: float | None, tolerances: Tolerances, probability: float,
                 payload_search: bool) -> dict[str, Any]:
    """Everything that determines a run's numbers, as JSON data: two runs with the same
    identity fly the same chunks and summarise them the same way."""
    table = b"".join(np.ascontiguousarray(a, dtype=np.float64).tobytes()
                     for a in (aero_table.mach, aero_table.alpha_deg, aero_table.cd,
                               aero_table.cl))
    return {
        "tool": "robust-ascent", "tool_version": _tool_version(), "format": CHUNK_FORMAT,
        "config_sha256": _sha256(config.model_dump_json().encode()),
        "aero_table_sha256": _sha256(table),
        "method": config.numerics.method,
        "law": law_of(config).name, "design": [float(v) for v in design],
        "samples": samples, "sampler": sampler, "seed": seed, "chunk_size": chunk_size,
        "stop_ci_width_m": stop_ci_width_m, "tolerances": tolerances.model_dump(),
        "probability": probability, "payload_search": payload_search,
    }


@dataclass(frozen=True)
class StoredRun:
    """The settings a folder of kept chunks records: ``run_montecarlo(config, **settings,
    keep=folder)`` goes on with that run."""

    config: Config
    settings: dict[str, Any]
    chunks: int  # chunk files found


def stored_run(folder: str | Path) -> StoredRun:
    """Read the run a folder of kept chunks belongs to (its run.json), to go on with it."""
    folder = Path(folder)
    path = folder / RUN_FILE
    try:
        data = json.loads(path.read_text())
        identity = data["identity"]
        config = parse_config(data["config_toml"], source=str(path))
        settings = {
            "design": tuple(float(v) for v in identity["design"]),
            "samples": int(identity["samples"]), "sampler": str(identity["sampler"]),
            "seed": int(identity["seed"]), "chunk_size": int(identity["chunk_size"]),
            "stop_ci_width_m": (None if identity["stop_ci_width_m"] is None
                                else float(identity["stop_ci_width_m"])),
            "tolerances": Tolerances(**identity["tolerances"]),
            "probability": float(identity["probability"]),
            "payload_search": bool(identity["payload_search"]),
        }
    except FileNotFoundError:
        raise ConfigError(f"{folder}: no {RUN_FILE} there: not a folder of kept Monte Carlo "
                          "chunks") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    except (ValueError, KeyError, TypeError, AttributeError, ValidationError):
        raise ConfigError(f"{path}: damaged, the run cannot go on from it: start it "
                          "again") from None
    return StoredRun(config, settings, len(list(folder.glob("chunk-*.npz"))))


class ChunkStore:
    """Finished chunks of one run in a folder: ``run.json`` (the run's identity and its
    configuration as TOML) and ``chunk-<first sample>.npz`` per chunk, plain arrays only
    (read with allow_pickle=False: loading one runs no code).

    Each file is written to a temporary name and renamed into place, so a file that exists
    is whole; a chunk whose file does not match the run (wrong size, another run's) is
    flown again.
    """

    def __init__(self, folder: str | Path, identity: dict[str, Any], config: Config) -> None:
        self.folder = Path(folder)
        self.identity = identity
        self.config = config
        self.key = _sha256(json.dumps(identity, sort_keys=True).encode())
        self.kept_samples = 0

    def open(self, spans: Sequence[tuple[int, int]]) -> dict[int, Chunk]:
        """Check (or record) the run's identity; the chunks already here, by first sample."""
        path = self.folder / RUN_FILE
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            if path.exists():
                self._check(path)
            else:
                self._write(path, lambda handle: handle.write(json.dumps(
                    {"identity": self.identity, "identity_sha256": self.key,
                     "config_toml": config_to_toml(self.config)}, indent=1).encode() + b"\n"))
        except OSError as exc:
            raise ChunkWriteError(Path(exc.filename or path), exc.strerror or str(exc),
                                  0, self.folder) from None
        for stray in self.folder.glob(".chunk-*"):  # a write cut short by a kill
            stray.unlink(missing_ok=True)
        found = {}
        for a, b in spans:
            chunk = self._load(a, b)
            if chunk is not None:
                found[a] = chunk
                self.kept_samples += b - a
        return found

    def _check(self, path: Path) -> None:
        try:
            theirs = json.loads(path.read_text())["identity"]
        except (OSError, ValueError, KeyError, TypeError):
            raise ConfigError(f"{path}: damaged: remove {self.folder} to start the run "
                              "afresh") from None
        if theirs == self.identity:
            return
        if not isinstance(theirs, dict):
            raise ConfigError(f"{path}: damaged: remove {self.folder} to start the run "
                              "afresh")
        key = next(k for k in sorted(set(theirs) | set(self.identity))
                   if theirs.get(k) != self.identity.get(k))
        raise ConfigError(f"{self.folder}: holds the chunks of another run ({key} "
                          f"{theirs.get(key)!r} there, {self.identity.get(key)!r} in this "
                          "one): go on with that run's own settings, or use another folder")

    def _name(self, a: int) -> Path:
        return self.folder / f"chunk-{a:09d}.npz"

    def _load(self, a: int, b: int) -> Chunk | None:
        try:
            with np.load(self._name(a), allow_pickle=False) as data:
                if str(data["run"]) != self.key:
                    return None
                chunk = tuple(np.array(data[name]) for name in CHUNK_ARRAYS)
        except (OSError, ValueError, KeyError, EOFError):
            return None  # missing or unreadable: fly it again
        final, final_time, status, left = chunk
        n = b - a
        if (final.shape != (n, 7) or any(x.shape != (n,) for x in chunk[1:])
                or final.dtype.kind != "f" or status.dtype.kind not in "iu"):
            return None
        return final, final_time, status, left

    def save(self, a: int, chunk: Chunk) -> None:
        """Store the chunk that starts at sample ``a`` (whole, or not at all)."""
        path = self._name(a)
        arrays = {"run": np.array(self.key), **dict(zip(CHUNK_ARRAYS, chunk, strict=True))}
        try:
            self._write(path, lambda handle: np.savez(handle, **arrays))  # type: ignore[arg-type]
        except OSError as exc:
            raise ChunkWriteError(path, exc.strerror or str(exc), self.kept_samples,
                                  self.folder) from None
        self.kept_samples += len(chunk[2])

    def _write(self, path: Path, write: Callable[[Any], Any]) -> None:
        # a Ctrl-C waits until the file is whole and in place: the chunks reported kept are
        temporary = path.with_name(f".chunk-{os.getpid()}-{path.name}.partial")
        with sigint_deferred():
            try:
                with temporary.open("wb") as handle:
                    write(handle)
                    handle.flush()
                    os.fsync(handle.fileno())
                os.replace(temporary, path)
            finally:
                temporary.unlink(missing_ok=True)

    def remove(self) -> None:
        """Remove the folder and its chunks (once the run's results are written)."""
        shutil.rmtree(self.folder, ignore_errors=True)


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
               n: int | None = None) -> tuple[SimulationResult, np.ndarray]:
        """The terminal result of the first n samples (all by default) and their propellant
        left aboard."""
        final, final_time, status, left = (self._joined(k, n) for k in range(4))
        designs = np.repeat(law.as_designs(design), len(status), axis=0)
        return terminal_result(designs, final, final_time, status, config, law=law), left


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
) -> MonteCarloResult:
    """Fly ``design`` (default: the law's basic design) under ``samples`` dispersions.

    The design is a row of the configuration's guidance law's variables. A sample succeeds
    when it ends 'ok' within ``tolerances`` (default: the paper's 1 km, 10 m/s, 0.1 deg) of
    every target; the summary gives the fraction with its Wilson 95 % interval, and the
    reserve at ``probability``. ``payload_search`` adds the payload capability at that
    probability, found on the same samples (robust_ascent.studies.reliability).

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
    if not 0.0 < probability < 1.0:
        raise ConfigError(f"--probability {probability}: must lie strictly between 0 and 1")
    tolerances = tolerances or Tolerances()
    nominal = simulate(config, [design])  # validates the design before any work
    aero_table = load_aero_table(config.vehicle.aerodynamics.table)
    lhs = sample_factors(config, "lhs", seed, 0, samples, samples) if sampler == "lhs" else None
    spans = [(a, min(a + chunk_size, samples)) for a in range(0, samples, chunk_size)]
    store: ChunkStore | None = None
    if keep is not None:
        store = ChunkStore(keep, run_identity(
            config, design, aero_table, samples=samples, sampler=sampler, seed=seed,
            chunk_size=chunk_size, stop_ci_width_m=stop_ci_width_m, tolerances=tolerances,
            probability=probability, payload_search=payload_search), config)
    stored = store.open(spans) if store is not None else {}

    missing = [(a, b) for a, b in spans if a not in stored]  # not kept by an earlier run

    def chunks() -> Iterator[tuple[Any, ...]]:
        for a, b in missing:
            factors = lhs[a:b] if lhs is not None else sample_factors(config, sampler, seed, a, b)
            yield (config, design, factors, aero_table)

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
                    ok = flown.status(point) == Status.OK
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
    result, left = flown.result(config, law, design, n)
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
        raise ConfigError(f"--samples {samples}: must be within 2-{MAX_SAMPLES:,} (every "
                          "result is kept in memory, about 0.4 kB a sample)")
    if sampler not in SAMPLERS:
        raise ConfigError(f"--sampler {sampler}: choose one of {', '.join(SAMPLERS)}")
    if seed < 0:
        raise ConfigError(f"--seed {seed}: must be a non-negative integer")
    if chunk_size < 1:
        raise ConfigError(f"--chunk {chunk_size}: must be at least 1")
    if stop_ci_width_m is not None:
        if not (stop_ci_width_m > 0 and math.isfinite(stop_ci_width_m)):
            raise ConfigError(f"--stop-ci-width {stop_ci_width_m}: must be a positive number")
        if sampler == "lhs":
            raise ConfigError("--stop-ci-width needs --sampler mc or sobol: a Latin "
                              "hypercube is only balanced over all its samples")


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
) -> dict[str, tuple[np.ndarray, float | None]]:
    """Terminal quantities and their targets; speed and flight-path angle in the target frame."""
    target = config.target
    frame = target.velocity_frame
    return {
        "altitude_m": (result.altitude_m, target.altitude_m),
        "speed_mps": (result.speed_in(frame), target.speed_mps),
        "flight_path_angle_deg": (result.flight_path_angle_in(frame),
                                  target.flight_path_angle_deg),
        "mass_kg": (result.mass_kg, None),
        "perigee_altitude_km": (result.perigee_altitude_km, target.altitude_m / 1e3),
        "apogee_altitude_km": (result.apogee_altitude_km, target.altitude_m / 1e3),
    }


def describe(values: np.ndarray, target: float | None) -> dict[str, Any]:
    """mean, std (eq. 13-14, population), mean |x - target|, p05/p50/p95, min, max."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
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
    """The JSON summary of ``ascent montecarlo``; statistics over the samples that ended ok.

    ``success`` counts the samples that ended ok within ``tolerances`` of the targets, with
    the Wilson 95 % interval; ``reached`` gives the statistics over those samples alone;
    ``reserve`` the propellant left and the flight performance reserve at ``probability``
    (robust_ascent.studies.reliability).
    """
    tolerances = tolerances or Tolerances()
    ok = mc.result.ok
    reached = mc.result.reached(config.target, tolerances)
    count = int(np.count_nonzero(reached))
    summary: dict[str, Any] = {
        "samples": mc.samples,
        "seed": mc.seed,
        "sampler": mc.sampler,
        "failed": int(np.count_nonzero(~ok)),
        "failed_by_status": {name: count for name, count
                             in sorted(mc.result.status_counts().items()) if name != "ok"},
        "law": mc.law.name,
        "design": mc.law.design_dict(mc.design),
        "velocity_frame": config.target.velocity_frame,
        "success": {"fraction": count / mc.samples,
                    "ci95": list(wilson_interval(count, mc.samples)),
                    "count": count,
                    "tolerances": {"altitude_m": tolerances.altitude_m,
                                   "speed_mps": tolerances.speed_mps,
                                   "flight_path_angle_deg": tolerances.flight_path_angle_deg}},
        "executor": mc.executor,
        "workers": mc.workers,
        "wall_time_s": mc.wall_time_s,
        "stopped_early": mc.stopped_early,
        "clipped_samples": mc.clipped_samples,
    }
    for name, (values, target) in quantities(config, mc.result).items():
        summary[name] = describe(values[ok], target)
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
    summary["reached"] = {name: describe(values[reached], target) for name, (values, target)
                          in quantities(config, mc.result).items()
                          if name in ("altitude_m", "speed_mps", "flight_path_angle_deg")}
    depleted = mc.result.depleted
    if np.any(depleted):
        # the shortfall of the flights that ran dry before their cut-off
        summary["depleted"] = {name: describe(values[depleted], target) for name, (values, target)
                               in quantities(config, mc.result).items()
                               if name in ("altitude_m", "speed_mps", "flight_path_angle_deg")}
    if mc.propellant_left_kg is not None:
        summary["reached"]["propellant_left_kg"] = describe(mc.propellant_left_kg[reached],
                                                            None)
    return strict_json(summary)

