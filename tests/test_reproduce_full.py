"""The committed reproduction (docs/results) is what `ascent reproduce` gives: slow (several
minutes on 2 cores), so marked `slow` and run with `pytest -m slow`."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from robust_ascent.cli import main

COMMITTED = Path(__file__).resolve().parents[1] / "docs" / "results"
TABLES = ("table3.md", "table3_paper_designs.md", "table_guided.md", "table3.csv",
          "table_guided.csv", "claims.json")


@pytest.mark.slow
def test_full_reproduction_matches_the_committed_tables(tmp_path):
    """The README's main job (`ascent reproduce --out`, the default method) writes the
    committed tables byte for byte, and `--from run.toml` repeats the same run: the same seed
    gives the same numbers on any machine with the same library versions."""
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == 0
    for name in TABLES:
        assert (out / name).read_bytes() == (COMMITTED / name).read_bytes(), name
    again = tmp_path / "again"
    assert main(["reproduce", "--from", str(COMMITTED / "run.toml"), "--out", str(again),
                 "--no-progress"]) == 0
    for name in ("table3.json", "table_guided.json"):
        assert json.loads((again / name).read_text()) == json.loads(
            (COMMITTED / name).read_text()), name


@pytest.mark.slow
def test_rk4_moves_table3_within_its_accuracy():
    """The committed designs flown with fixed-step RK4 at 2 s (the method the committed run
    used until issue 16): misses within 5 m, 0.02 m/s and 2e-4 deg of the committed
    default-method numbers, sigma(h_f) within 1 m, final mass within 1 kg (docs/model.md,
    "How far Table 3 moves": measured 2.75 m, 0.0075 m/s, 7e-5 deg, 0.19 m, 0 kg: RK4's own
    error at 2 s, about twice its error against the Cartesian cross-check's designs)."""
    from robust_ascent.config import load_config
    from robust_ascent.simulate import simulate
    from robust_ascent.studies.montecarlo import run_montecarlo

    config = load_config()
    config = config.model_copy(update={"numerics": config.numerics.model_copy(
        update={"method": "rk4"})})
    for row in json.loads((COMMITTED / "table3.json").read_text()):
        x = [row["t1_s"], row["tf_s"], row["theta1_deg"]]
        miss = simulate(config, [x]).target_misses(config.target)[0]
        assert abs(miss[0] - row["miss_altitude_m"]) < 5.0
        assert abs(miss[1] - row["miss_speed_mps"]) < 0.02
        assert abs(miss[2] - row["miss_flight_path_angle_deg"]) < 2e-4
        mc = run_montecarlo(config, x, samples=1000, seed=0)
        assert abs(mc.result.altitude_m.std() / 1e3 - row["altitude_std_km"]) < 1e-3
        assert abs(mc.nominal.mass_kg[0] / 1e3 - row["final_mass_t"]) < 1e-3
