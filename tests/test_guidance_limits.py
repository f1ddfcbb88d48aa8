"""Guidance that knows when it is wrong (statuses that say why), the attitude limits, and the
loads every flight reports (docs/model.md, "Guidance laws" and "Attitude limits and loads")."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from robust_ascent.config import load_config, with_law
from robust_ascent.config.models import Config
from robust_ascent.physics.us76_model import us76_properties
from robust_ascent.simulate import simulate

DESIGN = [[153.55, 27.06]]
"""The closed-loop design of the committed results (t1_s, theta1_deg)."""
BASIC = [[153.54, 25.34]]
"""The paper's basic first arc: a 10.2 deg step from theta1 to guidance's first command."""


def edited(config: Config, **sections: dict[str, Any]) -> Config:
    """``config`` with the fields of each dotted section replaced, validated again."""
    data = config.model_dump(exclude_unset=True)
    for section, fields in sections.items():
        node = data
        for part in section.split("."):
            node = node.setdefault(part, {})
        node.update(fields)
    return Config.model_validate(data)


@pytest.fixture(scope="module")
def closed_loop() -> Config:
    return with_law(load_config(), "closed-loop")


def test_a_cutoff_guidance_did_not_predict_ends_unconverged(closed_loop):
    """Cut at the target speed, but 14.6 s before (200 km, 3500 m/s) or 5 s after (300 km,
    4000 m/s) the cut-off guidance predicted: 'unconverged', not 'ok' (both ended 'ok' off
    target before). The default target ends 'ok', its cut-off within 1 ms of the prediction."""
    for target in ({"altitude_m": 200e3, "speed_mps": 3500.0},
                   {"altitude_m": 300e3, "speed_mps": 4000.0}):
        result = simulate(edited(closed_loop, **{"mission.target": target}), DESIGN)
        assert result.status == ["unconverged"], target
        # the cut-off itself met its condition to the event locator's 1e-9 relative
        assert abs(result.inertial_speed_mps[0] - target["speed_mps"]) < 1e-5
        assert result.completed[0] and not result.reached()[0]
    nominal = simulate(closed_loop, DESIGN)
    assert nominal.status == ["ok"] and nominal.reached()[0]


def test_ok_means_on_target_within_the_mission_tolerances(closed_loop):
    """A 120 s terminal freeze flies the default target to +1073 m and +0.15 deg: beyond the
    mission's 1 km and 0.1 deg it ends 'off_target'; with tolerances of 2 km and 0.2 deg the
    same flight is 'ok'. The paper's basic design reaches 200 km only on average: off target,
    but completed."""
    frozen = edited(closed_loop, guidance={"terminal_freeze_s": 120.0})
    result = simulate(frozen, DESIGN)
    assert result.status == ["off_target"] and result.completed[0]
    assert 1000.0 < result.target_misses()[0, 0] < 1200.0
    looser = edited(frozen, **{"mission.tolerances": {"altitude_m": 2000.0,
                                                       "flight_path_angle_deg": 0.2}})
    assert simulate(looser, DESIGN).status == ["ok"]
    paper = simulate(load_config(), [[153.54, 365.49, 25.34]])
    assert paper.status == ["off_target"] and paper.completed[0]
    assert paper.summary()["status"] == "off_target"


def test_loads_agree_with_the_history_of_the_same_flight(closed_loop):
    """The kernel's largest q and q |alpha| against its 2 s history rows: where q exceeds
    1 kPa the rows are among the load samples, so the largest is at least the rows' and, the
    peak lying within a second of a row, within 0.1 %. The history's q column against
    0.5 rho V^2 with rho from the full US76 model (not the kernel's table): within 5e-4, the
    table's interpolation across a layer boundary inside a 250 m cell (3.4e-4 at 32.1 km,
    where ln rho's slope changes; 1e-8 elsewhere). Loads are the same whether the history is
    recorded or not."""
    result = simulate(closed_loop, DESIGN, history=True)
    table = result.histories[0].as_table()
    q = table["dynamic_pressure_pa"]
    loads = result.loads
    assert q.max() <= loads.max_dynamic_pressure_pa[0] <= 1.001 * q.max()
    q_alpha = np.max(q * np.abs(table["angle_of_attack_deg"])) / 1000.0
    assert q_alpha <= loads.max_q_alpha_kpa_deg[0] <= 1.001 * q_alpha
    peak = np.argmax(q)
    assert abs(loads.max_dynamic_pressure_time_s[0] - table["time_s"][peak]) <= 2.0
    low = table["altitude_m"] < 80e3
    rho = us76_properties(table["altitude_m"][low])["density_kgpm3"]
    expected = 0.5 * rho * table["speed_mps"][low] ** 2
    assert np.allclose(q[low], expected, rtol=5e-4, atol=1e-6)
    unrecorded = simulate(closed_loop, DESIGN)
    assert np.array_equal(unrecorded.loads.columns(), loads.columns())


def test_the_attitude_rate_limit_ramps_every_new_command(closed_loop):
    """The basic first arc hands over with a 10.2 deg step (two history rows at the handover's
    time); with max_rate_dps = 2 the same command is flown as a ramp: no step, the history's
    pitch moves at most 2 deg/s plus the command's own rate (0.3 deg/s), the largest step
    asked for is still reported, and the flight still ends on target."""
    free = simulate(closed_loop, BASIC, history=True)
    limited = simulate(edited(closed_loop, attitude={"max_rate_dps": 2.0}), BASIC,
                       history=True)

    def steps_and_rate(result) -> tuple[float, float]:
        table = result.histories[0].as_table()
        dt = np.diff(table["time_s"])
        change = np.abs(np.diff(table["pitch_deg"]))
        return float(np.max(change[dt < 1e-9])), float(np.max(change[dt > 1e-6]
                                                              / dt[dt > 1e-6]))

    assert free.loads.max_command_step_deg[0] == pytest.approx(10.17, abs=0.01)
    assert steps_and_rate(free)[0] == pytest.approx(10.17, abs=0.01)
    step, rate = steps_and_rate(limited)
    assert step < 1e-9 and 1.9 < rate <= 2.3
    assert limited.loads.max_attitude_rate_dps[0] <= 2.3
    assert limited.loads.max_command_step_deg[0] == pytest.approx(10.17, abs=0.05)
    assert free.status == limited.status == ["ok"]


def test_angle_of_attack_limits_hold_where_they_apply(closed_loop):
    """q |alpha| <= 120 kPa deg (183 unlimited) holds on every sample and history row, and
    guidance still ends on target; |alpha| <= 2 deg where q >= 1 kPa holds on the rows with
    that q, while the vacuum rows keep their larger angles."""
    capped = simulate(edited(closed_loop, attitude={"max_q_alpha_kpa_deg": 120.0}), DESIGN,
                      history=True)
    table = capped.histories[0].as_table()
    assert capped.loads.max_q_alpha_kpa_deg[0] <= 120.0 * (1.0 + 1e-12)
    assert np.max(table["dynamic_pressure_pa"] * np.abs(table["angle_of_attack_deg"])) \
        <= 120e3 * (1.0 + 1e-12)
    assert capped.status == ["ok"]
    alpha = simulate(edited(closed_loop, attitude={"max_alpha_deg": 2.0,
                                                   "alpha_limit_min_q_pa": 1000.0}),
                     DESIGN, history=True)
    table = alpha.histories[0].as_table()
    dense = table["dynamic_pressure_pa"] >= 1000.0
    assert np.max(np.abs(table["angle_of_attack_deg"][dense])) <= 2.0 + 1e-9
    assert np.max(np.abs(table["angle_of_attack_deg"][~dense])) > 2.0
    assert math.isfinite(alpha.mass_kg[0])


def test_rows_are_counted_once_where_the_loads_sample_inside_steps(closed_loop):
    """The loads sample the dense output near their peaks whether or not the history is
    recorded; the rows counted without a history are the rows a recorded one holds."""
    from robust_ascent.plan import compile_plan, run_kernel

    plan = compile_plan(closed_loop, DESIGN)
    counted = run_kernel(plan).history_count[0]
    recorded = run_kernel(plan, history=True)
    assert counted == recorded.history_count[0]
    assert np.array_equal(run_kernel(plan).loads, recorded.loads)


def test_an_alpha_floor_without_its_limit_is_refused():
    from robust_ascent.config import parse_config
    from robust_ascent.config.io import default_config_text
    from robust_ascent.errors import ConfigError

    text = default_config_text() + "\n[attitude]\nalpha_limit_min_q_pa = 500.0\n"
    with pytest.raises((ConfigError, ValueError), match="alpha_limit_min_q_pa only qualifies"):
        parse_config(text)
