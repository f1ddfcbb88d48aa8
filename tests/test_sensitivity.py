"""Sobol indices: the Ishigami function's analytic values, consistency on the flight model
with a one-at-a-time scan, and the `ascent sensitivity` command."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robust_ascent.cli import main
from robust_ascent.studies.sensitivity import (
    one_at_a_time_spread,
    run_sensitivity,
    saltelli_uniforms,
    sobol_indices,
)


def test_ishigami_indices_match_the_analytic_values():
    """Ishigami (a = 7, b = 0.1) on [-pi, pi]^3 (Ishigami and Homma 1990; the values in
    Saltelli et al. 2010): every estimate within 2x SALib's 95 % bootstrap interval of the
    analytic index (the bootstrap interval alone covers 95 % of the time; 12 checks)."""
    a, b = 7.0, 0.1
    variance = a**2 / 8 + b * math.pi**4 / 5 + b**2 * math.pi**8 / 18 + 0.5
    v1 = 0.5 * (1 + b * math.pi**4 / 5) ** 2
    v2 = a**2 / 8
    vt3 = 8 * b**2 * math.pi**8 / 225
    exact_s1 = {"x1": v1 / variance, "x2": v2 / variance, "x3": 0.0}
    exact_st = {"x1": (v1 + vt3) / variance, "x2": v2 / variance, "x3": vt3 / variance}
    x = -math.pi + 2 * math.pi * saltelli_uniforms(3, 4096, seed=0)
    y = np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])
    got = sobol_indices(["x1", "x2", "x3"], y, seed=0)
    for name in exact_s1:
        assert abs(got["S1"][name] - exact_s1[name]) <= 2 * got["S1_conf"][name]
        assert abs(got["ST"][name] - exact_st[name]) <= 2 * got["ST_conf"][name]


@pytest.fixture(scope="module")
def basic_sensitivity(config):
    return run_sensitivity(config, samples=256, seed=3)


def test_flight_model_indices_are_consistent(basic_sensitivity):
    """S1 <= ST within their intervals for every parameter and output."""
    for output in basic_sensitivity.outputs.values():
        for name in basic_sensitivity.parameters:
            slack = output["S1_conf"][name] + output["ST_conf"][name]
            assert output["S1"][name] <= output["ST"][name] + slack


def test_dominant_factor_agrees_with_a_one_at_a_time_scan(config, basic_sensitivity):
    """The parameter with the largest total index for h_f also moves h_f most when varied
    alone by +-1 sigma (measured: thrust 37.5 km, aerodynamics 4.6 km, dry mass 4.9 km)."""
    names = basic_sensitivity.parameters
    spreads = [one_at_a_time_spread(config, (153.54, 365.49, 25.34), j)["altitude_m"]
               for j in range(len(names))]
    assert basic_sensitivity.dominant("altitude_m") == names[int(np.argmax(spreads))]
    assert basic_sensitivity.dominant("altitude_m") == "engine thrust"


def test_few_samples_are_flagged_and_many_are_not(config, basic_sensitivity, capsys):
    """At N = 8 the intervals reach +-1, S1 exceeds ST and the ranking is not resolved: the
    command says so instead of "dominated by"; at N = 256 the thrust's dominance of h_f is
    resolved and no warning stands for it."""
    assert main(["sensitivity", "--samples", "8", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "dominated by" not in out and "warning: 95 % intervals" in out
    assert "raise --samples" in out
    assert basic_sensitivity.dominance_resolved("altitude_m")
    assert basic_sensitivity.warnings("altitude_m") == []


def test_sensitivity_json_shape(capsys):
    assert main(["sensitivity", "--law", "closed-loop", "--samples", "64", "--json",
                 "--no-progress"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["samples"] == 64 and data["trajectories"] == 64 * (3 + 2)
    assert set(data["outputs"]) == {"altitude_m", "speed_mps", "flight_path_angle_deg",
                                    "mass_kg", "success", "propellant_left_kg"}
    assert set(data["warnings"]) == set(data["outputs"]) == set(data["dominance_resolved"])
    for output in data["outputs"].values():
        assert set(output) >= {"S1", "S1_conf", "ST", "ST_conf"}
        assert set(output["ST"]) == set(data["parameters"])


@pytest.mark.parametrize("seed", [0, 9])  # 0: SALib would read it as "no seed"
def test_same_seed_same_indices_and_intervals(config, seed):
    first = run_sensitivity(config, samples=64, seed=seed).outputs
    np.random.seed(12345)  # the global generator must not matter
    second = run_sensitivity(config, samples=64, seed=seed).outputs
    assert first == second  # S1, ST and their bootstrap intervals


@pytest.mark.parametrize(("args", "expected"), [
    (["--samples", "100"], "give a power of 2"),
    (["--samples", "1"], "--samples 1: must be within"),
    (["--seed", "-2"], "--seed -2"),
])
def test_bad_sensitivity_arguments_are_one_line(args, expected, capsys, tmp_path):
    assert main(["sensitivity", "--out", str(tmp_path / "x"), *args]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1
    assert not (tmp_path / "x").exists()
