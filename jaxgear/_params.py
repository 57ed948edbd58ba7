"""Named continuous design parameters of a `PlanetarySystem`: read, replace, validate.

The sensitivity, sweep and design tools address a parameter by name (e.g.
`"sleeve_thickness"`); each name maps to one float leaf of the system (or,
for `face_width`, the common face width of the three gears), in SI units.
Replacing goes through `eqx.tree_at`, so traced values pass through and
`jax.grad` / `jax.vmap` see the parameter; `validate` re-runs every
module's construction checks on a concrete system.
"""

import dataclasses

import equinox as eqx
import jax.numpy as jnp


def _leaf(path):
    return path, None


def _planet_one(get_array):
    # Planet 1's entry of a per-planet array.
    def get(s):
        return get_array(s)[0]

    def set_(s, v):
        return eqx.tree_at(get_array, s, get_array(s).at[0].set(v))

    return get, set_


def _gears_face_width():
    paths = (lambda s: s.gears.sun.face_width, lambda s: s.gears.planet.face_width,
             lambda s: s.gears.ring.face_width)

    def get(s):
        return s.gears.planet.face_width

    def set_(s, v):
        return eqx.tree_at(lambda s: tuple(p(s) for p in paths), s, (v, v, v))

    return get, set_


# name: (getter, setter or None for a plain leaf, unit, rule, description)
PARAMETERS = {
    "sleeve_thickness": (lambda s: s.ring_structure.sleeve_thickness, None, "m", "positive",
                         "wall thickness t of the thin-walled sleeve"),
    "sleeve_height": (lambda s: s.ring_structure.sleeve_height, None, "m", "positive",
                      "axial height H of the sleeve"),
    "face_width": (*_gears_face_width(), "m", "positive", "face width B of all three gears"),
    "youngs_modulus": (lambda s: s.material.youngs_modulus, None, "Pa", "positive", "Young's modulus"),
    "input_speed": (lambda s: s.operating.input_speed, None, "rad/s", "positive", "sun speed"),
    "input_torque": (lambda s: s.operating.input_torque, None, "N m", "positive", "torque on the sun"),
    "mesh_damping_ratio": (lambda s: s.dynamics.mesh_damping_ratio, None, "-", "nonnegative",
                           "mesh damping ratio"),
    "support_damping_ratio": (lambda s: s.dynamics.support_damping_ratio, None, "-", "nonnegative",
                              "support and bearing damping ratio"),
    "planet_bearing_stiffness": (lambda s: s.dynamics.planet.bearing_stiffness, None, "N/m", "positive",
                                 "planet bearing stiffness"),
    "sun_support_stiffness": (lambda s: s.dynamics.sun.support_stiffness, None, "N/m", "nonnegative",
                              "sun radial support stiffness"),
    "ring_support_stiffness": (lambda s: s.dynamics.ring.support_stiffness, None, "N/m", "nonnegative",
                               "ring radial support stiffness"),
    "carrier_support_stiffness": (lambda s: s.dynamics.carrier.support_stiffness, None, "N/m", "nonnegative",
                                  "carrier radial support stiffness"),
    "sun_mesh_error": (lambda s: s.errors.sun_mesh_error, None, "m", "nonnegative",
                       "sun-planet comprehensive mesh error amplitude"),
    "ring_mesh_error": (lambda s: s.errors.ring_mesh_error, None, "m", "nonnegative",
                        "ring-planet comprehensive mesh error amplitude"),
    "pin_tangential_error": (*_planet_one(lambda s: s.errors.pin_tangential), "m", "any",
                             "planet 1's tangential pin-hole position error"),
    "pin_radial_error": (*_planet_one(lambda s: s.errors.pin_radial), "m", "any",
                         "planet 1's radial pin-hole position error"),
    "sun_eccentricity": (lambda s: s.errors.sun_eccentricity, None, "m", "nonnegative",
                         "sun run-out"),
}


def _entry(name: str):
    if name not in PARAMETERS:
        raise ValueError(f"parameter {name!r} is invalid: it must be one of {sorted(PARAMETERS)}.")
    return PARAMETERS[name]


def get_parameter(system, name: str):
    """The value of the named parameter in `system` (SI units, see `PARAMETERS`)."""
    return _entry(name)[0](system)


def set_parameter(system, name: str, value):
    """`system` with the named parameter replaced by `value` (may be traced)."""
    get, set_ = _entry(name)[:2]
    value = jnp.asarray(value, dtype=jnp.result_type(get(system)))
    if set_ is None:
        return eqx.tree_at(get, system, value)
    return set_(system, value)


def set_parameters(system, names, values):
    """`system` with `names[i]` replaced by `values[i]`."""
    for i, name in enumerate(names):
        system = set_parameter(system, name, values[i])
    return system


def check_value(name: str, value: float) -> None:
    """ValueError naming the parameter, its value and the rule, for an invalid concrete value."""
    rule = _entry(name)[3]
    v = float(value)
    if not jnp.isfinite(v):
        raise ValueError(f"{name}={v!r} is invalid: it must be finite.")
    if rule == "positive" and not v > 0:
        raise ValueError(f"{name}={v!r} is invalid: it must be > 0.")
    if rule == "nonnegative" and not v >= 0:
        raise ValueError(f"{name}={v!r} is invalid: it must be >= 0.")


def validate(system) -> None:
    """Re-run the construction checks of every module in `system` (concrete values); ValueError if any fails."""

    def walk(node):
        if isinstance(node, eqx.Module):
            for field in dataclasses.fields(node):
                walk(getattr(node, field.name))
            check = getattr(type(node), "__check_init__", None)
            if check is not None:
                check(node)

    walk(system)
