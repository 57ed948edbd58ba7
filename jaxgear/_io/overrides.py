"""Overrides of a design (`--set key=value`, `override_design`) and named parameters in any unit (`--vary`)."""

import decimal
from collections.abc import Mapping

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser as a package
    import tomli as tomllib  # type: ignore[no-redef]

from .._system.registry import PARAMETERS
from .keys import KINDS, PLANETARY_SECTIONS, DesignFileError, Key, is_gear_key, parse_key
from .units import UNITS, to_si


def apply_overrides(document: dict, overrides: Mapping[str, str], path: str = "--set") -> dict:
    """`document` with `--set`-style overrides `{"sleeve_thickness_mm": "9", "sun.mass_kg": "10"}` applied.

    A key is `section.key` or a key found in one section only; a gear key
    found in `[sun]`, `[planet]` and `[ring]` alike (`module_mm`,
    `pressure_angle_deg`, `face_width_mm`, ...) sets all three (`profile_shift`
    as the zero-sum set: the sun's is its negative). The unit may
    differ from the file's (`sleeve_thickness_m=0.009`); the file's key is
    then replaced. Values are TOML values (`9`, `true`, `"paper"`, `[0, 10e-6, 0]`);
    a bare word is a string. The result goes through `design_from_document`.
    """
    document = {s: dict(t) if isinstance(t, Mapping) else t for s, t in document.items()}
    kind = (
        document.get("design", {}).get("kind", "planetary")
        if isinstance(document.get("design"), Mapping)
        else ""
    )
    sections = KINDS.get(kind, PLANETARY_SECTIONS)
    for spec, text in overrides.items():
        if "." in spec:
            section, file_key = spec.split(".", 1)
            if section not in sections:
                raise DesignFileError(
                    f"{path} {spec}: unknown section [{section}]; sections: {list(sections)}"
                )
            targets = [section]
        else:
            file_key = spec
            targets = [s for s, keys in sections.items() if parse_key(file_key, keys)[0] is not None]
            if not targets:
                wrong_unit = [s for s, keys in sections.items() if parse_key(file_key, keys)[1] is not None]
                if wrong_unit:
                    section = wrong_unit[0]
                    targets = [section]  # reported below with the units it takes
                else:
                    raise DesignFileError(f"{path} {spec}: unknown key (see docs/design_files.md)")
            gear_sections = {"sun", "planet", "ring"}
            if len(targets) > 1 and not (set(targets) == gear_sections and is_gear_key(file_key)):
                raise DesignFileError(
                    f"{path} {spec}: ambiguous key, found in {targets}; write it as "
                    f"{' or '.join(f'{s}.{file_key}' for s in targets)}"
                )
        raw = _parse_value(text)
        for section in targets:
            value = raw
            if len(targets) > 1 and file_key == "profile_shift" and section == "sun":
                # The one shift of a zero-sum set (x_s = -x_p, x_r = x_p), as `profile_shift` in Python.
                value = -raw if isinstance(raw, (int, decimal.Decimal)) and not isinstance(raw, bool) else raw
            key, unit = parse_key(file_key, sections[section])
            if key is None:
                if isinstance(unit, Key):
                    raise DesignFileError(
                        f"{path} {spec} has an invalid unit: {unit.name} takes "
                        f"{', '.join(unit.file_key(u) for u in UNITS[unit.quantity])}"
                    )
                raise DesignFileError(f"{path} {spec}: unknown key in [{section}]")
            table = document.setdefault(section, {})
            if not isinstance(table, dict):
                raise DesignFileError(f"{path} {spec}: [{section}] is not a table in the design")
            for other in list(table):
                found, _ = parse_key(other, sections[section])
                if found is not None and found.name == key.name:
                    del table[other]
            table[file_key] = value
    return document


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}", parse_float=decimal.Decimal)["v"]
    except tomllib.TOMLDecodeError:
        return text


def parameter_value(key: str, text: str, what: str = "--set") -> tuple[str, float]:
    """A named parameter's value given in any unit its quantity takes: `("sleeve_thickness", 0.009)`.

    **Arguments:** `key`, a name of `jaxgear.PARAMETERS` with a unit suffix as a
    design file writes it (`sleeve_thickness_mm`, `pin_tangential_um`,
    `input_speed_rpm`) or without one (SI); `text`, the number; `what`, where
    it came from, for the message.

    **Returns:** the parameter's name and its SI value (a power-of-ten unit
    is a decimal shift, as in design files: `18` mm is `18e-3` m exactly).

    **Raises:** `ValueError` naming the key and the forms it may take.
    """
    name, unit = key, None
    if key not in PARAMETERS:
        for candidate, entry in PARAMETERS.items():
            for u in UNITS.get(entry.quantity, {}):
                if key == f"{candidate}_{u}":
                    name, unit = candidate, u
    if name not in PARAMETERS:
        raise ValueError(
            f"{what} {key!r} is invalid: it must name a parameter of jaxgear.PARAMETERS, in SI or with a "
            "unit suffix as a design file writes it (e.g. sleeve_thickness_mm, pin_tangential_um)"
        )
    try:
        number = decimal.Decimal(text.strip())
        if not number.is_finite():
            raise decimal.InvalidOperation
    except (decimal.InvalidOperation, AttributeError):
        raise ValueError(f"{what} {key}={text!r} is invalid: the value is not a finite number") from None
    quantity = PARAMETERS[name].quantity
    conv = UNITS[quantity][unit] if unit is not None else ("shift", 0)
    return name, to_si(number, conv)
