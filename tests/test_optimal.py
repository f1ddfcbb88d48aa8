"""The optimal ascent (optimal.solve, ``ascent optimal``): the published Delta III optimum,
the paper's vehicle under an angle-of-attack limit, a target out of reach, and the command.

Betts (Practical Methods for Optimal Control and Estimation Using Nonlinear Programming, 2nd
ed., SIAM 2010, Ex. 6.15) gives 7 529.71 kg for the Delta III GTO ascent, as do YAPSS
(7 529.71), ASSET (7 529.75) and PSOPT (7 529.66): the tolerance, 0.01 % (0.75 kg), is the
issue's and ten times their spread. Solve times are measured by benchmarks/optimal.py, not here.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import tomli_w

pytest.importorskip("casadi")

from robust_ascent.cli import main
from robust_ascent.config import load_config, with_law
from robust_ascent.optimal.output import history, replay, summary
from robust_ascent.optimal.solve import solve_optimal
from robust_ascent.physics.orbit import orbit_elements
from robust_ascent.simulate import simulate

BETTS_FINAL_MASS_KG = 7529.71


@pytest.fixture(scope="module")
def gto():
    config = load_config(vehicle="delta-iii-gto")
    return config, solve_optimal(config)


def test_delta_iii_gto_matches_the_published_optimum(gto) -> None:
    _, result = gto
    assert result.status == "optimal"
    assert abs(result.final_mass_kg - BETTS_FINAL_MASS_KG) < 1e-4 * BETTS_FINAL_MASS_KG
    # Betts: about 924.1 s
    assert result.final_time_s == pytest.approx(924.1, abs=0.5)
    # the mesh stopped because doubling it moved the final mass by less than 1 kg
    assert len(result.meshes) >= 2
    assert abs(result.meshes[-1].final_mass_kg - result.meshes[-2].final_mass_kg) < 1.0


def test_delta_iii_gto_meets_the_orbit(gto) -> None:
    config, result = gto
    tr = result.trajectory
    model = result.model
    elements = orbit_elements(tr["position_m"][-1], tr["velocity_mps"][-1], model.mu_m3ps2,
                              model.earth_radius_m)
    orbit = config.mission.target.orbit
    assert elements["semi_major_axis_km"] * 1e3 == pytest.approx(orbit.semi_major_axis_m,
                                                               abs=10.0)
    assert elements["eccentricity"] == pytest.approx(orbit.eccentricity, abs=1e-6)
    assert elements["inclination_deg"] == pytest.approx(orbit.inclination_deg, abs=1e-5)
    assert elements["node_deg"] == pytest.approx(orbit.node_deg, abs=1e-5)
    assert elements["argument_of_perigee_deg"] == pytest.approx(orbit.argument_of_perigee_deg,
                                                                abs=1e-4)
    # the state is continuous and the mass falls by the burns and drops only
    assert np.all(np.diff(tr["time_s"]) >= 0.0)
    assert np.all(np.diff(tr["mass_kg"]) <= 1e-9)
    assert np.allclose(np.linalg.norm(tr["thrust_axis"], axis=1), 1.0, atol=1e-6)


def test_paper_vehicle_optimum_keeps_the_alpha_limit() -> None:
    config = load_config()
    config = config.model_copy(update={"optimal": config.optimal.model_copy(
        update={"max_alpha_deg": 8.0})})
    result = solve_optimal(config)
    assert result.status == "optimal", result.message
    table = history(result)
    data = summary(result, config, table)
    alpha = data["constraints"]["angle_of_attack_deg"]
    assert alpha["max"] <= 8.0 + 1e-3
    assert alpha["active"]
    final = data["final"]
    target = config.mission.target
    assert final["altitude_m"] == pytest.approx(target.altitude_m, abs=1.0)
    assert final["inertial_speed_mps"] == pytest.approx(target.speed_mps, abs=0.01)
    assert final["inertial_flight_path_angle_deg"] == pytest.approx(0.0, abs=1e-4)
    # more than any guided design of the project reaches (158 651.6 kg, the tabulated first
    # arc, within a tighter envelope), less than the unlimited optimum (159 977 kg)
    assert 158_700.0 < result.final_mass_kg < 159_977.0
    # the optimal first arc, flown by the kernel with guidance after t1, reaches the target
    # and carries more than the closed-loop optimum (158 492.3 kg), less than the optimum
    design = data["first_arc_design"]
    assert design is not None and design["t1_s"] == pytest.approx(result.staging_time_s)
    flown = simulate(with_law(config, "closed-loop-tabulated"), [list(design.values())])
    assert flown.reached()[0]
    assert 158_492.3 < flown.mass_kg[0] < result.final_mass_kg
    # the whole optimum replayed open loop by the kernel (the tabulated law) misses the
    # target by less than 100 m and 0.5 m/s (the bound; measured 8.8 m, 3e-4 m/s:
    # the collocation's own discretisation error, the two models agreeing to 1 m)
    replayed, entry = replay(config, result, table)
    assert replayed is not None and entry["status"] == "ok" and entry["reached"]
    assert abs(entry["misses"]["altitude_m"]) < 100.0
    assert abs(entry["misses"]["speed_mps"]) < 0.5
    assert abs(entry["misses"]["flight_path_angle_deg"]) < 0.01
    # an open-loop flight to the same final time burns the same propellant
    assert entry["final_mass_kg"] == pytest.approx(result.final_mass_kg, abs=1e-3)


def test_unreachable_speed_is_reported_with_the_largest_reachable() -> None:
    config = load_config()
    target = config.mission.target.model_copy(update={"velocity_frame": "relative"})
    config = config.model_copy(update={"mission": config.mission.model_copy(
        update={"target": target})})
    result = solve_optimal(config)
    assert result.status == "unreachable"
    assert result.reachable_speed_mps is not None
    # 7 800 m/s inertial is within reach; Earth-relative the rotation's 408 m/s is missing
    assert 7_300.0 < result.reachable_speed_mps < 7_800.0 - 100.0
    assert "out of reach" in result.message
    # all the propellant burnt: the final mass is the dry mass
    assert result.final_mass_kg == pytest.approx(result.phase_plan.final_dry_mass_kg, abs=0.5)


def test_command_writes_its_outputs(tmp_path, capsys) -> None:
    out = tmp_path / "optimum"
    code = main(["optimal", "--vehicle", "delta-iii-gto", "--out", str(out), "--json",
                 "--intervals", "20"])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "history.csv", "optimal.json", "optimal.png", "replay.toml"]
    written = json.loads((out / "optimal.json").read_text())
    assert written["final_mass_kg"] == printed["final_mass_kg"]
    assert math.isclose(written["final_mass_kg"], BETTS_FINAL_MASS_KG, rel_tol=1e-4)
    assert {"status", "constraints", "mesh", "orbit", "final", "phases"} <= set(written)
    header = (out / "history.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "phase", "altitude_m"]
    # the replay: its config reloads and flies the optimum's steering open loop; this
    # optimum is free from lift-off, which the kernel's 0.2 s vertical rise is not, and the
    # note says so (its miss measured 48 m and 0.50 m/s: 1.1 m with the rise in both)
    entry = written["replay"]
    assert entry["config"] == "replay.toml" and "vertical rise" in entry["note"]
    replayed = load_config(out / "replay.toml")
    assert replayed.guidance.law == "tabulated" and replayed.mission.flight_end == "tf"
    flown = simulate(replayed, np.zeros((1, 0)))
    assert flown.mass_kg[0] == pytest.approx(entry["final_mass_kg"], rel=1e-12)
    assert flown.time_s[0] == pytest.approx(written["final_time_s"])
    # the table gives the thrust's azimuth: no launch azimuth is searched for the target's
    # inclination, and a table that misses the plane is a flight off target, not an error
    data = replayed.toml_data()
    data["guidance"]["steering"]["azimuth_deg"] = [
        a + 0.5 for a in data["guidance"]["steering"]["azimuth_deg"]]
    off = simulate(type(replayed).model_validate(data), np.zeros((1, 0)))
    assert off.status[0] == "off_target"


@pytest.mark.parametrize("args, words", [
    (["--max-alpha", "-1"], "--max-alpha -1"),
    (["--max-q", "nan"], "--max-q nan: give a finite number"),
    (["--intervals", "1"], "--intervals 1"),
    (["--speed-frame", "relative"], "state target"),
])
def test_command_refuses_bad_flags(args, words, capsys) -> None:
    code = main(["optimal", "--vehicle", "delta-iii-gto", *args])
    err = capsys.readouterr().err
    assert code == 2
    assert words in err
    assert len(err.strip().splitlines()) == 1


def test_path_limits_take_the_configs_units() -> None:
    """kPa deg to Pa rad: 183 kPa deg is 3 194 Pa rad (a limit in the wrong unit would be
    3 283 times too loose and never bind)."""
    from robust_ascent.optimal.solve import OptimalSettings

    config = load_config()
    config = config.model_copy(update={"optimal": config.optimal.model_copy(update={
        "max_alpha_deg": 8.0, "max_dynamic_pressure_kpa": 43.8, "max_q_alpha_kpa_deg": 183.0,
        "max_axial_g": 5.0})})
    limits = OptimalSettings.of(config).limits
    assert limits.alpha_max_rad == pytest.approx(math.radians(8.0))
    assert limits.q_max_pa == pytest.approx(43_800.0)
    assert limits.q_alpha_max_parad == pytest.approx(183e3 * math.pi / 180.0)
    assert limits.axial_max_g == 5.0


def test_a_staging_guess_past_the_burnout_starts_before_it() -> None:
    """Table 3's robust design stages at 170 s, after the booster's burnout (153.55 s): the
    phases start from just before the burnout, the booster never carried empty."""
    from robust_ascent.optimal.phases import phase_plan

    plan = phase_plan(load_config(), 170.0, (100.0, 200.0))
    assert plan.t1_guess_s < 153.55
    assert plan.t1_bounds_s is not None and plan.t1_bounds_s[1] == pytest.approx(153.549, abs=1e-3)


def test_unreachable_orbit_is_reported_with_the_largest_reachable_apogee() -> None:
    """The Delta III aimed at a = 90 000 km, e = 0.92 (apogee 165 000 km): out of reach; the
    answer is the highest apogee it reaches on the target's perigee, plane and apsides."""
    config = load_config(vehicle="delta-iii-gto")
    orbit = config.mission.target.orbit.model_copy(update={"semi_major_axis_m": 9.0e7,
                                                          "eccentricity": 0.92})
    target = config.mission.target.model_copy(update={"orbit": orbit})
    config = config.model_copy(update={"mission": config.mission.model_copy(
        update={"target": target})})
    result = solve_optimal(config)
    assert result.status == "unreachable"
    assert "out of reach" in result.message
    apogee = result.reachable_apogee_altitude_m
    # the perigee held at the target's 822 km costs apogee: 23 338 km when measured, below the
    # GTO's 35 786 km (at a 180 km perigee) and far below the target's 165 000 km
    assert apogee is not None and 0.0 < apogee < 9.0e7 * 1.92 - result.model.earth_radius_m
    tr = result.trajectory
    elements = orbit_elements(tr["position_m"][-1], tr["velocity_mps"][-1],
                              result.model.mu_m3ps2, result.model.earth_radius_m)
    assert elements["apogee_altitude_km"] * 1e3 == pytest.approx(apogee, abs=100.0)
    assert elements["perigee_altitude_km"] * 1e3 == pytest.approx(
        9.0e7 * 0.08 - result.model.earth_radius_m, abs=100.0)
    assert result.final_mass_kg == pytest.approx(result.phase_plan.final_dry_mass_kg, abs=0.5)


def test_optimize_states_the_best_designs_gap_to_the_bound(tmp_path, capsys) -> None:
    """``ascent optimize --bound``: the optimum under the best design's own peak q and
    q|alpha| (studies.bound.design_bound), and the gap; a coarse mesh (10 intervals, 100 kg)
    keeps it to seconds, well inside the gap of hundreds of kg."""
    data = load_config().toml_data()
    data["optimal"].update(intervals=10, mass_tolerance_kg=100.0)
    path = tmp_path / "coarse.toml"
    path.write_text(tomli_w.dumps(data))
    code = main(["optimize", "--config", str(path), "--law", "closed-loop", "--generations",
                 "1", "--population", "4", "--samples", "2", "--bound", "--json",
                 "--no-progress"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    bound = result["bound"]
    assert bound["status"] == "optimal"
    assert bound["design_final_mass_kg"] == pytest.approx(result["best"]["final_mass_kg"])
    assert bound["gap_kg"] == pytest.approx(bound["final_mass_kg"] - bound["design_final_mass_kg"])
    assert bound["gap_kg"] > 100.0  # an upper bound, beyond the mesh's tolerance
    assert main(["optimize", "--resume", str(tmp_path), "--bound"]) == 2
    assert "--bound applies to a new run" in capsys.readouterr().err
