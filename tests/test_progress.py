"""Progress on stderr when it is not a terminal: plain lines with done/total, the rate and the
time left, at most one per interval plus one at the end; none with --no-progress. The
interval is ASCENT_PROGRESS_INTERVAL (0 here: a line per update), and the lines' timing is
tested on a clock of the test's own, never the machine's."""

from __future__ import annotations

import io
import re

import pytest

from robust_ascent.api.progress import ProgressLines, duration, progress_interval
from robust_ascent.cli import main
from robust_ascent.cli.optimize import objective_rows, ordinal
from robust_ascent.cli.progress import StageProgress

LINE = re.compile(r"progress: (?:(?P<stage>[^:]+): )?(?P<done>[\d,]+)/(?P<total>[\d,]+) "
                  r"(?P<unit>trajectories|generations) \([\d.]+%\)"
                  r"(?:, (?P<rate>[\d.,e+-]+) (?P=unit)/s)?"
                  r"(?:, (?P<left>.+) left|, took (?P<took>.+?))?(?:; .*)?$")


def _progress(stderr: str) -> list[re.Match[str]]:
    lines = [line for line in stderr.splitlines() if line.startswith("progress:")]
    matches = [LINE.fullmatch(line) for line in lines]
    assert all(matches), lines
    return [m for m in matches if m is not None]


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_lines_at_most_one_per_interval_and_one_at_the_end():
    clock, out = Clock(), io.StringIO()
    lines = ProgressLines("trajectories", 5.0, stream=out, clock=clock)
    for second in range(1, 13):  # an update a second, 100 trajectories each
        clock.now = float(second)
        lines.update(100 * second, 1200)
    lines.finish()
    found = _progress(out.getvalue())
    assert [int(m["done"].replace(",", "")) for m in found] == [100, 600, 1100, 1200]
    assert found[0]["rate"] is None  # the first: no rate yet (compiling came before it)
    assert [m["rate"] for m in found[1:]] == ["100", "100", "100"]
    assert [m["left"] for m in found] == [None, "6 s", "1 s", None]
    assert found[-1]["took"] == "12 s"


def test_the_interval_from_the_environment(monkeypatch):
    monkeypatch.delenv("ASCENT_PROGRESS_INTERVAL", raising=False)
    assert progress_interval() == 5.0
    monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", "0")
    assert progress_interval() == 0.0
    for bad in ("soon", "-1", "nan", "inf"):
        monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", bad)
        with pytest.raises(Exception, match="ASCENT_PROGRESS_INTERVAL"):
            progress_interval()
    assert [duration(s) for s in (0.4, 59, 61, 3599, 7500)] == [
        "0 s", "59 s", "1 min 01 s", "59 min 59 s", "2 h 05 min"]


def test_montecarlo_prints_lines_in_a_log(monkeypatch, capsys):
    monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", "0")
    assert main(["montecarlo", "--samples", "40", "--chunk", "10", "--json"]) == 0
    found = _progress(capsys.readouterr().err)
    assert [int(m["done"]) for m in found] == [10, 20, 30, 40, 40]
    assert {m["total"] for m in found} == {"40"}
    assert found[-1]["took"] is not None and all(m["rate"] for m in found[1:])


def test_no_progress_prints_none(monkeypatch, capsys):
    monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", "0")
    assert main(["montecarlo", "--samples", "20", "--chunk", "10", "--json",
                 "--no-progress"]) == 0
    assert "progress" not in capsys.readouterr().err


def test_a_bad_interval_is_an_input_error(monkeypatch, capsys):
    monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", "often")
    assert main(["montecarlo", "--samples", "20", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ASCENT_PROGRESS_INTERVAL")


def test_optimize_prints_generations(monkeypatch, capsys):
    monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", "0")
    assert main(["optimize", "--generations", "2", "--population", "4", "--json"]) == 0
    found = _progress(capsys.readouterr().err)
    assert [(m["done"], m["total"], m["unit"]) for m in found] == [
        ("1", "2", "generations"), ("2", "2", "generations"), ("2", "2", "generations")]


def test_stages_each_have_their_lines(monkeypatch, capsys):
    monkeypatch.setenv("ASCENT_PROGRESS_INTERVAL", "0")
    with StageProgress(enabled=True) as progress:
        progress.stage("warm-up")
        progress.stage("deterministic optimisation")
        progress.advance("deterministic optimisation", 1, 2)
        progress.advance("deterministic optimisation", 2, 2)
        progress.stage("Monte Carlo, basic")
        progress.advance("Monte Carlo, basic", 100, 100)
    found = _progress(capsys.readouterr().err)
    assert [(m["stage"], m["done"], m["unit"], bool(m["took"])) for m in found] == [
        ("deterministic optimisation", "1", "generations", False),
        ("deterministic optimisation", "2", "generations", False),
        ("deterministic optimisation", "2", "generations", True),
        ("Monte Carlo, basic", "100", "trajectories", False),
        ("Monte Carlo, basic", "100", "trajectories", True)]


def test_objectives_and_ordinals_read_as_what_they_are():
    assert objective_rows("(-m_f [t], sigma(h_f) [m])", [-8.97, 1037.94]) == [
        ("objective 1: final mass (t), maximised", "8.97"),
        ("objective 2: σ(h_f) (m), minimised", "1037.94")]
    assert objective_rows("-m_f [t]", -8.5) == [("objective: final mass (t), maximised", "8.5")]
    assert [ordinal(n) for n in (1, 2, 3, 4, 11, 12, 13, 21, 22, 102, 111)] == [
        "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "102nd", "111th"]
