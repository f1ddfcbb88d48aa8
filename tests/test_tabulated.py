"""The tabulated law (guidance 'tabulated'): its steering table in the kernel, its checks,
and a flight of it against the law it tabulates.

The kernel evaluates the table's piecewise cubics (physics.guidance.tabulated_direction_rad);
the rows come from scipy's CubicSpline (guidance.steering_table_rows), whose not-a-knot
spline reproduces any cubic exactly: the first tests hold the evaluation to rounding. The
flight test tabulates the pitch and heading of an eq. (2) flight and flies them back: the
tabulated law's thrust then lies in the velocity's plane as eq. (2)'s does, through the
out-of-plane branch of eq. (1), a second path through the physics.
"""

from __future__ import annotations

import numpy as np
import pytest

from robust_ascent.config import load_config
from robust_ascent.config.io import config_to_toml, parse_config
from robust_ascent.config.models import Config
from robust_ascent.errors import ConfigError, DesignError
from robust_ascent.guidance import steering_table_rows
from robust_ascent.physics.guidance import tabulated_direction_rad
from robust_ascent.simulate import simulate


def _evaluate(rows: np.ndarray, times: np.ndarray, segment_start_s: float = 0.0) -> np.ndarray:
    """(n, 2) pitch and azimuth (deg, from north towards east) of the kernel's table, in a
    segment that starts at ``segment_start_s``."""
    out = np.array([tabulated_direction_rad(float(t), rows, segment_start_s) for t in times])
    return np.column_stack([np.degrees(out[:, 0]), 90.0 - np.degrees(out[:, 1])])


def test_a_cubic_is_reproduced_to_rounding() -> None:
    t = np.array([10.0, 10.4, 11.5, 13.0, 17.0, 18.0, 25.0, 40.0])
    pitch = 80.0 - 0.5 * (t - 10.0) + 0.01 * (t - 10.0) ** 2 - 2e-4 * (t - 10.0) ** 3
    azimuth = 90.0 + 0.05 * (t - 10.0)
    rows = steering_table_rows(t, pitch, azimuth)
    probe = np.linspace(10.0, 40.0, 301)
    got = _evaluate(rows, probe)
    want_pitch = 80.0 - 0.5 * (probe - 10.0) + 0.01 * (probe - 10.0) ** 2 \
        - 2e-4 * (probe - 10.0) ** 3
    # rounding of a cubic's coefficients over 30 s: 1e-10 deg is a thousand times above it
    assert np.max(np.abs(got[:, 0] - want_pitch)) < 1e-10
    assert np.max(np.abs(got[:, 1] - (90.0 + 0.05 * (probe - 10.0)))) < 1e-10


def test_linear_jumps_and_the_ends() -> None:
    t = np.array([5.0, 6.0, 8.0, 8.0, 9.0, 12.0])
    pitch = np.array([90.0, 80.0, 70.0, 60.0, 55.0, 40.0])
    azimuth = np.full(t.size, 95.0)
    rows = steering_table_rows(t, pitch, azimuth, "linear")
    probe = np.array([0.0, 5.5, 7.0, 8.0 - 1e-9, 8.5, 11.0, 30.0])
    got = _evaluate(rows, probe)[:, 0]
    want = [90.0, 85.0, 75.0, 70.0, 57.5, 45.0, 40.0]
    assert got == pytest.approx(want, abs=1e-6)
    # at the jump itself: the side of the segment asking (a step that ends there, one that
    # starts there), so that neither flies the other's control at its end stage
    assert _evaluate(rows, np.array([8.0]), segment_start_s=6.0)[0, 0] == pytest.approx(70.0)
    assert _evaluate(rows, np.array([8.0]), segment_start_s=8.0)[0, 0] == pytest.approx(60.0)
    # a cubic table splits at the jump too: each run its own spline
    cubic = _evaluate(steering_table_rows(t, pitch, azimuth), np.array([8.0 - 1e-9, 8.0 + 1e-9]))
    assert cubic[:, 0] == pytest.approx([70.0, 60.0], abs=1e-6)


def test_an_azimuth_across_north_turns_the_short_way() -> None:
    t = np.array([0.0, 1.0, 2.0])
    rows = steering_table_rows(t, [10.0, 10.0, 10.0], [358.0, 0.0, 2.0], "linear")
    got = _evaluate(rows, np.array([0.5, 1.5]))[:, 1]
    assert np.mod(got, 360.0) == pytest.approx([359.0, 1.0], abs=1e-9)


def _tabulated(config: Config, steering: dict) -> Config:
    data = config.toml_data()
    data["guidance"] = {"law": "tabulated", "steering": steering}
    return Config.model_validate(data)


def test_a_tabulated_eq2_flight_flies_as_eq2() -> None:
    config = load_config()
    b = config.mission.basic_design
    design = [[b.t1_s, b.tf_s, b.theta1_deg]]
    reference = simulate(config, design, history=True)
    h = reference.histories[0].as_table()
    t0 = config.mission.vertical_rise_s
    keep = (h["time_s"] >= t0) & np.concatenate([np.diff(h["time_s"]) > 0, [True]])
    t, pitch = h["time_s"][keep], h["pitch_deg"][keep]
    azimuth = np.degrees(np.unwrap(np.radians(h["heading_deg"][keep])))
    # eq. (2) changes form at t1: a jump in the table (each side its own spline)
    before, after = t < b.t1_s, t > b.t1_s
    grid = np.concatenate([t[before], [b.t1_s, b.t1_s], t[after]])

    def at(values: np.ndarray) -> np.ndarray:
        left = np.interp(b.t1_s, t, values)
        return np.concatenate([values[before], [left, left], values[after]])

    pitch_t1 = float(np.degrees(np.radians(b.theta1_deg)))
    steering = {"time_s": list(map(float, grid)),
                "pitch_deg": list(map(float, np.concatenate(
                    [pitch[before], [pitch_t1, pitch_t1], pitch[after]]))),
                "azimuth_deg": list(map(float, at(azimuth))),
                "t1_s": b.t1_s}
    flown = simulate(_tabulated(config, steering), np.zeros((1, 0)))
    assert flown.status[0] == reference.status[0]
    assert flown.time_s[0] == pytest.approx(b.tf_s)
    # measured 0.21 m and 1.0e-3 m/s: the heading read off the history's rows and splined
    # (the pitch is eq. (2)'s quadratic and line, which the splines reproduce); 1 m and
    # 0.01 m/s leave room for that, and a pitch 0.001 deg low throughout misses by 17 m
    assert flown.altitude_m[0] == pytest.approx(reference.altitude_m[0], abs=1.0)
    assert flown.speed_mps[0] == pytest.approx(reference.speed_mps[0], abs=0.01)
    assert flown.mass_kg[0] == pytest.approx(reference.mass_kg[0], rel=1e-12)


def test_a_jump_keeps_rk4_fourth_order() -> None:
    """A table that jumps by 10 deg at 200 s, flown with RK4 at 2 s and at 0.25 s: a step's
    last stage at the jump flies its own side's control (physics.guidance
    .tabulated_direction_rad), so the two agree as RK4 agrees without a jump. Taking the other
    side there made the 2 s flight miss by 150 m (first order); fourth order, 3 m."""
    config = load_config()
    b = config.mission.basic_design
    t = np.array([10.0, 100.0, b.t1_s, b.t1_s, 200.0, 200.0, 300.0, 365.0])
    pitch = np.array([80.0, 50.0, 30.0, 30.0, 20.0, 10.0, 0.0, -5.0])
    jumped = _tabulated(config, {"time_s": list(t), "pitch_deg": list(pitch),
                                 "azimuth_deg": [90.0] * t.size, "t1_s": b.t1_s,
                                 "interpolation": "linear"})
    coarse = simulate(jumped, np.zeros((1, 0)), step_s=2.0)
    fine = simulate(jumped, np.zeros((1, 0)), step_s=0.25)
    assert coarse.altitude_m[0] == pytest.approx(fine.altitude_m[0], abs=5.0)
    assert coarse.speed_mps[0] == pytest.approx(fine.speed_mps[0], abs=0.05)


BASE = config_to_toml(load_config())


@pytest.mark.parametrize("steering, words", [
    ("time_s = [0.0, 1.0, 2.0]\npitch_deg = [90.0, 80.0]\nazimuth_deg = [90.0, 90.0, 90.0]",
     "pitch_deg has 2 values and time_s 3"),
    ("time_s = [0.0, 2.0, 1.0]\npitch_deg = [90.0, 80.0, 70.0]\nazimuth_deg = [90.0, 90.0, 90.0]",
     "time_s[2] = 1 s is before time_s[1]"),
    ("time_s = [0.0, 1.0, 1.0, 1.0, 2.0]\npitch_deg = [90.0, 80.0, 70.0, 60.0, 50.0]\n"
     "azimuth_deg = [90.0, 90.0, 90.0, 90.0, 90.0]", "given three times"),
    ("time_s = [0.0, 1.0]\npitch_deg = [90.0, 91.0]\nazimuth_deg = [90.0, 90.0]",
     "pitch_deg[1] = 91"),
    ("time_s = [0.0, 1.0, 1.0]\npitch_deg = [90.0, 80.0, 70.0]\nazimuth_deg = [90.0, 90.0, 90.0]",
     "repeats its first or last time"),
    ("time_s = [-1.0, 1.0]\npitch_deg = [90.0, 80.0]\nazimuth_deg = [90.0, 90.0]",
     "after lift-off"),
])
def test_a_bad_table_is_a_one_line_error(steering, words) -> None:
    text = BASE.replace('[guidance]\nlaw = "paper"', '[guidance]\nlaw = "tabulated"') \
        + "\n[guidance.steering]\n" + steering + "\n"
    with pytest.raises(ConfigError, match=r"guidance\.steering") as info:
        parse_config(text)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_the_law_needs_its_table_and_others_refuse_it() -> None:
    text = BASE.replace('[guidance]\nlaw = "paper"', '[guidance]\nlaw = "tabulated"')
    with pytest.raises(ConfigError, match=r"guidance\.steering is missing"):
        parse_config(text)
    table = "\n[guidance.steering]\ntime_s = [0.0, 1.0]\npitch_deg = [90.0, 80.0]\n" \
        "azimuth_deg = [90.0, 90.0]\n"
    with pytest.raises(ConfigError, match="steering is a setting of law 'tabulated'"):
        parse_config(BASE + table)
    # the paper's booster separates at t1: the table must say when
    with pytest.raises(DesignError, match="t1_s"):
        simulate(parse_config(text + table), np.zeros((1, 0)))
