"""Running an optimisation: generations with a checkpoint after each, resume, Ctrl-C, polish.

The checkpoint is data only (optimize/checkpoint.py); ``resume`` brings a re-created
algorithm to the stored generation by replaying the stored evaluations, so a resumed run
ends with the result of an uninterrupted run with the same seed, at no flight cost for the
generations already flown.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robust_ascent.config.models import Config
from robust_ascent.errors import ArgumentError, ConfigError
from robust_ascent.guidance import PAPER_PITCH_PROGRAM, GuidanceLaw, law_of
from robust_ascent.jsonable import strict_json
from robust_ascent.optimize.algorithms import make_algorithm
from robust_ascent.optimize.checkpoint import (
    CHECKPOINT,
    CHECKPOINT_VERSION,
    OLD_CHECKPOINT,
    ReplayedProblem,
    load_checkpoint,
    replay,
    save_checkpoint,
)
from robust_ascent.optimize.pattern import pattern_search
from robust_ascent.optimize.problems import (
    MISS_NAMES,
    MODES,
    DesignEvaluator,
    Evaluation,
)
from robust_ascent.optimize.study import Study, check_bounds_fly, study_bounds

MAX_BATCH = 5_000_000  # trajectories flown in one generation's call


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
        if "bound" in self.extra:  # the optimal-control bound (studies.bound.design_bound)
            data["bound"] = self.extra["bound"]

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
    stored: list[dict[str, np.ndarray]] = []
    if resume is not None:
        state, stored = load_checkpoint(Path(resume))
        state["polish"] = state["polish"] or polish
        config, study = state["config"], state["study"]
        mode, algorithm = state["mode"], state["algorithm_name"]
        out = Path(resume) if out is None else out
    else:
        if config is None or study is None:
            raise ValueError("optimize needs a config and a study unless it resumes")
        if mode not in MODES:
            raise ArgumentError("mode", f"{mode}: choose one of {', '.join(MODES)}")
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
    problem = ReplayedProblem(DesignEvaluator(config, study, mode), decoder, stored)
    pymoo_algorithm.setup(problem, termination=("n_gen", study.algorithm.generations),
                          seed=study.seed, verbose=False)
    algo = pymoo_algorithm
    evaluator: DesignEvaluator = problem.evaluator
    if resume is not None:
        replay(algo, problem, state, Path(resume))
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
                save_checkpoint(folder, state, algo, problem)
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
    if evaluation.nominal_loads is not None:
        record["loads"] = {"max_dynamic_pressure_kpa": float(evaluation.nominal_loads[i, 0]),
                           "max_q_alpha_kpa_deg": float(evaluation.nominal_loads[i, 1]),
                           "max_attitude_rate_dps": float(evaluation.nominal_loads[i, 2])}
    if mode != "deterministic":
        std = float(evaluation.altitude_std_m[i])
        record["altitude_std_m"] = std if np.isfinite(std) else None
        record["mean_abs_altitude_dev_m"] = float(evaluation.mean_abs_altitude_dev_m[i])
        record["nominal_mass_kg"] = float(evaluation.nominal_mass_kg[i])
        record["success_fraction"] = float(evaluation.success_fraction[i])
        record["mass_mean_kg"] = float(evaluation.mass_mean_kg[i])
        record["mass_std_kg"] = float(evaluation.mass_std_kg[i])
    return record


def _rank_key(evaluation: Evaluation, study: Study, mode: str, row: int = 0
              ) -> tuple[float, float]:
    """Feasibility first: (summed positive violation, objective) of design ``row``; penalty
    mode: (0, f)."""
    f = float(evaluation.objectives(study, mode)[row, 0])
    if study.constraints.handling == "penalty":
        return (0.0, f)
    return (float(np.sum(np.maximum(evaluation.violations(study)[row], 0.0))), f)


def _polish(result: OptimizationResult, evaluator: DesignEvaluator) -> None:
    """A batched pattern search (optimize/pattern.py) from the GA's best design, ranking
    (violation, objective) as the GA does, within the bounds; the polished design replaces
    the best only if it ranks better."""
    study, mode, law = evaluator.study, evaluator.mode, evaluator.law
    lower, upper = study_bounds(study, law)
    start = np.array([result.best[name] for name in law.design_names])

    def rank(designs: np.ndarray) -> list[tuple[float, float]]:
        evaluation = evaluator.evaluate(designs)
        return [_rank_key(evaluation, study, mode, row) for row in range(len(designs))]

    found = pattern_search(rank, start, lower, upper, seed=study.seed,
                           max_evaluations=study.algorithm.polish_evaluations)
    calls = found.evaluations
    after_eval = evaluator.evaluate(found.design)
    improved = found.improved
    result.polish = {"method": "pattern search", "evaluations": calls,
                     "iterations": found.iterations, "improved": improved,
                     "interrupted": found.interrupted, "start": law.design_dict(start)}
    result.evaluations += calls + 1
    result.trajectories = evaluator.trajectories
    if improved:
        result.best = design_record(after_eval, 0, study, mode, law)


