"""The README's Quick start, run as written (in a scratch folder, `ascent` as this Python's
``-m robust_ascent``): every line exits 0, and the files it names appear."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def quick_start_lines() -> list[str]:
    text = README.read_text()
    section = text.split("## Quick start", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section, re.S)
    assert block is not None, "the Quick start has no bash block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_the_quick_start_runs_as_written(tmp_path):
    python = shlex.quote(sys.executable)
    for line in quick_start_lines():
        command = re.sub(r"^ascent ", f"{python} -m robust_ascent ", line)
        done = subprocess.run(command, shell=True, cwd=tmp_path, capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, f"{line}\n{done.stderr[-2000:]}"
    assert (tmp_path / "my-vehicle.toml").is_file() and (tmp_path / "kourou.toml").is_file()
    assert {p.name for p in (tmp_path / "flight").iterdir()} >= {
        "history.csv", "history.png", "summary.json"}
