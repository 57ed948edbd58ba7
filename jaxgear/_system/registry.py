"""Named continuous design parameters of a `PlanetarySystem`: read, replace, validate.

The sensitivity, sweep and design tools address a parameter by name (e.g.
`"sleeve_thickness"`); each name maps to one float leaf of the system (or,
for `face_width`, the common face width of the three gears), in SI units.
`replace(system, sleeve_thickness=9e-3)` goes through `eqx.tree_at`, so
traced values pass through and `jax.grad` / `jax.vmap` see the parameter;
`validate` re-runs every module's construction checks on a concrete system.
"""

import dataclasses
import math
from collections.abc import Callable, Sequence
from typing import Any, Literal, NamedTuple

import equinox as eqx
import jax.numpy as jnp

from .system import PlanetarySystem

Rule = Literal["positive", "nonnegative", "any"]


class Parameter(NamedTuple):
    """One entry of the registry `PARAMETERS`.

    **Fields:** `name`; `unit` (SI); `get`, `system -> value`; `set`,
    `(system, value) -> system`; `description`; `rule`, the sign rule a
    concrete value must meet (`"positive"`, `"nonnegative"` or `"any"`).
    """

    name: str
    unit: str
    get: Callable[[PlanetarySystem], Any]
    set: Callable[[PlanetarySystem, Any], PlanetarySystem]
    description: str
    rule: Rule


def _leaf(name: str, unit: str, path: Callable, description: str, rule: Rule) -> Parameter:
    return Parameter(name, unit, path, lambda s, v: eqx.tree_at(path, s, v), description, rule)


def _planet_one(name: str, unit: str, get_array: Callable, description: str, rule: Rule = "any") -> Parameter:
    # Planet 1's entry (its first harmonic, for a mesh-error table) of a per-planet field;
    # a scalar field (the same for every planet) is the value itself. The other planets keep theirs.
    def get(s):
        value = jnp.asarray(get_array(s))
        return value[(0,) * value.ndim]

    def set_(s, v):
        value = jnp.asarray(get_array(s))
        new = v if value.ndim == 0 else value.at[(0,) * value.ndim].set(v)
        return eqx.tree_at(get_array, s, new)

    return Parameter(name, unit, get, set_, description, rule)


def _face_width() -> Parameter:
    def set_(s, v):
        return eqx.tree_at(
            lambda s: (s.gears.sun.face_width, s.gears.planet.face_width, s.gears.ring.face_width),
            s,
            (v, v, v),
        )

    return Parameter(
        "face_width",
        "m",
        lambda s: s.gears.planet.face_width,
        set_,
        "face width B of all three gears",
        "positive",
    )


_ENTRIES = (
    _leaf(
        "sleeve_thickness",
        "m",
        lambda s: s.ring_structure.sleeve_thickness,
        "wall thickness t of the thin-walled sleeve",
        "positive",
    ),
    _leaf(
        "sleeve_height",
        "m",
        lambda s: s.ring_structure.sleeve_height,
        "axial height H of the sleeve",
        "positive",
    ),
    _face_width(),
    _leaf("youngs_modulus", "Pa", lambda s: s.material.youngs_modulus, "Young's modulus", "positive"),
    _leaf("input_speed", "rad/s", lambda s: s.operating.input_speed, "sun speed", "positive"),
    _leaf("input_torque", "N m", lambda s: s.operating.input_torque, "torque on the sun", "positive"),
    _leaf(
        "mesh_damping_ratio",
        "-",
        lambda s: s.dynamics.mesh_damping_ratio,
        "mesh damping ratio",
        "nonnegative",
    ),
    _leaf(
        "support_damping_ratio",
        "-",
        lambda s: s.dynamics.support_damping_ratio,
        "support and bearing damping ratio",
        "nonnegative",
    ),
    _leaf(
        "planet_bearing_stiffness",
        "N/m",
        lambda s: s.dynamics.planet.bearing_stiffness,
        "planet bearing stiffness",
        "positive",
    ),
    _leaf(
        "sun_support_stiffness",
        "N/m",
        lambda s: s.dynamics.sun.support_stiffness,
        "sun radial support stiffness",
        "nonnegative",
    ),
    _leaf(
        "ring_support_stiffness",
        "N/m",
        lambda s: s.dynamics.ring.support_stiffness,
        "ring radial support stiffness",
        "nonnegative",
    ),
    _leaf(
        "carrier_support_stiffness",
        "N/m",
        lambda s: s.dynamics.carrier.support_stiffness,
        "carrier radial support stiffness",
        "nonnegative",
    ),
    _planet_one(
        "sun_mesh_error",
        "m",
        lambda s: s.errors.sun_mesh_error,
        "sun-planet comprehensive mesh error amplitude (planet 1's first harmonic where per planet)",
        "nonnegative",
    ),
    _planet_one(
        "ring_mesh_error",
        "m",
        lambda s: s.errors.ring_mesh_error,
        "ring-planet comprehensive mesh error amplitude (planet 1's first harmonic where per planet)",
        "nonnegative",
    ),
    _planet_one(
        "pin_tangential_error",
        "m",
        lambda s: s.errors.pin_tangential,
        "planet 1's tangential pin-hole position error",
    ),
    _planet_one(
        "pin_radial_error", "m", lambda s: s.errors.pin_radial, "planet 1's radial pin-hole position error"
    ),
    _leaf("sun_eccentricity", "m", lambda s: s.errors.sun_eccentricity, "sun run-out", "nonnegative"),
    _planet_one(
        "planet_eccentricity",
        "m",
        lambda s: s.errors.planet_eccentricity,
        "planet run-out (planet 1's where per planet)",
        "nonnegative",
    ),
    _leaf("ring_eccentricity", "m", lambda s: s.errors.ring_eccentricity, "ring run-out", "nonnegative"),
    _leaf(
        "carrier_eccentricity",
        "m",
        lambda s: s.errors.carrier_eccentricity,
        "offset of the pin circle from the carrier axis",
        "nonnegative",
    ),
    _planet_one(
        "tooth_thickness_error",
        "m",
        lambda s: s.errors.tooth_thickness_error,
        "planet tooth-thickness deviation (planet 1's where per planet)",
    ),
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
    for name, value in values.items():
        parameter(name)
        if _is_concrete(value):
            check_value(name, value)
        else:
            concrete = False
    for name, value in values.items():
        system = replace_value(system, name, value)
    if concrete:
        validate(system)
    return system


def _is_concrete(value) -> bool:
    try:
        float(value)
    except Exception:  # a tracer: checked where it is consumed
        return False
    return True


def replace_value(system: PlanetarySystem, name: str, value) -> PlanetarySystem:
    """`system` with the named parameter set to `value` (may be traced; not checked)."""
    entry = parameter(name)
    value = jnp.asarray(value, dtype=jnp.result_type(entry.get(system)))
    return entry.set(system, value)


def replace_values(system: PlanetarySystem, names: Sequence[str], values) -> PlanetarySystem:
    """`system` with `names[i]` set to `values[i]` (a 1-D array, may be traced; not checked)."""
    for i, name in enumerate(names):
        system = replace_value(system, name, values[i])
    return system


def check_value(name: str, value) -> None:
    """ValueError naming the parameter, its value and the rule, for an invalid concrete value."""
    rule = parameter(name).rule
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name}={v!r} is invalid: it must be finite.")
    if rule == "positive" and not v > 0:
        raise ValueError(f"{name}={v!r} is invalid: it must be > 0.")
    if rule == "nonnegative" and not v >= 0:
        raise ValueError(f"{name}={v!r} is invalid: it must be >= 0.")


def validate(system: PlanetarySystem) -> None:
    """Re-run the construction checks of every module in `system` (concrete values); ValueError if any fails."""

    def walk(node):
        if isinstance(node, eqx.Module):
            for field in dataclasses.fields(node):
                walk(getattr(node, field.name))
            check = getattr(type(node), "__check_init__", None)
            if check is not None:
                check(node)

    walk(system)
