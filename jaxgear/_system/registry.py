"""Named continuous design parameters of a `PlanetarySystem`: read, replace, validate.

The sensitivity, sweep and design tools address a parameter by name (e.g.
`"sleeve_thickness"`), in SI units. The registry is made from the fields'
declarations (`jaxgear/_core/schema.py`), so every float leaf of the system
has a name: the field's own for the stage-wide sets (`sleeve_thickness`,
`youngs_modulus`, `input_speed`, `pin_tangential`), the member's prefix for a
gear's or member's field (`sun_mass`, `planet_bearing_stiffness`,
`ring_rim_outer_radius`), and one name for what the three gears share
(`module`, `pressure_angle`, `face_width`, the zero-sum `profile_shift`).
`replace(system, sleeve_thickness=9e-3)` goes through `eqx.tree_at`, so
traced values pass through and `jax.grad` / `jax.vmap` see the parameter;
`validate` re-runs every module's construction checks on a concrete system.
"""

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._core.checks import namespace
from .._core.schema import Rule, Spec, field_specs, traced_check
from .._core.schema import check_value as check_rule
from .._gears.gear import SpurGear
from .._gears.material import Material
from .._ring.structure import RingStructure, sleeve_fits_traced
from .errors import ErrorModel
from .members import CentralMember, OperatingPoint, PlanetMember, StageDynamics
from .system import PlanetarySystem


class Parameter(NamedTuple):
    """One entry of the registry `PARAMETERS`, made from its field's declaration.

    **Fields:** `name`; `unit` (SI); `get`, `system -> value`; `set`,
    `(system, value) -> system` (unchecked; `replace` checks); `description`;
    `rule`, the `Rule` a value must meet (its `text` is what a message says);
    `quantity`, the kind of value (`"length"`, `"angle"`, ...; it sets the
    units a design file or the command line may use); `section` and `key`,
    where a design file holds it (`[section] key_unit`; `""` for a name that
    sets several fields at once); `per_planet`: the field may hold one value per
    planet, and the name reaches planet 1's (its first harmonic's, for a
    mesh-error table): a scalar sets that entry, an array of the field's shape
    the whole field.
    """

    name: str
    unit: str
    get: Callable[[PlanetarySystem], Any]
    set: Callable[[PlanetarySystem, Any], PlanetarySystem]
    description: str
    rule: Rule
    quantity: str
    section: str
    key: str
    per_planet: bool


def _entry(name: str, section: str, key: str, path: Callable, spec: Spec, description: str) -> Parameter:
    if not spec.per_planet:
        get = path

        def set_(s, v):
            return eqx.tree_at(path, s, v)

    else:
        # Planet 1's entry (its first harmonic, for a mesh-error table) of a per-planet field; a
        # scalar field (the same for every planet) is the value itself. The other planets keep theirs.
        def get(s):
            value = path(s)
            value = namespace(value).asarray(value)
            return value[(0,) * value.ndim]

        def set_(s, v):
            value = path(s)
            xp = namespace(value, v)
            value = xp.asarray(value)
            if np.ndim(v) and np.shape(v) == value.shape:
                return eqx.tree_at(path, s, v)
            if value.ndim == 0:
                new = v
            elif xp is np:  # host numbers: a copy with planet 1's entry set
                new = value.copy()
                new[(0,) * value.ndim] = v
            else:
                new = jnp.asarray(value).at[(0,) * value.ndim].set(v)
            return eqx.tree_at(path, s, new)

    return Parameter(
        name, spec.unit, get, set_, description, spec.rule, spec.quantity, section, key, spec.per_planet
    )


def _declared(
    section: str, prefix: str, path: Callable, cls, rename: dict[str, str] | None = None, skip=()
) -> tuple[Parameter, ...]:
    # Every declared field of the Module `cls` found at `path`, named `prefix + key` (the key as the
    # design file writes it: the field's name unless renamed).
    rename = rename or {}
    out = []
    for field, spec in field_specs(cls).items():
        if field in skip:
            continue
        key = rename.get(field, field)
        out.append(_entry(prefix + key, section, key, lambda s, f=field: getattr(path(s), f), spec, spec.doc))
    return tuple(out)


def _joint(name: str, field: str, description: str, signs=(1.0, 1.0, 1.0)) -> Parameter:
    # One value for a field that the planetary set requires the three gears to share (the module,
    # the pressure angle), or that a stage has once (the face width); `signs` carries the zero-sum
    # profile shift x_s = -x_p, x_r = x_p.
    spec = field_specs(SpurGear)[field]
    paths = (lambda s: s.gears.sun, lambda s: s.gears.planet, lambda s: s.gears.ring)

    def set_(s, v):
        return eqx.tree_at(
            lambda s: tuple(getattr(p(s), field) for p in paths), s, tuple(sign * v for sign in signs)
        )

    return Parameter(
        name,
        spec.unit,
        lambda s: getattr(s.gears.planet, field),
        set_,
        description,
        spec.rule,
        spec.quantity,
        "",
        "",
        False,
    )


_SHARED = ("module", "pressure_angle", "profile_shift")
_ENTRIES = (
    _joint("module", "module", "module m of all three gears (they must share it)"),
    _joint("pressure_angle", "pressure_angle", "standard pressure angle of all three gears"),
    _joint("face_width", "face_width", "face width B of all three gears"),
    _joint(
        "profile_shift",
        "profile_shift",
        "the planet's profile shift x_p, with x_s = -x_p and x_r = x_p (zero-sum set)",
        signs=(-1.0, 1.0, 1.0),
    ),
    *_declared("stage", "", lambda s: s, PlanetarySystem),
    *_declared("stage", "", lambda s: s.dynamics, StageDynamics),
    *_declared("material", "", lambda s: s.material, Material),
    *_declared("sun", "sun_", lambda s: s.gears.sun, SpurGear, {"rim_radius": "bore_radius"}, _SHARED),
    *_declared("sun", "sun_", lambda s: s.dynamics.sun, CentralMember),
    *_declared(
        "planet", "planet_", lambda s: s.gears.planet, SpurGear, {"rim_radius": "bore_radius"}, _SHARED
    ),
    *_declared("planet", "planet_", lambda s: s.dynamics.planet, PlanetMember),
    *_declared(
        "ring", "ring_", lambda s: s.gears.ring, SpurGear, {"rim_radius": "rim_outer_radius"}, _SHARED
    ),
    *_declared("ring", "ring_", lambda s: s.dynamics.ring, CentralMember),
    *_declared("carrier", "carrier_", lambda s: s.dynamics.carrier, CentralMember),
    *_declared("ring_structure", "", lambda s: s.ring_structure, RingStructure),
    *_declared("operating", "", lambda s: s.operating, OperatingPoint),
    *_declared("errors", "", lambda s: s.errors, ErrorModel),
)

#: Every named parameter, by name.
PARAMETERS: dict[str, Parameter] = {p.name: p for p in _ENTRIES}


def parameter(name: str) -> Parameter:
    """The registry entry of `name`; ValueError naming the allowed names otherwise."""
    if name not in PARAMETERS:
        raise ValueError(f"parameter {name!r} is invalid: it must be one of {sorted(PARAMETERS)}.")
    return PARAMETERS[name]


def get_parameter(system: PlanetarySystem, name: str):
    """The value of the named parameter in `system` (SI units, see `PARAMETERS`)."""
    return parameter(name).get(system)


def replace(system: PlanetarySystem, **values) -> PlanetarySystem:
    """`system` with the named parameters replaced, e.g. `replace(system, sleeve_thickness=9e-3)`.

    **Arguments:**

    - `system`: a `PlanetarySystem`.
    - `**values`: parameter names of `PARAMETERS` with their new values (SI
      units; scalars, possibly traced, so `jax.grad` and `jax.vmap` see them).

    **Returns:** the new `PlanetarySystem`; `system` itself is unchanged.

    **Raises:** `ValueError` naming an unknown parameter, or a concrete value
    that breaks the parameter's rule or the system's construction checks
    (e.g. a sleeve thicker than the rim).
    """
    concrete = True
    for name, value in list(values.items()):
        entry = parameter(name)
        if _is_concrete(value):
            check_value(name, value)
        else:
            # Under jit / vmap / grad the same rule is a runtime check (`eqx.error_if`).
            values[name] = traced_check(name, value, entry.rule)
            concrete = False
    original = system
    for name, value in values.items():
        system = replace_value(system, name, value)
    if concrete:
        validate(system, like=original)
    else:
        # The rules across fields that a traced value can break, as run-time checks too.
        structure = sleeve_fits_traced(system.gears.ring, system.ring_structure)
        system = eqx.tree_at(lambda s: s.ring_structure, system, structure)
    return system


def _is_concrete(value) -> bool:
    try:
        np.asarray(value, dtype=float)
    except Exception:  # a tracer: checked where it is consumed
        return False
    return True


def replace_value(system: PlanetarySystem, name: str, value) -> PlanetarySystem:
    """`system` with the named parameter set to `value` (may be traced; not checked)."""
    entry = parameter(name)
    current = entry.get(system)
    xp = namespace(value, current)  # host numbers stay numpy leaves
    value = xp.asarray(value, dtype=xp.result_type(current))
    return entry.set(system, value)


def replace_values(system: PlanetarySystem, names: Sequence[str], values) -> PlanetarySystem:
    """`system` with `names[i]` set to `values[i]` (a 1-D array, may be traced; not checked)."""
    for i, name in enumerate(names):
        system = replace_value(system, name, values[i])
    return system


def check_value(name: str, value) -> None:
    """ValueError naming the parameter, its value and the rule, for an invalid concrete value."""
    check_rule(name, value, parameter(name).rule)


def validate(system: PlanetarySystem, like: PlanetarySystem | None = None) -> None:
    """Re-run the construction checks of every module in `system` (concrete values); ValueError if any fails.

    With `like`, a system already known to be valid, a part whose leaves are the same
    objects as `like`'s (what `eqx.tree_at` leaves alone) is not checked again: after a
    change of the sleeve thickness only the ring structure and the system are.
    """

    def same(node, old) -> bool:
        if old is None:
            return False
        a, tree_a = jax.tree_util.tree_flatten(node)
        b, tree_b = jax.tree_util.tree_flatten(old)
        return tree_a == tree_b and all(x is y for x, y in zip(a, b))

    def walk(node, old):
        if isinstance(node, eqx.Module):
            if same(node, old):
                return
            for field in dataclasses.fields(node):
                child = getattr(old, field.name, None) if type(old) is type(node) else None
                walk(getattr(node, field.name), child)
            check = getattr(type(node), "__check_init__", None)
            if check is not None:
                check(node)

    walk(system, like)
