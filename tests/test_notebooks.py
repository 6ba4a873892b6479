"""Every notebook is stored without outputs, and runs: the docs build executes each of them (shrunk
through BIPED_SLIP_TEST, never skipped) with errors as failures, and tests/test_docs.py checks the
executed copies it leaves."""

from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 5


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "stored with outputs"
    assert all(c.get("id") for c in nb.cells), "a cell without an id"
