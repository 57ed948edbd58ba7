"""The design-file key table and the parameter table of the docs, made from the declarations."""

import numpy as np

from .._system.registry import PARAMETERS
from .keys import KINDS, PLANETARY_SECTIONS, REQUIRED
from .units import UNITS
from .write import write_number


def keys_table() -> list[tuple[str, str, str, str, str, str, str]]:
    """Every key of both design kinds, for the docs.

    **Returns:** rows `(kind, section, key, units, default, rule, description)`:
    the key as written, the units it takes (the first is the one written), the
    default in the written unit (`required` if none), the rule a value must
    meet and the one-line description, all from the fields' declarations.
    """
    rows = []
    for kind, sections in KINDS.items():
        for section, keys in sections.items():
            for key in keys:
                units = ", ".join(UNITS[key.quantity]) if key.quantity in UNITS else key.quantity
                if key.default is REQUIRED:
                    default = "required"
                elif key.default is None:
                    default = {"errors": "zeros", "ring_model": "the model's"}.get(
                        key.target, "one of the two"
                    )
                elif key.rule is not None:
                    default = str(next(iter(write_number(key, np.asarray(key.default, float)).values())))
                else:
                    default = repr(key.default)
                rule = key.rule.short if key.rule is not None else ""
                rows.append((kind, section, key.file_key(), units, default, rule, key.description))
    return rows


def keys_markdown() -> str:
    """`keys_table` as the Markdown table of `docs/design_files.md`."""
    lines = [
        "| kind | section | key | units it takes | default | rule | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for kind, section, key, units, default, rule, description in keys_table():
        cells = (kind, f"[{section}]", f"`{key}`", units, default, _cell(rule), _cell(description))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def parameters_markdown() -> str:
    """`jaxgear.PARAMETERS` as the Markdown table of `docs/parameters.md`."""
    lines = [
        "| name | SI unit | rule | design-file key | meaning |",
        "|---|---|---|---|---|",
    ]
    for p in PARAMETERS.values():
        if p.section:
            key = next(k for k in PLANETARY_SECTIONS[p.section] if k.name == p.key)
            where = f"`[{p.section}] {key.file_key()}`"
        else:
            where = "the same key in `[sun]`, `[planet]`, `[ring]`"
        doc = p.description + (" (planet 1's entry where per planet)" if p.per_planet else "")
        lines.append(f"| `{p.name}` | {p.unit} | {_cell(p.rule.short)} | {where} | {_cell(doc)} |")
    return "\n".join(lines) + "\n"
