"""The notebooks of examples/ run, top to bottom, in a fresh Jupyter kernel (nbclient), at
the small sample counts they are written with; each asserts what it shows (a probability, a
mass, a figure), so a notebook that runs but shows something else fails here. They are
stored without outputs."""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="the test extra (nbclient, ipykernel)")
nbclient = pytest.importorskip("nbclient", reason="the test extra (nbclient, ipykernel)")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOTEBOOKS = sorted(EXAMPLES.glob("*.ipynb"))


def test_there_are_the_five_notebooks():
    assert [p.name for p in NOTEBOOKS] == [
        "01-first-flight.ipynb", "02-your-own-vehicle.ipynb",
        "03-closed-loop-montecarlo.ipynb", "04-robust-optimisation.ipynb",
        "05-delta-iii.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_the_notebook_runs_and_its_assertions_hold(path, tmp_path):
    book = nbformat.read(path, as_version=4)
    code = [cell for cell in book.cells if cell.cell_type == "code"]
    assert all(not cell.outputs and cell.execution_count is None for cell in code), \
        f"{path.name} is stored with outputs: clear them"
    assert sum("assert " in cell.source for cell in code) >= 2
    client = nbclient.NotebookClient(book, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as exc:
        raise AssertionError(f"{path.name}: {str(exc)[-3000:]}") from None
