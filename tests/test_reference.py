"""The reference path (robust_ascent.reference: the flight driver with Dormand-Prince at
tolerance 1e-12) against an independent integration of the same plans: scipy's DOP853 at
rtol 1e-11, walking the segments, guidance cycles and events in Python
(tests/scipy_reference.py).

Measured on these designs (2026-12-16): altitude within 2.5 mm, speed 6e-6 m/s, flight-path
angle 7e-8 deg, cut-off time 1.4e-6 s, mass 5e-4 kg. The tolerances are about four times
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


CASES = {
    "paper": lambda c: (c, PAPER_DESIGNS),
    "closed-loop": lambda c: (with_law(c, "closed-loop"),
                              np.array([[153.55, 27.06], [153.54, 25.34], [165.0, 23.0]])),
    "linear-tangent, speed cut-off": lambda c: (
        with_law(_mission(c, flight_end="speed"), "linear-tangent"),
        np.array([[160.0, 330.0, 26.0, -7.0]])),
    "delta-iii, closed loop": lambda c: (load_config(vehicle="delta-iii"),
                                         np.array([[100.0, 30.0]])),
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
