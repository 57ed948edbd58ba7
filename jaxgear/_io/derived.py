"""What a planetary design file may leave out, and how it is filled in.

A stage runs from its gear data alone (teeth, module, pressure angle, face width,
shifts, the ring's outer radius, the sleeve, torque and speed). What is left out is
filled in, and every value so filled is reported (`jaxgear run` prints them):

- **Masses and inertias, from the geometry and the material's density** $\\rho$ (face width
  $b$, pitch radius $r$, base radius $r_b$):
    - sun and planet: a solid blank from the bore $r_i$ to the pitch circle (the teeth are
      half tooth, half space), $m = \\rho\\pi(r^2 - r_i^2)b$, $I = m(r^2 + r_i^2)/2$;
    - ring: the rim from the pitch circle to its outer radius $r_o$,
      $m = \\rho\\pi(r_o^2 - r^2)b$, $I = m(r_o^2 + r^2)/2$ (the sleeve is the ring
      structure's, not the member's);
    - carrier (no geometry in the file): as heavy as the planets it carries, $m = N m_p$,
      its mass at the centre distance $a$, $I = m a^2$ (a placeholder of the right order:
      give the carrier's own values where known);
    - the rotational masses are $I / r_b^2$ ($I / a^2$ for the carrier).
- **Bore radii** of sun and planet: half the root radius.
- **Stiffnesses and damping, the paper preset's** (`jaxgear.paper_system`): `DEFAULTS`.
- **Material**: steel (206 GPa, 0.3, 7850 kg/m^3).
"""

import math
from typing import Any

#: The stated defaults of a planetary design file's support, bearing, damping and material
#: keys, `(section, key without unit): value (SI)`: the paper preset's stage and steel.
DEFAULTS: dict[tuple[str, str], float] = {
    ("stage", "mesh_damping_ratio"): 0.07,
    ("stage", "support_damping_ratio"): 0.05,
    ("material", "youngs_modulus"): 206e9,
    ("material", "poisson_ratio"): 0.3,
    ("sun", "support_stiffness"): 1e8,
    ("sun", "torsional_stiffness"): 1e8,
    ("planet", "bearing_stiffness"): 4.5e7,
    ("ring", "support_stiffness"): 5e9,
    ("ring", "torsional_stiffness"): 0.0,
    ("carrier", "support_stiffness"): 1e8,
    ("carrier", "torsional_stiffness"): 0.0,
}

#: The fraction of the root radius a left-out bore radius takes.
BORE_FRACTION = 0.5


def _value(values: dict, target: str, attr: str, default: float | None = None) -> float:
    v = values.get(target, {}).get(attr, default)
    return float(v) if v is not None else math.nan


def derive_bores(values: dict[str, dict[str, Any]], derived: dict[str, float]) -> None:
    """Fill the sun's and planet's bore radii (`rim_radius`, m) where the file leaves them out.

    `values`: the file's values by target and argument (SI); `derived` receives each value
    filled in, by file key, in that key's unit (mm here, kg for the masses).
    """
    for name in ("sun", "planet"):
        gear = values.setdefault(f"{name}_gear", {})
        if "rim_radius" in gear:
            continue
        m, z = _value(values, f"{name}_gear", "module"), _value(values, f"{name}_gear", "n_teeth")
        h_f = _value(values, f"{name}_gear", "dedendum_coefficient", 1.25)
        x = _value(values, f"{name}_gear", "profile_shift", 0.0)
        root = m * (z / 2 - h_f + x)
        if root > 0:  # else the gear's own checks name the bad module or tooth count
            gear["rim_radius"] = BORE_FRACTION * root
            derived[f"[{name}] bore_radius_mm"] = gear["rim_radius"] * 1e3


def derive_masses(
    values: dict[str, dict[str, Any]], gears, density: float, derived: dict[str, float]
) -> None:
    """Fill each member's mass and rotational mass (kg) where the file leaves them out (module docstring)."""

    def blank(r_in: float, r_out: float, width: float) -> tuple[float, float]:
        mass = density * math.pi * (r_out**2 - r_in**2) * width
        return mass, mass * (r_out**2 + r_in**2) / 2

    sun, planet, ring = gears.sun, gears.planet, gears.ring
    bodies = {
        "sun": (
            blank(float(sun.rim_radius), float(sun.pitch_radius), float(sun.face_width)),
            sun.base_radius,
        ),
        "planet": (
            blank(float(planet.rim_radius), float(planet.pitch_radius), float(planet.face_width)),
            planet.base_radius,
        ),
        "ring": (
            blank(float(ring.pitch_radius), float(ring.rim_radius), float(ring.face_width)),
            ring.base_radius,
        ),
    }
    for name, ((mass, inertia), radius) in bodies.items():
        member = values.setdefault(f"{name}_member", {})
        if "mass" not in member:
            member["mass"] = mass
            derived[f"[{name}] mass_kg"] = mass
        if "rotational_mass" not in member:
            member["rotational_mass"] = inertia / float(radius) ** 2
            derived[f"[{name}] rotational_mass_kg"] = member["rotational_mass"]
    carrier = values.setdefault("carrier_member", {})
    if "mass" not in carrier:
        carrier["mass"] = gears.n_planets * float(values["planet_member"]["mass"])
        derived["[carrier] mass_kg"] = carrier["mass"]
    if "rotational_mass" not in carrier:
        carrier["rotational_mass"] = float(carrier["mass"])  # I = m a^2, over a^2
        derived["[carrier] rotational_mass_kg"] = carrier["rotational_mass"]
