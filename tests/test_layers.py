"""The package's layers: every import runs down (or within a layer, without a circle), the
physics kernels import nothing but physics, and an import inside a function only defers a
heavy optional library.

The layer order, bottom to top, is the one docs/extending.md draws. The checks read the
source (ast), so they see imports in functions and under ``if TYPE_CHECKING:`` as well as at
module level; a failing check names the file, the line and the import.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

import robust_ascent

PACKAGE = Path(robust_ascent.__file__).parent
LAYERS: tuple[tuple[str, ...], ...] = (
    ("robust_ascent.physics", "robust_ascent.errors", "robust_ascent.interrupts",
     "robust_ascent.jsonable", "robust_ascent.version"),
    ("robust_ascent.data", "robust_ascent.staging", "robust_ascent.flight_end",
     "robust_ascent.executors"),
    ("robust_ascent.guidance",),
    ("robust_ascent.config",),
    ("robust_ascent.plan",),
    ("robust_ascent.simulate", "robust_ascent.derived"),
    ("robust_ascent.reference", "robust_ascent.uncertainty"),
    ("robust_ascent.optimize", "robust_ascent.optimal"),
    ("robust_ascent.studies",),
    ("robust_ascent.report",),
    ("robust_ascent.api",),
    ("robust_ascent.cli", "robust_ascent.entry", "robust_ascent.__main__"),
    ("robust_ascent",),  # the package's face: load_config, simulate
)
"""Bottom to top; a module belongs to the layer of the longest prefix that names it."""
DEFERRED = ("matplotlib", "dask", "distributed", "SALib", "casadi", "pandas", "pyarrow",
            "IPython")
"""Heavy optional libraries a function may import where it needs them, with a comment that
starts "# deferred" and says why."""
DEFERRED_WITHIN = {
    "robust_ascent.entry": ("robust_ascent.cli",),
    "robust_ascent": ("robust_ascent.config", "robust_ascent.simulate", "robust_ascent.api"),
    "robust_ascent.api.results": ("robust_ascent.optimal",),
    "robust_ascent.api.runs": ("robust_ascent.optimal",),
    "robust_ascent.cli.optimal": ("robust_ascent.optimal", "robust_ascent.report.optimal"),
    "robust_ascent.studies.bound": ("robust_ascent.optimal",),
}
"""The package's own modules a function may defer, with a "# deferred" comment: the entry
point loads the command only once it has taken Ctrl-C, the package's face, which every
command imports first, loads load_config and simulate on their first use (PEP 562), and
``ascent optimal`` and the reproduction's optimal-control bound load the optimal-control
modules (and with them CasADi, an optional extra) only when they run."""
PLATFORM_OPTIONAL = ("fcntl",)
"""Standard modules missing on some platforms: imported where their absence is handled (with
any comment saying so)."""
PHYSICS_MAY_IMPORT = ("robust_ascent.physics", "numpy", "numba", "scipy",
                      *sorted(sys.stdlib_module_names))
"""The kernels' world: themselves, the numerical libraries and the standard library (no
pydantic, no files of the configuration, no printing, no plotting)."""


@dataclass(frozen=True)
class Edge:
    """``importer`` imports ``imported`` at ``line``; ``local`` when inside a function."""

    importer: str
    imported: str
    path: Path
    line: int
    local: bool
    comment: str

    def __str__(self) -> str:
        where = "in a function" if self.local else "at module level"
        return (f"{self.path.relative_to(PACKAGE.parent)}:{self.line}: {self.importer} -> "
                f"{self.imported} ({where})")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str, modules: dict[str, Path]) -> str:
    """The package module an imported name lives in (``a.b.c`` -> the longest module)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name


def import_edges() -> list[Edge]:
    """Every import of every module of the package (any library, not only this package)."""
    modules = _modules()
    edges = []
    for importer, path in modules.items():
        text = path.read_text()
        lines = text.splitlines()
        tree = ast.parse(text)
        local_lines = {sub.lineno for node in ast.walk(tree)
                       if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
                       for sub in ast.walk(node) if isinstance(sub, ast.Import | ast.ImportFrom)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                names = [f"{base}.{alias.name}" for alias in node.names]
            else:
                continue
            comment = _comment_of(lines, node.lineno)
            for name in names:
                target = _resolve(name, modules) if name.startswith("robust_ascent") else name
                edges.append(Edge(importer, target, path, node.lineno,
                                  node.lineno in local_lines, comment))
    return edges


def _comment_of(lines: list[str], lineno: int) -> str:
    """The import's comment: on its own line, else on the line above it or above the run of
    imports it belongs to ("" when there is none)."""
    own = lines[lineno - 1]
    if "#" in own:
        return own[own.index("#"):]
    i = lineno - 2
    while i >= 0 and lines[i].strip().startswith(("import ", "from ")):
        if "#" in lines[i]:
            return lines[i][lines[i].index("#"):]
        i -= 1
    return lines[i].strip() if i >= 0 and lines[i].strip().startswith("#") else ""


def layer_of(module: str) -> int:
    best, rank = -1, -1
    for i, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > best:
                best, rank = len(name), i
    return rank


def circles(edges: list[Edge]) -> list[list[str]]:
    """The import circles among the package's modules (Tarjan's strongly connected
    components of more than one module, or a module importing itself)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        if e.imported.startswith("robust_ascent"):
            graph.setdefault(e.importer, set()).add(e.imported)
            graph.setdefault(e.imported, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def upward(edges: list[Edge]) -> list[Edge]:
    """Imports from a lower layer into a higher one, the package's face excepted (importing
    any module of a package runs its __init__ first: that is Python's, not an arrow)."""
    return [e for e in edges if e.imported.startswith("robust_ascent")
            and e.imported != "robust_ascent" and layer_of(e.imported) > layer_of(e.importer)]


def misplaced_local_imports(edges: list[Edge]) -> list[Edge]:
    """Imports inside functions that do not defer a heavy optional library with a comment
    "# deferred: why", or a platform-optional module with a comment."""
    def allowed(e: Edge) -> bool:
        if e.imported.startswith((*DEFERRED, *DEFERRED_WITHIN.get(e.importer, ()))):
            return e.comment.startswith("# deferred")
        return e.imported.startswith(PLATFORM_OPTIONAL) and e.comment != ""

    return [e for e in edges if e.local and not allowed(e)]


EDGES = import_edges()


def test_every_module_has_a_layer():
    assert [m for m in _modules() if layer_of(m) < 0] == []


def test_no_import_circle():
    assert circles(EDGES) == []


def test_no_import_runs_up_a_layer():
    assert [str(e) for e in upward(EDGES)] == []


def test_functions_import_only_heavy_optional_libraries_with_a_comment():
    assert [str(e) for e in misplaced_local_imports(EDGES)] == []


def test_physics_imports_only_physics_and_numerics():
    offenders = [str(e) for e in EDGES if e.importer.startswith("robust_ascent.physics")
                 and e.imported.split(".")[0] not in PHYSICS_MAY_IMPORT
                 and not e.imported.startswith("robust_ascent.physics")]
    assert offenders == []


FLIGHT = ("robust_ascent.simulate.simulate", "robust_ascent.optimize.optimize",
          "robust_ascent.studies.montecarlo.run_montecarlo",
          "robust_ascent.studies.montecarlo.drawn_histories",
          "robust_ascent.studies.sensitivity.run_sensitivity")


def test_the_report_flies_nothing():
    """No report module flies a trajectory, compiles a plan or reaches into the kernels (but
    trajectory.py's conversion of a recorded history to the inertial frame): it formats what
    the studies return."""
    offenders = []
    for path in sorted((PACKAGE / "report").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom) or not (node.module or "").startswith(
                    "robust_ascent"):
                continue
            module = node.module or ""
            names = [f"{module}.{alias.name}" for alias in node.names]
            kernel = module.startswith(("robust_ascent.physics", "robust_ascent.plan",
                                        "robust_ascent.uncertainty"))
            if kernel and not (path.name == "trajectory.py"
                               and module == "robust_ascent.physics.orbit"):
                offenders.append(f"{path.name}: {module}")
            offenders += [f"{path.name}: {name}" for name in names if name in FLIGHT]
    assert offenders == []


def test_the_checks_catch_an_injected_circle_and_an_upward_import():
    """The checks themselves: a kernel importing a study (up five layers) and that study's own
    imports close a circle; both are reported, and so is a function-local import of it, or of
    matplotlib without a "# deferred" comment."""
    path = PACKAGE / "physics" / "eom.py"
    injected = [*EDGES,
                Edge("robust_ascent.physics.eom", "robust_ascent.studies.montecarlo", path, 1,
                     False, ""),
                Edge("robust_ascent.physics.eom", "robust_ascent.studies.montecarlo", path, 2,
                     True, "# deferred: to break the circle"),
                Edge("robust_ascent.physics.eom", "matplotlib.pyplot", path, 3, True,
                     "# plotting"),
                Edge("robust_ascent.physics.eom", "matplotlib.pyplot", path, 4, True,
                     "# deferred: slow to import"),
                Edge("robust_ascent.entry", "robust_ascent.config", path, 5, True,
                     "# deferred: not the command"),
                Edge("robust_ascent.entry", "robust_ascent.cli", path, 6, True, "# the command"),
                Edge("robust_ascent.entry", "robust_ascent.cli", path, 7, True,
                     "# deferred: the command")]
    found = circles(injected)
    assert any({"robust_ascent.physics.eom", "robust_ascent.studies.montecarlo"} <= set(c)
               for c in found)
    assert any(e.importer == "robust_ascent.physics.eom" for e in upward(injected))
    misplaced = {e.line for e in misplaced_local_imports(injected)}
    assert {2, 3} <= misplaced and 4 not in misplaced  # a heavy library needs "# deferred"
    assert {5, 6} <= misplaced and 7 not in misplaced  # the entry point defers the cli only


def test_the_face_and_the_entry_point_load_no_numerical_library():
    """What runs before the command takes Ctrl-C stays light: the package's face and the
    entry point load neither numpy nor pydantic, nor the command; the face's names still
    load on first use."""
    probe = ("import sys, robust_ascent, robust_ascent.entry; "
             "heavy = [m for m in ('numpy', 'scipy', 'numba', 'pydantic', 'rich', "
             "'robust_ascent.cli') if m in sys.modules]; "
             "from robust_ascent import simulate, load_config, Config, SimulationResult; "
             "import robust_ascent.simulate; "
             "print(heavy, callable(robust_ascent.simulate), callable(load_config))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["[]", "True", "True"]


@pytest.mark.parametrize("module", [
    "robust_ascent.studies.montecarlo", "robust_ascent.studies.reliability",
    "robust_ascent.studies.sensitivity", "robust_ascent.optimize.problems",
    "robust_ascent.report.montecarlo", "robust_ascent.guidance", "robust_ascent.plan",
    "robust_ascent.config", "robust_ascent.physics.flight", "robust_ascent.staging",
    "robust_ascent.studies.results", "robust_ascent.studies.verdicts",
    "robust_ascent.studies.guided", "robust_ascent.studies.reproduce",
    "robust_ascent.report.reproduce",
])
def test_each_module_imports_first(module):
    """No import order bites whichever module a program imports first (a fresh interpreter
    each: a circle only shows from the side that starts it)."""
    done = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
