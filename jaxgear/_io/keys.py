"""The sections and keys of a design file; a float key is its field's declaration (`jaxgear/_core/schema.py`)."""

import dataclasses
from collections.abc import Callable
from typing import Any, NamedTuple

from .._core.schema import Rule, field_default, field_specs
from .._gears.gear import SpurGear
from .._gears.material import Material
from .._ring.structure import RingStructure
from .._system.errors import ErrorModel
from .._system.lumped_stage import LumpedStage
from .._system.members import CentralMember, OperatingPoint, PlanetMember, StageDynamics
from .._system.system import PlanetarySystem
from .derived import DEFAULTS
from .units import UNITS

#: The design-file format this module reads and writes.
FORMAT = 1
REQUIRED = object()
#: The default of a key that a planetary file may leave out, filled in from the rest
#: (`jaxgear/_io/derived.py`: masses and inertias from the geometry, bore radii).
DERIVED = object()


class DesignFileError(ValueError):
    """A design file (or a `--set` override) that cannot be read: the message names the file and the key."""


class Key(NamedTuple):
    """One key of a design-file section.

    **Fields:** `name` (without its unit); `target`, the object it belongs to
    (`"sun_gear"`, `"ring_member"`, `"structure"`, ...); `attr`, that
    object's constructor argument; `quantity`, a key of `UNITS`, `"one"`
    (dimensionless float), `"int"`, `"bool"` or `"str"`; `rule`, the
    field's `Rule` (None for non-floats); `default` (`REQUIRED` if the key
    must be given, `DERIVED` if it is filled in from the others); `array`: an array is allowed (per-planet and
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


def _k(name, target, quantity, default=REQUIRED, attr=None, description=""):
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
        default = REQUIRED if default is dataclasses.MISSING else default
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
    bore = rim_key == "bore_radius"  # the sun's and planet's: half the root radius if left out
    return (
        _k("n_teeth", g, "int", description="number of teeth"),
        _f("module", g),
        _f("pressure_angle", g),
        _f("face_width", g),
        _f(
            rim_key,
            g,
            attr="rim_radius",
            description=rim_description,
            **({"default": DERIVED} if bore else {}),
        ),
        _f("addendum_coefficient", g),
        _f("dedendum_coefficient", g),
        _f("profile_shift", g),
        _f("fillet_radius_coefficient", g),
    )


def _central_keys(member: str, inertia: bool = True) -> tuple[Key, ...]:
    # inertia: a planetary design's member (its mass derived and its supports at the stated
    # defaults when left out); a lumped design's must be given.
    m = f"{member}_member"
    radius = "centre distance" if member == "carrier" else "base radius"
    return (
        _f("mass", m, **({"default": DERIVED} if inertia else {})),
        *_rotational_keys(m, radius, inertia),
        _f("support_stiffness", m, **_stated(member, "support_stiffness", inertia)),
        _f("torsional_stiffness", m, **_stated(member, "torsional_stiffness", inertia)),
    )


def _stated(section: str, name: str, planetary: bool = True) -> dict:
    # The keyword giving a planetary key its stated default (`derived.DEFAULTS`).
    return {"default": DEFAULTS[(section, name)]} if planetary else {}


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
        _f("mass", "planet_member", description="mass", **({"default": DERIVED} if inertia else {})),
        *_rotational_keys("planet_member", "base radius", inertia),
        _f("bearing_stiffness", "planet_member", **_stated("planet", "bearing_stiffness", inertia)),
    )


_RING_HELD = _k(
    "rotation_held", "dynamics", "bool", default=True, attr="ring_rotation_held", description="ring bolted"
)
_DAMPING = (_f("mesh_damping_ratio", "dynamics"), _f("support_damping_ratio", "dynamics"))
_STATED_DAMPING = (
    _f("mesh_damping_ratio", "dynamics", **_stated("stage", "mesh_damping_ratio")),
    _f("support_damping_ratio", "dynamics", **_stated("stage", "support_damping_ratio")),
)


def _error_keys() -> tuple[Key, ...]:
    # Every ErrorModel field, as declared, each phase after its amplitude; the pin-hole errors
    # default to zeros, one per planet.
    specs = field_specs(ErrorModel)
    names = [n for n in specs if not n.endswith("_phase")]
    names = [m for n in names for m in (n, f"{n}_phase") if m in specs]
    # Every other error defaults to 0 (an ideal stage: a minimal file runs without them).
    return tuple(_f(name, "errors", default=None if specs[name].shape == "pins" else 0.0) for name in names)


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
        *_STATED_DAMPING,
    ),
    "material": (
        _f("youngs_modulus", "material", **_stated("material", "youngs_modulus")),
        _f("poisson_ratio", "material", **_stated("material", "poisson_ratio")),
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
        _k("model", "ring_model", "str", default="solid", attr="name", description='"solid" or "paper"'),
        _k(
            "n_harmonics",
            "ring_model",
            "int",
            default=None,
            description="Fourier harmonics of the solid model (its default: 96)",
        ),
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
KINDS = {"planetary": PLANETARY_SECTIONS, "lumped": LUMPED_SECTIONS}

# Where each target lives in a built object (for saving).
PLANETARY_TARGETS: dict[str, Callable[[Any], Any]] = {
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
    "ring_model": lambda s: s.ring_structure.model,
    "operating": lambda s: s.operating,
    "errors": lambda s: s.errors,
}
LUMPED_TARGETS: dict[str, Callable[[Any], Any]] = {
    "lumped": lambda s: s,
    "sun_member": lambda s: s.dynamics.sun,
    "planet_member": lambda s: s.dynamics.planet,
    "ring_member": lambda s: s.dynamics.ring,
    "carrier_member": lambda s: s.dynamics.carrier,
    "dynamics": lambda s: s.dynamics,
}


# --------------------------------------------------------------------------- reading


def parse_key(file_key: str, keys: tuple[Key, ...]) -> tuple[Key, str] | tuple[None, Key | None]:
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


def is_gear_key(file_key: str) -> bool:
    gear_keys = _gear_keys("sun", "bore_radius", "")
    return any(parse_key(file_key, (k,))[0] is not None for k in gear_keys if k.name != "bore_radius")
