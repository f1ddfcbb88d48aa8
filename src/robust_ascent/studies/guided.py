"""The paper's study extended to guidance that reaches orbit (part of ``ascent reproduce``).

The paper's method (deterministic and eq. (15) robust optimisation with its GA settings) on
the closed-loop law, plus the reliability objective (maximise P(success)); each design then
flown under the run's Monte Carlo samples for P(success), the propellant reserve, the flight
performance reserve and the payload capability, and the Sobol indices of the paper's basic
design and of the reliability optimum.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from robust_ascent.config import with_law
from robust_ascent.config.models import Config
from robust_ascent.optimize import Study, optimize
from robust_ascent.optimize.run import OptimizationResult
from robust_ascent.optimize.study import Robust
from robust_ascent.studies.montecarlo import run_montecarlo
from robust_ascent.studies.results import GUIDED_DESIGNS, GuidedStudy
from robust_ascent.studies.sensitivity import run_sensitivity
from robust_ascent.studies.tables import guided_table
from robust_ascent.studies.verdicts import guided_claim

SOBOL_SAMPLES = 1024
QUICK_SOBOL_SAMPLES = 64


def run_guided_study(
    config: Config,
    study: Study,
    samples: int,
    seed: int,
    quick: bool,
    timed: Callable[[str, Callable[[], Any]], Any],
    advance: Callable[[str, int, int], None] | None = None,
) -> GuidedStudy:
    """Optimise, disperse and analyse the closed-loop law as the paper did its own law; the
    result carries its table (studies.tables.guided_table) and its verdict
    (studies.verdicts.guided_claim)."""
    guided = with_law(config, "closed-loop")
    reliability_study = study.model_copy(update={
        "robust": Robust(**{**study.robust.model_dump(), "objective": "success"})})
    runs = {"deterministic": (study, "deterministic"), "robust": (study, "robust"),
            "reliability": (reliability_study, "robust")}
    designs: dict[str, tuple[float, ...]] = {}
    optimizations: dict[str, OptimizationResult] = {}
    for name, (chosen, mode) in runs.items():
        label = f"closed loop, {name} optimisation"

        def on_generation(row: dict[str, Any], label: str = label,
                          total: int = chosen.algorithm.generations) -> None:
            if advance is not None:
                advance(label, row["generation"], total)

        result = timed(label, partial(optimize, guided, chosen, mode, "ga",
                                      progress=on_generation))
        if result.interrupted:
            raise KeyboardInterrupt
        optimizations[name] = result
        designs[name] = (result.best["t1_s"], result.best["theta1_deg"])
    montecarlo = {}
    for name in GUIDED_DESIGNS:
        label = f"closed loop, Monte Carlo, {name}"

        def on_samples(done: int, total: int, label: str = label) -> None:
            if advance is not None:
                advance(label, done, total)

        montecarlo[name] = timed(label, partial(run_montecarlo, guided, designs[name],
                                                samples=samples, seed=seed,
                                                progress=on_samples, payload_search=True))
    n_sobol = QUICK_SOBOL_SAMPLES if quick else SOBOL_SAMPLES
    sensitivity = {
        "basic": timed("Sobol indices, basic design", lambda: run_sensitivity(
            config, samples=n_sobol, seed=seed)),
        "reliability": timed("Sobol indices, closed-loop reliability optimum",
                             lambda: run_sensitivity(guided, designs["reliability"],
                                                     samples=n_sobol, seed=seed)),
    }
    guided_study = GuidedStudy(designs=designs, optimizations=optimizations,
                               montecarlo=montecarlo, sensitivity=sensitivity)
    guided_study.table = guided_table(guided_study)
    guided_study.claim = guided_claim(guided_study.table)
    return guided_study
