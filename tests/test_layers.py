"""The layering rule: physics kernels import nothing from the layers above them."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import robust_ascent.physics

FORBIDDEN = ("robust_ascent.config", "robust_ascent.report", "robust_ascent.cli",
             "robust_ascent.simulate", "robust_ascent.plan", "robust_ascent.data",
             "robust_ascent.guidance", "robust_ascent.studies.montecarlo", "robust_ascent.optimize",
             "pydantic", "matplotlib", "rich")


def test_physics_imports_only_physics_and_numerics():
    folder = Path(robust_ascent.physics.__file__).parent
    offenders = []
    for path in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            offenders += [f"{path.name}: {n}" for n in names if n.startswith(FORBIDDEN)]
    assert offenders == []


@pytest.mark.parametrize("module", [
    "robust_ascent.studies.montecarlo", "robust_ascent.studies.reliability",
    "robust_ascent.studies.sensitivity", "robust_ascent.studies.results",
    "robust_ascent.studies.phrasing", "robust_ascent.studies.tables",
    "robust_ascent.studies.verdicts", "robust_ascent.studies.guided",
    "robust_ascent.studies.reproduce", "robust_ascent.optimize.problems",
    "robust_ascent.report.montecarlo", "robust_ascent.report.reproduce",
    "robust_ascent.guidance", "robust_ascent.plan",
])
def test_each_module_imports_first(module):
    """No import cycle bites whichever module a program imports first (a fresh interpreter
    each: a cycle only shows from the side that starts it)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
