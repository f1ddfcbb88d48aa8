"""Invariants over the paper's design bounds (hypothesis): mass never increases, the flight
ends at tf, angles stay in range, and the terminal state matches the last history row."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from robust_ascent.config import load_config
from robust_ascent.simulate import simulate

CONFIG = load_config()

designs = st.tuples(
    st.floats(100.0, 200.0), st.floats(300.0, 400.0), st.floats(20.0, 30.0)
)


@settings(max_examples=25, deadline=None)
@given(designs)
def test_invariants_within_the_papers_bounds(design):
    result = simulate(CONFIG, [design], history=True)
    history = result.histories[0]
    mass = history.column("mass_kg")
    assert np.all(np.diff(mass) <= 0.0)
    time = history.column("time_s")
    assert np.all(np.diff(time) >= 0.0)
    assert np.max(np.diff(time)) <= CONFIG.numerics.step_s * (1 + 1e-12)
    if result.ok[0]:
        assert result.time_s[0] == design[1]
        assert mass[-1] >= 157_510.9  # never below the core's dry mass (+ payload)
    assert history.column("altitude_m")[-1] == result.altitude_m[0]
    assert -90.0 <= result.flight_path_angle_deg[0] <= 90.0
    # heading_deg is the azimuth (clockwise from north) of the Earth-relative velocity, whose
    # east and north components are V cos(gamma) cos(psi) and V cos(gamma) sin(psi) (eq. 1)
    psi = history.column("heading_rad")[-1]
    east, north = np.cos(psi), np.sin(psi)
    azimuth = np.degrees(np.arctan2(east, north)) % 360.0
    assert abs((result.heading_deg[0] - azimuth + 180.0) % 360.0 - 180.0) < 1e-9
    # launched due east with no out-of-plane steering (mu = 0), only the Coriolis and
    # centrifugal terms turn the heading: measured 95.9-100.0 deg over 200 designs
    assert 90.0 < result.heading_deg[0] < 105.0
