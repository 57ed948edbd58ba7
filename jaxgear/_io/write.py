"""Writing a design file: every key in its first unit, as the shortest decimal that reads back exactly."""

import pathlib
from typing import Any

import numpy as np
import tomli_w

from .._core.schema import field_default
from .._system.lumped_stage import LumpedStage
from .._system.system import PlanetarySystem
from .keys import FORMAT, LUMPED_SECTIONS, LUMPED_TARGETS, PLANETARY_SECTIONS, PLANETARY_TARGETS, Key
from .units import UNITS, exact_decimal

# --------------------------------------------------------------------------- writing


def design_document(system: PlanetarySystem | LumpedStage, name: str = "", source: str = "") -> dict:
    """The normalised design document of `system` (every key, in its written unit; numbers as decimals)."""
    if isinstance(system, LumpedStage):
        kind, sections, targets = "lumped", LUMPED_SECTIONS, LUMPED_TARGETS
    elif isinstance(system, PlanetarySystem):
        kind, sections, targets = "planetary", PLANETARY_SECTIONS, PLANETARY_TARGETS
    else:
        raise TypeError(
            f"system of type {type(system).__name__} is invalid: a PlanetarySystem or LumpedStage"
        )
    meta = {"format": FORMAT, "kind": kind, "name": name, "source": source}
    document: dict[str, dict[str, Any]] = {}
    for section, keys in sections.items():
        table: dict[str, Any] = {}
        for key in keys:
            if key.target == "design":
                if meta[key.name] != "" or key.name in ("format", "kind"):
                    table[key.file_key()] = meta[key.name]
                continue
            if key.name == "inertia":
                continue  # written as the rotational mass, which reads back exactly
            target = targets[key.target](system)
            if not hasattr(target, key.attr):
                continue  # a key of another variant (the solid ring model's harmonics)
            value = getattr(target, key.attr)
            if key.quantity in ("int", "bool", "str"):
                if key.default is None and value == field_default(type(target), key.attr):
                    continue  # an optional key at its default is left out (it would bind the variant)
                table[key.file_key()] = value
                continue
            try:
                array = np.asarray(value, dtype=np.float64)
            except Exception:
                raise ValueError(
                    f"{key.target}.{key.attr} is invalid for a design file: it must be concrete (not traced)"
                ) from None
            if array.ndim > (2 if key.array else 0):
                raise ValueError(
                    f"{key.target}.{key.attr} has shape {array.shape}, which is invalid for a design file "
                    "(a batch of designs? save one at a time)"
                )
            table.update(write_number(key, array))
        document[section] = table
    return document


def write_number(key: Key, array: np.ndarray) -> dict[str, Any]:
    units = UNITS.get(key.quantity, {"": ("shift", 0)})
    flat = [float(x) for x in array.ravel()]
    # One unit for the whole array: the first in which every entry reads back exactly (a
    # power-of-ten unit always does; degrees and rpm only for some values).
    for unit, conv in units.items():
        digits = [exact_decimal(x, conv) for x in flat]
        if any(d is None for d in digits):
            continue
        numbers = np.asarray(digits, dtype=object).reshape(array.shape)
        value = numbers.tolist() if array.ndim else numbers.item()
        return {key.file_key(unit) if key.quantity in UNITS else key.name: value}
    raise AssertionError(f"{key.name}: no unit reads back")  # unreachable: every quantity has a shift unit


def design_to_toml(system: PlanetarySystem | LumpedStage, name: str = "", source: str = "") -> str:
    """The normalised design file of `system` as text (what `save_design` writes)."""
    return tomli_w.dumps(design_document(system, name, source))


def save_design(
    system: PlanetarySystem | LumpedStage, path, name: str = "", source: str = ""
) -> pathlib.Path:
    """Write `system` as a design file; `load_design` of it equals `system` leaf by leaf, bit for bit.

    **Arguments:** `system` (concrete, one design); `path`; optional `name`
    and `source` (where the values come from), kept in `[design]`.

    **Returns:** the path written.
    """
    path = pathlib.Path(path)
    text = design_to_toml(system, name, source)
    path.write_text(text, encoding="utf-8")
    return path
