"""What the reproduction report says, checked on its Markdown, HTML, CSV files and figure
objects: one test per defect of the newcomer review (summary, the paper's designs flown here,
speeds in the target's frame, target lines, Figure 10's axis, histograms, what was run,
tables, Figure 13's caption, prose derived from the configuration, no missing citations).

One quick reproduction per session (``quick_reproduction``, shared with
test_report_browser.py); one more for a modified vehicle and target.
"""

from __future__ import annotations

import base64
import csv
import dataclasses
import html
import json
import re
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from robust_ascent import __version__, simulate
from robust_ascent.cli import main
from robust_ascent.config import Config, load_config, with_law
from robust_ascent.optimize import Study
from robust_ascent.report.dispersion import dispersion_figures
from robust_ascent.report.document import markdown, markdown_html
from robust_ascent.report.guided_figures import guided_figure, required_label, sensitivity_figure
from robust_ascent.report.montecarlo import write_montecarlo_outputs
from robust_ascent.report.output import output_folder
from robust_ascent.report.paper_figures import (
    FIGURES,
    REPEATED,
    figure_captions,
    mass_figure,
    trajectory_figures,
    written_figures,
)
from robust_ascent.report.prose import PAPER_TITLE
from robust_ascent.report.reproduce import write_reproduction
from robust_ascent.report.trajectory import history_table, write_history_csv
from robust_ascent.studies.montecarlo import drawn_histories, run_montecarlo
from robust_ascent.studies.phrasing import worst_miss_text
from robust_ascent.studies.reliability import DEFAULT_PROBABILITY
from robust_ascent.studies.reproduce import (
    DESIGNS,
    PAPER_TABLE_3,
    WARMUP_STAGE,
    Reproduction,
    Settings,
    run_reproduction,
)
from robust_ascent.studies.verdicts import model_gap

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "results"
QUICK = Settings(samples=20, seed=0, quick=True)


@dataclass
class QuickReport:
    folder: Path
    rep: Reproduction
    command: tuple[str, ...]

    def text(self, name: str) -> str:
        return (self.folder / name).read_text()


def build_report(config: Config, folder: Path) -> QuickReport:
    """A quick reproduction through the library, written as ``ascent reproduce`` writes it."""
    command = ("ascent", "reproduce", "--quick", "--samples", "20", "--out", str(folder))
    study = Study()
    rep = run_reproduction(config, study, QUICK, command_line=command)
    with output_folder(folder) as scratch:
        write_reproduction(rep, scratch, study, destination=folder)
    return QuickReport(folder=folder, rep=rep, command=command)


_BUILT: dict[str, QuickReport] = {}


@pytest.fixture(autouse=True)
def _close_figures():
    """The tests inspect figure objects; close them after each test."""
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def quick_reproduction(tmp_path_factory: pytest.TempPathFactory) -> QuickReport:
    """The session's one quick reproduction of the default vehicle (built on first use)."""
    if "default" not in _BUILT:
        folder = tmp_path_factory.mktemp("quick-report") / "results"
        _BUILT["default"] = build_report(load_config(), folder)
    return _BUILT["default"]


@pytest.fixture(scope="session")
def quick(tmp_path_factory: pytest.TempPathFactory) -> QuickReport:
    return quick_reproduction(tmp_path_factory)


def _edited(config: Config, edit: Any) -> Config:
    """``config`` with its TOML data edited by ``edit(data)``, validated as a whole."""
    data = config.toml_data()
    edit(data)
    return Config.model_validate(data, strict=False)


def _modified_config() -> Config:
    """Another target and vehicle geometry: every number the prose gives must follow."""

    def edit(data: dict[str, Any]) -> None:
        for element in data["vehicle"]["elements"]:
            element["nozzle_exit_area_per_engine_m2"] = 3.5
        data["vehicle"]["aerodynamics"]["reference_area_m2"] = 60.0
        data["mission"]["target"]["altitude_m"] = 250_000.0
        data["mission"]["vertical_rise_s"] = 12.0

    return _edited(load_config(), edit)


@pytest.fixture(scope="module")
def modified(tmp_path_factory: pytest.TempPathFactory) -> QuickReport:
    return build_report(_modified_config(), tmp_path_factory.mktemp("modified") / "results")


def _section(markdown: str, heading: str) -> str:
    """The text of one '## heading' section."""
    start = markdown.index(f"## {heading}\n")
    rest = markdown[start + len(heading) + 4:]
    end = rest.find("\n## ")
    return rest if end < 0 else rest[:end]


def _captions(report: QuickReport) -> dict[str, str]:
    return figure_captions(report.rep)


def _legend_texts(fig: Any) -> list[str]:
    """The texts of every legend of ``fig``: its axes' and its own (below the axes)."""
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_text() for legend in [*legends, *fig.legends] for t in legend.get_texts()]


# 1. the summary, and the coinciding optima said where a reader looks


def test_summary_opens_the_report_and_says_what_holds_and_what_is_feasible(quick):
    md = quick.text("report.md")
    headings = re.findall(r"^## (.+)$", md, flags=re.M)
    assert headings[0] == "Summary"
    summary = _section(md, "Summary")
    assert "Feasible designs" in summary and "miss = achieved − target" in summary
    rows = quick.rep.table3
    if not any(r["feasible"] for r in rows):
        assert "**none** of this run's designs" in summary
    for claim in json.loads(quick.text("claims.json")):
        verdict = "holds" if claim["holds"] else "does not hold"
        assert f"\"{claim['claim']}\" **{verdict}**" in summary


def test_coinciding_optima_are_said_in_summary_caption_figures_and_legends(quick):
    rep = quick.rep
    same = np.allclose(rep.designs["deterministic"], rep.designs["robust"])
    assert same, "the quick run's optima coincide on this model (as the full run's do)"
    md = quick.text("report.md")
    assert "The deterministic and robust optima coincide" in _section(md, "Summary")
    assert "optima coincide in this run" in _section(md, "Table 3")
    captions = _captions(quick)
    assert "same as Figure 6" in captions["fig08_altitude_dispersion_robust.png"]
    assert "same as Figure 7" in captions["fig09_speed_dispersion_robust.png"]
    for name in ("fig10_final_masses.png", "fig11_altitude.png", "fig15_flight_path_angle.png"):
        assert "same design" in captions[name], name
    for name, fig in trajectory_figures(rep).items():
        assert "deterministic = robust optimum (same design)" in _legend_texts(fig), name
    fig = mass_figure(rep)
    assert "robust\n(= deterministic)" in [t.get_text() for t in fig.axes[0].get_xticklabels()]


def test_more_mass_verdict_carries_the_caveat_that_both_miss_the_target(quick):
    claims = json.loads(quick.text("claims.json"))
    more_mass = next(c for c in claims if c["claim"].startswith("The deterministic optimum "
                                                                 "carries more mass"))
    rows = {r["design"]: r for r in quick.rep.table3}
    assert not rows["basic"]["feasible"] and not rows["deterministic"]["feasible"]
    assert more_mass["why"].startswith("Caveat: both designs miss the target")
    assert "(both designs miss the target)" in _section(quick.text("report.md"), "Summary")


def test_the_report_writes_the_tables_and_verdicts_the_study_drew(quick):
    """The rows and the verdicts are the study's (studies.tables, studies.verdicts), kept on
    the result; the report writes them as they are."""
    rep = quick.rep
    assert rep.guided is not None and rep.guided.claim == rep.all_claims[-1]
    assert json.loads(quick.text("claims.json")) == json.loads(json.dumps(rep.all_claims))
    assert json.loads(quick.text("table3.json")) == json.loads(json.dumps(rep.table3))
    assert json.loads(quick.text("table3_paper_designs.json")) == json.loads(
        json.dumps(rep.paper_table))
    assert json.loads(quick.text("table_guided.json")) == json.loads(
        json.dumps(rep.guided.table))


# 2. the paper's own designs flown on this model, Table 3 files unchanged in form


def test_paper_designs_are_flown_on_this_model_in_their_own_table(quick, config):
    rows = json.loads(quick.text("table3_paper_designs.json"))
    assert [r["design"] for r in rows] == list(DESIGNS)
    with (quick.folder / "table3_paper_designs.csv").open() as handle:
        assert [r["design"] for r in csv.DictReader(handle)] == list(DESIGNS)
    assert "paper's deterministic design" in quick.text("table3_paper_designs.md")
    for row in rows:
        paper = PAPER_TABLE_3[row["design"]]
        x = (paper["t1_s"], paper["tf_s"], paper["theta1_deg"])
        assert (row["t1_s"], row["tf_s"], row["theta1_deg"]) == x
        flown = simulate(config, [x])
        assert row["final_mass_t"] == pytest.approx(float(flown.mass_kg[0]) / 1e3, rel=1e-12)
        assert row["paper_final_mass_t"] == paper["final_mass_t"]
        # the same samples as the optimisers' designs
        assert row["samples"] == quick.rep.montecarlo["basic"].samples
        mc = run_montecarlo(config, x, samples=row["samples"], seed=0)
        assert row["altitude_std_km"] == pytest.approx(mc.summary["altitude_m"]["std"] / 1e3)
    assert "## The paper's designs flown on this model" in quick.text("report.md")


def test_table_3_files_keep_their_form(quick):
    """table3.* are compared byte for byte with docs/results by the slow test: same columns,
    same Markdown form as the committed ones."""
    rows = json.loads(quick.text("table3.json"))
    committed = json.loads((COMMITTED / "table3.json").read_text())
    assert [list(r) for r in rows] == [list(r) for r in committed]
    with (quick.folder / "table3.csv").open() as handle:
        header = next(csv.reader(handle))
    with (COMMITTED / "table3.csv").open() as handle:
        assert header == next(csv.reader(handle))
    ours = quick.text("table3.md").splitlines()
    theirs = (COMMITTED / "table3.md").read_text().splitlines()
    assert ours[:2] == theirs[:2]
    assert [line.split(" | ")[0] for line in ours] == [line.split(" | ")[0] for line in theirs]


# 3. speed in the target's frame; frames in column names and axis labels


def test_history_csv_names_its_columns_by_frame(tmp_path, config):
    x = PAPER_TABLE_3["basic"]
    result = simulate(config, [(x["t1_s"], x["tf_s"], x["theta1_deg"])], history=True)
    assert result.histories is not None
    path = tmp_path / "history.csv"
    write_history_csv(result.histories[0], path, config)
    with path.open() as handle:
        reader = csv.DictReader(handle)
        header = reader.fieldnames or []
        last = list(reader)[-1]
    assert {"relative_speed_mps", "inertial_speed_mps", "relative_flight_path_angle_deg",
            "inertial_flight_path_angle_deg"} <= set(header)
    assert "speed_mps" not in header and "flight_path_angle_deg" not in header
    assert float(last["inertial_speed_mps"]) == pytest.approx(
        float(result.inertial_speed_mps[0]), rel=1e-9)
    assert float(last["inertial_flight_path_angle_deg"]) == pytest.approx(
        float(result.inertial_flight_path_angle_deg[0]), abs=1e-8)
    assert float(last["relative_speed_mps"]) == pytest.approx(float(result.speed_mps[0]),
                                                              rel=1e-9)
    without = history_table(result.histories[0])  # no config: Earth-relative only
    assert "inertial_speed_mps" not in without and "relative_speed_mps" in without


def test_figures_plot_speed_in_the_target_frame(quick):
    rep = quick.rep
    assert rep.config.target.velocity_frame == "inertial"
    fig = trajectory_figures(rep)["fig12_speed.png"]
    ax = fig.axes[0]
    assert "inertial" in ax.get_ylabel()
    line = next(li for li in ax.get_lines() if li.get_label().startswith("deterministic"))
    assert line.get_ydata()[-1] == pytest.approx(
        float(rep.nominal["deterministic"].inertial_speed_mps[0]), rel=1e-9)
    gamma = trajectory_figures(rep)["fig15_flight_path_angle.png"].axes[0]
    assert "inertial" in gamma.get_ylabel()
    figs = dispersion_figures(rep.montecarlo["deterministic"], rep.config,
                              rep.drawn["deterministic"], kinds=["speed"])
    ax = figs["speed"].axes[0]
    assert "inertial" in ax.get_ylabel()
    nominal = next(li for li in ax.get_lines() if li.get_label() == "nominal")
    assert nominal.get_ydata()[-1] == pytest.approx(
        float(rep.nominal["deterministic"].inertial_speed_mps[0]), rel=1e-9)


def test_relative_target_frame_is_plotted_relative(config):
    def edit(data: dict[str, Any]) -> None:
        data["mission"]["target"].update({"velocity_frame": "relative", "speed_mps": 7400.0})

    relative = _edited(config, edit)
    mc = run_montecarlo(relative, samples=8, seed=0)
    drawn = drawn_histories(mc, relative)
    ax = dispersion_figures(mc, relative, drawn, kinds=["speed"])["speed"].axes[0]
    assert "Earth-relative" in ax.get_ylabel()
    nominal = next(li for li in ax.get_lines() if li.get_label() == "nominal")
    assert nominal.get_ydata()[-1] == pytest.approx(float(mc.nominal.speed_mps[0]), rel=1e-9)


def test_montecarlo_files_name_their_frames(tmp_path, config):
    mc = run_montecarlo(config, samples=8, seed=0)
    write_montecarlo_outputs(mc, config, tmp_path, drawn_histories(mc, config))
    with np.load(tmp_path / "samples.npz") as data:
        names = set(data.files)
        assert str(data["velocity_frame"]) == "inertial"
    assert {"relative_speed_mps", "inertial_speed_mps", "relative_flight_path_angle_deg",
            "inertial_flight_path_angle_deg"} <= names
    assert "speed_mps" not in names and "flight_path_angle_deg" not in names
    rows = [line.split(",")[0] for line in
            (tmp_path / "summary.csv").read_text().splitlines()[1:]]
    assert "inertial_speed_mps" in rows and "inertial_flight_path_angle_deg" in rows
    assert "speed_mps" not in rows
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "speed_mps" in summary and summary["velocity_frame"] == "inertial"  # keys kept


# 4. target lines and titles


def _target_line(ax: Any, prefix: str) -> Any:
    lines = [li for li in ax.get_lines() if str(li.get_label()).startswith(prefix)]
    assert lines, f"no line labelled {prefix!r}: {[li.get_label() for li in ax.get_lines()]}"
    return lines[0]


@pytest.mark.parametrize("which", ["quick", "modified"])
def test_target_lines_are_drawn_and_labelled_from_the_config(which, request):
    report = request.getfixturevalue(which)
    rep = report.rep
    target = rep.config.target
    km = target.altitude_m / 1e3
    figures = trajectory_figures(rep)
    for name, value, label in (
        ("fig11_altitude.png", km, f"target, {km:g} km"),
        ("fig12_speed.png", target.speed_mps, f"target, {target.speed_mps:g} m/s"),
        ("fig15_flight_path_angle.png", target.flight_path_angle_deg,
         f"target, γ = {target.flight_path_angle_deg:g} deg"),
    ):
        ax = figures[name].axes[0]
        line = _target_line(ax, label)
        assert np.allclose(line.get_ydata(), value), name
        assert label in _legend_texts(figures[name])
    for name in ("deterministic", "robust"):
        figs = dispersion_figures(rep.montecarlo[name], rep.config, rep.drawn[name])
        assert np.allclose(_target_line(figs["altitude"].axes[0], f"target, {km:g} km")
                           .get_ydata(), km)
        assert np.allclose(_target_line(figs["speed"].axes[0], "target, ").get_ydata(),
                           target.speed_mps)
        assert np.allclose(_target_line(figs["altitude_histogram"].axes[0], "target, ")
                           .get_xdata(), km)
        for fig in figs.values():
            assert fig.axes[0].get_title()
    for fig in figures.values():
        assert fig.axes[0].get_title()
    captions = _captions(report)
    for name in ("fig06_altitude_dispersion_deterministic.png", "fig11_altitude.png"):
        assert f"the target, {km:g} km" in captions[name]
    for name in ("fig07_speed_dispersion_deterministic.png", "fig12_speed.png"):
        assert f"the target, {target.speed_mps:g} m/s" in captions[name]


# 5. Figure 10 from zero, values on the bars


def test_final_mass_figure_starts_at_zero_and_labels_its_bars(quick):
    rows = quick.rep.table3
    paper_rows = quick.rep.paper_table
    fig = mass_figure(quick.rep)
    ax = fig.axes[0]
    assert ax.get_ylim()[0] == 0.0
    assert ax.get_title()
    labels = {t.get_text() for t in ax.texts}
    for r in rows:
        assert f"{r['final_mass_t']:.1f}" in labels
    for r in paper_rows:
        assert f"{r['final_mass_t']:.1f}" in labels and f"{r['paper_final_mass_t']:.1f}" in labels


# 6. histograms of every design in the report


def test_histograms_of_every_design_are_in_the_report(quick):
    md = quick.text("report.md")
    page = quick.text("report.html")
    same = quick.rep.optima_coincide
    for name in DESIGNS:
        for quantity in ("altitude", "speed"):
            file = f"histogram_{quantity}_{name}.png"
            assert file in FIGURES
            if same and name == "robust":  # the deterministic one's, not drawn twice
                assert not (quick.folder / file).exists()
                continue
            assert f"]({file})" in md
            assert (quick.folder / file).read_bytes()[:4] == b"\x89PNG"
    assert page.count("<img ") == len(written_figures(quick.rep))


# 7. what was run, the citation, the repeat command, --quick, wall times


def test_report_says_what_was_run(quick):
    md = quick.text("report.md")
    run = _section(md, "What was run")
    versions = quick.rep.versions
    assert f"`{shlex.join(quick.command)}`" in run
    assert f"robust-ascent {__version__}" in run
    assert re.search(r"started \d{4}-\d\d-\d\dT\d\d:\d\d:\d\d", run)
    for library in ("python", "numpy", "numba", "scipy"):
        assert f"{library} {versions[library]}" in run
    assert PAPER_TITLE in md and "Journal of Aerospace Technology and Management" in md


def test_quick_runs_are_marked_in_the_title(quick):
    mark = "(quick run: not the paper's settings)"
    assert quick.text("report.md").splitlines()[0].endswith(mark)
    head = quick.text("report.html").split("</h1>")[0]
    assert head.count(html.escape(mark, quote=False)) == 1  # the <h1>
    assert head.count(html.escape(mark)) == 1  # the <title>


def test_wall_times_per_stage_keep_the_warm_up_apart(quick):
    rep = quick.rep
    assert WARMUP_STAGE not in rep.stage_seconds and rep.warmup_s > 0.0
    md = quick.text("report.md")
    assert f"| {WARMUP_STAGE} | {rep.warmup_s:.1f} |" in md
    for name, seconds in rep.stage_seconds.items():
        assert f"| {name} | {seconds:.1f} |" in md
    assert "| total |" in md


def test_the_printed_repeat_command_runs_as_written(quick, monkeypatch):
    md = quick.text("report.md")
    command = re.search(r"repeat it exactly \(from the directory it was started in\): `([^`]+)`",
                        md)
    assert command is not None
    args = shlex.split(command.group(1))
    assert args[:2] == ["ascent", "reproduce"] and args[args.index("--from") + 1] == str(
        quick.folder / "run.toml")
    monkeypatch.chdir(quick.folder.parent)
    assert main([*args[1:], "--no-progress"]) == 0
    again = Path(args[args.index("--out") + 1])
    assert (again / "table3.json").read_bytes() == quick.text("table3.json").encode()


# 8. tables: labels left, units, sign convention, 600 px, inline code


def test_tables_are_readable_and_state_the_sign_of_a_miss(quick):
    md = quick.text("report.md")
    table3 = _section(md, "Table 3")
    assert "A miss is achieved − target" in table3
    assert "|:---|---:|" in table3  # labels left, numbers right
    labels = [line.split(" | ")[0].lstrip("| ") for line in table3.splitlines()
              if line.startswith("| ") and not line.startswith("| quantity")]
    assert all("(" in label for label in labels), labels  # units, or the tolerances judged by
    assert "| reached the target (within 1000 m, 10 m/s, 0.1 deg) |" in table3
    page = quick.text("report.html")
    assert "name='viewport' content='width=device-width, initial-scale=1'" in page
    assert ".table-scroll{overflow-x:auto" in page
    assert "th:first-child,td:first-child{text-align:left" in page
    tables = page.count("<table>")
    assert tables >= 4 and page.count("<div class='table-scroll'><table>") == tables
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", page)
    assert "`" not in text  # inline code became <code>
    assert "<code>ascent reproduce --from" in text or "<code>ascent reproduce" in text


def test_inline_markdown_becomes_escaped_html(tmp_path):
    assert markdown_html("run `a <b>` and **c & d** <i>e</i>", tmp_path) == (
        "<p>run <code>a &lt;b&gt;</code> and <strong>c &amp; d</strong> "
        "&lt;i&gt;e&lt;/i&gt;</p>\n")


def test_html_tables_scroll_with_row_headers_and_figures_embed_or_drop(tmp_path):
    """Tables in the scrolling box with row headers; a figure becomes <figure> with its
    caption and the PNG as a data URI; a figure whose PNG is missing is left out."""
    png = b"\x89PNG\r\n\x1a\n not decoded here"  # test_report_browser decodes the real ones
    (tmp_path / "here.png").write_bytes(png)
    text = markdown([("table_md", "| quantity | a |\n|:---|---:|\n| t1 (s) | 1.00 |"),
                     ("figures", [("here.png", "Figure 1: **here** & `now`"),
                                  ("gone.png", "Figure 2: missing")])])
    page = markdown_html(text, tmp_path)
    assert page.startswith("<div class='table-scroll'><table>")
    assert "</table></div>" in page
    assert re.search(r'<th [^>]*scope="row"[^>]*>t1 \(s\)</th>', page)
    assert re.search(r'<th [^>]*scope="col"[^>]*>quantity</th>', page)
    data = base64.b64encode(png).decode()
    assert (f'<figure><img src="data:image/png;base64,{data}" alt="Figure 1: here &amp; now"'
            in page)
    assert ("<figcaption>Figure 1: <strong>here</strong> &amp; <code>now</code></figcaption>"
            in page)
    assert page.count("<figure>") == 1 and "gone.png" not in page and "Figure 2" not in page
    assert "](here.png)" in text and "](gone.png)" in text  # report.md keeps both


# 9. Figure 13: the booster carried from its burnout to t1


def test_mass_figure_caption_explains_the_booster_jettisoned_at_t1(quick):
    caption = _captions(quick)["fig13_mass.png"]
    booster = quick.rep.config.vehicle.elements[0]
    burnout = booster.propellant_mass_kg / booster.mass_flow_kgps
    assert f"burns out at {burnout:.1f} s" in caption
    assert "jettisoned at t1, not at its burnout" in caption and "eq. (3)-(6)" in caption
    assert f"{booster.dry_mass_kg / 1e3:.1f} t" in caption
    legend = _legend_texts(trajectory_figures(quick.rep)["fig13_mass.png"])
    assert any("burnout" in text and "jettisoned at t1" in text for text in legend)


# 10. the prose's numbers come from the run's configuration


def test_prose_numbers_follow_the_configuration(modified, quick):
    md = modified.text("report.md")
    assert "250 km" in md and "200 km" not in md
    assert "reference area of 60 m^2" in md and "55.4 m^2" not in md and "55.418" not in md
    assert "booster 3.5 m^2" in md and "core 3.5 m^2" in md and " 4 m^2" not in md
    assert "t0 = 12 s" in md and "t0 = 10 s" not in md
    assert "mean abs(h_f - 250 km) (km)" in modified.text("table3.md")
    default = quick.text("report.md")
    assert "reference area of 55.418 m^2" in default and "t0 = 10 s" in default
    assert "booster 4 m^2" in default


# 11. the repository stands alone


def test_no_citation_of_files_outside_the_repository():
    missing = ("paper-" + "gaps.md", "../" + "shared")
    files = [ROOT / "README.md", *(ROOT / "docs").rglob("*.md"),
             *(ROOT / "src" / "robust_ascent").rglob("*.py")]
    offenders = [f"{path.relative_to(ROOT)}: {word}" for path in files
                 for word in missing if word in path.read_text(errors="replace")]
    assert offenders == []


# issue 16, item 2: a design that misses the target is never a plain mass result


def test_a_missed_design_mass_is_flagged_in_the_summary_and_figure_10(quick):
    rep = quick.rep
    summary = _section(quick.text("report.md"), "Summary")
    missed = [r for r in rep.paper_table if not r["feasible"]]
    assert missed, "the paper's designs miss γ on this model"
    for row in missed:
        flag = worst_miss_text(row, rep)
        assert flag is not None and f"{row['design']} {row['final_mass_t']:.2f} t ({flag}" in \
            summary, row["design"]
    robust = next(r for r in rep.paper_table if r["design"] == "robust")
    assert worst_miss_text(robust, rep).startswith("misses V by -14")  # 1404 m/s short
    assert "propellant unburnt" in summary
    if not any(r["feasible"] for r in rep.paper_table):
        assert "gap is the model's" not in summary and "is the model's" not in summary
        assert "None of them reaches the target" in summary
    fig = mass_figure(rep)
    ax = fig.axes[0]
    texts = [t.get_text() for t in ax.texts]
    for row in [*rep.table3, *rep.paper_table]:
        if not row["feasible"]:
            assert worst_miss_text(row, rep) in texts
    hatched = [p for p in ax.patches if p.get_hatch()]
    assert len(hatched) == sum(not r["feasible"] for r in [*rep.table3, *rep.paper_table])


def test_the_model_gap_is_read_from_designs_that_reach_the_target_only(quick):
    """With one paper design made to reach the target, the gap is claimed for it alone."""
    rep = quick.rep
    reached = [{**r, "feasible": r["design"] == "basic"} for r in rep.paper_table]
    text = model_gap(dataclasses.replace(rep, paper_table=reached))
    basic = reached[0]
    gap = basic["final_mass_t"] - basic["paper_final_mass_t"]
    assert f"(basic {gap:+.2f} t, this model minus Table 3) is the model's" in text
    assert "deterministic, robust designs miss the target here" in text
    assert f"basic {basic['final_mass_t']:.2f} t," in text  # reached: no flag


# issue 16, item 3: closed-loop dispersion figures tell the outcomes apart


@pytest.fixture(scope="module")
def closed_loop(quick):
    rep = quick.rep
    assert rep.guided is not None
    config = with_law(rep.config, "closed-loop")
    mc = rep.guided.montecarlo["deterministic"]
    return mc, config, drawn_histories(mc, config)


def test_closed_loop_dispersion_figures_separate_reached_and_depleted(closed_loop):
    mc, config, drawn = closed_loop
    status = mc.result.status_counts()
    assert status.get("depleted", 0) > 0 and status.get("ok", 0) > 0
    figs = dispersion_figures(mc, config, drawn, title="deterministic optimum")
    legend = _legend_texts(figs["altitude"])
    reached = mc.summary["success"]["count"]
    assert any(t.startswith("reached the target") and f"({reached} of {mc.samples}" in t
               for t in legend), legend
    assert any(t.startswith("ran out of propellant") and
               f"({status['depleted']} of {mc.samples}" in t for t in legend), legend
    colours = {tuple(li.get_color()) if not isinstance(li.get_color(), str) else li.get_color()
               for li in figs["altitude"].axes[0].get_lines()[:len(drawn.samples)]}
    assert len(colours) >= 2  # not one grey for all
    for fig in figs.values():
        assert "closed-loop law" in " ".join(fig.axes[0].get_title().split())
    assert {"propellant_histogram", "shortfall_histogram"} <= set(figs)


def test_a_pinned_final_speed_is_shown_as_its_miss_without_offset(closed_loop):
    mc, config, drawn = closed_loop
    fig = dispersion_figures(mc, config, drawn, kinds=["speed_histogram"])["speed_histogram"]
    ax = fig.axes[0]
    fig.canvas.draw()
    assert "pinned by guidance" in " ".join(ax.get_title().split())  # wrapped to fit
    assert "achieved − target" in ax.get_xlabel()
    assert ax.xaxis.get_offset_text().get_text() == ""
    labels = [t.get_text() for t in ax.get_xticklabels()]
    assert all("e" not in t and len(t) <= 6 for t in labels), labels


def test_an_open_loop_final_altitude_is_not_called_pinned(quick):
    rep = quick.rep
    fig = dispersion_figures(rep.montecarlo["basic"], rep.config, None,
                             kinds=["altitude_histogram"])["altitude_histogram"]
    assert "pinned" not in " ".join(fig.axes[0].get_title().split())
    assert fig.axes[0].get_xlabel() == "final altitude [km]"


# issue 16, item 4: Figure 16 from 0 with values and the required probability; 17 with values


def test_figure_16_starts_at_zero_prints_values_and_draws_the_required_probability(quick):
    guided = quick.rep.guided
    fig = guided_figure(guided)
    left, right = fig.axes[:2]
    assert left.get_ylim()[0] == 0.0
    texts = {t.get_text() for t in left.texts}
    assert all(f"{r['final_mass_t']:.2f} t" in texts for r in guided.table)
    right_texts = " ".join(t.get_text() for t in right.texts)
    assert all(f"{100 * r['success_fraction']:.1f} %" in right_texts for r in guided.table)
    line = _target_line(right, required_label())
    assert np.allclose(line.get_ydata(), 100 * DEFAULT_PROBABILITY)
    assert required_label() in _legend_texts(fig)
    fig17 = sensitivity_figure(guided)
    names = list(guided.sensitivity["basic"].parameters)
    assert len([t for t in fig17.axes[0].texts if t.get_text()]) == 4 * len(names)


# issue 16, item 5: repeated figures, titles, legends


def test_repeated_figures_are_not_written_when_the_optima_coincide(quick):
    rep = quick.rep
    assert rep.optima_coincide
    md = quick.text("report.md")
    for name in REPEATED:
        assert not (quick.folder / name).exists(), name
        assert f"]({name})" not in md
    assert "*Figure 8: same as Figure 6" in md and "*Figure 9: same as Figure 7" in md
    apart = dataclasses.replace(rep, designs={**rep.designs, "robust": tuple(
        v + 1.0 for v in rep.designs["robust"])})
    assert not apart.optima_coincide
    assert set(REPEATED) <= set(written_figures(apart))


LEGIBLE_PX = 8.0
"""Smallest legend text (px) when a figure is scaled to a 600 px page."""
PAGE_600_CSS_PX = 568
"""The figure's width on a 600 px page: less the body's 1em padding each side (measured by
test_report_browser.py's test_tables_and_figures_are_legible_at_600_px)."""


def _report_figures(rep: Reproduction) -> dict[str, Any]:
    figures = {**trajectory_figures(rep), "fig10_final_masses.png": mass_figure(rep),
               "fig16": guided_figure(rep.guided), "fig17": sensitivity_figure(rep.guided)}
    for name, fig in dispersion_figures(rep.montecarlo["deterministic"], rep.config,
                                        rep.drawn["deterministic"], "deterministic optimum",
                                        numbers={"altitude": "Figure 6"}).items():
        figures[name] = fig
    return figures


def test_titles_fit_and_legends_are_legible_at_600_px(quick):
    for name, fig in _report_figures(quick.rep).items():
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        titles = [ax.title for ax in fig.axes if ax.get_title()]
        titles += [fig._suptitle] if fig._suptitle is not None else []
        for title in titles:
            extent = title.get_window_extent(renderer)
            assert extent.x0 >= box.x0 - 1 and extent.x1 <= box.x1 + 1, (name, title)
            assert extent.y1 <= box.y1 + 1, (name, title)
        legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + fig.legends
        width_in = fig.get_figwidth()
        for legend in legends:
            for text in legend.get_texts():
                px = text.get_fontsize() * PAGE_600_CSS_PX / (72 * width_in)
                assert px >= LEGIBLE_PX, (name, text.get_text(), px)


def test_figure_10_legend_covers_no_bar(quick):
    fig = mass_figure(quick.rep)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    for bar in fig.axes[0].patches:
        assert not legend.overlaps(bar.get_window_extent(renderer))
