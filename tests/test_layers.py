"""The layering rule: physics kernels import nothing from the layers above them."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import robust_ascent.physics
import robust_ascent.report
import robust_ascent.studies

FORBIDDEN = ("robust_ascent.config", "robust_ascent.report", "robust_ascent.cli",
             "robust_ascent.simulate", "robust_ascent.plan", "robust_ascent.data",
             "robust_ascent.guidance", "robust_ascent.studies.montecarlo", "robust_ascent.optimize",
             "pydantic", "matplotlib", "rich")


def _imports(path: Path) -> list[tuple[str, str]]:
    """(module, name) of every import in a file; name is "" for ``import module``."""
    found: list[tuple[str, str]] = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(alias.name, "") for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            found += [(node.module or "", alias.name) for alias in node.names]
    return found


def test_physics_imports_only_physics_and_numerics():
    folder = Path(robust_ascent.physics.__file__).parent
    offenders = [f"{path.name}: {module}" for path in sorted(folder.glob("*.py"))
                 for module, _ in _imports(path) if module.startswith(FORBIDDEN)]
    assert offenders == []


def test_studies_import_nothing_from_report_or_cli():
    """report/ reads the studies' results; the studies never reach up into the report."""
    folder = Path(robust_ascent.studies.__file__).parent
    offenders = [f"{path.name}: {module}" for path in sorted(folder.glob("*.py"))
                 for module, _ in _imports(path)
                 if module.startswith(("robust_ascent.report", "robust_ascent.cli"))]
    assert offenders == []


FLIGHT = {("robust_ascent.simulate", "simulate"), ("robust_ascent.optimize", "optimize"),
          ("robust_ascent.studies.montecarlo", "run_montecarlo"),
          ("robust_ascent.studies.montecarlo", "drawn_histories"),
          ("robust_ascent.studies.sensitivity", "run_sensitivity")}


def test_the_report_flies_nothing():
    """No report module flies a trajectory, compiles a plan or reaches into the kernels (but
    trajectory.py's conversion of a recorded history to the inertial frame)."""
    folder = Path(robust_ascent.report.__file__).parent
    offenders = []
    for path in sorted(folder.glob("*.py")):
        for module, name in _imports(path):
            kernel = module.startswith(("robust_ascent.physics", "robust_ascent.plan"))
            if kernel and not (path.name == "trajectory.py"
                               and module == "robust_ascent.physics.orbit"):
                offenders.append(f"{path.name}: {module}")
            elif (module, name) in FLIGHT or module == "robust_ascent.uncertainty":
                offenders.append(f"{path.name}: {module} {name}")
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
