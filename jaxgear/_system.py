"""Parameter sets of a planetary stage, and the paper preset.

`PlanetarySystem` is the one object every jaxgear function takes. Its
continuous values are float leaves (traced, differentiable, vmappable);
tooth counts, planet and bolt counts and the quadrature order are static.
"""

import dataclasses
import math

import equinox as eqx

from ._geometry import PlanetaryGears, SpurGear
from ._material import Material, steel
from ._ring import RingStructure, check_sleeve_fits


class PlanetarySystem(eqx.Module):
    """A planetary stage with a flexible (sleeve-supported) ring gear.

    **Arguments:**

    - `gears`: the `PlanetaryGears` (sun, planet, ring, number of planets).
    - `material`: the gears' and ring's `Material`.
    - `ring_structure`: the `RingStructure` (sleeve and bolts).
    - `quadrature_order`: Gauss–Legendre points per tooth segment (static).
    """

    gears: PlanetaryGears
    material: Material
    ring_structure: RingStructure
    quadrature_order: int = eqx.field(static=True, default=16)

    def __check_init__(self):
        check_sleeve_fits(self.gears.ring, self.ring_structure)
        if not isinstance(self.quadrature_order, int) or self.quadrature_order < 2:
            raise ValueError(
                f"quadrature_order={self.quadrature_order!r} is invalid: it must be an int >= 2."
            )

    @property
    def n_planets(self) -> int:
        return self.gears.n_planets


@dataclasses.dataclass(frozen=True)
class Assumption:
    """One value of the paper preset that Zhao et al. (2019) Table I does not give."""

    name: str
    value: float
    unit: str
    reason: str


# Every value of the paper preset that Table I does not give, with its reason.
# This table is the one place they live; `paper_system` reads it.
PAPER_ASSUMPTIONS: tuple[Assumption, ...] = (
    Assumption("n_planets", 3, "-",
               "Not stated. Three planets is the usual count for this ratio; (48+162)/3 = 70 assembles "
               "and it leaves a 112 mm gap between planet tips. N = 5, 6, 7 also assemble."),
    Assumption("youngs_modulus", 206e9, "Pa", "Through-hardened gear steel (the paper gives no material)."),
    Assumption("poisson_ratio", 0.3, "-", "Gear steels have 0.28-0.30; 0.3 as in ISO 6336."),
    Assumption("density", 7850.0, "kg/m^3", "Carbon and alloy steels (not used by the stiffness)."),
    Assumption("fillet_radius_coefficient", 0.25, "-",
               "ISO 53 basic rack profile C (h_fP = 1.25 m, rho_fP = 0.25 m). With profile A "
               "(rho_fP = 0.38 m) the ring's tip would reach 0.13 mm below the planet's form circle "
               "(fillet interference), which jaxgear refuses."),
    Assumption("sun_bore_radius", 35e-3, "m",
               "Sun on a 70 mm input shaft; h_f = r_f / r_int = 2.27, inside the range of Sainsot's fit."),
    Assumption("planet_bore_radius", 50e-3, "m",
               "Planet bearing seat of 100 mm; h_f = 1.91."),
    Assumption("ring_rim_thickness", 21e-3, "m",
               "Rim from root circle to outer radius, 6 m. Backup ratio h_r/h_t = 2.67 (> 1.2, AGMA "
               "2001's limit for a rim that does not weaken the tooth) and thick enough to carry the "
               "paper's thickest sleeve (18 mm)."),
    Assumption("sleeve_thickness", 6e-3, "m", "Table II's first row (the paper studies 3-18 mm)."),
    Assumption("n_bolts", 24, "-",
               "Not stated. 24 bolts on the ~0.64 m bolt circle give an 84 mm bolt pitch, about 5-7 "
               "bolt diameters (M12-M16), a usual flange spacing; a multiple of 3 so that every planet "
               "sees the same bolt pattern."),
)


def _assumption(name: str) -> float:
    for a in PAPER_ASSUMPTIONS:
        if a.name == name:
            return a.value
    raise KeyError(name)


_PAPER_OVERRIDES = (
    "face_width", "module", "pressure_angle", "n_planets", "sleeve_thickness", "sleeve_height",
    "n_bolts", "rim_thickness", "youngs_modulus", "poisson_ratio", "quadrature_order",
)


def paper_system(**overrides) -> PlanetarySystem:
    """The planetary stage of Zhao, Shen, Shang & Li (PNTIM 2019), Table I.

    From Table I: $z_s = 48$, $z_p = 57$, $z_r = 162$, $m$ = 3.5 mm,
    $\\alpha_0$ = 20°, $B$ = 88 mm, sleeve height $H$ = 66 mm. Every other value
    comes from `PAPER_ASSUMPTIONS`, each with its reason.

    **Arguments:** keyword overrides, SI units (traced values pass through, so
    `jax.grad` of a function of `paper_system(face_width=b)` works):
    `face_width` (all three gears), `module`, `pressure_angle` (rad),
    `n_planets`, `sleeve_thickness`, `sleeve_height`, `n_bolts`,
    `rim_thickness`, `youngs_modulus`, `poisson_ratio`, `quadrature_order`.
    The sun and planet bores scale with the module (the Sainsot ratio
    $h_f = r_f/r_{int}$ stays fixed); the ring rim keeps its thickness.
    """
    unknown = set(overrides) - set(_PAPER_OVERRIDES)
    if unknown:
        raise ValueError(
            f"paper_system got unknown override(s) {sorted(unknown)}; allowed: {list(_PAPER_OVERRIDES)}."
        )
    o = overrides.get
    m = o("module", 3.5e-3)
    alpha = o("pressure_angle", math.radians(20.0))
    b = o("face_width", 88e-3)
    fillet = _assumption("fillet_radius_coefficient")
    zs, zp, zr = 48, 57, 162
    rim_t = o("rim_thickness", _assumption("ring_rim_thickness"))
    # The ring rim's outer radius follows the module so that module overrides keep the rim.
    ring_root = 0.5 * m * zr + 1.25 * m
    common = dict(module=m, pressure_angle=alpha, face_width=b, fillet_radius_coefficient=fillet)
    sun = SpurGear(zs, rim_radius=_assumption("sun_bore_radius") * m / 3.5e-3, **common)
    planet = SpurGear(zp, rim_radius=_assumption("planet_bore_radius") * m / 3.5e-3, **common)
    ring = SpurGear(zr, rim_radius=ring_root + rim_t, internal=True, **common)
    gears = PlanetaryGears(sun, planet, ring, n_planets=o("n_planets", int(_assumption("n_planets"))))
    material = Material(
        youngs_modulus=o("youngs_modulus", _assumption("youngs_modulus")),
        poisson_ratio=o("poisson_ratio", _assumption("poisson_ratio")),
        density=_assumption("density"),
    )
    structure = RingStructure(
        sleeve_thickness=o("sleeve_thickness", _assumption("sleeve_thickness")),
        sleeve_height=o("sleeve_height", 66e-3),
        n_bolts=o("n_bolts", int(_assumption("n_bolts"))),
    )
    return PlanetarySystem(gears, material, structure, quadrature_order=o("quadrature_order", 16))


__all__ = ["PAPER_ASSUMPTIONS", "Assumption", "PlanetarySystem", "paper_system", "steel"]
