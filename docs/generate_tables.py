"""Write the schema's tables into the docs: `python docs/generate_tables.py`.

The parameter table (`docs/parameters.md`) and the design-file key table
(`docs/design_files.md`) are made from the fields' declarations; a test checks
that the files hold them as generated.
"""

import pathlib
import re

from jaxgear._io.tables import keys_markdown, parameters_markdown

DOCS = pathlib.Path(__file__).resolve().parent


def _write(path: pathlib.Path, marker: str, table: str) -> None:
    text = path.read_text(encoding="utf-8")
    start, end = f"<!-- {marker}: generated -->\n", f"<!-- {marker}: end -->"
    pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
    if not pattern.search(text):
        raise SystemExit(f"{path}: no {start.strip()} ... {end} block")
    path.write_text(pattern.sub(lambda _: start + table + end, text), encoding="utf-8")


if __name__ == "__main__":
    _write(DOCS / "design_files.md", "keys", keys_markdown())
    _write(DOCS / "parameters.md", "parameters", parameters_markdown())
