"""Reliability statistics of a dispersed flight: probability of reaching orbit, the flight
performance reserve, the samples a probability needs, and the payload capability.

- P(success) with the Wilson score interval (Wilson, "Probable inference, the law of
  succession, and statistical inference", JASA 22, 1927), which keeps its coverage near 0 and
  1 where the normal approximation fails.
- The reserve: the propellant left at the end of flight, sample by sample, over the flights
  that flew to their end or ran dry (a depleted flight has none left); its low quantiles and
  the flight performance reserve FPR = nominal propellant left - its (1 - p) quantile, the
  Monte Carlo reading of the reserve launch vehicle performance analysis carries (Hanson, Pinson and
  Beard, "Calculating launch vehicle flight performance reserve", AIAA GNC 2011), with
  p = 99.865 % by default, the one-sided 3-sigma convention.
- Samples that show P(success) >= p at confidence c with no failure: n = ln(1 - c) / ln(p)
  (the zero-failure success-run theorem; Hanson and Beard, NASA/TP-2010-216447).
- Payload capability: the largest payload added to ``vehicle.payload_mass_kg`` for which
  P(success) >= p, by bracketing and bisection on common random numbers (the same samples at
  every payload, so that P(success) is a monotone step function of the payload).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from robust_ascent.config.models import Config, Tolerances
from robust_ascent.errors import ConfigError
from robust_ascent.guidance import law_of
from robust_ascent.simulate import simulate
from robust_ascent.uncertainty import dispersed_inputs

DEFAULT_PROBABILITY = 0.99865
DEFAULT_CONFIDENCE = 0.90
MAX_PAYLOAD_KG = 1e7  # beyond this the search reports the probability as out of reach
RESERVE_QUANTILES = {"p00135_kg": 0.00135, "p01_kg": 0.01, "p05_kg": 0.05}


def wilson_interval(successes: int, trials: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (scipy.stats.binomtest)."""
    if trials <= 0:
        return (math.nan, math.nan)
    interval = stats.binomtest(successes, trials).proportion_ci(level, method="wilson")
    return float(interval.low), float(interval.high)


def samples_for_confidence(probability: float, confidence: float = DEFAULT_CONFIDENCE) -> int:
    """Samples with no failure that show P(success) >= ``probability`` at ``confidence``."""
    if not 0.0 < probability < 1.0 or not 0.0 < confidence < 1.0:
        raise ConfigError(f"probability {probability} and confidence {confidence} must lie "
                          "strictly between 0 and 1")
    return math.ceil(math.log(1.0 - confidence) / math.log(probability))


def reserve_statistics(left_kg: np.ndarray, nominal_kg: float,
                       probability: float = DEFAULT_PROBABILITY) -> dict[str, Any]:
    """The propellant-left distribution (kg, one entry per sample that flew to their end or ran dry)
    and the flight performance reserve at ``probability``."""
    x = np.asarray(left_kg, dtype=float)
    x = x[np.isfinite(x)]
    out: dict[str, Any] = {"nominal_kg": float(nominal_kg), "probability": probability,
                           "samples": int(x.size)}
    if x.size == 0:
        return {**out, "mean_kg": None, "std_kg": None, "fpr_kg": None,
                "empty_fraction": None, "fpr_is_lower_bound": None,
                **dict.fromkeys(RESERVE_QUANTILES)}
    out["mean_kg"] = float(x.mean())
    out["std_kg"] = float(x.std())
    for key, q in RESERVE_QUANTILES.items():
        out[key] = float(np.quantile(x, q))
    out["fpr_kg"] = float(nominal_kg - np.quantile(x, 1.0 - probability))
    # the fraction of flights with no propellant left; when it exceeds 1 - p the reserve those
    # flights needed is not observed, and the FPR above (nominal - 0) is only a lower bound
    out["empty_fraction"] = float(np.mean(x <= 0.0))
    out["fpr_is_lower_bound"] = bool(out["empty_fraction"] > 1.0 - probability)
    return out


@dataclass(frozen=True)
class PayloadCapability:
    """The largest added payload with P(success) >= probability, and how it was found."""

    payload_kg: float  # added to vehicle.payload_mass_kg; negative: mass must come off;
    # NaN: the probability is out of reach whatever the payload (as_json: null)
    probability: float
    success_fraction: float  # at payload_kg
    ci95: tuple[float, float]
    samples: int
    evaluations: int
    tolerance_kg: float

    def as_json(self) -> dict[str, Any]:
        return {"payload_kg": self.payload_kg, "probability": self.probability,
                "success_fraction": self.success_fraction, "ci95": list(self.ci95),
                "samples": self.samples, "evaluations": self.evaluations,
                "tolerance_kg": self.tolerance_kg}


def with_added_payload(config: Config, added_kg: float) -> Config:
    """``config`` with ``added_kg`` more payload (guidance's nominal vehicle included).

    A negative total is kept as a mass taken off the vehicle (the packaged vehicle carries
    its payload inside the core's dry mass), so the model is copied without re-validation.
    """
    vehicle = config.vehicle.model_copy(
        update={"payload_mass_kg": config.vehicle.payload_mass_kg + added_kg})
    return config.model_copy(update={"vehicle": vehicle})


def payload_capability(
    success_at: Callable[[float], np.ndarray],
    probability: float = DEFAULT_PROBABILITY,
    *,
    first_step_kg: float = 1000.0,
    tolerance_kg: float = 1.0,
    max_evaluations: int = 60,
) -> PayloadCapability:
    """Bracket, then bisect, the added payload where P(success) falls below ``probability``.

    ``success_at(payload_kg)`` returns the per-sample success of the same samples flown with
    that added payload. The bracket doubles from ``first_step_kg`` away from 0 until it
    holds; bisection stops when it is narrower than ``tolerance_kg``. Where no payload within
    MAX_PAYLOAD_KG (or ``max_evaluations``) brackets it, ``payload_kg`` is NaN.
    """
    if not 0.0 < probability < 1.0:
        raise ConfigError(f"probability {probability}: must lie strictly between 0 and 1")
    if not (first_step_kg > 0 and tolerance_kg > 0):
        raise ConfigError("first_step_kg and tolerance_kg must be positive")
    evaluations = 0
    cache: dict[float, np.ndarray] = {}

    def ok(payload: float) -> bool:
        nonlocal evaluations
        if payload not in cache:
            evaluations += 1
            cache[payload] = np.asarray(success_at(payload), dtype=bool)
        return float(cache[payload].mean()) >= probability

    def unreachable(payload: float) -> PayloadCapability:
        passed = cache[payload]
        count = int(passed.sum())
        return PayloadCapability(
            payload_kg=math.nan, probability=probability,
            success_fraction=count / passed.size, ci95=wilson_interval(count, passed.size),
            samples=int(passed.size), evaluations=evaluations, tolerance_kg=tolerance_kg)

    step = first_step_kg
    if ok(0.0):
        low, high = 0.0, step
        while ok(high):
            if evaluations >= max_evaluations or high > MAX_PAYLOAD_KG:
                return unreachable(high)  # no payload makes it fail: nothing to bracket
            low, step = high, 2.0 * step
            high = low + step
    else:
        high, low = 0.0, -step
        while not ok(low):
            if evaluations >= max_evaluations or -low > MAX_PAYLOAD_KG:
                return unreachable(low)  # no mass taken off reaches the probability
            high, step = low, 2.0 * step
            low = high - step
    while high - low > tolerance_kg:
        middle = 0.5 * (low + high)
        if ok(middle):
            low = middle
        else:
            high = middle
    passed = cache[low]
    count = int(passed.sum())
    return PayloadCapability(
        payload_kg=float(low), probability=probability,
        success_fraction=count / passed.size, ci95=wilson_interval(count, passed.size),
        samples=int(passed.size), evaluations=evaluations, tolerance_kg=tolerance_kg)


def search_payload_capability(
    config: Config,
    design: Sequence[float],
    factors: np.ndarray,
    tolerances: Tolerances,
    probability: float = DEFAULT_PROBABILITY,
    *,
    first_step_kg: float | None = None,
    tolerance_kg: float = 1.0,
    threads: int | None = None,
) -> PayloadCapability:
    """Payload capability of ``design`` under the sample ``factors`` (common random numbers).

    The first bracket step is the nominal flight's propellant left (at least 100 kg).
    """
    law = law_of(config)
    row = law.as_designs(design)
    designs = np.repeat(row, len(factors), axis=0)
    inputs = dispersed_inputs(config, factors)
    if first_step_kg is None:
        nominal = simulate(config, row)
        left = nominal.propellant_left_kg
        first_step_kg = max(100.0, float(left[0]) if left is not None else 0.0)

    def success_at(added_kg: float) -> np.ndarray:
        loaded = with_added_payload(config, added_kg)
        elements = dataclasses.replace(
            inputs.elements, payload_mass_kg=inputs.elements.payload_mass_kg + added_kg)
        result = simulate(loaded, designs, elements=elements, aero_scale=inputs.aero_scale,
                          threads=threads)
        return result.reached(loaded.target, tolerances)

    return payload_capability(success_at, probability, first_step_kg=first_step_kg,
                              tolerance_kg=tolerance_kg)
