"""Cross-check of eq. (1) (spherical, physics.eom) against an independent Cartesian model.

``cartesian_model.fly_cartesian`` flies the same flight plans in Earth-fixed Cartesian
coordinates (Newton's law in the rotating frame, written from first principles; it never calls
the spherical equations). Agreement of the final states checks the transcription of eq. (1):
every term of it, with the Earth's rotation on (Coriolis and centrifugal terms) and with lift
acting (the pitch program gives a non-zero angle of attack). The heading hold's effect on
the final state is below 1e-3 m, too small for this comparison to see, so the Cartesian
model's hold rule is checked on its own (test_hold_rule_keeps_heading).

A second flight checks the cut-off path: the linear-tangent law (evaluated by the Cartesian
model itself) with the engines cut at a target inertial speed, the cut-off located by each
integrator (the Cartesian model's solve_ivp event on |v_rel + omega x r| in ECEF; the
flight driver's Illinois locator, physics.events.locate, inside an RK4 step for the kernel and
inside a Dormand-Prince step at tolerance 1e-12 for the reference path).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from robust_ascent.config import load_config, with_law
from robust_ascent.config.models import Target
from robust_ascent.guidance import law_named
from robust_ascent.physics import peg
from robust_ascent.physics.guidance import pitch_angle_rad
from robust_ascent.plan import compile_plan
from robust_ascent.reference import reference_outputs, simulate_reference
from robust_ascent.simulate import fly, simulate

from cartesian_model import (
    _Model,
    flight,
    fly_cartesian,
    inertial_state,
    pitch_program,
    to_cartesian,
    to_spherical,
)

DESIGNS = np.array([
    [153.54, 365.49, 25.34],  # the paper's basic design (Table 3)
    [143.15, 379.84, 29.85],
    [170.0, 330.0, 23.27],
    [200.0, 400.0, 30.0],  # corners of the design bounds
    [100.0, 300.0, 20.0],
    [120.0, 340.0, 22.0],
])

# Required agreement of the final state with the fixed-step RK4 kernel: the bounds,
# 10 m, 0.1 m/s, 0.001 deg. At the default 2 s step the kernel's errors on these designs are up
# to about 3.4 m, 5e-3 m/s, 9e-5 deg. They are 1000 times smaller than the effect of the
# Earth's rotation (about 15 km, 25 m/s, 1 deg) or of lift (3-7 km): a missing or wrong rotating
# or aerodynamic term of eq. (1) cannot hide.
TOL_H_M = 10.0
TOL_V_MPS = 0.1
TOL_GAMMA_DEG = 1e-3
# Against the reference path (the flight driver, Dormand-Prince 5(4) at tolerance 1e-12; the
# Cartesian model: DOP853, rtol 1e-11) the two formulations agree to 2.1e-3 m, 4.3e-6 m/s and
# 5.7e-8 deg (measured 2026-12-17), so they are held ~30x tighter than the kernel: a sign flip of
# the smallest rotating term (latitude-dependent centrifugal part of d(gamma)/dt: 46 m,
# 2.5e-3 deg) fails this by orders of magnitude.
TOL_REF_H_M = 0.1
TOL_REF_V_MPS = 1e-4
TOL_REF_GAMMA_DEG = 1e-5
# Position and heading are checked too: 1e-4 deg of latitude or longitude is about 11 m; the
# heading of the two adaptive solutions agrees to about 1e-7 deg. The RK4 kernel's heading
# error is larger (up to 0.0101 deg at its 2 s step, on [100, 300, 20]; shrinking at fourth
# order): just after the hold is released, at gamma = 89 deg, the horizontal speed
# V cos(gamma) is small and the heading turns fast (eq. 1's 1/(V cos gamma) terms); 0.03 deg
# gives that worst case a factor 3.
TOL_LATLON_DEG = 1e-4
TOL_PSI_DEG = 1e-3
TOL_PSI_KERNEL_DEG = 3e-2
TOL_MASS_KG = 1e-3  # mass is a function of time alone (plus staging), so this is exact-ish


@pytest.fixture(scope="module")
def config():
    return load_config()


@pytest.fixture(scope="module")
def plan(config):
    return compile_plan(config, DESIGNS)


@pytest.fixture(scope="module")
def plan_no_rotation(plan):
    env = plan.tables.env.copy()
    env[2] = 0.0
    return dataclasses.replace(plan, tables=plan.tables._replace(env=env))


@pytest.fixture(scope="module")
def cartesian(plan):
    return np.array([fly_cartesian(plan, i) for i in range(plan.size)])


@pytest.fixture(scope="module")
def cartesian_no_rotation(plan_no_rotation):
    return np.array([fly_cartesian(plan_no_rotation, i) for i in range(plan_no_rotation.size)])


def _reference(plan):
    out = reference_outputs(plan)
    assert np.all(out.status == 0)
    assert out.final_time == pytest.approx(plan.segments.end[:, -1], abs=1e-9)
    return out.final


def _wrap_deg(angle: np.ndarray) -> np.ndarray:
    return (np.asarray(angle) + 180.0) % 360.0 - 180.0


def _assert_close_to_reference(cart: np.ndarray, ref: np.ndarray) -> None:
    d = cart - ref
    assert np.all(np.abs(d[:, 2]) < TOL_REF_H_M), d[:, 2]
    assert np.all(np.abs(d[:, 3]) < TOL_REF_V_MPS), d[:, 3]
    assert np.all(np.abs(np.degrees(d[:, 4])) < TOL_REF_GAMMA_DEG), np.degrees(d[:, 4])
    assert np.all(np.abs(_wrap_deg(np.degrees(d[:, 0]))) < TOL_LATLON_DEG)
    assert np.all(np.abs(np.degrees(d[:, 1])) < TOL_LATLON_DEG)
    assert np.all(np.abs(_wrap_deg(np.degrees(d[:, 5]))) < TOL_PSI_DEG)
    assert np.all(np.abs(d[:, 6]) < TOL_MASS_KG)


def _assert_close_to_kernel(cart: np.ndarray, result) -> None:
    assert np.all(result.completed)
    assert np.all(np.abs(cart[:, 2] - result.altitude_m) < TOL_H_M)
    assert np.all(np.abs(cart[:, 3] - result.speed_mps) < TOL_V_MPS)
    assert np.all(np.abs(np.degrees(cart[:, 4]) - result.flight_path_angle_deg) < TOL_GAMMA_DEG)
    heading = (90.0 - np.degrees(cart[:, 5])) % 360.0  # azimuth, clockwise from north
    assert np.all(np.abs(_wrap_deg(heading - result.heading_deg)) < TOL_PSI_KERNEL_DEG)
    assert np.all(np.abs(cart[:, 6] - result.mass_kg) < TOL_MASS_KG)


def test_defaults_exercise_rotation_and_lift(plan, config) -> None:
    """The default plans fly over a rotating Earth at non-zero angle of attack."""
    assert plan.tables.env[2] > 7e-5
    result = fly(plan, config, history=True)
    for history in result.histories:
        table = history.as_table()
        assert np.max(np.abs(table["angle_of_attack_deg"])) > 1.0
    # lift changes the final state by far more than the tolerances (km, m/s)
    no_lift = dataclasses.replace(plan, trajectories=plan.trajectories._replace(
        aero_scale=np.array([[1.0, 0.0]] * plan.size)))
    state = fly_cartesian(no_lift, 0)
    nominal = fly_cartesian(plan, 0)
    assert abs(state[2] - nominal[2]) > 100 * TOL_H_M
    assert abs(state[3] - nominal[3]) > 10 * TOL_V_MPS


def test_cartesian_matches_spherical_reference(plan, cartesian) -> None:
    _assert_close_to_reference(cartesian, _reference(plan))


def test_cartesian_matches_rk4_kernel(plan, config, cartesian) -> None:
    _assert_close_to_kernel(cartesian, fly(plan, config))


def test_cartesian_matches_without_rotation(
    plan_no_rotation, config, cartesian, cartesian_no_rotation
) -> None:
    """omega = 0: both formulations still agree, and the rotating terms' effect is large.

    Measured effect of the rotation (omega on minus off) on the final state: altitude
    +10.5 to +17.5 km, Earth-relative speed -20 to -30 m/s, flight-path angle +1.04 to +1.30
    deg, heading -3.8 to -4.3 deg over the first four designs (the two low corners, which end
    low or descending, see 0.8-4.9 km and are left out of that check). The agreement with
    rotation on (test_cartesian_matches_spherical_reference) is thus a check of the Coriolis and
    centrifugal terms of eq. (1) to better than 1e-6 of their effect.
    """
    _assert_close_to_reference(cartesian_no_rotation, _reference(plan_no_rotation))
    _assert_close_to_kernel(cartesian_no_rotation, fly(plan_no_rotation, config))
    effect = (cartesian - cartesian_no_rotation)[:4]
    assert np.all(np.abs(effect[:, 2]) > 1000 * TOL_H_M)
    assert np.all(np.abs(effect[:, 3]) > 100 * TOL_V_MPS)
    assert np.all(np.abs(np.degrees(effect[:, 4])) > 500 * TOL_GAMMA_DEG)


def test_each_rotating_term_is_visible(plan, cartesian) -> None:
    """Coriolis and centrifugal terms each move the final state far beyond the tolerance.

    (Basic design: without Coriolis h changes by 13 km, V by 26 m/s, gamma by 1.0 deg;
    without the centrifugal term by 1.7 km, 1.3 m/s, 0.075 deg.) So an error in either term
    of eq. (1) alone would fail the cross-check.
    """
    for option in ("coriolis", "centrifugal"):
        d = cartesian[0] - fly_cartesian(plan, 0, **{option: False})
        assert abs(d[2]) > 100 * TOL_H_M, option
        assert abs(d[3]) > 10 * TOL_V_MPS, option
        assert abs(math.degrees(d[4])) > 50 * TOL_GAMMA_DEG, option


@pytest.mark.parametrize("psi_deg", [0.0, 40.0, -120.0])
def test_hold_rule_keeps_heading(plan, psi_deg: float) -> None:
    """The derived hold rule a.e_psi = V^2 cos^2(gamma) cos(psi) tan(tau) / r holds psi fixed.

    Integrated over 20 s from a state well away from gamma = 90 deg (the rule is exact at any
    gamma), psi stays constant to 1e-9 rad; without the rule (a.e_psi = 0) it drifts visibly.
    """
    i = 0
    seg = plan.segments
    k = int(np.flatnonzero(~seg.vertical[i])[0])  # first segment after the vertical rise
    assert seg.thrust_vac[i, k] > 0.0
    radius = plan.tables.env[0]
    start = to_cartesian([plan.trajectories.initial[i, 0], math.radians(35.0), 3000.0, 400.0,
                          math.radians(60.0), math.radians(psi_deg), 1.5e6], radius)
    drift = {}
    for rule in (True, False):
        model = _Model(plan, i, hold_rule=rule)
        model.psi0 = math.radians(psi_deg)
        model.configure(seg.thrust_vac[i, k], seg.exit_area[i, k], seg.mdot[i, k],
                        vertical=False, holding=True)
        sol = solve_ivp(model.rhs, (30.0, 50.0), start, method="DOP853", rtol=1e-12,
                        atol=1e-9, dense_output=True)
        psis = [to_spherical(sol.sol(t), radius)[5] for t in np.linspace(30.0, 50.0, 9)]
        drift[rule] = np.max(np.abs(np.array(psis) - math.radians(psi_deg)))
    assert drift[True] < 1e-9
    assert drift[False] > 1e-6


# --- a linear-tangent flight ending at a speed cut-off --------------------------------------

CUTOFF_TARGET = Target(altitude_m=200_000.0, speed_mps=7750.0)  # inertial
# [t1_s, tf_s, theta1_deg, thetaf_deg]: cuts off at 363.62 s, 1.87 s before the core's
# burnout (3437 kg of propellant left), at 194.8 km, gamma -0.19 deg
CUTOFF_DESIGN = [153.54, 365.49, 27.0, -15.0]

# Required agreement of the cut-off flight with the RK4 kernel at its default 2 s step. The
# kernel's errors at the cut-off (measured, Cartesian minus kernel): time 1.2e-4 s, altitude
# 2.3 m, relative speed 2.0e-3 m/s, gamma 8.1e-5 deg (inertial 7.7e-5 deg), mass 0.21 kg; at a
# 1 s step they fall to 7e-7 s, 0.07 m, 1.4e-4 m/s, 1.7e-6 deg, 1.3e-3 kg, so they are the
# kernel's discretisation error. Altitude, speed and angles keep the tolerances above (margins
# 4x, 50x, 12x). The cut-off time: a speed error dV of the integration moves the crossing by
# dV / a, a = 48 m/s^2 at the cut-off, so the kernel's 2e-3 m/s allow 4e-5 s; 1e-3 s gives the
# measured 1.2e-4 s a margin of 8. The mass differs by exactly mdot dt (mass is a function of
# time alone here: 1836 kg/s times the time error), so 1 kg bounds the time error by 5.4e-4 s,
# a margin of 4.7 on the measured 0.21 kg. The inertial speed is the event's own condition:
# both integrators stop within 1e-9 of the target (7.8e-6 m/s, events.CUTOFF_RELATIVE_TOLERANCE;
# measured 7.2e-6 m/s), so it is held to 1e-4 m/s.
TOL_CUTOFF_TIME_S = 1e-3
TOL_CUTOFF_MASS_KG = 1.0
TOL_CUTOFF_INERTIAL_V_MPS = 1e-4
# Against the reference path (same plan, eq. 1, Dormand-Prince at tolerance 1e-12, the cut-off
# located by physics.events.locate): measured 2026-12-17 time 2.2e-7 s, altitude 1.3e-3 m,
# speed 9e-8 m/s (inertial 8e-12 m/s), gamma 7.7e-8 deg, mass 4.1e-4 kg. Held to 1e-6 s (4.5x)
# and 2e-3 kg (1e-6 s of flow, 5x); altitude, speed and angles keep the reference tolerances
# above (75x, 1000x, 130x).
TOL_REF_CUTOFF_TIME_S = 1e-6
TOL_REF_CUTOFF_MASS_KG = 2e-3


@pytest.fixture(scope="module")
def cutoff_config(config):
    config = with_law(config, "linear-tangent")
    mission = config.mission.model_copy(update={"flight_end": "speed",
                                                "target": CUTOFF_TARGET})
    return config.model_copy(update={"mission": mission})


@pytest.fixture(scope="module")
def cutoff_plan(cutoff_config):
    return compile_plan(cutoff_config, [CUTOFF_DESIGN])


@pytest.fixture(scope="module")
def cutoff_flight(cutoff_plan):
    """The Cartesian model's cut-off flight: a dict of the compared quantities."""
    return _cutoff_quantities(cutoff_plan)


def _cutoff_quantities(plan, **options) -> dict:
    state, time, status, y = flight(plan, 0, **options)
    speed_in, gamma_in = inertial_state(y, float(plan.tables.env[2]))
    return {"status": status, "time_s": time, "altitude_m": state[2], "speed_mps": state[3],
            "inertial_speed_mps": speed_in, "flight_path_angle_deg": math.degrees(state[4]),
            "inertial_flight_path_angle_deg": math.degrees(gamma_in), "mass_kg": state[6]}


def _result_quantities(result) -> dict:
    return {"status": result.status[0], **{
        key: float(getattr(result, key)[0])
        for key in ("time_s", "altitude_m", "speed_mps", "inertial_speed_mps",
                    "flight_path_angle_deg", "inertial_flight_path_angle_deg", "mass_kg")}}


CUTOFF_TOLERANCES = {  # against the kernel at its 2 s step
    "time_s": TOL_CUTOFF_TIME_S, "altitude_m": TOL_H_M, "speed_mps": TOL_V_MPS,
    "inertial_speed_mps": TOL_CUTOFF_INERTIAL_V_MPS, "flight_path_angle_deg": TOL_GAMMA_DEG,
    "inertial_flight_path_angle_deg": TOL_GAMMA_DEG, "mass_kg": TOL_CUTOFF_MASS_KG,
}
REF_CUTOFF_TOLERANCES = {  # against the adaptive reference
    "time_s": TOL_REF_CUTOFF_TIME_S, "altitude_m": TOL_REF_H_M, "speed_mps": TOL_REF_V_MPS,
    "inertial_speed_mps": TOL_REF_V_MPS, "flight_path_angle_deg": TOL_REF_GAMMA_DEG,
    "inertial_flight_path_angle_deg": TOL_REF_GAMMA_DEG, "mass_kg": TOL_REF_CUTOFF_MASS_KG,
}


def _misses(a: dict, b: dict, tolerances: dict) -> dict:
    """|a - b| / tolerance for each compared quantity."""
    return {key: abs(a[key] - b[key]) / tol for key, tol in tolerances.items()}


@pytest.mark.parametrize("law", ["paper", "paper-final-pitch", "linear-tangent"])
def test_pitch_programs_match_the_package(config, law: str) -> None:
    """The Cartesian model's own pitch laws equal the kernel's (same formulas, written twice),
    on a 0.5 s grid and on every segment boundary (t0, t1, tf, burnouts)."""
    config = with_law(config, law)
    names = law_named(law).design_names
    rows = [{"t1_s": 153.54, "tf_s": 365.49, "theta1_deg": 25.34, "thetaf_deg": -10.0},
            {"t1_s": 120.0, "tf_s": 340.0, "theta1_deg": 22.0, "thetaf_deg": 5.0}]
    plan = compile_plan(config, [[row[n] for n in names] for row in rows])
    gstate = np.zeros(peg.GS_SIZE)
    times = np.concatenate([np.linspace(0.0, 450.0, 901), plan.segments.end.ravel()])
    for i in range(plan.size):
        theta = pitch_program(plan, i)
        code = int(plan.trajectories.law[i])
        params = plan.trajectories.params[i]
        worst = max(abs(theta(t) - pitch_angle_rad(code, params, gstate, t)) for t in times)
        assert worst < 1e-12, (law, i, worst)


def test_cutoff_flight_is_a_cutoff(cutoff_plan, cutoff_flight) -> None:
    """The design cuts off on its inertial speed well before the last burnout."""
    assert cutoff_plan.law.name == "linear-tangent"
    assert cutoff_plan.step_s == 2.0
    assert cutoff_flight["status"] == "ok"
    assert cutoff_plan.segments.end[0, -1] - cutoff_flight["time_s"] > 1.0
    assert cutoff_flight["inertial_speed_mps"] == pytest.approx(CUTOFF_TARGET.speed_mps,
                                                                abs=1e-6)
    # the relative speed is some 420 m/s lower: the frame of the cut-off matters
    assert CUTOFF_TARGET.speed_mps - cutoff_flight["speed_mps"] > 300.0


def test_cutoff_matches_rk4_kernel(cutoff_config, cutoff_flight) -> None:
    kernel = _result_quantities(simulate(cutoff_config, [CUTOFF_DESIGN]))
    assert kernel["status"] == "off_target"  # cut at the speed; the altitude is not aimed at
    misses = _misses(cutoff_flight, kernel, CUTOFF_TOLERANCES)
    assert max(misses.values()) < 1.0, misses


def test_cutoff_matches_spherical_reference(cutoff_config, cutoff_flight) -> None:
    reference = _result_quantities(simulate_reference(cutoff_config, [CUTOFF_DESIGN]))
    assert reference["status"] == "off_target"
    misses = _misses(cutoff_flight, reference, REF_CUTOFF_TOLERANCES)
    assert max(misses.values()) < 1.0, misses


@pytest.mark.parametrize("option", [{"coriolis": False}, {"centrifugal": False},
                                    {"cutoff_frame": "relative"}])
def test_cutoff_crosscheck_detects_errors(cutoff_plan, cutoff_flight, option: dict) -> None:
    """One wrong term, or the cut-off on the relative instead of the inertial speed, misses the
    kernel tolerances (the looser ones) by more than 100 times.

    Measured (error minus model): without Coriolis the cut-off comes 0.73 s earlier, 12.8 km
    lower, gamma 0.90 deg, 1339 kg heavier; without the centrifugal term 4.9e-3 s, 1.7 km,
    0.077 deg, 9 kg; cut on the relative speed, 7750 m/s is never reached and the flight is
    'depleted' at burnout, 1.87 s later, 88 m/s faster (inertial) and 3437 kg lighter.
    """
    wrong = _cutoff_quantities(cutoff_plan, **option)
    misses = _misses(wrong, cutoff_flight, CUTOFF_TOLERANCES)
    assert max(misses.values()) > 100.0, misses
    if "cutoff_frame" in option:
        assert wrong["status"] == "depleted"
