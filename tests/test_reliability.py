"""Reliability statistics: the Wilson interval's coverage, reserve quantiles, the zero-failure
sample count, and the payload-capability search (synthetic and on the flight model)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robust_ascent.cli import main
from robust_ascent.config import with_law
from robust_ascent.config.models import Tolerances
from robust_ascent.errors import ConfigError
from robust_ascent.studies.montecarlo import run_montecarlo
from robust_ascent.studies.reliability import (
    payload_capability,
    reserve_statistics,
    samples_for_confidence,
    search_payload_capability,
    wilson_interval,
)
from robust_ascent.uncertainty import sample_factors


def test_wilson_interval_covers_a_known_proportion():
    """4000 seeded binomial experiments (n = 50, p = 0.3): the 95 % interval covers p in
    93.5-96.5 % of them (the binomial spread of a 95 % coverage over 4000 trials is 0.34 %;
    Wilson's coverage at n = 50 oscillates within about 94-96 %)."""
    rng = np.random.default_rng(1927)
    p, n = 0.3, 50
    counts = rng.binomial(n, p, size=4000)
    intervals = {k: wilson_interval(int(k), n) for k in np.unique(counts)}
    covered = np.mean([intervals[k][0] <= p <= intervals[k][1] for k in counts])
    assert 0.935 < covered < 0.965
    low, high = wilson_interval(0, 1000)
    assert low == 0.0 and 0.003 < high < 0.004  # the 0-of-1000 case stays informative


def test_reserve_quantiles_match_numpy():
    rng = np.random.default_rng(3)
    left = rng.gamma(4.0, 300.0, size=5000)
    left[:20] = 0.0  # depleted flights have none left
    stats = reserve_statistics(left, nominal_kg=1500.0, probability=0.99)
    assert stats["mean_kg"] == pytest.approx(left.mean(), rel=1e-12)
    assert stats["std_kg"] == pytest.approx(left.std(), rel=1e-12)
    for key, q in (("p00135_kg", 0.00135), ("p01_kg", 0.01), ("p05_kg", 0.05)):
        assert stats[key] == pytest.approx(np.quantile(left, q), rel=1e-12)
    assert stats["fpr_kg"] == pytest.approx(1500.0 - np.quantile(left, 0.01), rel=1e-12)
    assert stats["empty_fraction"] == pytest.approx(20 / 5000)
    assert not stats["fpr_is_lower_bound"]  # 0.4 % ran dry, below 1 - p = 1 %


def test_zero_failure_sample_count():
    """ln(0.1) / ln(0.99865) = 1704.4: 1705 runs (the figure quoted in FPR practice)."""
    assert samples_for_confidence(0.99865, 0.90) == 1705
    assert samples_for_confidence(0.9, 0.9) == 22
    with pytest.raises(ConfigError):
        samples_for_confidence(1.0)


def test_payload_search_brackets_and_converges():
    """Synthetic margins: a sample succeeds while the added payload is below its margin, so
    P >= 0.9 holds up to the 10 % quantile of the margins, which the search must find to
    its 1 kg tolerance, from either side of 0."""
    rng = np.random.default_rng(5)
    for shift in (2000.0, -3000.0):
        margins = rng.normal(shift, 800.0, 400)
        found = payload_capability(lambda added, m=margins: m > added, 0.9,
                                   first_step_kg=300.0, tolerance_kg=1.0)
        exact = np.sort(margins)[40]  # 40 of 400 may fail: P = 0.9 up to the 41st margin
        assert exact - 1.0 <= found.payload_kg <= exact
        assert found.success_fraction >= 0.9
        assert found.ci95[0] <= found.success_fraction <= found.ci95[1]


def test_heavier_payload_never_raises_success(config):
    """On common random numbers the flight model's P(success) falls with the payload, and the
    search's answer holds on its own samples."""
    cfg = with_law(config, "closed-loop")
    factors = sample_factors(cfg, "mc", 11, 0, 200)
    design = (153.55, 27.06)
    found = search_payload_capability(cfg, design, factors, Tolerances(), 0.9,
                                      tolerance_kg=20.0)
    from robust_ascent.simulate import simulate
    from robust_ascent.studies.reliability import with_added_payload
    from robust_ascent.uncertainty import dispersed_inputs

    inputs = dispersed_inputs(cfg, factors)
    fractions = []
    for added in (found.payload_kg - 2000.0, found.payload_kg, found.payload_kg + 2000.0):
        loaded = with_added_payload(cfg, added)
        import dataclasses

        elements = dataclasses.replace(inputs.elements,
                                       payload_mass_kg=inputs.elements.payload_mass_kg + added)
        result = simulate(loaded, np.repeat([design], 200, axis=0), elements=elements,
                          aero_scale=inputs.aero_scale)
        fractions.append(result.reached(loaded.target, Tolerances()).mean())
    assert fractions[0] >= fractions[1] >= fractions[2]
    assert fractions[1] >= 0.9 > fractions[2]


def test_montecarlo_json_has_reserve_and_capability(capsys):
    assert main(["montecarlo", "--law", "closed-loop", "--samples", "100", "--json",
                 "--payload-search", "--probability", "0.9", "--no-progress"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["reserve"]) >= {"nominal_kg", "mean_kg", "std_kg", "p00135_kg", "p01_kg",
                                    "p05_kg", "fpr_kg", "probability"}
    assert data["reserve"]["probability"] == 0.9
    assert data["payload_capability_kg"] == data["payload_capability"]["payload_kg"]
    assert data["payload_capability"]["success_fraction"] >= 0.9
    assert data["samples_for_confidence"]["samples_with_no_failure"] == 22


def test_empty_fraction_counts_the_flights_that_ran_dry(config):
    """A depleted flight keeps about 1e-10 kg of rounding in its mass bookkeeping; counted as
    a reserve, it made empty_fraction 0.24 where half the flights ran dry. Propellant left
    below plan.RESIDUAL_FRACTION of the final mass is none: the fraction equals the share of
    depleted flights, and no depleted flight reports any propellant."""
    mc = run_montecarlo(with_law(config, "closed-loop"), (153.55, 27.06), samples=200, seed=0)
    depleted = mc.result.depleted
    assert 0.2 < depleted.mean() < 0.8  # the test needs both kinds of flight
    left = mc.summary["reserve"]
    assert left["empty_fraction"] == pytest.approx(depleted.mean(), abs=1e-12)
    assert np.all(mc.propellant_left_kg[depleted] == 0.0)


def test_a_bad_probability_is_one_line(capsys):
    assert main(["montecarlo", "--samples", "10", "--probability", "1.5"]) == 2
    err = capsys.readouterr().err
    assert "--probability 1.5" in err and err.count("\n") == 1


def test_montecarlo_out_writes_the_reliability_table(tmp_path):
    out = tmp_path / "mc"
    assert main(["montecarlo", "--law", "closed-loop", "--samples", "40", "--out", str(out),
                 "--no-progress"]) == 0
    rows = dict(line.split(",", 1) for line in
                (out / "reliability.csv").read_text().splitlines()[1:])
    assert {"success_fraction", "success_ci95_low", "reserve_fpr_kg",
            "samples_with_no_failure_for_probability"} <= set(rows)
    samples = np.load(out / "samples.npz")
    assert samples["success"].shape == (40,) and samples["propellant_left_kg"].shape == (40,)
