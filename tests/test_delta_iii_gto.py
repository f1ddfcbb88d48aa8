"""The Delta III GTO benchmark (`--vehicle delta-iii-gto`): Betts, "Practical Methods for
Optimal Control and Estimation Using Nonlinear Programming", 2nd ed., SIAM 2010, Example 6.15.

Its published optimum is 7 529.7 kg at the end of the second-stage burn (Betts; YAPSS
7 529.71 kg, ASSET 7 529.75 kg, PSOPT 7 529.66 kg) with a free thrust direction. The closed-
loop law (eq. 2's first arc, then explicit guidance with plane control and a free injection
point) must come within 1 % of it on the target orbit: a within 10 km, e within 5e-4,
inclination and node within 0.01 deg, argument of perigee within 0.1 deg.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from robust_ascent import load_config, simulate
from robust_ascent.config.models import Config, OrbitTarget
from robust_ascent.physics.orbit import orbit_elements
from robust_ascent.studies.montecarlo import run_montecarlo

PUBLISHED_KG = 7529.7
DESIGN = (75.2, 40.176)  # benchmarks/delta_iii_gto_study.toml's optimum (README)


@pytest.fixture(scope="module")
def gto():
    return load_config(vehicle="delta-iii-gto")


def test_the_benchmark_model(gto) -> None:
    """The packaged model is the benchmark's: exponential atmosphere, C_D 0.5 without lift,
    no back-pressure, its Earth constants, the site at right ascension 0 at lift-off."""
    earth = gto.earth
    assert (earth.atmosphere, earth.sea_level_density_kgpm3, earth.scale_height_m) == (
        "exponential", 1.225, 7200.0)
    assert earth.radius_m == 6378145.0
    assert earth.surface_gravity_mps2 * earth.radius_m**2 == pytest.approx(3.986012e14,
                                                                           rel=1e-12)
    assert earth.rotation_rate_radps == 7.29211585e-5
    assert gto.vehicle.aerodynamics.table == "constant_cd050"
    assert all(e.nozzle_exit_area_per_engine_m2 == 0.0 for e in gto.vehicle.elements)
    orbit = gto.mission.target.orbit
    assert (orbit.semi_major_axis_m, orbit.eccentricity, orbit.inclination_deg,
            orbit.node_deg, orbit.argument_of_perigee_deg) == (
                24361140.0, 0.7308, 28.5, 269.8, 130.5)
    assert gto.mission.launch_latitude_deg == 28.5
    assert gto.mission.launch_right_ascension_deg == 0.0


def test_optimised_design_within_one_percent_on_the_orbit(gto) -> None:
    result = simulate(gto, [DESIGN])
    assert result.status == ["ok"]
    assert result.mass_kg[0] >= 0.99 * PUBLISHED_KG  # 7 454.4 kg; measured 7 480.4 kg
    assert abs(result.semi_major_axis_km[0] - 24361.14) < 10.0
    assert abs(result.eccentricity[0] - 0.7308) < 5e-4
    assert abs(result.inclination_deg[0] - 28.5) < 0.01
    assert abs(result.node_deg[0] - 269.8) < 0.01
    assert abs(result.argument_of_perigee_deg[0] - 130.5) < 0.1
    # injected past perigee, where it pays, as the published optimum does
    assert 1.0 < result.true_anomaly_deg[0] < 20.0
    assert result.altitude_m[0] > gto.target.altitude_m + 5000.0


def test_perigee_injection_costs_mass(gto) -> None:
    """Without the argument of perigee the flight aims at the perigee (gamma 0): the same
    design then delivers less (the 1 % line is out of reach with injection at perigee)."""
    orbit = gto.mission.target.orbit
    at_perigee = gto.model_copy(update={"mission": gto.mission.model_copy(update={
        "target": gto.mission.target.model_copy(update={"orbit": OrbitTarget(
            semi_major_axis_m=orbit.semi_major_axis_m, eccentricity=orbit.eccentricity,
            inclination_deg=orbit.inclination_deg, node_deg=orbit.node_deg)})})})
    free = simulate(gto, [DESIGN])
    fixed = simulate(at_perigee, [DESIGN])
    assert fixed.status == ["ok"]
    assert fixed.inertial_flight_path_angle_deg[0] == pytest.approx(0.0, abs=1e-3)
    assert fixed.mass_kg[0] < free.mass_kg[0] - 10.0


def test_dispersed_flights_reach_the_orbit(gto) -> None:
    """Under the Table-1-style dispersions every flight reaches the orbit; a booster that
    burns past its nominal burnout (thrust 0.7 % low) no longer sends guidance astray (it
    crashed before guidance skipped the cycles across an off-nominal staging)."""
    mc = run_montecarlo(gto, DESIGN, samples=60, seed=0)
    assert mc.summary["success"]["fraction"] == 1.0
    assert mc.summary["success"]["plane"] is True
    assert mc.summary["reserve"]["fpr_kg"] > 0.0
    # the misses are from the orbit's state at each flight's injection point
    assert mc.summary["altitude_m"]["mean_abs_dev_from_target"] < 1.0
    assert mc.summary["apogee_altitude_km"]["mean_abs_dev_from_target"] < 1.0


def test_orbit_target_by_shape_or_altitudes_agree() -> None:
    """a, e and perigee/apogee altitudes describe the same orbit."""
    by_shape = OrbitTarget(semi_major_axis_m=7e6, eccentricity=0.01)
    r_p, r_a = by_shape.radii_m(6.378e6)
    by_altitude = OrbitTarget(perigee_altitude_m=r_p - 6.378e6, apogee_altitude_m=r_a - 6.378e6)
    assert by_altitude.radii_m(6.378e6) == pytest.approx((r_p, r_a), rel=1e-15)
    normal = OrbitTarget(semi_major_axis_m=7e6, eccentricity=0.0, inclination_deg=90.0,
                         node_deg=0.0).plane_normal()
    assert normal == pytest.approx((0.0, -1.0, 0.0), abs=1e-15)  # the x-z plane, prograde


@pytest.mark.parametrize("orbit, fragment", [
    ({"semi_major_axis_m": 7e6}, "one pair, both of it"),
    ({"semi_major_axis_m": 7e6, "eccentricity": 0.1, "perigee_altitude_m": 2e5,
      "apogee_altitude_m": 2e5}, "one pair"),
    ({"semi_major_axis_m": 7e6, "eccentricity": 0.1, "node_deg": 10.0}, "needs inclination"),
    ({"semi_major_axis_m": 7e6, "eccentricity": 0.1, "inclination_deg": 30.0,
      "argument_of_perigee_deg": 10.0}, "needs node_deg"),
])
def test_orbit_target_errors_name_the_fix(orbit: dict, fragment: str) -> None:
    with pytest.raises(ValueError, match=fragment):
        OrbitTarget(**orbit)


def test_node_needs_the_launch_right_ascension() -> None:
    base = load_config(vehicle="delta-iii-gto").toml_data()
    base["mission"].pop("launch_right_ascension_deg")
    with pytest.raises(ValueError, match="launch_right_ascension_deg"):
        Config.model_validate(base)


def test_perigee_below_the_surface_is_refused() -> None:
    base = load_config(vehicle="delta-iii-gto").toml_data()
    base["mission"]["target"]["orbit"]["eccentricity"] = 0.74
    with pytest.raises(ValueError, match="perigee below the surface"):
        Config.model_validate(base)


def test_orbit_elements_round_trip() -> None:
    """orbit_elements recovers the elements of a state built from them (Vallado's
    algorithm 10, written out here)."""
    mu, a, e = 3.986e14, 24361.14e3, 0.7308
    inc, node, argp, nu = (math.radians(x) for x in (28.5, 269.8, 130.5, 7.0))
    p = a * (1 - e * e)
    r_pqw = p / (1 + e * math.cos(nu)) * np.array([math.cos(nu), math.sin(nu), 0.0])
    v_pqw = math.sqrt(mu / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])

    def rz(x: float) -> np.ndarray:
        return np.array([[math.cos(x), -math.sin(x), 0], [math.sin(x), math.cos(x), 0],
                         [0, 0, 1]])

    rx = np.array([[1, 0, 0], [0, math.cos(inc), -math.sin(inc)],
                   [0, math.sin(inc), math.cos(inc)]])
    rot = rz(node) @ rx @ rz(argp)
    out = orbit_elements((rot @ r_pqw)[None], (rot @ v_pqw)[None], mu, 6378e3)
    assert out["semi_major_axis_km"][0] == pytest.approx(a / 1e3, rel=1e-12)
    assert out["eccentricity"][0] == pytest.approx(e, rel=1e-12)
    assert out["inclination_deg"][0] == pytest.approx(28.5, abs=1e-10)
    assert out["node_deg"][0] == pytest.approx(269.8, abs=1e-10)
    assert out["argument_of_perigee_deg"][0] == pytest.approx(130.5, abs=1e-9)
    assert out["true_anomaly_deg"][0] == pytest.approx(7.0, abs=1e-9)
