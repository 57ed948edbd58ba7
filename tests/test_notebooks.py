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


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_stored_notebooks_hold_their_outputs(path):
    # What a reader sees before running anything (GitHub, Jupyter, the docs site): every code
    # cell executed once, in order, top to bottom (docs/make_notebooks.py), no error output,
    # and the notebook prints or draws something.
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.execution_count for c in code] == list(range(1, len(code) + 1)), path.name
    outputs = [o for c in code for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"], path.name
    assert any(o.output_type == "stream" for o in outputs), path.name
    assert any("image/png" in o.get("data", {}) for o in outputs), path.name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebooks_name_only_what_jaxgear_has(path):
    # Every code cell compiles, and every `jg.NAME` it uses is a public name of jaxgear (what a
    # rename would break), for the notebooks that only the extended tier executes too.
    import ast
    import re

    import jaxgear as jg

    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            ast.parse(cell.source)
            for name in re.findall(r"\bjg\.([A-Za-z_]\w*)", cell.source):
                assert name in jg.__all__ or hasattr(jg, name) and name.startswith("__"), (
                    f"{path.name}: jg.{name}"
                )


# Notebooks take 15 s to a minute or more each on two cores (a kernel of their own, and the
# solves that the tests check: tests/test_stiffness.py, test_ring.py, test_dynamics.py,
# test_sweep.py, test_design.py, test_constrained.py): they execute in the extended tier; the
# default suite checks what they store and every name they use.
PARAMS = [pytest.param(p, id=p.name, marks=[pytest.mark.extended]) for p in NOTEBOOKS]


@pytest.mark.parametrize("path", PARAMS)
def test_notebook_runs(path, tmp_path):
    _execute(nbformat.read(path, as_version=4), tmp_path)
