"""The reference path (robust_ascent.reference: the flight driver with Dormand-Prince at
tolerance 1e-12) against an independent integration of the same plans: scipy's DOP853 at
rtol 1e-11, walking the segments, guidance cycles and events in Python
(tests/scipy_reference.py).

Measured on these designs (2026-12-17): altitude within 2.5 mm, speed 7e-6 m/s, flight-path
angle 1.2e-7 deg, cut-off time 1.4e-6 s, mass 5e-4 kg. The tolerances are two to four times
those: two integrators at these tolerances differ by their own errors alone, while a wrong
event location, a missed guidance cycle or a lost mass drop moves these quantities by metres,
m/s and tonnes.
"""

from __future__ import annotations

import numpy as np
import pytest

from robust_ascent.config import load_config, with_law
from robust_ascent.reference import simulate_reference

from conftest import PAPER_DESIGNS
from scipy_reference import simulate_scipy

TOL_H_M = 0.01
TOL_V_MPS = 3e-5
TOL_GAMMA_DEG = 3e-7
TOL_TIME_S = 1e-5
TOL_MASS_KG = 3e-3


def _mission(config, **changes):
    return config.model_copy(update={"mission": config.mission.model_copy(update=changes)})


def _numerics(config, **changes):
    return config.model_copy(update={"numerics": config.numerics.model_copy(update=changes)})


def _target(config, **changes):
    target = config.mission.target.model_copy(update=changes)
    return _mission(config, target=target)


CASES = {
    "paper": lambda c: (c, PAPER_DESIGNS),
    "closed-loop": lambda c: (with_law(c, "closed-loop"),
                              np.array([[153.55, 27.06], [153.54, 25.34], [165.0, 23.0]])),
    "linear-tangent, speed cut-off": lambda c: (
        with_law(_mission(c, flight_end="speed"), "linear-tangent"),
        np.array([[160.0, 330.0, 26.0, -7.0]])),
    "delta-iii, closed loop": lambda c: (load_config(vehicle="delta-iii"),
                                         np.array([[100.0, 30.0]])),
    "linear-tangent, energy cut-off": lambda c: (
        with_law(_mission(c, flight_end="energy"), "linear-tangent"),
        np.array([[160.0, 330.0, 26.0, -7.0]])),
    # at tf or the last burnout, whichever is first: a tf before, at and after the burnout
    "flight end 'cutoff'": lambda c: (
        _mission(c, flight_end="cutoff"),
        np.array([[153.54, 365.49, 25.34], [170.0, 330.0, 23.27], [143.15, 420.0, 29.85]])),
    # handover at 12-20 s with the hold at 80 deg: the release falls inside a guided cycle
    "closed loop, hold released under guidance": lambda c: (
        _numerics(with_law(c, "closed-loop"), heading_hold_above_deg=80.0),
        np.array([[12.0, 85.0], [20.0, 70.0]])),
    # a cut-off already met when it is armed (at handover) ends the flight there
    "closed loop, cut-off met when armed": lambda c: (
        _target(with_law(c, "closed-loop"), speed_mps=1500.0), np.array([[153.55, 27.06]])),
}


@pytest.mark.parametrize("case", list(CASES))
def test_reference_path_agrees_with_an_independent_integration(config, case):
    cfg, designs = CASES[case](config)
    ours = simulate_reference(cfg, designs)
    scipy = simulate_scipy(cfg, designs)
    assert ours.status == scipy.status
    assert np.all(np.abs(ours.altitude_m - scipy.altitude_m) < TOL_H_M)
    assert np.all(np.abs(ours.speed_mps - scipy.speed_mps) < TOL_V_MPS)
    assert np.all(np.abs(ours.flight_path_angle_deg - scipy.flight_path_angle_deg)
                  < TOL_GAMMA_DEG)
    assert np.all(np.abs(ours.time_s - scipy.time_s) < TOL_TIME_S)
    assert np.all(np.abs(ours.mass_kg - scipy.mass_kg) < TOL_MASS_KG)
