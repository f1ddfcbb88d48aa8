"""Guidance laws: pitch programs against hand-computed values, cut-off events, the
closed-loop law reaching its target in the kernel and the reference path, and depletion."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from robust_ascent.config import load_config, with_law
from robust_ascent.config.models import Guidance, Target
from robust_ascent.errors import DesignError
from robust_ascent.guidance import LAWS, law_named
from robust_ascent.physics import guidance as kernel
from robust_ascent.physics import peg
from robust_ascent.plan import ElementArrays, compile_plan
from robust_ascent.reference import simulate_reference
from robust_ascent.simulate import simulate

FLOW = 2580329.28 / (430.0 * 9.80665)  # kg/s per engine, T_vac / (Isp g0)
CORE_GROSS_KG = 828461.064
CORE_PROPELLANT_KG = 670950.126
NO_STATE = np.zeros(peg.GS_SIZE)
D2R = math.pi / 180.0


def _with(config, *, law=None, flight_end=None, speed=None, altitude=200e3, **guidance):
    mission = config.mission
    if speed is not None:
        mission = mission.model_copy(
            update={"target": Target(altitude_m=altitude, speed_mps=speed)})
    if flight_end is not None:
        mission = mission.model_copy(update={"flight_end": flight_end})
    config = config.model_copy(update={"mission": mission})
    if law is not None:
        config = config.model_copy(update={"guidance": Guidance(law=law, **guidance)})
    return config


# --- pitch programs, by hand -----------------------------------------------------------------
# t0 = 10 s, t1 = 150 s, tf = 350 s, theta1 = 30 deg, theta_f = -20 deg:
# first arc at t = 80 s (halfway): (90 - 30) / 140^2 * 70^2 + 30 = 60 / 4 + 30 = 45 deg.
T0, T1, TF, TH1, THF = 10.0, 150.0, 350.0, 30.0, -20.0


@pytest.mark.parametrize(
    ("t", "expected_deg"),
    [(5.0, 90.0), (10.0, 90.0), (80.0, 45.0), (150.0, 30.0), (250.0, 15.0), (350.0, 0.0),
     (450.0, -15.0), (2000.0, -90.0)],
)
def test_paper_pitch_by_hand(t, expected_deg):
    """Eq. (2): linear from 30 deg at t1 to 0 at tf, continued past tf (250 s: 15 deg), but
    never below -90 deg (a cut-off flight may run long past tf)."""
    params = np.array([T0, T1, TF, TH1 * D2R])
    got = kernel.pitch_angle_rad(kernel.PAPER_PITCH, params, NO_STATE, t) / D2R
    assert got == pytest.approx(expected_deg, abs=1e-12)


@pytest.mark.parametrize(
    ("t", "expected_deg"),
    [(80.0, 45.0), (150.0, 30.0), (250.0, 5.0), (350.0, -20.0), (400.0, -32.5),
     (1000.0, -90.0)],
)
def test_final_pitch_by_hand(t, expected_deg):
    """Linear from 30 deg at t1 to -20 deg at tf: halfway 5 deg; 50 s past tf, -32.5 deg."""
    params = np.array([T0, T1, TF, TH1 * D2R, THF * D2R])
    got = kernel.pitch_angle_rad(kernel.PAPER_FINAL_PITCH, params, NO_STATE, t) / D2R
    assert got == pytest.approx(expected_deg, abs=1e-12)


@pytest.mark.parametrize(
    ("t", "expected_deg"),
    [(80.0, 45.0), (150.0, 30.0),
     # halfway: tan = (tan 30 + tan(-20)) / 2 = (0.5773503 - 0.3639702) / 2 = 0.1066900
     (250.0, 6.0898510),
     (350.0, -20.0),
     # 100 s past tf: tan = tan(-20) + (tan(-20) - tan 30) / 2 = -0.8346305
     (450.0, -39.8494049)],
)
def test_linear_tangent_by_hand(t, expected_deg):
    params = np.array([T0, T1, TF, TH1 * D2R, THF * D2R])
    got = kernel.pitch_angle_rad(kernel.LINEAR_TANGENT, params, NO_STATE, t) / D2R
    assert got == pytest.approx(expected_deg, abs=1e-6)  # the hand values carry 7 decimals


def test_closed_loop_pitch_by_hand():
    """Open loop (first arc, then theta1 held) until the first cycle; then the command
    sin(theta) = f_r0 + f_rdot (t - t_cycle): 0.5 - 0.01 * 20 = 0.3 -> 17.4576 deg."""
    params = np.zeros(peg.CL_SIZE)
    params[[peg.CL_T0, peg.CL_T1, peg.CL_THETA1]] = T0, T1, TH1 * D2R
    state = np.zeros(peg.GS_SIZE)
    assert kernel.pitch_angle_rad(kernel.CLOSED_LOOP, params, state, 80.0) / D2R == \
        pytest.approx(45.0, abs=1e-12)
    assert kernel.pitch_angle_rad(kernel.CLOSED_LOOP, params, state, 160.0) / D2R == \
        pytest.approx(30.0, abs=1e-12)
    state[[peg.GS_ACTIVE, peg.GS_T_CYCLE, peg.GS_FR0, peg.GS_FRDOT]] = 1.0, 200.0, 0.5, -0.01
    got = kernel.pitch_angle_rad(kernel.CLOSED_LOOP, params, state, 220.0) / D2R
    assert got == pytest.approx(math.degrees(math.asin(0.3)), abs=1e-12)


# --- the registry -----------------------------------------------------------------------------
def test_every_law_declares_its_design_once(config):
    assert list(LAWS) == ["paper", "paper-final-pitch", "linear-tangent", "closed-loop",
                          "closed-loop-tabulated", "tabulated"]
    assert LAWS["paper"].design_names == ("t1_s", "tf_s", "theta1_deg")
    assert LAWS["closed-loop"].design_names == ("t1_s", "theta1_deg")
    assert LAWS["tabulated"].design_names == ()
    for law in LAWS.values():
        if law.required_settings:  # its table is the design: tests/test_tabulated.py
            with pytest.raises(DesignError, match=r"guidance\.steering"):
                law.validate(law.as_designs(law.basic_design(config)), config)
            continue
        lower, upper = law.default_bounds()
        assert len(lower) == len(upper) == law.size
        assert law.check_bounds(lower, upper, config) is None  # the defaults all fly
        design = law.basic_design(config)
        law.validate(law.as_designs(design), config)
        assert list(law.design_dict(design)) == list(law.design_names)


def test_paper_final_pitch_at_zero_is_the_paper_law(config):
    """theta_f = 0 gives eq. (2): the same flight to 1e-9 m (the two formulas round apart)."""
    paper = simulate(config, [(153.54, 365.49, 25.34)])
    final = simulate(config, [(153.54, 365.49, 25.34, 0.0)], law="paper-final-pitch")
    assert final.altitude_m[0] == pytest.approx(paper.altitude_m[0], abs=1e-6)
    assert final.mass_kg[0] == paper.mass_kg[0]


def test_a_design_of_the_wrong_length_names_the_law(config):
    with pytest.raises(DesignError, match=r"law 'closed-loop' takes designs \[t1_s, theta1_deg\]"):
        simulate(config, [(153.54, 365.49, 25.34)], law="closed-loop")
    with pytest.raises(DesignError, match="thetaf_deg = 95 must be within -90 and 90"):
        simulate(config, [(153.54, 365.49, 25.34, 95.0)], law="linear-tangent")
    with pytest.raises(DesignError, match="guidance law 'pid' is not known"):
        law_named("pid")


# --- cut-off events ---------------------------------------------------------------------------
LT_DESIGN = (153.54, 365.49, 27.0, -15.0)


def test_speed_cutoff_is_located_on_its_condition(config):
    """Linear tangent with an inertial-speed cut-off at 7750 m/s: the kernel ends within
    1e-6 relative of the condition (the locator's tolerance is 1e-9) and within 1e-3 s of
    the reference path's cut-off (the same locator in a Dormand-Prince step at tolerance 1e-12);
    the mass is what is left, to 1 kg."""
    cfg = _with(with_law(config, "linear-tangent"), flight_end="speed", speed=7750.0)
    fast = simulate(cfg, [LT_DESIGN])
    slow = simulate_reference(cfg, [LT_DESIGN])
    assert fast.status == slow.status == ["off_target"]  # cut at the speed; h not aimed at
    assert abs(fast.inertial_speed_mps[0] / 7750.0 - 1.0) < 1e-6
    assert abs(slow.inertial_speed_mps[0] / 7750.0 - 1.0) < 1e-6
    assert abs(fast.time_s[0] - slow.time_s[0]) < 1e-3
    cut = fast.time_s[0]
    assert cut < CORE_PROPELLANT_KG / (3 * FLOW)  # before the core burns out
    # the booster left at t1; the core burnt 3 engines' flow until the cut-off
    assert fast.mass_kg[0] == pytest.approx(CORE_GROSS_KG - 3 * FLOW * cut, abs=1.0)
    assert fast.propellant_left_kg[0] == pytest.approx(CORE_PROPELLANT_KG - 3 * FLOW * cut,
                                                       abs=1.0)


def test_energy_cutoff_reaches_the_target_energy(config):
    cfg = _with(with_law(config, "linear-tangent"), flight_end="energy", speed=7750.0)
    result = simulate(cfg, [LT_DESIGN])
    mu = config.mu_m3ps2
    r = config.earth.radius_m
    energy = 0.5 * result.inertial_speed_mps[0] ** 2 - mu / (r + result.altitude_m[0])
    goal = 0.5 * 7750.0**2 - mu / (r + 200e3)
    assert result.status == ["off_target"]  # the energy, not the state, is aimed at
    assert abs(energy / goal - 1.0) < 1e-6


def test_a_cutoff_out_of_reach_is_depleted(config):
    """8500 m/s is beyond the vehicle: the flight ends at the core's burnout, 'depleted'."""
    cfg = _with(with_law(config, "linear-tangent"), flight_end="speed", speed=8500.0)
    result = simulate(cfg, [LT_DESIGN])
    assert result.status == ["depleted"]
    assert result.time_s[0] == pytest.approx(CORE_PROPELLANT_KG / (3 * FLOW), abs=1e-9)
    assert result.propellant_left_kg[0] == pytest.approx(0.0, abs=1e-3)


# --- the closed-loop law ----------------------------------------------------------------------
CL_DESIGNS = [(153.54, 25.34), (165.0, 23.0)]
# benchmarks/paper_tabulated_study.toml's optimum (GA 100 x 100, pattern-search polish)
TABULATED_OPTIMUM = (153.5491968728986, 73.18290463658823, 65.49535487743317,
                     47.67421183463604, 39.31431529660733, 35.91709003261815,
                     33.15297494885878, 30.562277685654664, 27.50616245478906)


@pytest.fixture(scope="module")
def reachable(config):
    return _with(config, law="closed-loop", speed=7750.0)


def test_closed_loop_reaches_a_target_within_reach(reachable):
    """7750 m/s inertial at 200 km, gamma 0: within 100 m, 0.5 m/s and 0.01 deg in the kernel
    (2 s steps, 2 s guidance cycle) and in the adaptive reference path (measured: 0.07 m,
    1e-6 m/s, 1.2e-4 deg)."""
    for result in (simulate(reachable, CL_DESIGNS), simulate_reference(reachable, CL_DESIGNS)):
        assert result.status == ["ok", "ok"]
        misses = result.target_misses(reachable.target)
        assert np.all(np.abs(misses[:, 0]) < 100.0)
        assert np.all(np.abs(misses[:, 1]) < 0.5)
        assert np.all(np.abs(misses[:, 2]) < 0.01)
        assert np.all(result.propellant_left_kg > 0.0)


def test_closed_loop_kernel_agrees_with_the_reference(reachable):
    """Same guidance on the same cycle: the cut-off times agree within 0.01 s and the masses
    within 20 kg (0.01 s of the core's 1836 kg/s)."""
    fast = simulate(reachable, CL_DESIGNS)
    slow = simulate_reference(reachable, CL_DESIGNS)
    assert np.all(np.abs(fast.time_s - slow.time_s) < 0.01)
    assert np.all(np.abs(fast.mass_kg - slow.mass_kg) < 20.0)


def test_guidance_reports_its_cycles(config, reachable):
    """Each guided flight says what its cycles did: on a target inside the envelope every
    cycle converges and none is clipped; 200 km at 3500 m/s (far below orbital speed: the
    speed cut-off comes while guidance is far from its solution) shows unconverged and
    clipped cycles and misses the target. Open-loop laws report no guidance."""
    inside = simulate(reachable, CL_DESIGNS)
    assert inside.guidance is not None
    assert np.all(inside.guidance.cycles > 50)  # a 2 s cycle over some 200 s of guided flight
    assert np.all(inside.guidance.clipped_cycles == 0)
    assert np.all(inside.guidance.unconverged_cycles == 0)
    assert inside.summary(0)["guidance"]["unconverged_cycles"] == 0
    edge = simulate(_with(config, law="closed-loop", speed=3500.0), CL_DESIGNS[:1])
    assert edge.guidance is not None
    assert edge.guidance.unconverged_cycles[0] > 0 and edge.guidance.clipped_cycles[0] > 0
    assert not edge.reached()[0]
    assert simulate(config, [[153.54, 365.49, 25.34]]).guidance is None
    assert "guidance" not in simulate(config, [[153.54, 365.49, 25.34]]).summary(0)


def test_a_cycling_time_to_go_is_closed_by_its_bracket(config):
    """300 km at 6000 m/s: Newton's slope leaves out how A and B change with T, and its
    iterates cycled (283 -> 172 -> 245 -> 170 s) on every one of the 100 cycles, the flight
    missing by -213 m and +0.96 deg. The trials on either side of the root bracket it, and
    the Illinois iteration closes the bracket: every cycle converges and the flight reaches
    the target (measured 0.09 m, 2e-4 deg)."""
    cfg = _with(config, law="closed-loop", speed=6000.0, altitude=300e3)
    result = simulate(cfg, CL_DESIGNS[:1])
    assert result.guidance is not None
    assert result.guidance.unconverged_cycles[0] == 0
    assert result.reached()[0]
    misses = result.target_misses()[0]
    assert abs(misses[0]) < 1.0 and abs(misses[2]) < 1e-3


def test_closed_loop_out_of_reach_is_depleted(config):
    cfg = _with(config, law="closed-loop", speed=8000.0)
    for result in (simulate(cfg, CL_DESIGNS[:1]), simulate_reference(cfg, CL_DESIGNS[:1])):
        assert result.status == ["depleted"]
        assert result.time_s[0] == pytest.approx(CORE_PROPELLANT_KG / (3 * FLOW), abs=1e-6)


def test_guidance_knows_only_the_nominal_vehicle(reachable):
    """The guidance's vehicle data are the nominal ones whatever the sample; yet with 1 % less
    thrust (first flight) or 1 % more dry mass (second), re-solving every cycle still reaches
    the target (both together exhaust the 2.6 t reserve and end 'depleted')."""
    nominal = ElementArrays.nominal(reachable, 2)
    thrust = np.array([[0.99], [1.0]])
    dispersed = dataclasses.replace(
        nominal, thrust_vac_n=nominal.thrust_vac_n * thrust,
        mass_flow_kgps=nominal.mass_flow_kgps * thrust,
        dry_mass_kg=nominal.dry_mass_kg * np.array([[1.0], [1.01]]))
    designs = np.array([CL_DESIGNS[0], CL_DESIGNS[0]])
    a = compile_plan(reachable, designs)
    b = compile_plan(reachable, designs, elements=dispersed)
    for field in a.burns._fields:
        assert np.array_equal(getattr(a.burns, field), getattr(b.burns, field))
    assert not np.array_equal(a.segments.end, b.segments.end)
    result = simulate(reachable, designs, elements=dispersed)
    misses = result.target_misses(reachable.target)
    assert result.status == ["ok", "ok"]
    assert np.all(np.abs(misses) < [100.0, 0.5, 0.01])


def test_a_relative_target_is_refused_for_closed_loop(config):
    from pydantic import ValidationError

    mission = config.mission.model_copy(
        update={"target": Target(velocity_frame="relative", speed_mps=7400.0)})
    data = config.model_copy(update={"mission": mission}).model_dump()
    data["guidance"] = {"law": "closed-loop"}
    with pytest.raises(ValidationError, match="needs an inertial target"):
        type(config).model_validate(data)


def test_tabulated_first_arc_by_hand():
    """closed-loop-tabulated's first arc: 90 deg at t0, the nodes' pitch at k/8 of [t0, t1]
    (k = 1 ... 7), theta1 at t1, linear in time between (hand values)."""
    law = LAWS["closed-loop-tabulated"]
    config = with_law(load_config(), "closed-loop-tabulated")
    t0 = config.mission.vertical_rise_s  # 10 s: nodes 17.5 s apart
    design = np.array([[150.0, 80.0, 70.0, 60.0, 50.0, 40.0, 35.0, 30.0, 27.0]])
    params = law.flight(design, config).parameters[0]
    state = np.zeros(peg.GS_SIZE)
    for t, expected in ((t0, 90.0), (t0 + 8.75, 85.0), (45.0, 70.0), (71.25, 55.0),
                        (115.0, 35.0), (141.25, 28.5), (150.0, 27.0)):
        got = kernel.pitch_angle_rad(kernel.CLOSED_LOOP, params, state, t) / D2R
        assert got == pytest.approx(expected, abs=1e-12), t
    events = law.flight(design, config).pitch_events_s[0]
    assert set(np.round(events, 9)) >= {27.5, 45.0, 62.5, 80.0, 97.5, 115.0, 132.5}


def test_tabulated_first_arc_flies_and_checks_its_nodes():
    config = with_law(load_config(), "closed-loop-tabulated")
    result = simulate(config, [TABULATED_OPTIMUM])
    assert result.status == ["ok"]
    assert result.mass_kg[0] > 158_600.0  # benchmarks/paper_tabulated_study.toml: 158 65x kg
    with pytest.raises(DesignError, match="theta_n2_deg = 95"):
        LAWS["closed-loop-tabulated"].flight(
            [[150.0, 80.0, 95.0, 60.0, 50.0, 40.0, 35.0, 30.0, 27.0]], config)


def test_tabulated_optimum_inside_the_load_envelope():
    """Issue 17's must-show: with the tabulated first arc, guidance delivers at least
    158 650 kg on the paper's target inside the eq. (2) closed-loop optimum's load envelope
    (q <= 43.8 kPa, q |alpha| <= 183 kPa deg), every command within the 2 deg/s rate limit
    (the benchmark's configuration). The design is the study's optimum to 16 digits: the q
    bound is active (43.7999 kPa), so rounded nodes could cross it."""
    config = load_config(Path(__file__).parents[1] / "benchmarks" / "paper_tabulated.toml")
    result = simulate(config, [TABULATED_OPTIMUM])
    assert result.status == ["ok"]
    assert result.mass_kg[0] >= 158_650.0
    assert result.loads.max_dynamic_pressure_pa[0] <= 43.8e3
    assert result.loads.max_q_alpha_kpa_deg[0] <= 183.0
    assert result.loads.max_attitude_rate_dps[0] <= 2.0 * (1 + 1e-9)


def test_a_law_needs_a_kernel_code_of_its_own():
    """A new law that reuses a taken kernel code (here the out-of-plane closed loop's) would
    fly another law's branch; registering it says so. A variant may share its parent's."""
    from robust_ascent.guidance import GuidanceLaw, registered

    class Clash(GuidanceLaw):
        name = "clash"
        code = kernel.CLOSED_LOOP_3D

    with pytest.raises(ValueError, match="kernel code 4 is taken"):
        registered(Clash)
    assert "clash" not in LAWS
    assert LAWS["closed-loop-tabulated"].code == LAWS["closed-loop"].code
