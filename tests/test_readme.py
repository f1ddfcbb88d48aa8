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


def code_blocks(language: str) -> list[tuple[int, str]]:
    """Every fenced block of ``language`` in the README: (line number, text)."""
    blocks, lines = [], README.read_text().splitlines()
    inside, start, body = False, 0, []
    for number, line in enumerate(lines, 1):
        if not inside and line.strip() == f"```{language}":
            inside, start, body = True, number, []
        elif inside and line.strip() == "```":
            blocks.append((start, "\n".join(body)))
            inside = False
        elif inside:
            body.append(line)
    return blocks


def test_every_python_block_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = code_blocks("python")
    assert blocks, "the README has no python block"
    for start, text in blocks:
        try:
            exec(compile(text, f"README.md:{start}", "exec"), {"__name__": "readme"})
        except Exception as exc:  # name the block
            raise AssertionError(f"README.md:{start}: {type(exc).__name__}: {exc}") from exc


def _commands(text: str) -> list[str]:
    """The block's command lines, continuations joined, comments dropped."""
    joined = re.sub(r"\\\n\s*", " ", text)
    return [line.split("  #")[0].strip() for line in joined.splitlines()
            if line.strip() and not line.lstrip().startswith("#")]


def test_every_shell_block_names_real_commands_flags_and_files():
    """Each ``ascent`` line of every bash block parses with the command's own parser (flags,
    types, choices), names files that exist, and for simulate and montecarlo loads its
    configuration and design (the checks a run makes before any flight); the other lines
    name extras of pyproject.toml and scripts that exist. (The Quick start is run in full
    above; the others start studies of minutes to hours.)"""
    from robust_ascent.cli import build_parser
    from robust_ascent.cli.common import config_and_design

    root = README.parent
    extras = re.findall(r"^(\w+) = \[", (root / "pyproject.toml").read_text(), re.M)
    parser = build_parser()
    checked = 0
    for start, text in code_blocks("bash"):
        for line in _commands(text):
            words = shlex.split(line)
            if words[0] == "ascent":
                words = words[:next((i for i, w in enumerate(words) if w in (">", "|")),
                                    len(words))]
                try:
                    args = parser.parse_args(words[1:])
                except SystemExit as exc:
                    raise AssertionError(f"README.md:{start}: {line}: does not parse") from exc
                made = False  # a file an earlier line of the README makes
                for name in ("config", "study"):
                    given = getattr(args, name, None)
                    if given is None:
                        continue
                    if (root / given).is_file():
                        setattr(args, name, root / given)
                    else:
                        made = True
                        assert str(given).startswith(("my-vehicle", "kourou", "alpha8/")), \
                            f"README.md:{start}: no file {given}"
                if args.command in ("simulate", "montecarlo") and not made:
                    config_and_design(args)
                checked += 1
            else:
                for extra in re.findall(r"\.\[(\w+)\]", line):
                    assert extra in extras, f"README.md:{start}: no extra {extra!r}"
                for script in re.findall(r"\b(benchmarks/\w+\.py)", line):
                    assert (root / script).is_file(), f"README.md:{start}: {script}"
    assert checked >= 30
