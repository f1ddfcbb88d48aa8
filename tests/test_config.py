"""Configuration: the packaged default is the paper's vehicle, and bad input is named."""

from __future__ import annotations

import math

import pytest

from robust_ascent.config import config_to_toml, default_config_text, load_config, parse_config
from robust_ascent.errors import ConfigError


def test_default_is_the_papers_vehicle(config):
    vehicle = config.vehicle
    # Table 2: total weight and booster mass, exact to the printed digits
    assert vehicle.liftoff_mass_kg == pytest.approx(1584542.2, abs=1e-6)
    booster, core = vehicle.elements
    assert booster.gross_mass_kg == 756081.136
    assert (booster.engine_count, core.engine_count) == (7, 3)  # k = 10 before staging, 3 after
    # propellant loads follow from Table 2's burn times at T_vac / (Isp g0): 0.1 s of flow
    flow = 2580329.28 / (430 * 9.80665)
    assert booster.propellant_mass_kg / (7 * flow) == pytest.approx(153.5491, abs=1e-5)
    assert core.propellant_mass_kg / (3 * flow) == pytest.approx(365.4963, abs=1e-5)
    target = config.mission.target
    assert (target.altitude_m, target.speed_mps, target.flight_path_angle_deg) == (2e5, 7800, 0)
    assert (config.mission.launch_longitude_deg, config.mission.launch_latitude_deg) == (
        -80.54, 28.5)


def test_round_trip_through_toml(config):
    assert parse_config(config_to_toml(config)) == config


def test_defaults_in_models_match_the_packaged_file(config):
    """Sections left out of a file take the same defaults the packaged file spells out."""
    text = default_config_text()
    vehicle_only = text[: text.index("[mission]")]
    assert parse_config(vehicle_only) == config


def _edited(old: str, new: str) -> str:
    text = default_config_text()
    assert old in text, old
    return text.replace(old, new, 1)


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("engine_count = 7", 'engine_count = "seven"', "vehicle.elements[0].engine_count"),
        ("engine_count = 7", "engine_count = 7.5", "vehicle.elements[0].engine_count"),
        ("isp_vac_s = 430.0\nnozzle", "isp_vac_s = 430.0\nisp_sl_s = 400.0\nnozzle",
         "vehicle.elements[0].isp_sl_s: unknown key"),
        ("gross_mass_kg = 756081.136", "gross_mass_kg = -1.0",
         "vehicle.elements[0].gross_mass_kg"),
        ("propellant_mass_kg = 657705.259", "propellant_mass_kg = 800000.0",
         "exceeds gross_mass_kg"),
        ("propellant_mass_kg = 657705.259", "propellant_mass_kg = nan",
         "vehicle.elements[0].propellant_mass_kg: nan is not allowed"),
        ('separation = "t1"', 'separation = "later"', "vehicle.elements[0].separation"),
        ('ignition = "liftoff"\nseparation = "never"', 'ignition = "separation:upper"\n'
         'separation = "never"', "ignites on separation of 'upper'"),
        ("vertical_rise_s = 10.0", "vertical_rise_s = -3.0", "mission.vertical_rise_s"),
        ('velocity_frame = "inertial"', 'velocity_frame = "ecef"',
         "mission.target.velocity_frame"),
        ("reference_area_m2 = 55.418", "reference_area_m2 = 0",
         "vehicle.aerodynamics.reference_area_m2"),
        ('separation = "never"', 'separation = "burnout"', "no mass is left after the last"),
        ('ignition = "liftoff"\nseparation = "t1"', 'ignition = "separation:core"\n'
         'separation = "t1"', "which never separates"),
        ('ignition = "liftoff"\nseparation = "t1"', 'ignition = 20.0\nseparation = 15.0',
         "not after its ignition"),
        ("vertical_rise_s = 10.0", "vertical_rise_s = 200.0",
         "mission.basic_design: t1_s = 153.54 must be greater than the vertical rise t0"),
        ("step_s = 2.0", "step_s = 1e-7", "numerics.step_s"),
        ('method = "dopri5"', 'method = "euler"', "numerics.method"),
        ('method = "dopri5"', "method = 4", "numerics.method"),
        ("tolerance = 1e-7", "tolerance = 0.0", "numerics.tolerance"),
        ("tolerance = 1e-7", "tolerance = 0.5", "numerics.tolerance"),
        ("max_step_s = 20.0", "max_step_s = -1.0", "numerics.max_step_s"),
        ("max_step_s = 20.0", "max_step_s = nan", "numerics.max_step_s"),
        ("heading_hold_above_deg = 89.0", "heading_hold_above_deg = 90.0",
         "numerics.heading_hold_above_deg"),
        ("thrust_vac_per_engine_n = 2580329.28\nisp_vac_s = 430.0\nnozzle_exit_area_per_engine_m2 "
         "= 4.0\ngross_mass_kg = 756081.136", "thrust_vac_per_engine_n = 258032.9\nisp_vac_s = "
         "430.0\nnozzle_exit_area_per_engine_m2 = 0.5\ngross_mass_kg = 756081.136",
         "thrust-to-weight must be > 1"),
    ],
)
def test_bad_input_names_the_field(old, new, expected):
    with pytest.raises(ConfigError) as info:
        parse_config(_edited(old, new))
    message = str(info.value)
    assert expected in message
    assert "\n" not in message


def test_malformed_toml_is_one_line():
    with pytest.raises(ConfigError, match="not valid TOML") as info:
        parse_config("[vehicle\nname = 1")
    assert "\n" not in str(info.value)


def test_non_utf8_file_is_a_config_error(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(path)


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path / "absent.toml")


def test_relative_aero_table_path_resolves_against_the_config(tmp_path):
    from robust_ascent.data.aero_tables import load_aero_table

    packaged = load_aero_table("atlas_slv3c")
    rows = ["mach,alpha_deg,cd,cl"]
    for i, mach in enumerate(packaged.mach):
        for j, alpha in enumerate(packaged.alpha_deg):
            rows.append(f"{mach},{alpha},{packaged.cd[i, j]},{packaged.cl[i, j]}")
    (tmp_path / "tables").mkdir()
    (tmp_path / "tables" / "mine.csv").write_text("\n".join(rows) + "\n")
    path = tmp_path / "vehicle.toml"
    path.write_text(_edited('table = "atlas_slv3c"', 'table = "tables/mine.csv"'))
    config = load_config(path)
    table = load_aero_table(config.vehicle.aerodynamics.table)
    assert math.isclose(table.cd[3, 2], packaged.cd[3, 2])


def test_bad_aero_table_is_named(tmp_path):
    from robust_ascent.data.aero_tables import load_aero_table

    cases = {
        "mach,alpha_deg,cd,cl\n0,0,0.3,0\n1,0,0.3,0\n0,4,0.3,0.1\n2,4,0.3,0.1\n":
            "full mach x alpha_deg grid",
        "mach,alpha_deg,cd,cl\n0,0,0.3,0.1\n1,0,0.3,0.1\n0,4,0.3,0.1\n1,4,0.3,0.1\n":
            "cl must be 0 at alpha_deg = 0",
        "mach,alpha_deg,cd,cl\n0,0,0.3\n1,0,0.3,0\n0,4,0.3,0.1\n1,4,0.3,0.1\n":
            "data row 1 has 3 fields",
        "mach,alpha,cd,cl\n0,0,0.3,0\n": "the header must be",
    }
    for i, (text, expected) in enumerate(cases.items()):
        bad = tmp_path / f"bad{i}.csv"
        bad.write_text(text)
        with pytest.raises(ConfigError, match=expected):
            load_aero_table(str(bad))


@pytest.mark.parametrize(("text", "expected"), [
    ('[mission.target]\norbitt = 1\n', "mission.target.orbitt: unknown key; did you mean 'orbit'?"),
    ('[numerics]\nmethd = "rk4"\n', "numerics.methd: unknown key; did you mean 'method'?"),
    ('[mission.target.orbit]\nperigee_altitude_m = 2e5\napogee_altitud_m = 3e5\n',
     "did you mean 'apogee_altitude_m'? this table takes perigee_altitude_m, "
     "apogee_altitude_m, semi_major_axis_m, eccentricity, inclination_deg, node_deg, "
     "argument_of_perigee_deg"),
])
def test_a_misspelt_key_gets_the_nearest_name_and_its_tables_keys(text, expected):
    """The hint names the key meant and lists the table's keys, wherever the table is (the
    orbit table is commented out in `ascent config show`, so pointing there did not help)."""
    with pytest.raises(ConfigError) as caught:
        parse_config('base = "paper-slv"\n' + text)
    assert expected in str(caught.value)
    assert "\n" not in str(caught.value)


def test_a_file_with_a_byte_order_mark_is_read(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b'\xef\xbb\xbfbase = "paper-slv"\n[mission]\nvertical_rise_s = 12.0\n')
    assert load_config(path).mission.vertical_rise_s == 12.0


def test_config_show_documents_the_orbit_target():
    """The packaged config shows the orbit table (commented), and uncommented as shown it is
    a valid config."""
    text = default_config_text()
    assert "# [mission.target.orbit]" in text
    lines = text.splitlines()
    start = lines.index("# [mission.target.orbit]")
    orbit = [line.removeprefix("# ") for line in lines[start:start + 4]]
    config = parse_config('base = "paper-slv"\n' + "\n".join(orbit) + "\n")
    assert config.target.altitude_m == 200_000.0
    assert config.mission.target.orbit.inclination_deg == 30.0
