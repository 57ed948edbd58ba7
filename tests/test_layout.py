"""The package's shape: imports run one way (import-linter checks the layers), no module
reaches into another's private names, and the public surface is `jaxgear/__init__.py`."""

import ast
import pathlib

import jaxgear as jg

PACKAGE = pathlib.Path(jg.__file__).resolve().parent


def _imports(path: pathlib.Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level > 0 or (node.module or "").startswith("jaxgear")):
            for alias in node.names:
                yield node, alias.name


def test_no_module_imports_a_private_name_of_another():
    bad = [
        f"{path.relative_to(PACKAGE)}:{node.lineno} imports {name}"
        for path in PACKAGE.rglob("*.py")
        for node, name in _imports(path)
        if name.startswith("_") and not name.startswith("__")
    ]
    assert not bad, bad


def test_imports_sit_at_module_level_except_the_figures_lazy_ones():
    # Function-level imports hide cycles; only the figures defer matplotlib's pyplot (the
    # caller picks the backend first).
    late = []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                for inner in ast.walk(node):
                    if isinstance(inner, ast.Import | ast.ImportFrom):
                        late.append(f"{path.relative_to(PACKAGE)}:{inner.lineno}")
    assert all(entry.startswith("plots.py:") for entry in late), late


def test_public_names_are_documented():
    # Every public function and class of the surface says what it is.
    missing = [
        name
        for name in dir(jg)
        if not name.startswith("_")
        and callable(getattr(jg, name))
        and not isinstance(getattr(jg, name), type(jg))
        and not (getattr(jg, name).__doc__ or "").strip()
    ]
    assert not missing, missing
