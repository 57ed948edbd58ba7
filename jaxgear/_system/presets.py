"""Presets: the paper's stage (Zhao et al. 2019, Table I plus stated assumptions) and Lin & Parker (1999)."""

import math
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from .._core.checks import namespace
from .._gears.gear import SpurGear
from .._gears.material import Material
from .._gears.planetary import PlanetaryGears
from .._gears.tooth import ToothModel
from .._ring.structure import RingStructure
from .errors import ErrorModel
from .lumped_stage import LumpedStage
from .members import CentralMember, OperatingPoint, PlanetMember, StageDynamics
from .system import PlanetarySystem


class Assumption(NamedTuple):
    """One value of the paper preset that Zhao et al. (2019) Table I does not give.

    **Fields:** `name`; `value` (SI, in `unit`); `unit`; `reason`.
    """

    name: str
    value: float | int
    unit: str
    reason: str


# Every value of the paper preset that Table I does not give, with its reason.
# This table is the one place they live; `paper_system` reads it.
PAPER_ASSUMPTIONS: tuple[Assumption, ...] = (
    Assumption(
        "n_planets",
        3,
        "-",
        "Not stated. Three planets is the usual count for this ratio; (48+162)/3 = 70 assembles "
        "and it leaves a 112 mm gap between planet tips. N = 5, 6, 7 also assemble.",
    ),
    Assumption("youngs_modulus", 206e9, "Pa", "Through-hardened gear steel (the paper gives no material)."),
    Assumption("poisson_ratio", 0.3, "-", "Gear steels have 0.28-0.30; 0.3 as in ISO 6336."),
    Assumption("density", 7850.0, "kg/m^3", "Carbon and alloy steels (not used by the stiffness)."),
    Assumption(
        "fillet_radius_coefficient",
        0.25,
        "-",
        "ISO 53 basic rack profile C (h_fP = 1.25 m, rho_fP = 0.25 m). With profile A "
        "(rho_fP = 0.38 m) the ring's tip would reach 0.13 mm below the planet's form circle "
        "(fillet interference), which jaxgear refuses.",
    ),
    Assumption(
        "sun_bore_radius",
        35e-3,
        "m",
        "Sun on a 70 mm input shaft; h_f = r_f / r_int = 2.27, inside the range of Sainsot's fit.",
    ),
    Assumption("planet_bore_radius", 50e-3, "m", "Planet bearing seat of 100 mm; h_f = 1.91."),
    Assumption(
        "ring_rim_thickness",
        21e-3,
        "m",
        "Rim from root circle to outer radius, 6 m. Backup ratio h_r/h_t = 2.67 (> 1.2, AGMA "
        "2001's limit for a rim that does not weaken the tooth) and thick enough to carry the "
        "paper's thickest sleeve (18 mm).",
    ),
    Assumption("sleeve_thickness", 6e-3, "m", "Table II's first row (the paper studies 3-18 mm)."),
    Assumption(
        "ring_rotation",
        0.0,
        "-",
        "Table I gives the ring 0 torsional stiffness and the paper holds it by bolts: its rotation "
        "is removed from the model (held), its translation rides on the 5e9 N/m support.",
    ),
    Assumption(
        "ring_rotational_mass",
        30.618,
        "kg",
        "Table I gives no ring inertia; unused while the ring's rotation is held (set to its mass).",
    ),
    Assumption(
        "mesh_damping_ratio",
        0.07,
        "-",
        "Not stated. Measured mesh damping ratios of spur gears lie in 0.03-0.17 (Li & Kahraman); "
        "0.07 is a common mid value.",
    ),
    Assumption(
        "support_damping_ratio",
        0.05,
        "-",
        "Not stated. Rolling-bearing supports, a few per cent of critical.",
    ),
    Assumption(
        "input_speed",
        1500 * 2 * math.pi / 60,
        "rad/s",
        "Not stated. The stage is driven by a motor (paper Fig. 1a); 1500 rpm is a 4-pole motor "
        "at 50 Hz. Mesh frequency 925 Hz.",
    ),
    Assumption(
        "input_torque",
        3000.0,
        "N m",
        "Not stated. 3000 N m on the sun (471 kW at 1500 rpm, a helicopter-class stage): 12.7 kN "
        "tangential load per sun mesh, 143 N/mm of face width, 7 um static sun-mesh deflection.",
    ),
    Assumption(
        "pin_tangential",
        20e-6,
        "m",
        "Not stated. A 20 um tangential pin-hole position error on planet 1 (carrier position "
        "tolerances are 10-30 um); the other planets exact. Table II's unequal sharing needs an "
        "asymmetry; this is the usual one (Bodas & Kahraman 2004).",
    ),
    Assumption(
        "mesh_error",
        2e-6,
        "m",
        "Not stated. Comprehensive mesh error amplitude of both meshes, at mesh frequency, each "
        "planet with its own mesh phase; 2 um keeps the teeth in contact at the preset load "
        "(static sun-mesh deflection 7 um).",
    ),
    Assumption(
        "n_bolts",
        24,
        "-",
        "Not stated. 24 bolts on the ~0.64 m bolt circle give an 84 mm bolt pitch, about 5-7 "
        "bolt diameters (M12-M16), a usual flange spacing; a multiple of 3 so that every planet "
        "sees the same bolt pattern.",
    ),
)


def _assumption(name: str) -> float | int:
    for a in PAPER_ASSUMPTIONS:
        if a.name == name:
            return a.value
    raise KeyError(name)


_PAPER_OVERRIDES = (
    "ring_model",
    "tooth_model",
    "face_width",
    "module",
    "pressure_angle",
    "n_planets",
    "sleeve_thickness",
    "sleeve_height",
    "n_bolts",
    "rim_thickness",
    "youngs_modulus",
    "poisson_ratio",
    "quadrature_order",
    "errors",
    "input_torque",
    "input_speed",
    "mesh_damping_ratio",
    "support_damping_ratio",
    "pin_tangential",
    "mesh_error",
    "bolt_phase",
    "planet_bearing_stiffness",
)


def paper_system(**overrides) -> PlanetarySystem:
    """The planetary stage of Zhao, Shen, Shang & Li (PNTIM 2019), Table I.

    From Table I: $z_s = 48$, $z_p = 57$, $z_r = 162$, $m$ = 3.5 mm,
    $\\alpha_0$ = 20°, $B$ = 88 mm, sleeve height $H$ = 66 mm. Every other value
    comes from `PAPER_ASSUMPTIONS`, each with its reason.

    **Arguments:** keyword overrides, SI units (traced values pass through, so
    `jax.grad` of a function of `paper_system(face_width=b)` works):

    - `face_width` (all three gears), `module`, `pressure_angle` (rad);
    - `n_planets`, `n_bolts`, `quadrature_order` (static integers);
    - `sleeve_thickness`, `sleeve_height`, `rim_thickness` (m);
    - `youngs_modulus` (Pa), `poisson_ratio`;
    - `input_torque` (N·m), `input_speed` (rad/s);
    - `mesh_damping_ratio`, `support_damping_ratio`, `planet_bearing_stiffness` (N/m);
    - `pin_tangential` (planet 1, m), `mesh_error` (both meshes, m), `bolt_phase` (rad);
    - `errors`: `False` zeroes every error, an `ErrorModel` replaces them;
    - `ring_model`: the flexible ring's model, `"solid"` (default, validated against
      the 3-D finite-element reference) or `"paper"` (the paper's in-plane rings, with
      which the paper's own numbers were computed);
    - `tooth_model`: a `ToothModel`; default `ToothModel()`, the tooth as cut
      (trochoidal fillet) in plane strain (B = 25 m here), validated against the 2-D
      finite-element tooth; `ToothModel("involute", "stress")` is the paper's
      sources' simplification (involute to the root circle, plane stress).

    The sun and planet bores scale with the module (the Sainsot ratio
    $h_f = r_f/r_{int}$ stays fixed); the ring rim keeps its thickness.

    **Returns:** a `PlanetarySystem`.

    **Raises:** `ValueError` for an unknown override or an invalid value.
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

    def gear(z, rim_radius, internal=False):
        return SpurGear(
            z,
            module=m,
            pressure_angle=alpha,
            face_width=b,
            rim_radius=rim_radius,
            internal=internal,
            fillet_radius_coefficient=fillet,
        )

    sun = gear(zs, _assumption("sun_bore_radius") * m / 3.5e-3)
    planet = gear(zp, _assumption("planet_bore_radius") * m / 3.5e-3)
    ring = gear(zr, ring_root + rim_t, internal=True)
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
        model=o("ring_model", "solid"),
    )
    n_p = gears.n_planets
    a = gears.center_distance
    rbs, rbp = sun.base_radius, planet.base_radius
    k_p = o("planet_bearing_stiffness", 4.5e7)
    dynamics = StageDynamics(
        # Table I: masses (kg), inertias (kg m^2) as I / r^2, support and torsional stiffness (N/m).
        sun=CentralMember(9.503, 0.056 / rbs**2, 1e8, 1e8),
        ring=CentralMember(30.618, _assumption("ring_rotational_mass"), 5e9, 0.0),
        carrier=CentralMember(10.749, 0.392 / a**2, 1e8, 0.0),
        planet=PlanetMember(8.835, 0.063 / rbp**2, k_p),
        mesh_damping_ratio=o("mesh_damping_ratio", _assumption("mesh_damping_ratio")),
        support_damping_ratio=o("support_damping_ratio", _assumption("support_damping_ratio")),
        ring_rotation_held=True,
    )
    operating = OperatingPoint(
        input_speed=o("input_speed", _assumption("input_speed")),
        input_torque=o("input_torque", _assumption("input_torque")),
    )
    errors = o("errors", True)
    if errors is False:
        errors = ErrorModel.none(n_p)
    elif errors is True:
        e_mesh = o("mesh_error", _assumption("mesh_error"))
        pin = np.zeros(n_p)
        pin_t = o("pin_tangential", _assumption("pin_tangential"))
        if namespace(pin_t) is np:  # host numbers: no JAX operation
            pin_t = np.where(np.arange(n_p) == 0, pin_t, pin).astype(pin.dtype)
        else:
            pin_t = jnp.asarray(pin).at[0].set(pin_t)
        errors = ErrorModel(e_mesh, e_mesh, 0.0, 0.0, np.zeros(n_p), pin_t)
    elif not isinstance(errors, ErrorModel):
        raise ValueError(f"errors={errors!r} is invalid: it must be True, False or an ErrorModel.")
    return PlanetarySystem(
        gears,
        material,
        structure,
        dynamics,
        operating,
        errors,
        bolt_phase=o("bolt_phase", 0.0),
        quadrature_order=o("quadrature_order", 16),
        tooth_model=o("tooth_model", ToothModel()),
    )


def lin_parker_1999(n_planets: int = 3) -> LumpedStage:
    """The example system of Lin & Parker (1999), `docs/validation.md` A.

    Constant mesh stiffnesses $k_{sp} = k_{rp}$ = 5e8 N/m, pressure angles 24.6°,
    carrier at rest, equally spaced identical planets; ring rotation on a
    1e9 N/m torsional spring.
    """
    dyn = StageDynamics(
        sun=CentralMember(0.40, 0.39, 1e8, 0.0),
        ring=CentralMember(2.35, 3.00, 1e8, 1e9),
        carrier=CentralMember(5.43, 6.29, 1e8, 0.0),
        planet=PlanetMember(0.66, 0.61, 1e8),
        mesh_damping_ratio=0.0,
        support_damping_ratio=0.0,
        ring_rotation_held=False,
    )
    alpha = math.radians(24.6)
    return LumpedStage(dyn, 5e8, 5e8, alpha, alpha, n_planets)
