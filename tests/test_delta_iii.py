"""The packaged Delta III benchmark vehicle (data/delta-iii.toml) against its published table.

Source: Betts, "Practical Methods for Optimal Control and Estimation Using Nonlinear
Programming", 2nd ed., SIAM 2010, Example 6.15, as also set up in the GPOPS-II "launch vehicle
ascent" example, ASSET (doc/examples/Delta3.rst) and YAPSS (examples/delta_iii_ascent.py).
The expected masses are computed here from that table alone, not from the configuration.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import robust_ascent
from robust_ascent import load_config, simulate
from robust_ascent.config import Config
from robust_ascent.data.aero_tables import load_aero_table, packaged_tables

G0 = 9.80665  # the unit convention of Isp (Element.mass_flow_kgps)
DELTA_III = Path(robust_ascent.__file__).parent / "data" / "delta-iii.toml"

# The published table, per booster / per stage: gross and propellant mass (kg), thrust (N),
# Isp (s), burn time (s). Isp as the sources list it to 8 figures (T tau / (m_prop g0)).
SOLID = {"gross": 19290.0, "propellant": 17010.0, "thrust": 628500.0, "isp": 283.33364,
         "burn": 75.2}
FIRST = {"gross": 104380.0, "propellant": 95550.0, "thrust": 1083100.0, "isp": 301.68776,
         "burn": 261.0}
SECOND = {"gross": 19300.0, "propellant": 16820.0, "thrust": 110094.0, "isp": 467.21311,
          "burn": 700.0}
PAYLOAD_KG = 4164.0
LIFTOFF_MASS_KG = 301454.0  # published: 9 solids + first + second stage + payload


def flow(stage: dict[str, float]) -> float:
    """Published mass flow of one engine, T / (Isp g0), kg/s."""
    return stage["thrust"] / (stage["isp"] * G0)


def dry(stage: dict[str, float]) -> float:
    return stage["gross"] - stage["propellant"]


# Published staging times: six solids out at 75.2 s, the three air-lit ones 75.2 s later,
# the first stage at 261 s.
T_SOLIDS_LIFTOFF = SOLID["burn"]
T_SOLIDS_AIR = 2 * SOLID["burn"]
T_FIRST_STAGE = FIRST["burn"]


def published_mass_after(separation: str) -> float:
    """Mass right after a separation: lift-off mass minus the propellant burnt at the
    published flow rates minus the dry masses dropped so far."""
    m = LIFTOFF_MASS_KG
    m -= (6 * flow(SOLID) + flow(FIRST)) * T_SOLIDS_LIFTOFF + 6 * dry(SOLID)
    if separation == "solids_liftoff":
        return m
    m -= (3 * flow(SOLID) + flow(FIRST)) * (T_SOLIDS_AIR - T_SOLIDS_LIFTOFF) + 3 * dry(SOLID)
    if separation == "solids_air":
        return m
    m -= flow(FIRST) * (T_FIRST_STAGE - T_SOLIDS_AIR) + dry(FIRST)
    return m


@pytest.fixture(scope="module")
def delta_iii() -> Config:
    return load_config(DELTA_III)


@pytest.fixture(scope="module")
def history(delta_iii: Config) -> dict[str, np.ndarray]:
    design = delta_iii.mission.basic_design
    # every staging must happen before the flight ends, within the allowed flight time
    assert T_FIRST_STAGE < design.tf_s < delta_iii.numerics.max_flight_time_s
    # the open-loop paper law to tf: every staging happens at its planned time
    result = simulate(delta_iii, [design.as_tuple()], history=True, law="paper")
    assert result.completed[0]  # flies to tf; the paper law does not aim at the target
    assert result.histories is not None
    return result.histories[0].as_table()


def separation_rows(table: dict[str, np.ndarray]) -> list[int]:
    """Index of the row right after each mass drop: rows are recorded before and after a
    separation at the same time, the second one lighter."""
    t, m = table["time_s"], table["mass_kg"]
    return [i for i in range(1, len(t)) if t[i] == t[i - 1] and m[i] < m[i - 1]]


def test_packaged_files_resolve(delta_iii: Config) -> None:
    assert "constant_cd050" in packaged_tables()
    assert delta_iii.vehicle.aerodynamics.table == "constant_cd050"
    table = load_aero_table("constant_cd050")
    assert np.all(table.cd == 0.5)
    assert np.all(table.cl == 0.0)
    assert delta_iii.vehicle.aerodynamics.reference_area_m2 == pytest.approx(4 * np.pi, rel=1e-15)
    earth = delta_iii.earth
    # the benchmark gives mu; the configuration holds g0 = mu / R^2
    assert earth.surface_gravity_mps2 * earth.radius_m**2 == pytest.approx(3.986012e14, rel=1e-12)
    assert [e.nozzle_exit_area_per_engine_m2 for e in delta_iii.vehicle.elements] == [0.0] * 4


def test_liftoff_mass(delta_iii: Config, history: dict[str, np.ndarray]) -> None:
    # 1 kg: the published masses are whole kilograms; the sum is in fact exact
    assert 9 * SOLID["gross"] + FIRST["gross"] + SECOND["gross"] + PAYLOAD_KG == LIFTOFF_MASS_KG
    assert delta_iii.vehicle.liftoff_mass_kg == pytest.approx(LIFTOFF_MASS_KG, abs=1.0)
    assert history["mass_kg"][0] == pytest.approx(LIFTOFF_MASS_KG, abs=1.0)


@pytest.mark.parametrize(
    ("order", "separation", "published_time_s"),
    [(0, "solids_liftoff", T_SOLIDS_LIFTOFF), (1, "solids_air", T_SOLIDS_AIR),
     (2, "first_stage", T_FIRST_STAGE)],
)
def test_mass_after_separation(
    history: dict[str, np.ndarray], order: int, separation: str, published_time_s: float
) -> None:
    rows = separation_rows(history)
    assert len(rows) == 3  # the second stage stays attached
    row = rows[order]
    # 1e-3 s: the burn times come out of m_prop / (T / (Isp g0)) with the 8-figure Isp, which
    # reproduces 75.2 / 150.4 / 261 s to a few microseconds; a wrong engine count, Isp or
    # ignition event would move them by seconds
    assert history["time_s"][row] == pytest.approx(published_time_s, abs=1e-3)
    # 1 kg, the resolution of the published masses. Mass is linear in time within a phase, so
    # RK4 integrates it exactly and the model agrees to round-off (~1e-9 kg); the published
    # value carries the flow times the few-microsecond burn-time offset (< 0.01 kg)
    expected = published_mass_after(separation)
    assert history["mass_kg"][row] == pytest.approx(expected, abs=1.0)
    # the benchmark's own phase masses (GPOPS-II, YAPSS, ASSET: first-stage propellant burnt
    # in proportion to time, 95 550 kg x t / 261 s) agree to the same 1 kg
    first_burnt = FIRST["propellant"] * min(published_time_s, FIRST["burn"]) / FIRST["burn"]
    solids = {"solids_liftoff": 6, "solids_air": 9, "first_stage": 9}[separation]
    benchmark = (LIFTOFF_MASS_KG - solids * SOLID["gross"] - first_burnt
                 - (dry(FIRST) if separation == "first_stage" else 0.0))
    assert history["mass_kg"][row] == pytest.approx(benchmark, abs=1.0)


@pytest.mark.parametrize(
    ("start_s", "end_s", "engines"),
    [(0.0, T_SOLIDS_LIFTOFF, "6 solids + first stage"),
     (T_SOLIDS_LIFTOFF, T_SOLIDS_AIR, "3 solids + first stage"),
     (T_SOLIDS_AIR, T_FIRST_STAGE, "first stage"),
     (T_FIRST_STAGE, np.inf, "second stage")],
)
def test_mass_flow_of_each_phase(
    history: dict[str, np.ndarray], start_s: float, end_s: float, engines: str
) -> None:
    published = {
        "6 solids + first stage": 6 * flow(SOLID) + flow(FIRST),
        "3 solids + first stage": 3 * flow(SOLID) + flow(FIRST),
        "first stage": flow(FIRST),
        "second stage": flow(SECOND),
    }[engines]
    t, m = history["time_s"], history["mass_kg"]
    # steps strictly inside the phase (0.01 s clear of its events, which the model places a few
    # microseconds from the published times); no separation row can fall among them
    inside = np.flatnonzero((t[:-1] >= start_s + 0.01) & (t[1:] <= end_s - 0.01))
    assert inside.size >= 5
    slope = -(m[inside + 1] - m[inside]) / (t[inside + 1] - t[inside])
    # relative 1e-9: the flow is constant within a phase and RK4 integrates it exactly; what
    # is left is round-off of a ~1e5 kg mass over ~2 s steps (~1e-11 relative)
    np.testing.assert_allclose(slope, published, rtol=1e-9)
    # and the published burn times: flow = m_prop / tau to the 8 figures of Isp (rel 1e-6)
    by_burn_time = {
        "6 solids + first stage": 6 * SOLID["propellant"] / SOLID["burn"]
        + FIRST["propellant"] / FIRST["burn"],
        "3 solids + first stage": 3 * SOLID["propellant"] / SOLID["burn"]
        + FIRST["propellant"] / FIRST["burn"],
        "first stage": FIRST["propellant"] / FIRST["burn"],
        "second stage": SECOND["propellant"] / SECOND["burn"],
    }[engines]
    np.testing.assert_allclose(slope, by_burn_time, rtol=1e-6)


def test_closed_loop_reaches_low_orbit():
    """The packaged Delta III flies closed-loop to a 200 km circular orbit (orbit target):
    within 100 m, 0.5 m/s and 0.01 deg, with propellant left in the second stage (measured
    4.6 t for the basic design, cut-off at 768 s of the 961 s available)."""
    config = load_config(vehicle="delta-iii")
    assert config.guidance.law == "closed-loop"
    target = config.target
    circular = math.sqrt(3.986012e14 / (6378145.0 + 200e3))
    assert target.speed_mps == pytest.approx(circular, rel=1e-12)
    result = simulate(config, [(100.0, 30.0), (150.0, 25.0)])
    assert result.status == ["ok", "ok"]
    misses = result.target_misses(target)
    assert np.all(np.abs(misses) < [100.0, 0.5, 0.01])
    assert np.all(result.propellant_left_kg > 1000.0)
    assert np.all(result.time_s < 961.0)
    assert np.all(np.abs(result.apogee_altitude_km - 200.0) < 1.0)


def test_closed_loop_kernel_agrees_with_the_reference_across_stagings():
    """Guidance from t1 = 100 s through three more burns: kernel (2 s steps) and adaptive
    reference agree on the cut-off within 0.05 s (measured 0.017 s) and both meet the orbit.
    The second stage's thrust-to-weight is 0.5: for about 18 s after its ignition the steering
    asks for more than straight-up thrust and is clipped (counted in the guidance state)."""
    from robust_ascent.physics import peg
    from robust_ascent.plan import compile_plan, run_kernel
    from robust_ascent.reference import simulate_reference

    config = load_config(vehicle="delta-iii")
    fast = simulate(config, [(100.0, 30.0)])
    slow = simulate_reference(config, [(100.0, 30.0)])
    assert fast.status == slow.status == ["ok"]
    assert abs(fast.time_s[0] - slow.time_s[0]) < 0.05
    for result in (fast, slow):
        assert np.all(np.abs(result.target_misses(config.target)) < [100.0, 0.5, 0.01])
    out = run_kernel(compile_plan(config, [(100.0, 30.0)]))
    assert 1 <= out.gstate[0, peg.GS_SATURATED] <= 15  # cycles of 2 s
