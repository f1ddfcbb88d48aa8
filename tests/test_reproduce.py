"""`ascent reproduce --quick` end to end: every artifact exists and parses, report.html's
embedded images decode, and `--from run.toml` repeats the run exactly."""

from __future__ import annotations

import base64
import csv
import io
import json
import re
import tomllib

import matplotlib.image
import pytest

from robust_ascent.cli import main
from robust_ascent.report.paper_figures import FIGURES, REPEATED


def _expected_figures(folder):
    """FIGURES less those that repeat others where the optima coincide (read off table3)."""
    rows = {r["design"]: r for r in json.loads((folder / "table3.json").read_text())}
    same = all(rows["deterministic"][k] == rows["robust"][k] for k in ("t1_s", "tf_s",
                                                                        "theta1_deg"))
    return [name for name in FIGURES if not (same and name in REPEATED)]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "results"
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress"]) == 0
    return out


def test_every_artifact_exists_and_parses(quick_run):
    rows = json.loads((quick_run / "table3.json").read_text())
    assert [r["design"] for r in rows] == ["basic", "deterministic", "robust"]
    assert rows[0]["t1_s"] == 153.54 and rows[0]["paper_final_mass_t"] == 162.0
    with (quick_run / "table3.csv").open() as handle:
        assert len(list(csv.DictReader(handle))) == 3
    table = (quick_run / "table3.md").read_text().splitlines()
    assert table[0].startswith("| quantity |") and all(
        line.count("|") == table[0].count("|") for line in table)  # a well-formed table
    claims = json.loads((quick_run / "claims.json").read_text())
    assert len(claims) == 4 and all({"claim", "measured", "holds", "why"} <= set(c)
                                    for c in claims)  # the paper's three, and the guided one
    guided = json.loads((quick_run / "table_guided.json").read_text())
    assert [r["design"] for r in guided] == ["deterministic", "robust", "reliability"]
    for row in guided:
        low, high = row["success_ci95"]
        assert 0.0 <= low <= row["success_fraction"] <= high <= 1.0
        assert row["payload_capability_kg"] is not None
    sobol = json.loads((quick_run / "sensitivity.json").read_text())
    assert set(sobol) == {"basic", "reliability"}
    assert sobol["basic"]["dominant"]["altitude_m"] == "engine thrust"
    run = tomllib.loads((quick_run / "run.toml").read_text())
    assert run["reproduce"]["quick"] is True and "config" in run and "study" in run
    report = (quick_run / "report.md").read_text()
    assert "Table 3" in report and "claims" in report
    for name in _expected_figures(quick_run):
        assert (quick_run / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in set(FIGURES) - set(_expected_figures(quick_run)):
        assert not (quick_run / name).exists(), name  # a repeat is not drawn


def test_the_optimal_control_bound_and_the_gaps(quick_run):
    """Each closed-loop design's gap to the two bounds (studies.bound), CasADi installed by
    the test command: a bound is an upper bound (at the quick mesh's 20 kg, well inside the
    gaps of hundreds of kg), and the envelope is the deterministic optimum's own peaks."""
    rows = json.loads((quick_run / "table_bound.json").read_text())
    guided = {r["design"]: r for r in json.loads((quick_run / "table_guided.json").read_text())}
    assert [r["design"] for r in rows] == ["deterministic", "robust", "reliability"]
    for row in rows:
        assert row["final_mass_kg"] == pytest.approx(1e3 * guided[row["design"]]["final_mass_t"])
        for bound in ("alpha", "envelope"):
            if row[f"within_{bound}"]:
                assert row[f"gap_{bound}_kg"] > 20.0
    assert rows[0]["within_envelope"]
    table = (quick_run / "table_bound.md").read_text().split("\n\n")
    for block in table:  # two well-formed tables
        lines = block.strip().splitlines()
        assert all(line.replace("\\|", "").count("|") ==
                   lines[0].replace("\\|", "").count("|") for line in lines)
    report = (quick_run / "report.md").read_text()
    assert "## The optimal-control bound" in report and "gap to envelope" in report


def test_report_html_images_decode(quick_run):
    page = (quick_run / "report.html").read_text()
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) == len(_expected_figures(quick_run))
    for data in images:
        pixels = matplotlib.image.imread(io.BytesIO(base64.b64decode(data)), format="png")
        assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert "src=\"fig" not in page  # self-contained: no link to a file beside it


def test_from_run_toml_repeats_the_run(quick_run, tmp_path):
    again = tmp_path / "again"
    assert main(["reproduce", "--from", str(quick_run / "run.toml"), "--out", str(again),
                 "--no-progress"]) == 0
    first = json.loads((quick_run / "table3.json").read_text())
    second = json.loads((again / "table3.json").read_text())
    assert first == second


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--quick", "--samples", "1"], "--samples 1: must be within"),
        (["--quick", "--seed", "-1"], "--seed -1"),
        (["--from", "/nonexistent/run.toml"], "run file /nonexistent/run.toml: cannot read it"),
        (["--from", "/nonexistent/run.toml", "--quick"], "--from repeats the stored run"),
    ],
)
def test_bad_arguments_are_one_line(args, expected, capsys, tmp_path):
    assert main(["reproduce", "--out", str(tmp_path / "x"), *args]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1
    assert not (tmp_path / "x").exists()


def test_without_casadi_the_report_says_the_bound_was_not_solved(monkeypatch):
    """The main job without the optional extra: the bound stage returns at once, saying how
    to get it, and the report's section says it was not solved (no table, no Figure 18)."""
    from robust_ascent.report.prose import bound_text
    from robust_ascent.studies import bound

    monkeypatch.setattr(bound, "casadi_available", lambda: False)
    study = bound.run_bound_study(None, None, True, lambda name, work: work())  # type: ignore[arg-type]
    assert study.bounds == [] and study.table == []
    text = bound_text(study)
    assert text.startswith("Not solved in this run") and "robust-ascent[optimal]" in text
