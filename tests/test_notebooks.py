"""Every notebook executes from top to bottom (so none can rot), and a raising cell fails."""

import pathlib

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((pathlib.Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def _execute(nb, cwd) -> None:
    # nbclient raises CellExecutionError on the first cell that raises (allow_errors=False).
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", allow_errors=False, resources={"metadata": {"path": str(cwd)}}
    )
    client.execute()


def test_there_are_notebooks():
    assert [p.name[:3] for p in NOTEBOOKS] == ["01_", "02_", "03_", "04_", "05_", "06_"]


def test_a_raising_cell_fails_the_run(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("raise RuntimeError('cell 2')")]
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="cell 2"):
        _execute(nb, tmp_path)


# Notebooks take most of a minute or more on two cores: they run in the slow suite.
PARAMS = [pytest.param(p, id=p.name, marks=[pytest.mark.slow]) for p in NOTEBOOKS]


@pytest.mark.parametrize("path", PARAMS)
def test_notebook_runs(path, tmp_path):
    _execute(nbformat.read(path, as_version=4), tmp_path)
