"""docs/extending.md, followed as written: its code blocks applied to a copy of the package
add a guidance law and a cut-off event, which then fly.

The copy compiles its own kernels (a fresh numba cache): about a minute on two cores, once for
both examples. The checks are of the examples' own physics: the toy law holds theta1 after
t1 and ends at the last engine stop; the toy cut-off stops the engines at the target altitude
within the cut-off tolerance (1e-9 relative: 0.2 mm at 200 km).
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from markdown_it import MarkdownIt

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "extending.md"
PACKAGE = ROOT / "src" / "robust_ascent"
MAX_FILES = {"law": 3, "event": 2}  # issue 15's targets for a new law and a new event


def edits(section: str) -> list[tuple[str, dict[str, str], str]]:
    """(file, placement, code) of each code block of the page's ``section`` (the text between
    its level-2 heading that starts with ``section`` and the next)."""
    tokens = MarkdownIt("commonmark").parse(PAGE.read_text())
    found, inside = [], False
    for i, token in enumerate(tokens):
        if token.type == "heading_open" and token.tag == "h2":
            inside = tokens[i + 1].content.startswith(section)
        elif inside and token.type == "fence" and "file=" in token.info:
            words = shlex.split(token.info)[1:]  # after the language: file=..., where
            placement = dict(word.partition("=")[::2] for word in words)
            found.append((placement.pop("file"), placement, token.content))
    return found


def apply(root: Path, file: str, placement: dict[str, str], code: str) -> None:
    """Insert ``code`` into ``root/file`` after or before the anchor line, or at its end."""
    path = root / file
    lines = path.read_text().splitlines(keepends=True)
    if "append" in placement:
        text = "".join(lines)
        path.write_text(text + ("" if text.endswith("\n") else "\n") + code)
        return
    anchor = placement.get("after", placement.get("before"))
    matches = [i for i, line in enumerate(lines) if line.rstrip("\n") == anchor]
    assert len(matches) == 1, f"{file}: anchor {anchor!r} found {len(matches)} times"
    at = matches[0] + (1 if "after" in placement else 0)
    lines[at:at] = [code]
    path.write_text("".join(lines))


def test_the_page_names_at_most_three_files_for_a_law_and_two_for_an_event():
    law = {file for file, _, _ in edits("Add a guidance law")}
    event = {file for file, _, _ in edits("Add a cut-off event")}
    assert law and len(law) <= MAX_FILES["law"], law
    assert event and len(event) <= MAX_FILES["event"], event
    for file in law | event:
        assert (ROOT / file).is_file() and file.startswith("src/robust_ascent/"), file


FLY = r"""
import json, sys
import numpy as np
from robust_ascent.config import load_config, parse_config, with_law
from robust_ascent.simulate import simulate

config = load_config()
law = with_law(config, "pitch-and-hold")
toy = simulate(law, [[150.0, 30.0]], history=True)
table = toy.histories[0].as_table()
after = table["time_s"] > 150.0 + 1e-9
event = config.model_copy(update={"mission": config.mission.model_copy(
    update={"flight_end": "altitude"})})
cut = simulate(event, [[153.54, 365.49, 25.34]])
print(json.dumps({
    "law_status": toy.status[0], "law_time_s": float(toy.time_s[0]),
    "pitch_after_t1_deg": [float(table["pitch_deg"][after].min()),
                           float(table["pitch_deg"][after].max())],
    "cut_status": cut.status[0], "cut_altitude_m": float(cut.altitude_m[0]),
    "cut_left_kg": float(cut.propellant_left_kg[0]), "cut_time_s": float(cut.time_s[0]),
}))
"""


@pytest.fixture(scope="module")
def extended(tmp_path_factory):
    """A copy of the package with the page's code blocks applied."""
    root = tmp_path_factory.mktemp("extended")
    shutil.copytree(PACKAGE, root / "src" / "robust_ascent",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    for file, placement, code in edits("Add a guidance law") + edits("Add a cut-off event"):
        apply(root, file, placement, code)
    return root


def _run(root: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root / "src"),
           "NUMBA_CACHE_DIR": str(root / "numba-cache")}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env,
                          cwd=root, timeout=1800)


def test_the_new_law_and_cut_off_fly(extended):
    done = _run(extended, "-c", FLY)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    # the law: theta1 held after t1; no tf, so the flight ends at the core's burnout
    # (670950.126 kg / (3 x 2580329.28 N / (430 s x g0)) = 365.50 s, the packaged Table 2)
    assert out["law_status"] == "off_target"  # held at 30 deg, it does not aim at 200 km
    assert out["pitch_after_t1_deg"] == pytest.approx([30.0, 30.0], abs=1e-12)
    assert out["law_time_s"] == pytest.approx(670950.126 / (3 * 2580329.28 / (430.0 * 9.80665)),
                                              abs=1e-9)
    # the cut-off: the basic design climbs through 200 km with propellant aboard
    assert out["cut_status"] == "off_target"  # at 200 km, but not at the target speed
    assert out["cut_altitude_m"] == pytest.approx(200_000.0, abs=200_000.0 * 1e-9)
    assert out["cut_left_kg"] > 0.0 and out["cut_time_s"] < 365.49


def test_the_new_law_is_a_choice_of_the_config_and_the_cli(extended):
    """Derived from the registry: the config accepts the law's name and the CLI lists it."""
    (extended / "law.toml").write_text('base = "paper-slv"\n[guidance]\nlaw = "pitch-and-hold"\n'
                                       '[mission]\nflight_end = "altitude"\n')
    check = _run(extended, "-m", "robust_ascent", "config", "check", "law.toml")
    assert check.returncode == 0, check.stderr
    helped = _run(extended, "-m", "robust_ascent", "simulate", "--help")
    assert "pitch-and-hold" in "".join(helped.stdout.split())  # argparse wraps at hyphens
    flown = _run(extended, "-m", "robust_ascent", "simulate", "--law", "pitch-and-hold",
                 "--design", "t1_s=150,theta1_deg=30", "--json")
    assert flown.returncode == 0, flown.stderr
    assert json.loads(flown.stdout)["design"] == {"t1_s": 150.0, "theta1_deg": 30.0}
