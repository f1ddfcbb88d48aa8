"""The ``ascent`` command: output shapes, files, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from robust_ascent.cli import main
from robust_ascent.config import default_config_text, parse_config
from robust_ascent.studies.phrasing import number_text as number

FINAL_KEYS = {"propellant_left_kg", "time_s", "altitude_m", "speed_mps", "flight_path_angle_deg",
              "inertial_speed_mps", "inertial_flight_path_angle_deg", "heading_deg",
              "longitude_deg", "latitude_deg", "mass_kg"}
ORBIT_KEYS = {"perigee_altitude_km", "apogee_altitude_km", "eccentricity", "inclination_deg",
              "semi_major_axis_km", "argument_of_perigee_deg", "true_anomaly_deg"}
"""The node is given only with mission.launch_right_ascension_deg (tests/test_delta_iii_gto)."""


def test_config_show_prints_the_default(capsys):
    assert main(["config", "show"]) == 0
    out = capsys.readouterr().out
    assert out == default_config_text()
    parse_config(out)


def test_simulate_json_has_the_documented_shape(capsys):
    assert main(["simulate", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["design"] == {"t1_s": 153.54, "tf_s": 365.49, "theta1_deg": 25.34}
    assert data["status"] == "off_target"  # the paper's basic design misses 200 km
    assert set(data["final"]) == FINAL_KEYS
    assert set(data["orbit"]) == ORBIT_KEYS
    assert data["final"]["time_s"] == pytest.approx(365.49)


def test_simulate_says_whether_the_target_was_reached(capsys, tmp_path):
    """A flight that flies to tf but misses (the design of issue 16: perigee -262 km) ends
    'off_target' and says 'NOT reached' with what it missed; the JSON carries reached, target,
    misses and the tolerances, and a study's tolerances change the verdict (not the status,
    which the mission's tolerances decide)."""
    assert main(["simulate", "--design", "150,370,26", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "off_target" and data["reached"] is False
    assert data["target"]["altitude_m"] == 200_000.0
    assert data["misses"]["altitude_m"] == pytest.approx(
        data["final"]["altitude_m"] - 200_000.0)
    assert data["tolerances"] == {"altitude_m": 1000.0, "speed_mps": 10.0,
                                  "flight_path_angle_deg": 0.1, "inclination_deg": 0.01,
                                  "node_deg": 0.01}
    assert main(["simulate", "--design", "150,370,26"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "target NOT reached" in out and "altitude +8.427 km" in out
    assert "perigee below the surface" in out
    assert "speed" not in out.split("misses")[1].split(";")[0]  # -3.16 m/s is within 10
    study = tmp_path / "loose.toml"
    study.write_text("[constraints.tolerances]\naltitude_m = 1e4\nspeed_mps = 10.0\n"
                     "flight_path_angle_deg = 5.0\n")
    assert main(["simulate", "--design", "150,370,26", "--study", str(study), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["reached"] is True


def test_simulate_prints_no_negative_zero():
    assert number(-1e-9, "+.3f") == "+0.000"
    assert number(-4e-4, ".3f") == "0.000"
    assert number(-5e-3, "+.2f") == "-0.01"
    assert number(-1234.5, ",.1f") == "-1,234.5"


def test_simulate_method_and_step_choose_the_integrator(capsys):
    """--method rk4 and --step 2 fly the RK4 baseline (the same numbers); the default
    adaptive method lands within its accuracy of them (docs/model.md, "Numerics")."""
    altitude = {}
    for name, flags in (("default", []), ("rk4", ["--method", "rk4"]), ("step", ["--step", "2"])):
        assert main(["simulate", "--json", *flags]) == 0
        altitude[name] = json.loads(capsys.readouterr().out)["final"]["altitude_m"]
    assert altitude["rk4"] == altitude["step"]
    assert 0.0 < abs(altitude["default"] - altitude["rk4"]) < 5.0


def test_simulate_table_names_the_targets(capsys):
    assert main(["simulate", "--design", "150,360,25"]) == 0
    out = capsys.readouterr().out
    assert "altitude (km)" in out and "200.000" in out and "inclination" in out


def test_simulate_out_writes_history_and_figure(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    lines = (out / "history.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert header[:3] == ["time_s", "altitude_m", "relative_speed_mps"]  # named by frame
    last = dict(zip(header, map(float, lines[-1].split(",")), strict=True))
    assert last["altitude_m"] == pytest.approx(summary["final"]["altitude_m"], rel=1e-9)
    assert (out / "history.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((out / "summary.json").read_text()) == summary
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no scratch folder left behind


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["simulate", "--design", "160,150,25"], "tf_s = 150 must be greater than t1_s"),
        (["simulate", "--design", "5,360,25"], "t1_s = 5 must be greater than the vertical rise"),
        (["simulate", "--design", "150,360,95"], "theta1_deg = 95 must be within 0-90 deg"),
        (["simulate", "--design", "150,360,-1"], "theta1_deg = -1 must be within 0-90 deg"),
        (["simulate", "--design", "150,360"], "law 'paper' takes 3 numbers"),
        (["simulate", "--design", "150,abc,20"], "tf_s 'abc' is not a number"),
        (["simulate", "--design", "nan,360,20"], "t1_s is nan"),
        (["simulate", "--step", "0"], "--step 0"),
        (["simulate", "--step", "1e-8"], "must be within 0.001-60 s"),
        (["simulate", "--step", "2", "--method", "dopri5"], "--step flies fixed-step RK4"),
        (["simulate", "--method", "euler"], "invalid choice: 'euler'"),
        (["simulate", "--design", "150,1e300,25"], "exceeds numerics.max_flight_time_s"),
        (["simulate", "--frobnicate"], "unrecognized arguments: --frobnicate"),
    ],
)
def test_bad_arguments_give_one_line_and_status_2(args, expected, capsys):
    assert main(args) == 2
    captured = capsys.readouterr()
    assert expected in captured.err
    assert captured.err.count("\n") == 1 and captured.out == ""


def test_out_that_is_a_file_fails_before_simulating(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        assert main(["simulate", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: --out") and err.count("\n") == 1


def test_json_is_strict_even_for_a_diverged_trajectory(monkeypatch, capsys):
    """No NaN in the output: a non-finite terminal value is null (strict JSON parsers)."""
    import importlib

    import numpy as np

    simulate_module = importlib.import_module("robust_ascent.simulate")

    real = simulate_module.terminal_result

    def poisoned(designs, final, *args, **kwargs):
        final = final.copy()
        final[:, 2] = np.nan
        return real(designs, final, *args, **kwargs)

    monkeypatch.setattr(simulate_module, "terminal_result", poisoned)
    assert main(["simulate", "--json"]) == 0
    text = capsys.readouterr().out
    data = json.loads(text, parse_constant=lambda name: pytest.fail(f"{name} in JSON"))
    assert data["final"]["altitude_m"] is None


def test_config_check_loads_the_aero_table(tmp_path, capsys):
    path = tmp_path / "v.toml"
    path.write_text(default_config_text().replace('table = "atlas_slv3c"',
                                                  'table = "missing.csv"'))
    assert main(["config", "check", str(path)]) == 2
    assert "missing.csv" in capsys.readouterr().err


def test_bad_config_file_real_process(tmp_path):
    """The installed entry point: exit status 2, one line, no traceback, no output folder."""
    bad = tmp_path / "bad.toml"
    bad.write_text(default_config_text().replace("gross_mass_kg = 756081.136",
                                                 "gross_mass_kg = -5.0"))
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "robust_ascent", "simulate", "--config", str(bad), "--out",
         str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert "vehicle.elements[0].gross_mass_kg" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()
