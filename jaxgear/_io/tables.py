"""The design-file key table and the parameter table of the docs, made from the declarations."""

import numpy as np
import tomli_w

from .._system.registry import PARAMETERS
from .keys import DERIVED, KINDS, PLANETARY_SECTIONS, REQUIRED, parse_key
from .units import UNITS
from .write import design_document, write_number


def keys_table() -> list[tuple[str, str, str, str, str, str, str]]:
    """Every key of both design kinds, for the docs.

    **Returns:** rows `(kind, section, key, units, default, rule, description)`:
    the key as written, the units it takes (the first is the one written), the
    default in the written unit (`required` if none, `derived` if filled in from the
    geometry: `jaxgear/_io/derived.py`), the rule a value must
    meet and the one-line description, all from the fields' declarations.
    """
    rows = []
    for kind, sections in KINDS.items():
        for section, keys in sections.items():
            for key in keys:
                units = ", ".join(UNITS[key.quantity]) if key.quantity in UNITS else key.quantity
                if key.default is REQUIRED:
                    default = "required"
                elif key.default is DERIVED:
                    default = "derived"
                elif key.default is None:
                    default = {"errors": "zeros", "ring_model": "the model's"}.get(
                        key.target,
                        "one of the two, or derived if neither" if kind == "planetary" else "one of the two",
                    )
                elif key.rule is not None:
                    default = str(next(iter(write_number(key, np.asarray(key.default, float)).values())))
                else:
                    default = repr(key.default)
                rule = key.rule.short if key.rule is not None else ""
                rows.append((kind, section, key.file_key(), units, default, rule, key.description))
    return rows


def design_template(system, name: str = "", source: str = "") -> str:
    """`system` as a design file with a comment above every key: what it is, the units it takes,
    its rule and whether it is required or has a default (what `jaxgear init` writes).

    The values are `save_design`'s (the file reads back bit for bit: comments are TOML's own).
    """
    document = design_document(system, name, source)
    kind = document["design"]["kind"]
    rows = {
        (k, s, key): (units, default, rule, text) for k, s, key, units, default, rule, text in keys_table()
    }
    out = [
        "# A jaxgear design file (TOML). Every key names its unit (mm, deg, um, ...); the comment",
        "# above each gives the units it takes, its rule and its default (docs/design_files.md).",
        "# Edit the values, then: jaxgear run THIS_FILE",
        "",
    ]
    for section, keys in KINDS[kind].items():
        table = document.get(section, {})
        if not table:
            continue
        out.append(f"[{section}]")
        for file_key, value in table.items():
            key = next((k for k in keys if parse_key(file_key, (k,))[0] is not None), None)
            if key is not None:
                units, default, rule, text = rows[(kind, section, key.file_key())]
                kind_of = {"one": "dimensionless"}.get(key.quantity, key.quantity)
                facts = [f"units: {units}" if key.quantity in UNITS else kind_of]
                facts += [f"rule: {rule}"] if rule else []
                facts += [
                    "required"
                    if default == "required"
                    else "derived from the geometry if left out"
                    if default == "derived"
                    else f"default {default}"
                ]
                out.append(f"# {text} ({'; '.join(facts)})")
            out.append(tomli_w.dumps({file_key: value}).rstrip("\n"))
        out.append("")
    return "\n".join(out)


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
