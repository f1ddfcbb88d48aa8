"""The API reference (mkdocs with mkdocstrings, ``mkdocs build --strict``): it builds with
no warning, every public name of robust_ascent.api has its entry, and a docstring that points
at a name that does not exist fails the build.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from robust_ascent import api

ROOT = Path(__file__).resolve().parents[1]
pytest.importorskip("mkdocstrings", reason="the docs extra (pip install -e '.[docs]')")


def _build(project: Path, site: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)],
                          cwd=project, capture_output=True, text=True, timeout=300)


def _copy_project(tmp_path: Path) -> Path:
    project = tmp_path / "project"
    shutil.copytree(ROOT / "docs", project / "docs", ignore=shutil.ignore_patterns("results"))
    shutil.copy(ROOT / "mkdocs.yml", project / "mkdocs.yml")
    text = (project / "mkdocs.yml").read_text().replace("paths: [src]",
                                                        f"paths: [{ROOT / 'src'}, {project}]")
    (project / "mkdocs.yml").write_text(text)
    return project


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    project = _copy_project(tmp_path_factory.mktemp("docs"))
    done = _build(project, project / "site")
    return done, project / "site"


def test_the_reference_builds_strict(built):
    done, _ = built
    assert done.returncode == 0, done.stderr[-3000:]
    assert "WARNING" not in done.stderr, done.stderr[-3000:]


def test_every_public_name_has_its_entry(built):
    _, site = built
    page = (site / "api" / "index.html").read_text()
    ids = set(re.findall(r'id="(robust_ascent\.[\w.]+)"', page))
    missing = [name for name in api.__all__ if f"robust_ascent.api.{name}" not in ids]
    assert not missing, f"not in docs/api.md: {missing}"
    for cls in (api.MonteCarloRun, api.SensitivityRun, api.OptimizationRun,
                api.ReproductionRun, api.OptimalRun):
        for method in ("to_dataframe", "plot", "save"):
            assert f"robust_ascent.api.{cls.__name__}.{method}" in ids


def test_a_broken_docstring_reference_fails_the_build(tmp_path):
    project = _copy_project(tmp_path)
    (project / "broken_refs.py").write_text(
        '"""Points at [a function that is not there][robust_ascent.api.no_such_function]."""\n')
    (project / "docs" / "broken.md").write_text("# Broken\n\n::: broken_refs\n")
    text = (project / "mkdocs.yml").read_text().replace("  - Extending: extending.md",
                                                        "  - Extending: extending.md\n"
                                                        "  - Broken: broken.md")
    (project / "mkdocs.yml").write_text(text)
    done = _build(project, project / "site")
    assert done.returncode != 0
    assert "robust_ascent.api.no_such_function" in done.stderr
