"""The paper's study extended to guidance that reaches orbit (part of ``ascent reproduce``).

The paper's method (deterministic and eq. (15) robust optimisation with its GA settings) on
the closed-loop law, plus the reliability objective (maximise P(success)); each design then
flown under the run's Monte Carlo samples for P(success), the propellant reserve, the flight
performance reserve and the payload capability, and the Sobol indices of the paper's basic
design and of the reliability optimum.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

from robust_ascent.config import with_law
from robust_ascent.config.models import Config
from robust_ascent.optimize import Study, optimize
from robust_ascent.optimize.run import OptimizationResult
from robust_ascent.optimize.study import Robust
from robust_ascent.studies.montecarlo import MonteCarloResult, run_montecarlo
from robust_ascent.studies.sensitivity import SensitivityResult, run_sensitivity

GUIDED_DESIGNS = ("deterministic", "robust", "reliability")
"""deterministic: max m_f; robust: eq. (15); reliability: max P(success) (all closed loop)."""
SOBOL_SAMPLES = 1024
QUICK_SOBOL_SAMPLES = 64


@dataclass
class GuidedStudy:
    designs: dict[str, tuple[float, ...]]
    optimizations: dict[str, OptimizationResult]
    montecarlo: dict[str, MonteCarloResult]
    sensitivity: dict[str, SensitivityResult]  # "basic" (paper's law), "reliability"


def run_guided_study(
    config: Config,
    study: Study,
    samples: int,
    seed: int,
    quick: bool,
    timed: Callable[[str, Callable[[], Any]], Any],
    advance: Callable[[str, int, int], None] | None = None,
) -> GuidedStudy:
    """Optimise, disperse and analyse the closed-loop law as the paper did its own law."""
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
    return GuidedStudy(designs=designs, optimizations=optimizations, montecarlo=montecarlo,
                       sensitivity=sensitivity)


def guided_table(guided: GuidedStudy) -> list[dict[str, Any]]:
    """One row per closed-loop design: mass, reliability, reserve, capability, spread."""
    rows = []
    for name in GUIDED_DESIGNS:
        s = guided.montecarlo[name].summary
        reserve = s["reserve"]
        nominal = guided.montecarlo[name].nominal
        rows.append({
            "design": name,
            "t1_s": guided.designs[name][0], "theta1_deg": guided.designs[name][1],
            "final_mass_t": float(nominal.mass_kg[0]) / 1e3,
            "success_fraction": s["success"]["fraction"],
            "success_ci95": s["success"]["ci95"],
            "propellant_left_mean_kg": reserve["mean_kg"],
            "propellant_left_p00135_kg": reserve["p00135_kg"],
            "fpr_kg": reserve["fpr_kg"], "fpr_is_lower_bound": reserve["fpr_is_lower_bound"],
            "payload_capability_kg": s["payload_capability_kg"],
            "altitude_std_reached_m": s["reached"]["altitude_m"]["std"],
            "samples": s["samples"],
        })
    return rows


def guided_claim(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The paper's qualitative claim, read for a guided vehicle: the robust design gives up a
    little mass for a much more reliable flight."""
    by = {r["design"]: r for r in rows}
    det, rel, rob = by["deterministic"], by["reliability"], by["robust"]
    given_up = (det["final_mass_t"] - rel["final_mass_t"]) * 1e3
    gained = rel["success_fraction"] - det["success_fraction"]
    separated = rel["success_ci95"][0] > det["success_ci95"][1]
    holds = given_up >= 0.0 and gained > 0.0 and separated
    same = abs(det["t1_s"] - rob["t1_s"]) < 1e-9 and abs(det["theta1_deg"]
                                                        - rob["theta1_deg"]) < 1e-9
    return {
        "claim": "On the closed-loop law the robust design gives up a little mass for a much "
                 "more reliable flight.",
        "measured": f"reliability optimum {rel['final_mass_t']:.2f} t against "
                    f"{det['final_mass_t']:.2f} t ({given_up:+.0f} kg given up), P(success) "
                    f"{rel['success_fraction']:.1%} against {det['success_fraction']:.1%} "
                    f"({gained:+.1%}) over {det['samples']} samples; eq. (15)'s robust optimum "
                    + ("is the deterministic one." if same else
                       f"is t1 = {rob['t1_s']:.2f} s, theta1 = {rob['theta1_deg']:.2f} deg."),
        "holds": bool(holds),
        "why": "Guided flights that reach the target do so within centimetres, so eq. (15)'s "
               "sigma_f term has almost nothing to trade; the probability of reaching orbit "
               "does"
               + (f": its optimum (t1 = {rel['t1_s']:.2f} s against {det['t1_s']:.2f} s) "
                  "keeps the booster until it has burnt out also when its thrust is low."
                  if holds else
                  ", but at this run's settings the reliability optimum does not beat the "
                  "deterministic one beyond the sampling noise (the intervals overlap; a "
                  "--quick run has few samples per design)."),
    }
