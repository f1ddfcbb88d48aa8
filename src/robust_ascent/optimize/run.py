"""Running an optimisation: generations with a checkpoint after each, resume, Ctrl-C, polish.

A checkpoint (``checkpoint.pkl`` in the output folder) holds the whole pymoo algorithm, whose
random generator is part of it, so ``resume`` continues exactly where the run stopped and ends
with the result an uninterrupted run with the same seed gives. Only load checkpoints you made:
they are pickles.
"""

from __future__ import annotations

import math
import os
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import dill
import numpy as np
from pymoo.core.algorithm import Algorithm as PymooAlgorithm
from scipy.optimize import minimize

from robust_ascent.config.models import Config
from robust_ascent.errors import ConfigError
from robust_ascent.guidance import PAPER_PITCH_PROGRAM, GuidanceLaw, law_of
from robust_ascent.interrupts import sigint_deferred
from robust_ascent.jsonable import strict_json
from robust_ascent.optimize.algorithms import make_algorithm
from robust_ascent.optimize.problems import (
    MISS_NAMES,
    MODES,
    AscentProblem,
    DesignEvaluator,
    Evaluation,
)
from robust_ascent.optimize.study import Study, check_bounds_fly, study_bounds

CHECKPOINT = "checkpoint.pkl"
CHECKPOINT_VERSION = 2  # 2: individuals carry their true violation
MAX_BATCH = 5_000_000  # trajectories flown in one generation's call
_STATE_KEYS = ("version", "mode", "algorithm_name", "algorithm", "history", "elapsed_s",
               "polish")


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
    if resume is not None:
        state = _load_checkpoint(Path(resume))
        state["polish"] = state["polish"] or polish
        out = Path(resume) if out is None else out
    else:
        if config is None or study is None:
            raise ValueError("optimize needs a config and a study unless it resumes")
        if mode not in MODES:
            raise ConfigError(f"--mode {mode}: choose one of {', '.join(MODES)}")
        if mode == "deterministic" and study.constraints.min_success_probability is not None:
            raise ConfigError("study: constraints.min_success_probability needs samples: it "
                              "applies to the robust and pareto modes only")
        law = law_of(config)
        check_bounds_fly(study, config, law)
        batch = study.algorithm.population * (1 + (study.robust.samples if mode != "deterministic"
                                                    else 0))
        if batch > MAX_BATCH:
            raise ConfigError(f"population x (samples + 1) = {batch:,} trajectories a "
                              f"generation exceeds {MAX_BATCH:,}: use fewer samples or a smaller "
                              "population")
        if out is not None and (Path(out) / CHECKPOINT).exists():
            raise ConfigError(f"out folder {out}: holds a checkpoint of another run: resume it "
                              "(resume=...), or choose another folder")
        pymoo_algorithm, decoder = make_algorithm(algorithm, study, mode,
                                                  *study_bounds(study, law))
        problem = AscentProblem(DesignEvaluator(config, study, mode), decoder)
        pymoo_algorithm.setup(problem, termination=("n_gen", study.algorithm.generations),
                              seed=study.seed, verbose=False)
        state = {"version": CHECKPOINT_VERSION, "mode": mode, "algorithm_name": algorithm,
                 "algorithm": pymoo_algorithm, "history": [], "elapsed_s": 0.0,
                 "polish": polish}
    folder = Path(out) if out is not None else None
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    algo = state["algorithm"]
    problem = algo.problem
    evaluator: DesignEvaluator = problem.evaluator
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
                _save_checkpoint(folder, state)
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


def _save_checkpoint(folder: Path, state: dict[str, Any]) -> None:
    """Write atomically and whole: a crash mid-write leaves the previous checkpoint intact,
    and a Ctrl-C waits until this one is in place (so the generation reported is the one
    stored)."""
    partial = folder / (CHECKPOINT + ".partial")
    with sigint_deferred():
        try:
            with partial.open("wb") as handle:
                dill.dump(state, handle, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(partial, folder / CHECKPOINT)
        finally:
            partial.unlink(missing_ok=True)


def _load_checkpoint(folder: Path) -> dict[str, Any]:
    path = folder / CHECKPOINT
    try:
        with path.open("rb") as handle:
            state = dill.load(handle)
    except OSError as exc:
        raise ConfigError(f"resume folder {folder}: cannot read {path.name} ({exc.strerror})") \
            from None
    except Exception as exc:  # a pickle can fail in any way when the file is not one
        raise ConfigError(f"resume folder {folder}: {path.name} is not a usable checkpoint "
                          f"({type(exc).__name__})") from None
    if not isinstance(state, dict) or any(k not in state for k in _STATE_KEYS):
        raise ConfigError(f"resume folder {folder}: {path.name} is not a checkpoint of this tool")
    if state["version"] != CHECKPOINT_VERSION:
        raise ConfigError(f"resume folder {folder}: checkpoint from another version of the tool")
    wrong = _wrongly_typed(state)
    if wrong:
        raise ConfigError(f"resume folder {folder}: {path.name} is damaged ({wrong} has the wrong "
                          "type): start the run again")
    return state


def _wrongly_typed(state: dict[str, Any]) -> str | None:
    """The first entry of a loaded checkpoint whose type is not what a run stores."""
    checks = {
        "mode": lambda v: v in MODES,
        "algorithm_name": lambda v: isinstance(v, str),
        "algorithm": lambda v: isinstance(v, PymooAlgorithm)
        and isinstance(getattr(getattr(v, "problem", None), "evaluator", None),
                       DesignEvaluator),
        "history": lambda v: isinstance(v, list) and all(_history_row_ok(r) for r in v),
        "elapsed_s": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)
        and math.isfinite(v) and v >= 0,
        "polish": lambda v: isinstance(v, bool),
    }
    wrong = next((key for key, ok in checks.items() if not ok(state.get(key))), None)
    if wrong is None and state["mode"] != state["algorithm"].problem.evaluator.mode:
        return "mode"  # the stored algorithm optimises another mode's objective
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
