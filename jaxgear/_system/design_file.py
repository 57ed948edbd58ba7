"""Design files: a `PlanetarySystem` (or a `LumpedStage`) as TOML, with the units in the key names.

A design file has one section per member (`[sun]`, `[planet]`, `[ring]`,
`[carrier]`) holding its gear and its lumped-parameter values, and sections
for the rest (`[stage]`, `[material]`, `[ring_structure]`, `[operating]`,
`[errors]`); every key ends in its unit (`module_mm`, `pressure_angle_deg`,
`input_speed_rpm`, `sleeve_thickness_mm`, `pin_tangential_um`, ...; no
suffix for a dimensionless value). A key may be written in any unit its
quantity takes (`sleeve_thickness_m = 0.006` for `sleeve_thickness_mm = 6`).
`docs/design_files.md` lists every key.

Exact round trip: `load_design(save_design(system))` equals `system` leaf by
leaf, bit for bit. Numbers are read as decimals, and a unit that is a power
of ten (mm, µm, GPa, kN·m) is a shift of the decimal point, so the shortest
decimal of the SI value, shifted, reads back to the same float. Degrees and
rpm are not powers of ten: a value is written in degrees (rpm) only when it
reads back exactly, else in radians (rad/s).
"""

import dataclasses
import decimal
import math
import pathlib
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np
import tomli_w

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser as a package
    import tomli as tomllib  # type: ignore[no-redef]

from .._core.schema import Rule, field_default, field_specs
from .._gears.gear import SpurGear
from .._gears.material import Material
from .._gears.planetary import PlanetaryGears
from .._gears.tooth import ToothModel
from .._ring.structure import RingStructure
from .errors import ErrorModel
from .lumped_stage import LumpedStage
from .members import CentralMember, OperatingPoint, PlanetMember, StageDynamics
from .registry import PARAMETERS
from .system import PlanetarySystem

#: The design-file format this module reads and writes.
FORMAT = 1

# Units of each quantity: unit suffix -> ("shift", k): SI = value * 10**k, exact in decimal;
# or ("factor", f): SI = float(value) * f. The first unit is the one written.
UNITS: dict[str, dict[str, tuple[str, Any]]] = {
    "length": {"mm": ("shift", -3), "m": ("shift", 0), "um": ("shift", -6)},
    "small_length": {"um": ("shift", -6), "mm": ("shift", -3), "m": ("shift", 0)},
    "angle": {"deg": ("factor", math.pi / 180.0), "rad": ("shift", 0)},
    "speed": {"rpm": ("factor", math.pi / 30.0), "rad_per_s": ("shift", 0)},
    "torque": {"Nm": ("shift", 0), "kNm": ("shift", 3)},
    "stiffness": {"N_per_m": ("shift", 0), "N_per_um": ("shift", 6)},
    "modulus": {"GPa": ("shift", 9), "MPa": ("shift", 6), "Pa": ("shift", 0)},
    "density": {"kg_per_m3": ("shift", 0)},
    "mass": {"kg": ("shift", 0)},
    "inertia": {"kg_m2": ("shift", 0)},
}
_REQUIRED = object()


class DesignFileError(ValueError):
    """A design file (or a `--set` override) that cannot be read: the message names the file and the key."""


class Key(NamedTuple):
    """One key of a design-file section.

    **Fields:** `name` (without its unit); `target`, the object it belongs to
    (`"sun_gear"`, `"ring_member"`, `"structure"`, ...); `attr`, that
    object's constructor argument; `quantity`, a key of `UNITS`, `"one"`
    (dimensionless float), `"int"`, `"bool"` or `"str"`; `rule`, the
    field's `Rule` (None for non-floats); `default` (`_REQUIRED` if the key
    must be given); `array`: an array is allowed (per-planet and
    per-harmonic error tables); `description`. A float key's quantity, rule,
    default and description are its field's declaration
    (`jaxgear/_core/schema.py`), read by `_f`.
    """

    name: str
    target: str
    attr: str
    quantity: str
    rule: Rule | None
    default: Any
    array: bool
    description: str

    def unit(self) -> str:
        """The unit written on save ("" for dimensionless and non-float keys)."""
        return next(iter(UNITS[self.quantity])) if self.quantity in UNITS else ""

    def file_key(self, unit: str | None = None) -> str:
        """The key as written, `name_unit`."""
        unit = self.unit() if unit is None else unit
        return f"{self.name}_{unit}" if unit else self.name


def _k(name, target, quantity, default=_REQUIRED, attr=None, description=""):
    # A key that is not a float leaf: an int, a bool or a string.
    return Key(name, target, attr or name, quantity, None, default, False, description)


# The parameter set each target builds.
_CLASSES = {
    "system": PlanetarySystem,
    "material": Material,
    "sun_gear": SpurGear,
    "planet_gear": SpurGear,
    "ring_gear": SpurGear,
    "sun_member": CentralMember,
    "ring_member": CentralMember,
    "carrier_member": CentralMember,
    "planet_member": PlanetMember,
    "dynamics": StageDynamics,
    "structure": RingStructure,
    "operating": OperatingPoint,
    "errors": ErrorModel,
    "lumped": LumpedStage,
}


def _f(name, target, attr=None, description=None, default: Any = dataclasses.MISSING, quantity=None, of=None):
    # A float key, as its field declares it (`of`: the field whose declaration it takes, when it is
    # not `attr` itself): quantity (the units it takes), rule, default and doc.
    attr = attr or name
    spec = field_specs(_CLASSES[target])[of or attr]
    if default is dataclasses.MISSING:
        default = field_default(_CLASSES[target], attr)
        default = _REQUIRED if default is dataclasses.MISSING else default
    return Key(
        name,
        target,
        attr,
        quantity or spec.quantity,
        spec.rule,
        default,
        spec.per_planet,
        spec.doc if description is None else description,
    )


def _gear_keys(member: str, rim_key: str, rim_description: str) -> tuple[Key, ...]:
    g = f"{member}_gear"
    return (
        _k("n_teeth", g, "int", description="number of teeth"),
        _f("module", g),
        _f("pressure_angle", g),
        _f("face_width", g),
        _f(rim_key, g, attr="rim_radius", description=rim_description),
        _f("addendum_coefficient", g),
        _f("dedendum_coefficient", g),
        _f("profile_shift", g),
        _f("fillet_radius_coefficient", g),
    )


def _central_keys(member: str, inertia: bool = True) -> tuple[Key, ...]:
    m = f"{member}_member"
    radius = "centre distance" if member == "carrier" else "base radius"
    return (
        _f("mass", m),
        *_rotational_keys(m, radius, inertia),
        _f("support_stiffness", m),
        _f("torsional_stiffness", m),
    )


def _rotational_keys(target: str, radius: str, inertia: bool) -> tuple[Key, ...]:
    # A planetary design takes either the rotational mass I/r^2 (what is written) or the inertia I
    # (converted with the gear's own radius); a lumped design has no gears, so only I/r^2.
    if not inertia:
        return (_f("rotational_mass", target, description=f"rotational mass I/r^2 (r: {radius})"),)
    return (
        _f(
            "rotational_mass",
            target,
            default=None,
            description=f"rotational mass I/r^2 (r: {radius}); this or inertia_kg_m2",
        ),
        # Read as I / r^2 into the rotational mass, with the rotational mass's rule.
        _f(
            "inertia",
            target,
            of="rotational_mass",
            default=None,
            quantity="inertia",
            description="polar moment of inertia I; this or rotational_mass_kg",
        ),
    )


def _planet_member(inertia: bool = True) -> tuple[Key, ...]:
    return (
        _f("mass", "planet_member", description="mass"),
        *_rotational_keys("planet_member", "base radius", inertia),
        _f("bearing_stiffness", "planet_member"),
    )


_RING_HELD = _k(
    "rotation_held", "dynamics", "bool", default=True, attr="ring_rotation_held", description="ring bolted"
)
_DAMPING = (_f("mesh_damping_ratio", "dynamics"), _f("support_damping_ratio", "dynamics"))


def _error_keys() -> tuple[Key, ...]:
    # Every ErrorModel field, as declared, each phase after its amplitude; the pin-hole errors
    # default to zeros, one per planet.
    specs = field_specs(ErrorModel)
    names = [n for n in specs if not n.endswith("_phase")]
    names = [m for n in names for m in (n, f"{n}_phase") if m in specs]
    return tuple(
        _f(name, "errors", default=None if specs[name].shape == "pins" else dataclasses.MISSING)
        for name in names
    )


_DESIGN = (
    _k("format", "design", "int", default=FORMAT, description="design-file format"),
    _k("kind", "design", "str", default="planetary", description='"planetary" or "lumped"'),
    _k("name", "design", "str", default="", description="a name for the design"),
    _k("source", "design", "str", default="", description="where the values come from"),
)

#: Sections and keys of a planetary design (`kind = "planetary"`), in file order.
PLANETARY_SECTIONS: dict[str, tuple[Key, ...]] = {
    "design": _DESIGN,
    "stage": (
        _k("n_planets", "gears", "int", description="number of planets"),
        _f("bolt_phase", "system"),
        _k("quadrature_order", "system", "int", default=16, description="Gauss points per tooth segment"),
        _k(
            "tooth_profile",
            "tooth",
            "str",
            default="generated",
            attr="profile",
            description='"generated" (the tooth as cut: trochoidal fillet) or "involute" (to the root circle, the paper\'s sources)',
        ),
        _k(
            "tooth_plane",
            "tooth",
            "str",
            default="auto",
            attr="plane",
            description='"auto" (plane strain for faces of at least 5 modules), "strain" or "stress"',
        ),
        _k(
            "tooth_ring_root",
            "tooth",
            "str",
            default="structure",
            attr="ring_root",
            description='"structure" (the ring\'s structure model carries its rim) or "rim" (the ring tooth\'s root on its rim held at its outer radius; rigid ring only)',
        ),
        *_DAMPING,
    ),
    "material": (
        _f("youngs_modulus", "material"),
        _f("poisson_ratio", "material"),
        _f("density", "material"),
    ),
    "sun": (*_gear_keys("sun", "bore_radius", "bore radius"), *_central_keys("sun")),
    "planet": (*_gear_keys("planet", "bore_radius", "bore radius"), *_planet_member()),
    "ring": (
        *_gear_keys("ring", "rim_outer_radius", "outer radius of the rim"),
        _k("cutter_teeth", "ring_gear", "int", default=28, description="teeth of the pinion-type cutter"),
        *_central_keys("ring"),
        _RING_HELD,
    ),
    "carrier": _central_keys("carrier"),
    "ring_structure": (
        _f("sleeve_thickness", "structure"),
        _f("sleeve_height", "structure"),
        _k("n_bolts", "structure", "int", description="number of bolts"),
        _f("shear_coefficient", "structure"),
        _f("flange_thickness", "structure"),
        _f("bolt_offset", "structure"),
        _f("flange_width", "structure"),
        _f("bolt_patch", "structure"),
        _k("model", "structure", "str", default="solid", description='"solid" or "paper"'),
        _k("n_harmonics", "structure", "int", default=96, description="Fourier harmonics (solid)"),
    ),
    "operating": (
        _f("input_speed", "operating"),
        _f("input_torque", "operating"),
    ),
    "errors": _error_keys(),
}

#: Sections and keys of a lumped stage (`kind = "lumped"`: constant mesh stiffnesses, modes only).
LUMPED_SECTIONS: dict[str, tuple[Key, ...]] = {
    "design": _DESIGN,
    "stage": (
        _k("n_planets", "lumped", "int", description="number of planets"),
        _f("carrier_speed", "lumped"),
        *_DAMPING,
    ),
    "meshes": (
        _f("sun_mesh_stiffness", "lumped"),
        _f("ring_mesh_stiffness", "lumped"),
        _f("sun_pressure_angle", "lumped"),
        _f("ring_pressure_angle", "lumped"),
    ),
    "sun": _central_keys("sun", inertia=False),
    "planet": _planet_member(inertia=False),
    "ring": (*_central_keys("ring", inertia=False), _RING_HELD),
    "carrier": _central_keys("carrier", inertia=False),
}
_KINDS = {"planetary": PLANETARY_SECTIONS, "lumped": LUMPED_SECTIONS}

# Where each target lives in a built object (for saving).
_PLANETARY_TARGETS: dict[str, Callable[[Any], Any]] = {
    "gears": lambda s: s.gears,
    "system": lambda s: s,
    "tooth": lambda s: s.tooth_model,
    "material": lambda s: s.material,
    "sun_gear": lambda s: s.gears.sun,
    "planet_gear": lambda s: s.gears.planet,
    "ring_gear": lambda s: s.gears.ring,
    "sun_member": lambda s: s.dynamics.sun,
    "planet_member": lambda s: s.dynamics.planet,
    "ring_member": lambda s: s.dynamics.ring,
    "carrier_member": lambda s: s.dynamics.carrier,
    "dynamics": lambda s: s.dynamics,
    "structure": lambda s: s.ring_structure,
    "operating": lambda s: s.operating,
    "errors": lambda s: s.errors,
}
_LUMPED_TARGETS: dict[str, Callable[[Any], Any]] = {
    "lumped": lambda s: s,
    "sun_member": lambda s: s.dynamics.sun,
    "planet_member": lambda s: s.dynamics.planet,
    "ring_member": lambda s: s.dynamics.ring,
    "carrier_member": lambda s: s.dynamics.carrier,
    "dynamics": lambda s: s.dynamics,
}

_DEC = decimal.Context(prec=60)


# --------------------------------------------------------------------------- numbers and units


def _to_si(value: decimal.Decimal, unit: tuple[str, Any]) -> float:
    kind, k = unit
    if kind == "shift":
        return float(value.scaleb(k, _DEC))
    return float(value) * k


def _exact(x: float, conv: tuple[str, Any]) -> decimal.Decimal | None:
    """The shortest decimal that reads back to `x` in this unit, or None if none does."""
    kind, k = conv
    if kind == "shift":
        # A power-of-ten unit shifts the decimal point of the shortest repr: always exact.
        return _tidy(decimal.Decimal(repr(x)).scaleb(-k, _DEC))
    if not math.isfinite(x):
        return None
    y = x / k
    for digits in range(1, 18):
        d = decimal.Decimal(f"{y:.{digits}g}")
        if _to_si(d, conv) == x:
            return _tidy(d)
    return None


def _tidy(d: decimal.Decimal) -> decimal.Decimal:
    """The same number, written plainly (`20`, `0.0035`) or, when very large or small, as `4.5e7`."""
    if not d.is_finite():
        return d
    d = d.normalize(_DEC)
    if d.is_zero():
        return decimal.Decimal("-0") if d.is_signed() else decimal.Decimal("0")
    if -5 <= d.adjusted() < 7:
        return decimal.Decimal(format(d, "f"))
    return d


def _decimal_tree(value, units, fail):
    """A nested list of TOML numbers -> nested list of floats (SI), checked for being numbers."""
    if isinstance(value, list):
        return [_decimal_tree(v, units, fail) for v in value]
    if isinstance(value, bool) or not isinstance(value, (int, decimal.Decimal)):
        fail(f"it must be a number, got {type(value).__name__}")
    return _to_si(decimal.Decimal(value), units)


# --------------------------------------------------------------------------- reading


def _parse_key(file_key: str, keys: tuple[Key, ...]) -> tuple[Key, str] | tuple[None, Key | None]:
    """(key, unit) for a file key; (None, key) when only the unit is wrong; (None, None) if unknown."""
    for key in keys:
        if key.quantity in UNITS:
            for unit in UNITS[key.quantity]:
                if file_key == key.file_key(unit):
                    return key, unit
        elif file_key == key.name:
            return key, ""
    for key in sorted(keys, key=lambda k: -len(k.name)):
        if file_key.startswith(key.name + "_") and key.quantity in UNITS:
            return None, key
    return None, None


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
        value = np.asarray(_decimal_tree(raw, conv, fail), dtype=float)
        if value.dtype == object or value.ndim > 2:
            fail("it must be a number, a list of numbers (one per planet) or a list of such lists")
    else:
        value = _decimal_tree(raw, conv, fail)
    _check_rule(key, value, fail)
    return value


def _where(path: str, section: str, file_key: str | None = None) -> str:
    return f"{path}: [{section}]" + (f" {file_key}" if file_key else "")


def design_values(document: Mapping, path: str = "<design>") -> tuple[str, dict[str, dict[str, Any]]]:
    """Check a parsed design document; return its kind and the SI values by target and argument."""
    if not isinstance(document.get("design", {}), Mapping):
        raise DesignFileError(f"{path}: [design] must be a table")
    kind = document.get("design", {}).get("kind", "planetary")
    if kind not in _KINDS:
        raise DesignFileError(
            f"{path}: [design] kind = {kind!r} is invalid: it must be one of {sorted(_KINDS)}"
        )
    sections = _KINDS[kind]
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
            key, unit = _parse_key(file_key, keys)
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
                if key.default is _REQUIRED:
                    raise DesignFileError(
                        f"{_where(path, section, key.file_key())} is missing: it is required ({key.description})"
                    )
                if key.default is not None:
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


def _build(kind: str, v: dict[str, dict[str, Any]], path: str):
    def make(cls, target, where, **extra):
        try:
            return cls(**v.get(target, {}), **extra)
        except ValueError as e:
            raise DesignFileError(f"{path}: {where}: {e}") from None

    gears = None
    if kind == "planetary":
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
            elif "rotational_mass" not in values:
                raise DesignFileError(
                    f"{path}: [{name}] rotational_mass_kg is missing: it is required (or inertia_kg_m2)"
                )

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
        ring_structure=make(RingStructure, "structure", "[ring_structure]"),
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
    kind, values = design_values(document, path)
    return _build(kind, values, path)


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
    the system's construction checks, text that is not TOML.
    """
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise DesignFileError(f"{path}: cannot be read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise DesignFileError(f"{path}: not valid TOML: it is not UTF-8 text") from None
    document = parse_design(text, str(path))
    if overrides:
        document = apply_overrides(document, overrides)
    return design_from_document(document, str(path))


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


# --------------------------------------------------------------------------- writing


def design_document(system: PlanetarySystem | LumpedStage, name: str = "", source: str = "") -> dict:
    """The normalised design document of `system` (every key, in its written unit; numbers as decimals)."""
    if isinstance(system, LumpedStage):
        kind, sections, targets = "lumped", LUMPED_SECTIONS, _LUMPED_TARGETS
    elif isinstance(system, PlanetarySystem):
        kind, sections, targets = "planetary", PLANETARY_SECTIONS, _PLANETARY_TARGETS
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
            value = getattr(targets[key.target](system), key.attr)
            if key.quantity in ("int", "bool", "str"):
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
            table.update(_write_number(key, array))
        document[section] = table
    return document


def _write_number(key: Key, array: np.ndarray) -> dict[str, Any]:
    units = UNITS.get(key.quantity, {"": ("shift", 0)})
    flat = [float(x) for x in array.ravel()]
    # One unit for the whole array: the first in which every entry reads back exactly (a
    # power-of-ten unit always does; degrees and rpm only for some values).
    for unit, conv in units.items():
        digits = [_exact(x, conv) for x in flat]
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


# --------------------------------------------------------------------------- overrides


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
    sections = _KINDS.get(kind, PLANETARY_SECTIONS)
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
            targets = [s for s, keys in sections.items() if _parse_key(file_key, keys)[0] is not None]
            if not targets:
                wrong_unit = [s for s, keys in sections.items() if _parse_key(file_key, keys)[1] is not None]
                if wrong_unit:
                    section = wrong_unit[0]
                    targets = [section]  # reported below with the units it takes
                else:
                    raise DesignFileError(f"{path} {spec}: unknown key (see docs/design_files.md)")
            gear_sections = {"sun", "planet", "ring"}
            if len(targets) > 1 and not (set(targets) == gear_sections and _is_gear_key(file_key)):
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
            key, unit = _parse_key(file_key, sections[section])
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
                found, _ = _parse_key(other, sections[section])
                if found is not None and found.name == key.name:
                    del table[other]
            table[file_key] = value
    return document


def _is_gear_key(file_key: str) -> bool:
    gear_keys = _gear_keys("sun", "bore_radius", "")
    return any(_parse_key(file_key, (k,))[0] is not None for k in gear_keys if k.name != "bore_radius")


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
    return name, _to_si(number, conv)


def keys_table() -> list[tuple[str, str, str, str, str, str, str]]:
    """Every key of both design kinds, for the docs.

    **Returns:** rows `(kind, section, key, units, default, rule, description)`:
    the key as written, the units it takes (the first is the one written), the
    default in the written unit (`required` if none), the rule a value must
    meet and the one-line description, all from the fields' declarations.
    """
    rows = []
    for kind, sections in _KINDS.items():
        for section, keys in sections.items():
            for key in keys:
                units = ", ".join(UNITS[key.quantity]) if key.quantity in UNITS else key.quantity
                if key.default is _REQUIRED:
                    default = "required"
                elif key.default is None:
                    default = "zeros" if key.target == "errors" else "one of the two"
                elif key.rule is not None:
                    default = str(next(iter(_write_number(key, np.asarray(key.default, float)).values())))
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
