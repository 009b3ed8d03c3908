"""The notebooks run top to bottom (small switch SEA_DESIGN_SMALL=1) and are stored stripped."""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
EXPECTED = [
    "01_tuning.ipynb",
    "02_dob_passivity.ipynb",
    "03_virtual_experiments.ipynb",
    "04_c_export.ipynb",
    "05_contact_frontier.ipynb",
]


def test_all_notebooks_present():
    assert [p.name for p in NOTEBOOKS] == EXPECTED


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, path.name
    text = " ".join(c.source for c in nb.cells if c.cell_type == "markdown")
    assert "differ from the paper" in text or "differs from the paper" in text
    assert "import sea_design" in " ".join(c.source for c in nb.cells if c.cell_type == "code")


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes(path, executed_notebooks):
    # executed once per session (conftest.py: SEA_DESIGN_SMALL=1, MPLBACKEND=Agg, a fresh
    # folder, 120 s a cell); a cell that raised re-raises here
    nb = executed_notebooks[path.name]
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors
    first = next(c for c in nb.cells if c.cell_type == "code")
    assert "small run" in "".join(o.get("text", "") for o in first.outputs)
