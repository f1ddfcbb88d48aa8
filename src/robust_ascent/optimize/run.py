"""Running an optimisation: generations with a checkpoint after each, resume, Ctrl-C, polish.

A checkpoint is data only: ``checkpoint.json`` (the configuration as TOML, the study, the
mode and algorithm, the history, the generation reached, the state of the algorithm's random
generator) and ``checkpoint.npz`` (every evaluation the algorithm asked for: the population
in, X, and what the problem gave back, F, G and the violation), read with
allow_pickle=False: loading one runs no code. pymoo's algorithm object is not rebuilt from
fields. ``resume`` re-creates it from the study and seed, as the run did, and replays the
stored generations: the algorithm draws the same numbers, asks for the same X (checked, bit
for bit) and receives the stored outputs instead of flying them, so it is in the state the
run left, at no flight cost; its random generator's state is then checked against the stored
one. A resumed run thus ends with the result of an uninterrupted run with the same seed.

A checkpoint.pkl of an earlier version (a pickle) is refused, never loaded.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError
from scipy.optimize import minimize

from robust_ascent.config import config_to_toml, parse_config
from robust_ascent.config.models import Config
from robust_ascent.errors import ConfigError, RobustAscentError
from robust_ascent.guidance import PAPER_PITCH_PROGRAM, GuidanceLaw, law_of
from robust_ascent.interrupts import sigint_deferred
from robust_ascent.jsonable import strict_json
from robust_ascent.optimize.algorithms import ALGORITHMS, make_algorithm
from robust_ascent.optimize.problems import (
    MISS_NAMES,
    MODES,
    AscentProblem,
    DesignEvaluator,
    Evaluation,
)
from robust_ascent.optimize.study import Study, check_bounds_fly, study_bounds

CHECKPOINT = "checkpoint.json"
CHECKPOINT_ARRAYS = "checkpoint.npz"
OLD_CHECKPOINT = "checkpoint.pkl"
"""The pickled checkpoint of versions before 3: refused, never loaded."""
CHECKPOINT_VERSION = 3  # 3: data only (JSON + npz), resumed by replay
MAX_BATCH = 5_000_000  # trajectories flown in one generation's call
_STATE_KEYS = ("version", "mode", "algorithm_name", "config_toml", "study", "history",
               "elapsed_s", "polish", "generations", "n_iter", "calls", "trajectories",
               "random_state")
OUTPUT_KEYS = ("F", "G", "violation")
"""What AscentProblem._evaluate gives back, stored per evaluation."""


@dataclass
class OptimizationResult:
    """Best design(s) and how the run went; ``as_json()`` is ``ascent optimize --json``."""

    mode: str
    algorithm: str
    seed: int
    evaluations: int
    trajectories: int
    wall_time_s: float
    best: dict[str, Any]
    front: list[dict[str, Any]] | None
    history: list[dict[str, Any]]
    interrupted: bool = False
    weighted_sum_best: dict[str, Any] | None = None
    polish: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "mode": self.mode,
            "law": self.extra.get("law", "paper"),
            "algorithm": self.algorithm,
            "seed": self.seed,
            "evaluations": self.evaluations,
            "trajectories": self.trajectories,
            "wall_time_s": self.wall_time_s,
            "interrupted": self.interrupted,
            "best": self.best,
        }
        if self.front is not None:
            data["front"] = self.front
            objectives = ("(-mean m_f, -P(success))" if self.extra.get("reliability")
                          else "(-m_f, sigma_f)")
            data["front_ranked_on"] = ("objectives plus the constraint penalty"
                                       if self.extra.get("penalty")
                                       else f"{objectives} with feasibility first")
            data["weighted_sum_best"] = self.weighted_sum_best
        if self.polish is not None:
            data["polish"] = self.polish

        return strict_json(data)  # JSON has no NaN or infinity: a design whose samples fail


class _StopRequestedError(Exception):
    """Raised by the ``stop_after`` test hook: behaves like Ctrl-C after a generation."""


class CheckpointWriteError(RobustAscentError):
    """A checkpoint could not be written (a full disk, a read-only folder): the last one
    written is kept, and the run can go on from it once the cause is gone."""

    def __init__(self, path: Path, reason: str, kept_generation: int) -> None:
        self.path, self.reason, self.kept_generation = path, reason, kept_generation
        kept = (f"the checkpoint of generation {kept_generation} is kept in {path.parent}; "
                "free space, then resume the run from there" if kept_generation else
                "no checkpoint was kept (this was the first): free space, then start again")
        super().__init__(f"cannot write {path} ({reason}): {kept}")


class _ReplayedProblem(AscentProblem):
    """An AscentProblem that records every evaluation (X in, outputs out) for the checkpoint
    and, on resume, answers the first ones from the stored record instead of flying: the
    algorithm, re-created from the seed, asks for the same X in the same order."""

    def __init__(self, evaluator: DesignEvaluator, decoder: Any,
                 replay: list[dict[str, np.ndarray]]) -> None:
        super().__init__(evaluator, decoder)
        self.calls: list[dict[str, np.ndarray]] = []
        self._replay = deque(replay)

    @property
    def replaying(self) -> bool:
        return bool(self._replay)

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        if self._replay:
            stored = self._replay.popleft()
            if not (stored["X"].shape == np.shape(x) and np.array_equal(stored["X"], x)):
                raise _ReplayMismatchError(len(self.calls))
            for key in OUTPUT_KEYS:
                if key in stored:
                    out[key] = stored[key].copy()
        else:
            super()._evaluate(x, out, *args, **kwargs)
        self.calls.append({"X": np.array(x), **{k: np.array(out[k]) for k in OUTPUT_KEYS
                                                if out.get(k) is not None}})


class _ReplayMismatchError(Exception):
    """The re-created algorithm asked for another X than the stored evaluation's."""


def optimize(
    config: Config | None = None,
    study: Study | None = None,
    mode: str = "deterministic",
    algorithm: str = "ga",
    *,
    out: str | Path | None = None,
    resume: str | Path | None = None,
    polish: bool = False,
    progress: Callable[[dict[str, Any]], None] | None = None,
    stop_after: int | None = None,
) -> OptimizationResult:
    """Run (or, with ``resume``, continue) an optimisation; checkpoints go to ``out``."""
    replay: list[dict[str, np.ndarray]] = []
    if resume is not None:
        state, replay = _load_checkpoint(Path(resume))
        state["polish"] = state["polish"] or polish
        config, study = state["config"], state["study"]
        mode, algorithm = state["mode"], state["algorithm_name"]
        out = Path(resume) if out is None else out
    else:
        if config is None or study is None:
            raise ValueError("optimize needs a config and a study unless it resumes")
        if mode not in MODES:
            raise ConfigError(f"--mode {mode}: choose one of {', '.join(MODES)}")
        if mode == "deterministic" and study.constraints.min_success_probability is not None:
            raise ConfigError("study: constraints.min_success_probability needs samples: it "
                              "applies to the robust and pareto modes only")
        check_bounds_fly(study, config, law_of(config))
        batch = study.algorithm.population * (1 + (study.robust.samples if mode != "deterministic"
                                                    else 0))
        if batch > MAX_BATCH:
            raise ConfigError(f"population x (samples + 1) = {batch:,} trajectories a "
                              f"generation exceeds {MAX_BATCH:,}: use fewer samples or a smaller "
                              "population")
        for name in (CHECKPOINT, OLD_CHECKPOINT):
            if out is not None and (Path(out) / name).exists():
                raise ConfigError(f"out folder {out}: holds a checkpoint of another run: "
                                  "resume it (resume=...), or choose another folder")
        state = {"version": CHECKPOINT_VERSION, "mode": mode, "algorithm_name": algorithm,
                 "config": config, "study": study, "history": [], "elapsed_s": 0.0,
                 "polish": polish}
    law = law_of(config)
    pymoo_algorithm, decoder = make_algorithm(algorithm, study, mode, *study_bounds(study, law))
    problem = _ReplayedProblem(DesignEvaluator(config, study, mode), decoder, replay)
    pymoo_algorithm.setup(problem, termination=("n_gen", study.algorithm.generations),
                          seed=study.seed, verbose=False)
    algo = pymoo_algorithm
    evaluator: DesignEvaluator = problem.evaluator
    if resume is not None:
        _replay(algo, problem, state, Path(resume))
    folder = Path(out) if out is not None else None
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    begin = time.perf_counter() - state["elapsed_s"]
    interrupted = False
    ran = False
    try:
        while algo.has_next():
            ran = True
            tick = time.perf_counter()
            before = evaluator.trajectories
            algo.next()
            row = _history_row(algo, evaluator, len(state["history"]) + 1,
                               (evaluator.trajectories - before) / (time.perf_counter() - tick))
            state["history"].append(row)
            state["elapsed_s"] = time.perf_counter() - begin
            if folder is not None:
                _save_checkpoint(folder, state, algo, problem)
            if progress is not None:
                progress(row)
            if stop_after is not None and row["generation"] >= stop_after:
                raise _StopRequestedError
    except (KeyboardInterrupt, _StopRequestedError):
        interrupted = True
    result = _summarize(state, algo, evaluator, interrupted, time.perf_counter() - begin)
    result.extra["finished_before_resume"] = resume is not None and not ran
    if state["polish"] and not interrupted and state["mode"] != "pareto":
        _polish(result, evaluator)
    return result


def _replay(algo: Any, problem: _ReplayedProblem, state: dict[str, Any], folder: Path) -> None:
    """Bring a re-created algorithm to the stored generation by replaying the stored
    evaluations; check that it is then where the run was (its random generator's state)."""
    damaged = (f"resume folder {folder}: {CHECKPOINT} cannot be replayed to generation "
               f"{state['generations']} here (made by robust-ascent {state.get('tool_version')} "
               f"with pymoo {state.get('pymoo_version')}, this is {_versions()[0]} with pymoo "
               f"{_versions()[1]}): start the run again")
    try:
        for _ in range(state["generations"]):
            if not algo.has_next():
                break
            algo.next()
    except _ReplayMismatchError:
        raise ConfigError(damaged) from None
    if (problem.replaying or algo.n_iter != state["n_iter"]
            or _random_state(algo) != state["random_state"]):
        raise ConfigError(damaged)
    problem.evaluator.trajectories = state["trajectories"]


def _versions() -> tuple[str, str]:
    """(robust-ascent, pymoo) versions, recorded in a checkpoint."""

    def version(name: str) -> str:
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return "unknown"

    return version("robust-ascent"), version("pymoo")


def _random_state(algo: Any) -> Any:
    """The algorithm's numpy Generator state as JSON data (pymoo seeds it in setup)."""
    return json.loads(json.dumps(algo.random_state.bit_generator.state))


def _history_row(algo: Any, evaluator: DesignEvaluator, generation: int, rate: float,
                 ) -> dict[str, Any]:
    opt = algo.opt
    f = opt.get("F")
    # the true violation (kept by the problem), not pymoo's CV, which is 0 under penalty
    # handling since pymoo then sees no constraints
    violation = np.asarray(opt.get("violation"), dtype=float).reshape(-1)
    return {
        "generation": generation,
        "evaluations": int(algo.evaluator.n_eval),
        "best_objective": float(np.min(f[:, 0])),
        "best_violation": float(np.min(violation)),
        "feasible": bool(np.any(violation <= 0.0)),
        "trajectories_per_second": rate,
    }


def _summarize(state: dict[str, Any], algo: Any, evaluator: DesignEvaluator,
               interrupted: bool, wall: float) -> OptimizationResult:
    problem = algo.problem
    study = evaluator.study
    mode = state["mode"]
    if algo.opt is None:
        raise KeyboardInterrupt  # stopped before the first generation finished: nothing to show
    x = problem.designs(algo.opt.get("X"))
    evaluation = evaluator.evaluate(x)
    records = [design_record(evaluation, i, study, mode, evaluator.law)
               for i in range(len(x))]
    front = None
    weighted = None
    if mode == "pareto":
        order = np.argsort([r["final_mass_kg"] for r in records])
        front = [records[i] for i in order]
        # the point --mode robust would rank first: eq. (15), with the same penalty if any
        scores = evaluation.objectives(study, "robust")[order, 0]
        pick = int(np.argmin(scores))
        weighted = {**front[pick], "weighted_objective": float(scores[pick])}
        best = weighted
    else:
        best = records[0]
    return OptimizationResult(
        mode=mode, algorithm=state["algorithm_name"], seed=study.seed,
        evaluations=int(algo.evaluator.n_eval), trajectories=evaluator.trajectories,
        wall_time_s=wall, best=best, front=front, history=list(state["history"]),
        interrupted=interrupted, weighted_sum_best=weighted,
        extra={"penalty": study.constraints.handling == "penalty", "law": evaluator.law.name,
               "reliability": evaluator.reliability,
               "objective_label": evaluation.objective_label(study, mode)},
    )


def design_record(evaluation: Evaluation, i: int, study: Study, mode: str,
                  law: GuidanceLaw = PAPER_PITCH_PROGRAM) -> dict[str, Any]:
    """The JSON object of one design: x (keyed by the law's names), final mass, objective,
    feasibility, whether the nominal flight reached the target, misses and the tolerances,
    sigma."""
    objectives = evaluation.objectives(study, mode)
    record: dict[str, Any] = {
        **law.design_dict(evaluation.designs[i]),
        "final_mass_kg": float(evaluation.final_mass_kg[i]),
        "objective": float(objectives[i, 0]) if mode != "pareto"
        else [float(v) for v in objectives[i]],
        "feasible": bool(evaluation.feasible(study)[i]),
        "violation": float(evaluation.total_violation(study)[i]),
        "status_ok": bool(evaluation.nominal_ok[i] and not evaluation.nominal_depleted[i]),
        "depleted": bool(evaluation.nominal_depleted[i]),
        "reached": bool(evaluation.nominal_reached(study)[i]),
        "miss": {name: float(evaluation.miss[i, j]) for j, name in enumerate(MISS_NAMES)},
        "tolerances": study.constraints.tolerances.model_dump(),
    }
    if mode != "deterministic":
        std = float(evaluation.altitude_std_m[i])
        record["altitude_std_m"] = std if np.isfinite(std) else None
        record["mean_abs_altitude_dev_m"] = float(evaluation.mean_abs_altitude_dev_m[i])
        record["nominal_mass_kg"] = float(evaluation.nominal_mass_kg[i])
        record["success_fraction"] = float(evaluation.success_fraction[i])
        record["mass_mean_kg"] = float(evaluation.mass_mean_kg[i])
        record["mass_std_kg"] = float(evaluation.mass_std_kg[i])
    return record


def _rank_key(evaluation: Evaluation, study: Study, mode: str) -> tuple[float, float]:
    """Feasibility first: (summed positive violation, objective); penalty mode: (0, f)."""
    f = float(evaluation.objectives(study, mode)[0, 0])
    if study.constraints.handling == "penalty":
        return (0.0, f)
    return (float(np.sum(np.maximum(evaluation.violations(study)[0], 0.0))), f)


def _polish(result: OptimizationResult, evaluator: DesignEvaluator) -> None:
    """Nelder-Mead from the GA's best design, on (violation, objective) folded into one
    number, within the bounds; the polished design replaces the best only if it ranks better.
    """
    study, mode, law = evaluator.study, evaluator.mode, evaluator.law
    lower, upper = study_bounds(study, law)
    start = np.array([result.best[name] for name in law.design_names])
    calls = 0

    def scalar(x: np.ndarray) -> float:
        nonlocal calls
        calls += 1
        violation, f = _rank_key(evaluator.evaluate(np.clip(x, lower, upper)), study, mode)
        return f + 1e3 * violation

    found = minimize(scalar, start, method="Nelder-Mead",
                     bounds=list(zip(lower, upper, strict=True)),
                     options={"maxfev": 200, "xatol": 1e-3, "fatol": 1e-6})
    x = np.clip(found.x, lower, upper)
    before = _rank_key(evaluator.evaluate(start), study, mode)
    after_eval = evaluator.evaluate(x)
    after = _rank_key(after_eval, study, mode)
    improved = after < before
    result.polish = {"method": "Nelder-Mead", "evaluations": calls, "improved": improved,
                     "start": law.design_dict(start)}
    result.evaluations += calls + 2
    result.trajectories = evaluator.trajectories
    if improved:
        result.best = design_record(after_eval, 0, study, mode, law)


def _save_checkpoint(folder: Path, state: dict[str, Any], algo: Any,
                     problem: _ReplayedProblem) -> None:
    """Write checkpoint.npz, then checkpoint.json, each atomically (a temporary file renamed
    into place): a crash at any moment leaves a JSON whose evaluations are all in the npz
    beside it (the npz may hold one generation more, which a resume does not use). A Ctrl-C
    waits until both are in place, so the generation reported is the one stored."""
    tool, pymoo = _versions()
    data = {
        "version": CHECKPOINT_VERSION, "tool_version": tool, "pymoo_version": pymoo,
        "mode": state["mode"], "algorithm_name": state["algorithm_name"],
        "config_toml": config_to_toml(state["config"]),
        "study": state["study"].model_dump(mode="json"),
        "history": state["history"], "elapsed_s": state["elapsed_s"],
        "polish": state["polish"], "generations": len(state["history"]),
        "n_iter": int(algo.n_iter),
        "calls": len(problem.calls), "trajectories": int(problem.evaluator.trajectories),
        "random_state": _random_state(algo),
    }
    arrays = {f"{key}_{i}": value for i, call in enumerate(problem.calls)
              for key, value in call.items()}
    with sigint_deferred():
        _atomic(folder / CHECKPOINT_ARRAYS, lambda handle: np.savez(handle, **arrays),  # type: ignore[arg-type]
                len(state["history"]) - 1)
        _atomic(folder / CHECKPOINT, lambda handle: handle.write(
            (json.dumps(data, indent=1) + "\n").encode()), len(state["history"]) - 1)


def _atomic(path: Path, write: Callable[[Any], Any], kept_generation: int) -> None:
    partial = path.with_name(path.name + ".partial")
    try:
        with partial.open("wb") as handle:
            write(handle)
        os.replace(partial, path)
    except OSError as exc:
        raise CheckpointWriteError(path, exc.strerror or str(exc), kept_generation) from None
    finally:
        partial.unlink(missing_ok=True)


def _load_checkpoint(folder: Path) -> tuple[dict[str, Any], list[dict[str, np.ndarray]]]:
    """The stored state (configuration and study validated as on the command line) and the
    stored evaluations to replay. Nothing here runs code from the folder."""
    path = folder / CHECKPOINT
    if not path.is_file() and (folder / OLD_CHECKPOINT).exists():
        raise ConfigError(old_checkpoint_message(folder))
    try:
        state = json.loads(path.read_text())
    except OSError as exc:
        raise ConfigError(f"resume folder {folder}: cannot read {path.name} ({exc.strerror})") \
            from None
    except ValueError:
        raise ConfigError(f"resume folder {folder}: {path.name} is not a usable checkpoint "
                          "(not JSON)") from None
    if not isinstance(state, dict) or any(k not in state for k in _STATE_KEYS):
        raise ConfigError(f"resume folder {folder}: {path.name} is not a checkpoint of this tool")
    if state["version"] != CHECKPOINT_VERSION:
        raise ConfigError(f"resume folder {folder}: checkpoint from another version of the tool")
    wrong = _wrongly_typed(state)
    if wrong is None:
        try:
            state["config"] = parse_config(state["config_toml"], source=str(path))
        except (ConfigError, ValueError, TypeError):
            wrong = "config_toml"
    if wrong is None:
        try:
            state["study"] = Study.model_validate(state["study"], strict=False)
        except (ValidationError, ValueError, TypeError):
            wrong = "study"
    if wrong is None:
        try:
            make_algorithm(state["algorithm_name"], state["study"], state["mode"],
                           *study_bounds(state["study"], law_of(state["config"])))
        except ConfigError:
            wrong = "mode"  # e.g. a GA checkpoint said to be of a Pareto run
    if wrong:
        raise ConfigError(f"resume folder {folder}: {path.name} is damaged ({wrong} has the wrong "
                          "type): start the run again")
    return state, _stored_calls(folder, state["calls"])


def _stored_calls(folder: Path, count: int) -> list[dict[str, np.ndarray]]:
    """The first ``count`` evaluations of checkpoint.npz (plain arrays only)."""
    path = folder / CHECKPOINT_ARRAYS
    damaged = (f"resume folder {folder}: {path.name} is missing or damaged (it holds the "
               "evaluations to replay): start the run again")
    try:
        with np.load(path, allow_pickle=False) as data:
            calls = []
            for i in range(count):
                call = {key: np.array(data[f"{key}_{i}"]) for key in ("X", *OUTPUT_KEYS)
                        if f"{key}_{i}" in data.files}
                if "X" not in call or "F" not in call or any(
                        v.dtype.kind not in "biuf" for v in call.values()):
                    raise ConfigError(damaged)
                calls.append(call)
    except (OSError, ValueError, KeyError, EOFError):
        raise ConfigError(damaged) from None
    return calls


def old_checkpoint_message(folder: Path) -> str:
    """Why an old pickled checkpoint is not resumed, and what to do."""
    return (f"resume folder {folder}: {OLD_CHECKPOINT} comes from an older version of "
            "robust-ascent, whose checkpoints were pickles that could run code when loaded: "
            "it is not loaded; start the run again (in a new folder, or with --overwrite)")


def _wrongly_typed(state: dict[str, Any]) -> str | None:
    """The first entry of a loaded checkpoint whose type is not what a run stores."""

    def count(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0

    checks = {
        "mode": lambda v: v in MODES,
        "algorithm_name": lambda v: v in ALGORITHMS,
        "config_toml": lambda v: isinstance(v, str),
        "study": lambda v: isinstance(v, dict),
        "history": lambda v: isinstance(v, list) and all(_history_row_ok(r) for r in v),
        "elapsed_s": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)
        and math.isfinite(v) and v >= 0,
        "polish": lambda v: isinstance(v, bool),
        "generations": lambda v: count(v) and v >= 1,
        "n_iter": count,
        "calls": count,
        "trajectories": count,
        "random_state": lambda v: isinstance(v, dict),
    }
    wrong = next((key for key, ok in checks.items() if not ok(state.get(key))), None)
    if wrong is None and state["generations"] != len(state["history"]):
        return "generations"
    return wrong


def _history_row_ok(row: Any) -> bool:
    """A history row as _history_row writes it: every column, finite numbers."""
    if not isinstance(row, dict):
        return False
    numbers = ("generation", "evaluations", "best_objective", "best_violation",
               "trajectories_per_second")
    return (all(isinstance(row.get(k), (int, float)) and not isinstance(row.get(k), bool)
                and math.isfinite(row[k]) for k in numbers)
            and isinstance(row.get("feasible"), bool))
