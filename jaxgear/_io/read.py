"""Reading a design file: TOML (numbers as exact decimals), every key checked, the stage built."""

import decimal
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser as a package
    import tomli as tomllib  # type: ignore[no-redef]

from .._gears.gear import SpurGear
from .._gears.material import Material
from .._gears.planetary import PlanetaryGears
from .._gears.tooth import ToothModel
from .._ring.models import AbstractRingModel, ring_model
from .._ring.structure import RingStructure
from .._system.errors import ErrorModel
from .._system.lumped_stage import LumpedStage
from .._system.members import CentralMember, OperatingPoint, PlanetMember, StageDynamics
from .._system.system import PlanetarySystem
from .derived import DEFAULTS, derive_bores, derive_masses
from .keys import DERIVED, FORMAT, KINDS, REQUIRED, DesignFileError, Key, parse_key
from .overrides import apply_overrides
from .units import UNITS, decimal_tree
from .write import design_document, write_number


def _check_rule(key: Key, value, fail) -> None:
    if key.rule is None:
        return
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        fail("it must be finite")
    if not np.all(key.rule.test(arr)):
        fail(key.rule.text)


def _read_value(key: Key, unit: str, raw, fail):
    q = key.quantity
    if q == "int":
        if isinstance(raw, bool) or not isinstance(raw, int):
            fail("it must be an integer")
        return raw
    if q == "bool":
        if not isinstance(raw, bool):
            fail("it must be true or false")
        return raw
    if q == "str":
        if not isinstance(raw, str):
            fail("it must be a string")
        return raw
    conv = UNITS[q][unit] if q in UNITS else ("shift", 0)
    if isinstance(raw, list):
        if not key.array:
            fail("it must be a number, not an array")
        value = np.asarray(decimal_tree(raw, conv, fail), dtype=float)
        if value.dtype == object or value.ndim > 2:
            fail("it must be a number, a list of numbers (one per planet) or a list of such lists")
    else:
        value = decimal_tree(raw, conv, fail)
    _check_rule(key, value, fail)
    return value


def _where(path: str, section: str, file_key: str | None = None) -> str:
    return f"{path}: [{section}]" + (f" {file_key}" if file_key else "")


def design_values(document: Mapping, path: str = "<design>") -> tuple[str, dict[str, dict[str, Any]]]:
    """Check a parsed design document; return its kind and the SI values by target and argument."""
    if not isinstance(document.get("design", {}), Mapping):
        raise DesignFileError(f"{path}: [design] must be a table")
    kind = document.get("design", {}).get("kind", "planetary")
    if kind not in KINDS:
        raise DesignFileError(
            f"{path}: [design] kind = {kind!r} is invalid: it must be one of {sorted(KINDS)}"
        )
    sections = KINDS[kind]
    for section in document:
        if section not in sections:
            raise DesignFileError(
                f"{path}: [{section}] is an unknown section: a {kind} design has {list(sections)}"
            )
    values: dict[str, dict[str, Any]] = {}
    for section, keys in sections.items():
        table = document.get(section, {})
        if not isinstance(table, Mapping):
            raise DesignFileError(f"{path}: {section} must be a table [{section}], got a value")
        seen: dict[str, str] = {}
        for file_key, raw in table.items():
            key, unit = parse_key(file_key, keys)
            if key is None:
                if isinstance(unit, Key):
                    raise DesignFileError(
                        f"{_where(path, section, file_key)} has an invalid unit: {unit.name} takes "
                        f"{', '.join(unit.file_key(u) for u in UNITS[unit.quantity])}"
                    )
                raise DesignFileError(
                    f"{_where(path, section, file_key)} is an unknown key: [{section}] takes "
                    f"{', '.join(k.file_key() for k in keys)}"
                )
            assert isinstance(unit, str)
            if key.name in seen:
                raise DesignFileError(
                    f"{_where(path, section, file_key)} is invalid: {key.name} is already given as {seen[key.name]}"
                )
            seen[key.name] = file_key

            def fail(rule, file_key=file_key, raw=raw):
                shown = _show(raw)
                raise DesignFileError(f"{_where(path, section, file_key)} = {shown} is invalid: {rule}")

            values.setdefault(key.target, {})[key.attr] = _read_value(key, unit, raw, fail)
        for key in keys:
            if key.name not in seen:
                if key.default is REQUIRED:
                    raise DesignFileError(
                        f"{_where(path, section, key.file_key())} is missing: it is required ({key.description})"
                    )
                if key.default is not None and key.default is not DERIVED:
                    values.setdefault(key.target, {})[key.attr] = key.default
    version = values["design"]["format"]
    if version != FORMAT:
        raise DesignFileError(
            f"{path}: [design] format = {version} is invalid: this jaxgear reads format {FORMAT}"
        )
    return kind, values


def _show(raw) -> str:
    if isinstance(raw, decimal.Decimal):  # as TOML writes it
        if raw.is_nan():
            return "nan"
        if raw.is_infinite():
            return "-inf" if raw.is_signed() else "inf"
        return str(raw)
    if isinstance(raw, list):
        return "[" + ", ".join(_show(v) for v in raw) + "]"
    return repr(raw) if isinstance(raw, str) else str(raw).lower() if isinstance(raw, bool) else str(raw)


def _ring_model(v: dict[str, dict[str, Any]], path: str) -> AbstractRingModel:
    given = v.get("ring_model", {})
    try:
        return ring_model(given.get("name", "solid"), given.get("n_harmonics"))
    except ValueError as e:
        raise DesignFileError(f"{path}: [ring_structure]: {e}") from None


def _build(kind: str, v: dict[str, dict[str, Any]], path: str, derived: dict[str, float]):
    # `derived` receives every value filled in from the others (`derived.py`), by file key (SI).
    def make(cls, target, where, **extra):
        try:
            return cls(**v.get(target, {}), **extra)
        except ValueError as e:
            raise DesignFileError(f"{path}: {where}: {e}") from None

    gears = None
    if kind == "planetary":
        derive_bores(v, derived)
        gears = make(
            PlanetaryGears,
            "gears",
            "[sun], [planet], [ring], [stage] n_planets",
            sun=make(SpurGear, "sun_gear", "[sun]", internal=False),
            planet=make(SpurGear, "planet_gear", "[planet]", internal=False),
            ring=make(SpurGear, "ring_gear", "[ring]", internal=True),
        )
        radii = {
            "sun": gears.sun.base_radius,
            "planet": gears.planet.base_radius,
            "ring": gears.ring.base_radius,
            "carrier": gears.center_distance,
        }
        for name, radius in radii.items():
            values = v.setdefault(f"{name}_member", {})
            inertia = values.pop("inertia", None)
            if inertia is not None and "rotational_mass" in values:
                raise DesignFileError(
                    f"{path}: [{name}] inertia_kg_m2 is invalid: rotational_mass_kg is given too; give one"
                )
            if inertia is not None:
                values["rotational_mass"] = inertia / float(radius) ** 2
        density = float(v["material"]["density"])
        derive_masses(v, gears, density, derived)

    def member(cls, name):
        return make(cls, f"{name}_member", f"[{name}]")

    try:
        dynamics = StageDynamics(
            member(CentralMember, "sun"),
            member(CentralMember, "ring"),
            member(CentralMember, "carrier"),
            member(PlanetMember, "planet"),
            **v["dynamics"],
        )
    except ValueError as e:
        if isinstance(e, DesignFileError):
            raise
        raise DesignFileError(f"{path}: [stage]: {e}") from None
    if kind == "lumped":
        return make(LumpedStage, "lumped", "[stage], [meshes]", dynamics=dynamics)
    assert gears is not None
    n = gears.n_planets
    errors = v.setdefault("errors", {})
    for name in ("pin_radial", "pin_tangential"):
        errors.setdefault(name, np.zeros(n))
    return make(
        PlanetarySystem,
        "system",
        "[stage], [ring_structure], [errors]",
        gears=gears,
        material=make(Material, "material", "[material]"),
        ring_structure=make(RingStructure, "structure", "[ring_structure]", model=_ring_model(v, path)),
        tooth_model=make(ToothModel, "tooth", "[stage] tooth_profile, tooth_plane, tooth_ring_root"),
        dynamics=dynamics,
        operating=make(OperatingPoint, "operating", "[operating]"),
        errors=make(ErrorModel, "errors", "[errors]"),
    )


def parse_design(text: str, path: str = "<design>") -> dict:
    """A design file's text as a TOML document, numbers as `decimal.Decimal` (exact)."""
    try:
        return tomllib.loads(text, parse_float=decimal.Decimal)
    except tomllib.TOMLDecodeError as e:
        raise DesignFileError(f"{path}: not valid TOML: {e}") from None


def design_from_document(document: Mapping, path: str = "<design>") -> PlanetarySystem | LumpedStage:
    """Build the system of a parsed design document (`parse_design`); `DesignFileError` names the key."""
    return design_and_derived(document, path)[0]


def design_and_derived(
    document: Mapping, path: str = "<design>"
) -> tuple[PlanetarySystem | LumpedStage, dict[str, float]]:
    """`design_from_document`, and what a file left out was filled in with: the values derived
    from the others and the stated defaults taken (`derived.py`), `{"[section] key_unit":
    value in that unit}`; empty for a file that gives them all."""
    kind, values = design_values(document, path)
    derived: dict[str, float] = {}
    system = _build(kind, values, path, derived)
    if kind == "planetary":  # and the stated defaults taken (`derived.DEFAULTS`)
        sections = KINDS[kind]
        for section, name in DEFAULTS:
            key = next(k for k in sections[section] if k.name == name)
            table = document.get(section, {})
            if not any(parse_key(file_key, (key,))[0] is not None for file_key in table):
                ((file_key, value),) = write_number(key, np.asarray(key.default, dtype=float)).items()
                derived[f"[{section}] {file_key}"] = float(value)
    return system, derived


def load_design(path, overrides: Mapping[str, str] | None = None) -> PlanetarySystem | LumpedStage:
    """Read a design file.

    **Arguments:**

    - `path` of a TOML design file (format in `docs/design_files.md`).
    - `overrides`: optional `{key: value}` in file units, as the CLI's
      `--set key=value` (see `override_design`), applied before the checks.

    **Returns:** its `PlanetarySystem` (`kind = "planetary"`, the default) or
    `LumpedStage` (`kind = "lumped"`), values in SI units.

    **Raises:** `DesignFileError` (a `ValueError`) naming the file, the
    section and key, the value and the rule: unknown or missing keys, a unit
    the quantity does not take, a wrong type, a value that breaks a rule or
    the system's construction checks, text that is not TOML, a file not named `.toml`.
    """
    return read_design(path, overrides)[0]


def read_design(
    path, overrides: Mapping[str, str] | None = None
) -> tuple[PlanetarySystem | LumpedStage, dict[str, float]]:
    """`load_design`, and the values it filled in from the others (`design_and_derived`)."""
    path = pathlib.Path(path)
    if path.suffix.lower() != ".toml":
        raise DesignFileError(
            f"{path}: {path.suffix or 'no extension'} is invalid for a design file: jaxgear reads TOML "
            "(a .toml file; docs/design_files.md), not YAML or JSON (convert it, or rename a TOML file "
            "to .toml)"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise DesignFileError(f"{path}: cannot be read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise DesignFileError(f"{path}: not valid TOML: it is not UTF-8 text") from None
    document = parse_design(text, str(path))
    if overrides:
        document = apply_overrides(document, overrides)
    return design_and_derived(document, str(path))


def override_design(
    system: PlanetarySystem | LumpedStage, overrides: Mapping[str, str]
) -> PlanetarySystem | LumpedStage:
    """`system` with design-file overrides applied, e.g. `{"sleeve_thickness_mm": "9"}`.

    Keys and values as in a design file (units in the key names; values as
    TOML text or numbers); see `apply_overrides` for how keys are found.
    `DesignFileError` names a bad key or value.
    """
    text = {k: v if isinstance(v, str) else repr(v) for k, v in overrides.items()}
    document = apply_overrides(_plain(design_document(system)), text)
    return design_from_document(document, "--set")


def _plain(document: dict) -> dict:
    return {s: dict(t) for s, t in document.items()}


# --------------------------------------------------------------------------- overrides
