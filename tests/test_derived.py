"""Derived per-trajectory outputs (robust_ascent.derived) against the history of the same
flight, and a second formulation of the axial acceleration.

Tolerances: the largest q is 0.1 % of the history's (issue 19's must-show 5; the kernel
samples the loads at the history's rows near the peak, so the two agree to rounding). The
axial acceleration is recomputed from the history's rows with the forces written again
(thrust by eq. 3-4, the aerodynamic coefficients by binary search: tests/eom_oracle.py's
route, not the kernel's index tables) and agrees to 0.1 %: its peak is at a segment's end,
a history row. An event's state is the history's row at that time to 1e-9 relative: the
same state, read from two buffers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from robust_ascent import api
from robust_ascent.derived import OUTPUTS, check_outputs, column_names
from robust_ascent.errors import ArgumentError
from robust_ascent.physics import flight, state
from robust_ascent.physics.aerodynamics import aero_coefficients
from robust_ascent.physics.atmosphere import atmosphere
from robust_ascent.physics.propulsion import thrust_n
from robust_ascent.plan import compile_plan

CASES = (("paper-slv", None), ("paper-slv", "closed-loop"), ("delta-iii", None),
         ("delta-iii-gto", None))


def _flown(vehicle, law):
    cfg = api.as_config(vehicle, law)
    return cfg, api.simulate(cfg, outputs="all", history=True)


@pytest.mark.parametrize(("vehicle", "law"), CASES)
def test_largest_q_and_its_time_are_the_historys(vehicle, law):
    _, result = _flown(vehicle, law)
    history = result.histories[0]
    q = history.column("dynamic_pressure_pa")
    assert result.derived["max_dynamic_pressure_pa"][0] == pytest.approx(q.max(), rel=1e-3)
    peak_time = history.column("time_s")[np.argmax(q)]
    assert result.derived["max_dynamic_pressure_time_s"][0] == pytest.approx(peak_time, abs=2.0)


def _axial_from_history(cfg, result):
    """(T - D cos(alpha) + L sin(alpha)) / m at each history row, forces written again."""
    plan = compile_plan(cfg, result.designs)
    tables = plan.tables
    seg = plan.segments
    history = {name: result.histories[0].column(name) for name in flight.HISTORY_COLUMNS}
    values = []
    for j, t in enumerate(history["time_s"]):
        k = int(np.searchsorted(seg.end[0], t - 1e-9))  # the segment a row at its end closes
        if j > 0 and t == history["time_s"][j - 1]:
            k += 1  # the row after a drop, at the same time: the next segment's start
        k = min(k, seg.end.shape[1] - 1)
        h, v, m = history["altitude_m"][j], history["speed_mps"][j], history["mass_kg"][j]
        alpha = history["angle_of_attack_rad"][j]
        env = tables.env
        _, pressure, density, sound = atmosphere(h, tables.atm,
                                                 env[state.ENV_ATMOSPHERE_SPACING_M])
        thrust = thrust_n(seg.thrust_vac[0, k], seg.exit_area[0, k], pressure)
        cd, cl = aero_coefficients(v / sound, abs(alpha), tables.mach_grid,
                                   tables.alpha_grid_deg, tables.aero, tables.mach_cubic)
        cd *= plan.trajectories.aero_scale[0, 0]
        cl *= plan.trajectories.aero_scale[0, 1]
        qs = 0.5 * density * v * v * env[state.ENV_REFERENCE_AREA_M2]
        values.append((thrust - qs * cd * math.cos(alpha) + qs * cl * math.sin(abs(alpha))) / m)
    return np.array(values)


@pytest.mark.parametrize(("vehicle", "law"), CASES)
def test_largest_axial_acceleration_against_a_second_formulation(vehicle, law):
    cfg, result = _flown(vehicle, law)
    again = _axial_from_history(cfg, result)
    assert result.derived["max_axial_acceleration_mps2"][0] == pytest.approx(again.max(),
                                                                             rel=1e-3)
    assert result.derived["max_axial_acceleration_g"][0] == pytest.approx(
        again.max() / 9.80665, rel=1e-3)


def test_staging_states_are_the_historys_rows_at_the_events():
    cfg, result = _flown("delta-iii-gto", None)
    table = {name: result.histories[0].column(name) for name in flight.HISTORY_COLUMNS}
    checked = 0
    for element in cfg.vehicle.elements:
        name = element.name.replace("-", "_").lower()
        for event in ("burnout", "separation"):
            t = result.derived[f"{name}_{event}_time_s"][0]
            if not math.isfinite(t):
                continue
            rows = np.flatnonzero(np.abs(table["time_s"] - t) < 1e-9)
            assert rows.size, f"no history row at {name} {event} ({t} s)"
            before = rows[np.argmax(table["mass_kg"][rows])]  # the row before the drop
            for quantity, column, scale in (("mass_kg", "mass_kg", 1.0),
                                            ("altitude_m", "altitude_m", 1.0),
                                            ("speed_mps", "speed_mps", 1.0),
                                            ("flight_path_angle_deg", "flight_path_angle_rad",
                                             180.0 / math.pi)):
                assert result.derived[f"{name}_{event}_{quantity}"][0] == pytest.approx(
                    table[column][before] * scale, rel=1e-9)
            checked += 1
    assert checked >= 4  # the Delta III's solids, twice, and the first stage


def test_an_event_after_the_end_of_flight_is_nan():
    _, result = _flown("paper-slv", None)  # the booster leaves at t1, before its burnout
    assert math.isnan(result.derived["booster_burnout_time_s"][0])
    assert result.derived["booster_separation_time_s"][0] == pytest.approx(153.54)
    assert math.isnan(result.derived["core_separation_mass_kg"][0])  # never separates


def test_the_hold_release_is_where_the_flight_path_angle_crosses_the_hold():
    cfg, result = _flown("paper-slv", None)
    table = {name: result.histories[0].column(name) for name in flight.HISTORY_COLUMNS}
    t = result.derived["hold_release_time_s"][0]
    gamma = np.interp(t, table["time_s"], table["flight_path_angle_rad"])
    assert math.degrees(gamma) == pytest.approx(cfg.numerics.heading_hold_above_deg, abs=0.05)
    assert result.derived["hold_release_mass_kg"][0] == pytest.approx(
        np.interp(t, table["time_s"], table["mass_kg"]), rel=1e-6)


def test_output_names_are_checked():
    assert check_outputs("all") == tuple(OUTPUTS)
    assert check_outputs(["staging", "max_q_alpha"]) == ("max_q_alpha", "staging")
    with pytest.raises(ArgumentError, match=r"^outputs 'max_g': choose from"):
        check_outputs(["max_g"])


def test_montecarlo_records_the_outputs_in_samples_and_frame(tmp_path):
    run = api.montecarlo(samples=40, seed=1, outputs=["max_axial_acceleration", "staging"],
                         progress=False)
    frame = run.to_dataframe()
    names = column_names(("max_axial_acceleration", "staging"), run.config)
    assert set(names) <= set(frame.columns)
    assert frame["max_axial_acceleration_g"].between(3.0, 8.0).all()
    run.save(tmp_path / "mc")
    with np.load(tmp_path / "mc" / "samples.npz") as npz:
        assert np.array_equal(npz["booster_separation_mass_kg"],
                              frame["booster_separation_mass_kg"].to_numpy(), equal_nan=True)
    plain = api.montecarlo(samples=40, seed=1, progress=False)
    assert np.array_equal(plain.result.result.altitude_m, run.result.result.altitude_m)
    assert "max_axial_acceleration_g" not in plain.to_dataframe().columns


def test_the_command_records_outputs_and_writes_parquet(tmp_path, capsys):
    from fuzz_support import run_cli
    from robust_ascent.cli import main

    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    assert main(["montecarlo", "--samples", "20", "--outputs", "max_axial_acceleration",
                 "--format", "parquet", "--out", str(tmp_path / "mc"), "--no-progress"]) == 0
    capsys.readouterr()
    frame = pd.read_parquet(tmp_path / "mc" / "samples.parquet")
    assert len(frame) == 20 and "max_axial_acceleration_g" in frame.columns
    assert not (tmp_path / "mc" / "samples.npz").exists()
    bad = run_cli(["montecarlo", "--outputs", "max_g", "--no-progress"])
    assert bad.code == 2 and "argument --outputs: 'max_g': choose from" in bad.err
    assert len(bad.err.strip().splitlines()) == 1
    lost = run_cli(["montecarlo", "--format", "parquet", "--no-progress"])
    assert lost.code == 2 and "give --out DIR" in lost.err
