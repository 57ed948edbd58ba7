"""Execute every notebook in `notebooks/` top to bottom and store its outputs in place.

The stored outputs are what a reader sees on GitHub, in Jupyter before running anything,
and on the documentation site (mkdocs-jupyter shows them, `execute: false`). Run it after
changing a notebook or a result it prints:

    .venv/bin/python docs/make_notebooks.py            # every notebook
    .venv/bin/python docs/make_notebooks.py 05 06      # those whose names start so

The test suite executes every notebook again (tests/test_notebooks.py) and checks that the
stored copy was executed in order and holds no error.
"""

import pathlib
import sys

import nbclient
import nbformat

ROOT = pathlib.Path(__file__).resolve().parent.parent


def main(prefixes: list[str]) -> None:
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        if prefixes and not any(path.name.startswith(p) for p in prefixes):
            continue
        nb = nbformat.read(path, as_version=4)
        client = nbclient.NotebookClient(
            nb,
            timeout=900,
            kernel_name="python3",
            allow_errors=False,
            resources={"metadata": {"path": str(ROOT)}},
        )
        client.execute()
        for cell in nb.cells:  # no machine-specific metadata in the stored copy
            cell.get("metadata", {}).pop("execution", None)
        nb.metadata.pop("widgets", None)
        nbformat.write(nb, path)
        print(f"executed and stored: {path.name}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
