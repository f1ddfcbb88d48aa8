"""The batched kernel, both methods (the default adaptive Dormand-Prince 5(4) and fixed-step
RK4): analytic cases, staging bookkeeping, events, order, batching, RK4 bitwise pinned."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robust_ascent.config import with_law
from robust_ascent.physics import state
from robust_ascent.plan import compile_plan, run_kernel, with_method, with_step
from robust_ascent.reference import reference_outputs
from robust_ascent.simulate import fly, simulate

from conftest import BASIC_DESIGN, PAPER_DESIGNS

FLOW = 2580329.28 / (430.0 * 9.80665)  # kg/s per engine, T_vac / (Isp g0)


def _vacuum_nonrotating_vertical(plan):
    """Gravity, rotation, aerodynamics and back-pressure off; thrust kept along the velocity."""
    env = plan.tables.env.copy()
    env[state.ENV_SURFACE_GRAVITY_MPS2] = 0.0
    env[state.ENV_ROTATION_RATE_RADPS] = 0.0
    seg = plan.segments
    return dataclasses.replace(
        plan,
        tables=plan.tables._replace(env=env),
        trajectories=plan.trajectories._replace(
            aero_scale=np.zeros_like(plan.trajectories.aero_scale)),
        segments=seg._replace(exit_area=np.zeros_like(seg.exit_area),
                              vertical=np.ones_like(seg.vertical)),
    )


@pytest.mark.parametrize("design", [BASIC_DESIGN, (120.0, 340.0, 22.0), (170.0, 380.0, 25.0)])
def test_rocket_equation_with_staging(config, design):
    """Tsiolkovsky per burn segment, V = sum c ln(m_start / m_end) with c = T_vac / mdot.

    Tolerance 1e-6 relative: RK4 at the default 2 s step integrates T/m, whose relative
    change per step is below 4 %, with a local error ~(0.04)^5; staging is exact.
    """
    plan = _vacuum_nonrotating_vertical(compile_plan(config, [design]))
    result = fly(plan, config)
    speed = 0.0
    mass = plan.trajectories.initial[0, 6]
    start = 0.0
    seg = plan.segments
    for k, end in enumerate(seg.end[0]):
        mdot = seg.mdot[0, k]
        if end > start and mdot > 0:
            burned = mass - mdot * (end - start)
            speed += seg.thrust_vac[0, k] / mdot * math.log(mass / burned)
            mass = burned
        mass -= seg.mass_drop[0, k]
        start = end
    assert result.speed_mps[0] == pytest.approx(speed, rel=1e-6)
    assert result.mass_kg[0] == pytest.approx(mass, abs=1e-6)


@pytest.mark.parametrize(
    ("design", "expected_kg"),
    [
        # t1 before booster burnout: the booster leaves with its unburnt propellant
        ((120.0, 340.0, 22.0), 828461.064 - 3 * FLOW * 340.0),
        # t1 after booster burnout: dead weight until t1, then only its dry mass leaves
        ((170.0, 330.0, 23.27), 828461.064 - 3 * FLOW * 330.0),
        # tf after core burnout: the core coasts to tf with no propellant left
        ((143.15, 379.84, 29.85), 828461.064 - 670950.126),
    ],
)
def test_mass_bookkeeping_across_staging(config, design, expected_kg):
    """Final mass = core gross - core propellant burned; exact to 1 kg (the issue's bound)."""
    result = simulate(config, [design])
    assert result.completed[0]
    assert result.mass_kg[0] == pytest.approx(expected_kg, abs=1.0)


@pytest.mark.parametrize("method", ["dopri5", "rk4"])
def test_events_land_on_their_times(config, method):
    """Steps end exactly on t0, t1, the burnouts and tf: each is a sample of the history."""
    config = _with_numerics(config, method=method)
    designs = [(170.0, 379.84, 23.27), (120.0, 340.0, 22.0)]
    result = simulate(config, designs, history=True)
    booster_burnout = 657705.259 / (7 * FLOW)
    core_burnout = 670950.126 / (3 * FLOW)
    expected = [
        (10.0, booster_burnout, 170.0, core_burnout, 379.84),
        (10.0, 120.0, 340.0),
    ]
    for history, events in zip(result.histories, expected, strict=True):
        times = history.column("time_s")
        for t in events:
            assert np.min(np.abs(times - t)) < 1e-9, t
    assert result.time_s.tolist() == [379.84, 340.0]
    mass = result.histories[0].column("mass_kg")
    at_t1 = np.flatnonzero(np.abs(result.histories[0].column("time_s") - 170.0) < 1e-9)
    assert mass[at_t1[0]] - mass[at_t1[-1]] == pytest.approx(756081.136 - 657705.259, abs=1e-3)


def test_cutoff_mode_ends_at_the_last_burnout(config):
    cutoff = config.model_copy(
        update={"mission": config.mission.model_copy(update={"flight_end": "cutoff"})})
    result = simulate(cutoff, [(143.15, 379.84, 29.85), BASIC_DESIGN])
    assert result.time_s[0] == pytest.approx(670950.126 / (3 * FLOW), abs=1e-9)
    assert result.time_s[1] == pytest.approx(365.49, abs=1e-12)


def _with_numerics(config, **settings):
    return config.model_copy(update={"numerics": config.numerics.model_copy(update=settings)})


@pytest.mark.parametrize("method", ["dopri5", "rk4"])
def test_batch_equals_one_at_a_time(config, method):
    config = _with_numerics(config, method=method)
    rng = np.random.default_rng(7)
    designs = np.column_stack([rng.uniform(100, 200, 12), rng.uniform(300, 400, 12),
                               rng.uniform(20, 30, 12)])
    batch = simulate(config, designs)
    for i, x in enumerate(designs):
        alone = simulate(config, [x])
        assert alone.altitude_m[0] == batch.altitude_m[i]  # bitwise: same code path
        assert alone.speed_mps[0] == batch.speed_mps[i]
        assert alone.mass_kg[0] == batch.mass_kg[i]
    one_thread = simulate(config, designs, threads=1)
    assert np.array_equal(one_thread.altitude_m, batch.altitude_m)
    with_history = simulate(config, designs, history=True)
    assert np.array_equal(with_history.altitude_m, batch.altitude_m)
    for i, history in enumerate(with_history.histories):
        assert history.column("altitude_m")[-1] == batch.altitude_m[i]


def _altitude_errors(config, plan, steps):
    reference = reference_outputs(plan).final[:, state.ALTITUDE]
    return np.array([fly(with_step(plan, s), config).altitude_m - reference for s in steps])


def test_rk4_is_fourth_order_on_a_smooth_model(config):
    """Events on multiples of 16 s so each halving halves every step exactly; constant C_D,
    no lift, so the right-hand side is smooth within segments. The order estimate
    log2(e(h) / e(h/2)) from 16 s to 4 s is within 3.2-4.8 (measured: 3.8-4.3): 'about 4'."""
    cfg = config.model_copy(
        update={"mission": config.mission.model_copy(update={"vertical_rise_s": 16.0})})
    plan = compile_plan(cfg, [(144.0, 352.0, 25.0), (128.0, 352.0, 28.0), (144.0, 336.0, 22.0)])
    aero = plan.tables.aero.copy()  # C_D, C_L and their Mach slopes
    aero[0], aero[1:] = 0.3, 0.0
    plan = dataclasses.replace(plan, tables=plan.tables._replace(aero=aero))
    errors = _altitude_errors(cfg, plan, (16.0, 8.0, 4.0))
    order = np.log2(np.abs(errors[:-1] / errors[1:]))
    assert np.all((order > 3.2) & (order < 4.8)), order


def test_rk4_order_on_the_packaged_model(config):
    """With the packaged tables the order shows between 2 s and 1 s (measured 3.3-5.3).

    Above 2 s the transonic drag rise (seconds long) is not yet resolved; below 1 s the error
    (~0.01 m) reaches the floor set by the C0 kinks of the atmosphere table and of linear
    interpolation in alpha. The RMS over designs is within 3.3-5.3: 'about 4'.
    """
    plan = compile_plan(config, PAPER_DESIGNS)
    errors = _altitude_errors(config, plan, (2.0, 1.0))
    rms = np.sqrt(np.mean(errors**2, axis=1))
    order = math.log2(rms[0] / rms[1])
    assert 3.3 < order < 5.3, (order, errors)
    assert np.max(np.abs(errors[0])) < 10.0  # the default step's accuracy target


def test_a_crash_is_a_status_and_the_batch_goes_on(config):
    designs = [(11.0, 400.0, 0.0), BASIC_DESIGN]  # pitched flat at 11 s: back to the ground
    result = simulate(config, designs)
    assert result.status == ["crashed", "off_target"]  # the basic design misses 200 km
    assert result.altitude_m[0] < 0.0 and result.time_s[0] < 400.0
    alone = simulate(config, [BASIC_DESIGN])
    assert result.altitude_m[1] == alone.altitude_m[0]
    summary = result.summary(0)
    assert summary["status"] == "crashed"


def test_a_non_finite_state_is_diverged(config):
    plan = compile_plan(config, [BASIC_DESIGN])
    params = plan.trajectories.params.copy()
    params[0, 3] = np.nan  # theta1 poisoned after validation: the kernel must not raise
    result = fly(dataclasses.replace(
        plan, trajectories=plan.trajectories._replace(params=params)), config)
    assert result.status == ["diverged"]


def test_heading_is_held_near_vertical_then_released(config):
    result = simulate(config, [BASIC_DESIGN], history=True)
    history = result.histories[0]
    gamma = history.column("flight_path_angle_rad")
    psi = history.column("heading_rad")
    high = gamma > math.radians(89.0)
    assert np.all(psi[high] == psi[0])
    assert np.any(psi[~high] != psi[0])


# Measured 2026-12-17 over these designs, hold at 89 deg: RK4 median 1e-7 rad, at most 2.1e-7
# (open loop) and 4.2e-5 rad (a pitch-over of 54 deg in 20 s straight after the vertical rise,
# where gamma leaves 90 deg quadratically and four trials of a 2 s step are not enough);
# Dormand-Prince at most 4e-13 rad in the first arc and 6e-11 rad inside a guided cycle (its
# first trial is the root on the dense output). The
# bounds are a few times those: a release missed by one step would show as 1e-2 rad.
HOLD_ACCURACY_RAD = {"rk4": 2e-4, "dopri5": 5e-10}


@pytest.mark.parametrize("method", ["rk4", "dopri5"])
@pytest.mark.parametrize("hold_deg", [89.0, 80.0])
def test_the_hold_release_is_located_on_the_hold_angle(config, method, hold_deg):
    """The release is a located event: one history row has gamma on the hold angle, whether
    it falls in the open-loop first arc or (hold at 80 deg, handover at 12-20 s) inside a
    guided cycle's step."""
    cfg = config.model_copy(update={"numerics": config.numerics.model_copy(
        update={"heading_hold_above_deg": hold_deg, "method": method})})
    flights = [(cfg, PAPER_DESIGNS),
               (with_law(cfg, "closed-loop"),
                np.array([[12.0, 85.0], [20.0, 70.0], [30.58, 35.77], [153.55, 27.06]]))]
    for flown, designs in flights:
        for history in simulate(flown, designs, history=True).histories:
            gamma = history.column("flight_path_angle_rad")
            assert np.min(np.abs(gamma - math.radians(hold_deg))) < HOLD_ACCURACY_RAD[method]


SERIAL_VEHICLE = """
[vehicle]
name = "two-stage"
payload_mass_kg = 5000.0
[[vehicle.elements]]
name = "first"
engine_count = 1
thrust_vac_per_engine_n = 1.0e6
isp_vac_s = 300.0
nozzle_exit_area_per_engine_m2 = 1.0
gross_mass_kg = 60000.0
propellant_mass_kg = 50000.0
ignition = "liftoff"
separation = "burnout"
[[vehicle.elements]]
name = "second"
engine_count = 1
thrust_vac_per_engine_n = 2.0e5
isp_vac_s = 350.0
nozzle_exit_area_per_engine_m2 = 0.5
gross_mass_kg = 12000.0
propellant_mass_kg = 10000.0
ignition = "separation:first"
separation = "never"
[vehicle.aerodynamics]
reference_area_m2 = 3.0
"""


def test_serial_stages_ignite_on_separation():
    """A second stage lit at the first stage's burnout: both burnouts are steps, and the mass
    left is payload + second-stage dry mass once both have burnt out (exact to 1 kg)."""
    from robust_ascent.config import parse_config

    config = parse_config(SERIAL_VEHICLE)
    first_burnout = 50000.0 / (1.0e6 / (300.0 * 9.80665))
    second_burnout = first_burnout + 10000.0 / (2.0e5 / (350.0 * 9.80665))
    design = (100.0, second_burnout + 20.0, 30.0)
    result = simulate(config, [design], history=True)
    times = result.histories[0].column("time_s")
    for t in (first_burnout, second_burnout):
        assert np.min(np.abs(times - t)) < 1e-9
    assert result.mass_kg[0] == pytest.approx(5000.0 + 2000.0, abs=1.0)


def test_sensitivity_to_the_heading_hold_angle(config):
    """The hold angle is a modelling choice (eq. 1 is singular at 90 deg, docs/model.md).

    Measured from 88 to 89.5 deg against the default 89 deg (basic design, 0.25 s steps):
    h within 15 m, V 0.14 m/s, gamma 0.0014 deg, but heading 0.8-1.2 deg and inclination
    0.07-0.14 deg, because with mu = 0 nothing steers the heading while V cos(gamma) is
    small. The bounds (30 m, 0.3 m/s, 0.003 deg, 2.5 deg, 0.3 deg) pin that behaviour.
    """
    def fly_with(hold):
        numerics = config.numerics.model_copy(update={"heading_hold_above_deg": hold})
        return simulate(config.model_copy(update={"numerics": numerics}), [BASIC_DESIGN],
                        step_s=0.25)

    base = fly_with(89.0)
    for hold in (88.0, 89.5):
        other = fly_with(hold)
        assert abs(other.altitude_m[0] - base.altitude_m[0]) < 30.0
        assert abs(other.speed_mps[0] - base.speed_mps[0]) < 0.3
        assert abs(other.flight_path_angle_deg[0] - base.flight_path_angle_deg[0]) < 3e-3
        assert abs(other.heading_deg[0] - base.heading_deg[0]) < 2.5
        assert abs(other.inclination_deg[0] - base.inclination_deg[0]) < 0.3


RK4_BASIC = ("0x1.a115714f23b5bp+17", "0x1.d2379385ba37dp+12", "0x1.33a9405c4d396p+17")
RK4_CLOSED_LOOP = ("0x1.86a002d1999c7p+17", "0x1.cd3e8463dc1a0p+12", "0x1.358da23085b10p+17",
                   "0x1.6cf65766514cap+8")


def test_rk4_is_bitwise_what_it_was(config):
    """numerics.method = 'rk4' at 2 s flies bit for bit what it flew when these values were
    pinned: final h, V, m of the basic design and h, V, m, cut-off time of the closed-loop
    optimum, as float.hex. Re-pinned once when the two flight loops became one (issue 15: one
    right-hand side, the Illinois event locator): against the values before, the basic design
    moved by +0.3 mm and -8.5e-6 m/s, the closed-loop one by -2.4e-5 m/s, +0.6 g and -3e-7 s
    (docs/model.md, "Numerics")."""
    from robust_ascent.config import with_law

    rk4 = _with_numerics(config, method="rk4")
    basic = simulate(rk4, [BASIC_DESIGN])
    assert tuple(float(v[0]).hex() for v in (basic.altitude_m, basic.speed_mps,
                                             basic.mass_kg)) == RK4_BASIC
    guided = simulate(with_law(rk4, "closed-loop"), [(153.55, 27.06)])
    assert tuple(float(v[0]).hex() for v in (guided.altitude_m, guided.speed_mps,
                                             guided.mass_kg, guided.time_s)) == RK4_CLOSED_LOOP


def test_adaptive_error_falls_with_the_tolerance(config):
    """Against the reference path over the paper's designs: the worst altitude error at
    tolerance 1e-9 is within 0.2 m and below a tenth of tolerance 1e-6's (measured
    1e-6: 22 m, 0.065 m/s; 1e-7: 0.59 m, 0.0017 m/s; 1e-9: 0.018 m); the default 1e-7 is
    within RK4 at 2 s (3.4 m, 0.0064 m/s on benchmarks/throughput.py's designs), bounded here
    by 2 m and 0.01 m/s."""
    plan = with_method(compile_plan(config, PAPER_DESIGNS), "dopri5")
    reference = reference_outputs(plan).final

    def worst(tolerance):
        out = fly(with_method(plan, "dopri5", tolerance), config)
        return (np.max(np.abs(out.altitude_m - reference[:, 2])),
                np.max(np.abs(out.speed_mps - reference[:, 3])))

    loose, default, tight = worst(1e-6), worst(config.numerics.tolerance), worst(1e-9)
    assert tight[0] < 0.2 and tight[0] < 0.1 * loose[0]
    assert default[0] < 2.0 and default[1] < 0.01


def test_adaptive_takes_under_half_the_evaluations_of_rk4(config):
    """The point of the method: fewer right-hand-side evaluations at the same accuracy
    (measured on the paper's designs: 316-324 against 684-824 at 2 s)."""
    plan = compile_plan(config, PAPER_DESIGNS)
    adaptive = run_kernel(with_method(plan, "dopri5"))
    rk4 = run_kernel(with_step(plan, 2.0))
    assert np.all(adaptive.evaluations < 0.5 * rk4.evaluations)
    assert np.all(rk4.evaluations >= 4 * rk4.steps)


def test_adaptive_steps_end_on_every_guidance_cycle(config):
    """Closed loop under dopri5: a step ends on every cycle (each is a history row); on the
    cycles the step is one RK4 step, so the flight costs no more evaluations than RK4's."""
    from robust_ascent.config import with_law

    guided = with_law(config, "closed-loop")
    plan = compile_plan(guided, [(153.55, 27.06)])
    result = fly(plan, guided, history=True)
    times = result.histories[0].column("time_s")
    cycles = np.arange(153.55, result.time_s[0] - 1e-6, guided.guidance.cycle_s)
    assert np.all(np.min(np.abs(times[None, :] - cycles[:, None]), axis=1) < 1e-9)
    assert run_kernel(plan).evaluations[0] <= run_kernel(with_step(plan, 2.0)).evaluations[0]


def test_adaptive_history_has_a_row_every_step_and_equals_the_flight(config):
    """Dense output fills the history to at least one row per numerics.step_s; the rows
    between steps agree with a fine RK4 history (0.05 s) to 0.5 m and 0.01 m/s."""
    result = simulate(config, [BASIC_DESIGN], history=True)
    fine = simulate(config, [BASIC_DESIGN], history=True, step_s=0.05).histories[0]
    history = result.histories[0]
    time = history.column("time_s")
    assert np.max(np.diff(time)) <= config.numerics.step_s * (1 + 1e-12)
    assert history.column("altitude_m")[-1] == result.altitude_m[0]
    inside = (np.diff(time, append=np.inf) > 1e-6) & (np.diff(time, prepend=-np.inf) > 1e-6)
    order = np.argsort(fine.column("time_s"), kind="stable")
    for name, limit in (("altitude_m", 0.5), ("speed_mps", 0.01)):
        expected = np.interp(time[inside], fine.column("time_s")[order],
                             fine.column(name)[order])
        assert np.max(np.abs(history.column(name)[inside] - expected)) < limit, name
