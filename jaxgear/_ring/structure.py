"""Flexible ring gear: toothed rim plus thin-walled sleeve on bolts (paper §III.B).

The ring gear is held to the housing by `n_bolts` equally spaced bolts
through a thin-walled sleeve. After the paper (and Kahraman, Ligata & Singh
2010 for the rim), the structure is two curved Timoshenko rings of the same
outer radius $R_o$, both bolted at the same angles ($u = w = 0$, rotation
free):

- the toothed rim, radial thickness $h_r = R_o - r_f$ (root to outer
  radius), axial width $B$ (the face width), centroidal radius
  $R_1 = r_f + h_r/2$, loaded by the radial and tangential components of the
  mesh force and the moment $m_{01}$ they make about its centroid $O_1$;
- the sleeve, wall thickness $t$, axial height $H$, centroidal radius
  $R_2 = R_o - t/2$, loaded by the moment $m_{02}$ of the mesh force about
  its centroid $O_2$ (the paper neglects the sleeve's translations under
  $F_r, F_t$, carried by the rim).

Geometry of one loaded ring tooth (the paper's Fig. 6), tooth centre line
along $e_r$ at angle $\\theta$ from bolt 0, contact at the pitch point A::

                 e_r (outward)
                  ^
                  |      O2  sleeve centroid, radius R2 = R_o - t/2
       R_o  ------+------------------------------------ outer radius (shared)
                  |      O1  rim centroid,    radius R1 = r_f + h_r/2
       r_f  ------+--------------  root circle (ring tooth root)
                  |\\
                  | \\  ring tooth (thickens towards its root)
                  B  A  contact point, radius r_A = r (pitch), A off the
                  |  .\\    centre line by |AB| = r_A sin(beta_A)
                  |    \\  F: mesh force on the ring, along the line of
                  |         action, at alpha_A + beta_A to e_t
                  O  ring centre

    F_r = F sin(alpha_A + beta_A),  F_t = -F cos(alpha_A + beta_A)
    |O1B| = R1 - r_A cos(beta_A),   |O2B| = R2 - r_A cos(beta_A)
    m01 = F_t |O1B| - F_r |AB| ... written as the cross product (A - O1) x F
    m02 = (A - O2) x F

Here $\\alpha_A$ is the involute pressure angle at A and $\\beta_A$ the ring
tooth's angular half-thickness there. The teeth themselves are rigid in this
part (their compliance is the energy method's). The contact-point deflection
along the line of action, per unit mesh force, is the work-conjugate
quadratic form
$\\delta_r/F = g^\\top C_{rim}(\\theta)\\,g$ with $g = (F_r, F_t, m_{01})/F$ —
that is the paper's $\\delta_r = w\\cos\\theta + u\\sin\\theta + \\varphi_1|O_1A|\\sin\\theta_1$ —
and $\\delta_t/F = (m_{02}/F)^2\\,C_{sleeve,MM}(\\theta)$ ($= \\varphi_2|O_2A|\\sin\\theta_2$),
so $K_{fr} = F/(\\delta_r + \\delta_t)$.

Assumptions, all stated: the load is placed at the pitch point for every
tooth pair (the lever arms change by under 10 % along the path); the
contact point's angle from the nearest bolt is the tooth centre line's; the
two rings are superposed (paper), not coupled; ring mass is not modelled.
"""

import functools
from typing import Literal

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._core.checks import as_float, concrete_values, require_int
from .._core.custom_types import Array
from .._core.schema import POSITIVE, check_fields, declare
from .._gears.gear import SpurGear
from .._gears.material import Material
from . import solid
from .beam import RingSection, bolted_ring_compliance

RING_MODELS = ("solid", "paper")
# The solid model's section mesh (elements across the rim below the sleeve wall, along the rim,
# along the sleeve); with the default 96 harmonics K_fr is 1.5-2.7 % above the 3-D reference
# and 1.4-1.9 % above this model on a 4x finer mesh with 256 harmonics, for t = 3...18 mm, at
# 0.3 of the cost of a (2, 4, 8) mesh with 128 harmonics (within 1.9 %); docs/validation.md, G.
SECTION_ELEMENTS = (1, 3, 6)
RIGID_FACTOR = 1e4  # a "rigid" part of the solid model: its modulus times this


class RingStructure(eqx.Module):
    """The flexible ring's support: sleeve and bolts (paper Table I, §III.B).

    **Arguments:**

    - `sleeve_thickness`: wall thickness $t$ (m).
    - `sleeve_height`: axial height $H$ (m); Table I gives 66 mm.
    - `n_bolts`: number of equally spaced bolts $n_b \\ge 2$ (static).
    - `shear_coefficient`: Timoshenko $\\kappa$ of both rings (-), paper model only.
    - `flange_thickness`: axial thickness $t_f$ of the sleeve's bolted flange (m); default 12 mm.
    - `bolt_offset`: bolt-circle radius minus the rim's outer radius, $r_b - R_o$ (m);
      default 11.125 mm (the paper stage's 0.64 m bolt circle).
    - `flange_width`: flange outer radius minus $R_o$ (m); default 26.125 mm.
    - `bolt_patch`: side of the square each bolt holds on the flange's far face (m);
      default 14 mm (an M12 bolt head). The paper gives none of the four flange values.
    - `model` (static): `"solid"` (default), the rim, sleeve and flange as one elastic
      solid of revolution over circumferential Fourier harmonics with discrete bolts
      (`jaxgear/_ring/solid.py`; within 2.7 % of the 3-D finite-element reference,
      `docs/validation.md` anchor G), or `"paper"`, the paper's two in-plane rings (§III.B;
      0.04-3x the reference's stiffness for t = 3...18 mm).
    - `n_harmonics` (static): Fourier harmonics of the solid model; default 96.

    The rim's thickness follows from the ring gear: `ring.rim_radius` minus
    its root radius.
    """

    sleeve_thickness: Array = eqx.field(
        converter=as_float, metadata=declare("length", POSITIVE, "wall thickness t of the thin-walled sleeve")
    )
    sleeve_height: Array = eqx.field(
        converter=as_float, metadata=declare("length", POSITIVE, "axial height H of the sleeve")
    )
    n_bolts: int = eqx.field(static=True)
    shear_coefficient: Array = eqx.field(
        converter=as_float,
        default=5.0 / 6.0,
        metadata=declare("one", POSITIVE, "Timoshenko shear coefficient kappa (paper ring model)"),
    )
    flange_thickness: Array = eqx.field(
        converter=as_float,
        default=12e-3,
        metadata=declare("length", POSITIVE, "axial thickness of the sleeve's bolted flange"),
    )
    bolt_offset: Array = eqx.field(
        converter=as_float,
        default=11.125e-3,
        metadata=declare("length", POSITIVE, "bolt-circle radius minus the rim's outer radius"),
    )
    flange_width: Array = eqx.field(
        converter=as_float,
        default=26.125e-3,
        metadata=declare("length", POSITIVE, "flange outer radius minus the rim's outer radius"),
    )
    bolt_patch: Array = eqx.field(
        converter=as_float,
        default=14e-3,
        metadata=declare("length", POSITIVE, "side of the square each bolt holds on the flange"),
    )
    model: Literal["solid", "paper"] = eqx.field(static=True, default="solid")
    n_harmonics: int = eqx.field(static=True, default=96)

    def __check_init__(self):
        check_fields(self)
        require_int("n_bolts", self.n_bolts, 2)
        if self.model not in RING_MODELS:
            raise ValueError(f"model={self.model!r} is invalid: it must be one of {RING_MODELS}.")
        require_int("n_harmonics", self.n_harmonics, 8)
        patch, offset, width = (
            concrete_values(x) for x in (self.bolt_patch, self.bolt_offset, self.flange_width)
        )
        if patch is not None and offset is not None and width is not None:
            if np.any(offset <= 0.5 * patch) or np.any(offset + 0.5 * patch >= width):
                raise ValueError(
                    f"bolt_offset={float(np.max(offset)):.6g} m is invalid: the bolt patch "
                    f"(bolt_patch={float(np.max(patch)):.6g} m) must lie on the flange, "
                    "bolt_patch/2 < bolt_offset < flange_width - bolt_patch/2 "
                    f"(flange_width={float(np.max(width)):.6g} m)."
                )


def check_sleeve_fits(ring_gear: SpurGear, structure: RingStructure) -> None:
    """ValueError unless $0 < t \\le h_r$: the sleeve is a wall of the rim's outer cylinder.

    A thickness equal to $h_r$ up to rounding (a few float64 ulps) is $h_r$: a sleeve as thick as
    the rim is allowed, however the two were computed.
    """
    t = concrete_values(structure.sleeve_thickness)
    h = concrete_values(ring_gear.rim_radius - ring_gear.root_radius)
    if t is None or h is None:
        return
    if np.any((t > h) & ~np.isclose(t, h, rtol=8 * np.finfo(float).eps, atol=0.0)):
        raise ValueError(
            f"sleeve_thickness={float(t):.6g} m is invalid: it must not exceed the rim thickness "
            f"h_r = rim_radius - root_radius = {float(h):.6g} m (the sleeve shares the rim's outer "
            "radius)."
        )


def sleeve_fits_traced(ring_gear: SpurGear, structure: RingStructure) -> RingStructure:
    """`structure`, its sleeve thickness under `eqx.error_if` of `check_sleeve_fits`'s rule (for traced values)."""
    t = structure.sleeve_thickness
    h = ring_gear.rim_radius - ring_gear.root_radius
    bad = jnp.any(t > h * (1.0 + 8 * jnp.finfo(jnp.result_type(t)).eps))
    t = eqx.error_if(
        t,
        bad,
        "sleeve_thickness is invalid: it must not exceed the rim thickness h_r = rim_radius - root_radius "
        "(a traced value broke it).",
    )
    return eqx.tree_at(lambda r: r.sleeve_thickness, structure, t)


def ring_sections(
    ring_gear: SpurGear, material: Material, structure: RingStructure
) -> tuple[RingSection, RingSection]:
    """The rim and sleeve as `RingSection`s (see the module docstring)."""
    r_o = ring_gear.rim_radius
    rf = ring_gear.root_radius
    h_rim = r_o - rf
    t = structure.sleeve_thickness
    rim = RingSection(rf + 0.5 * h_rim, h_rim, ring_gear.face_width, material, structure.shear_coefficient)
    sleeve = RingSection(r_o - 0.5 * t, t, structure.sleeve_height, material, structure.shear_coefficient)
    return rim, sleeve


def mesh_load_vectors(ring_gear: SpurGear, rim: RingSection, sleeve: RingSection) -> tuple[Array, Array]:
    """Unit mesh-force resultants on the rim, $g_1 = (F_r, F_t, m_{01})/F$, and on the sleeve, $m_{02}/F$ (m)."""
    alpha_a = ring_gear.pressure_angle
    r_a = ring_gear.pitch_radius
    beta_a = ring_gear.half_tooth_angle(alpha_a)
    a_x, a_y = r_a * jnp.cos(beta_a), r_a * jnp.sin(beta_a)
    f_r = jnp.sin(alpha_a + beta_a)
    f_t = -jnp.cos(alpha_a + beta_a)
    m01 = (a_x - rim.radius) * f_t - a_y * f_r
    m02 = (a_x - sleeve.radius) * f_t - a_y * f_r
    return jnp.stack([f_r, f_t, m01]), m02


def ring_structural_compliance(
    ring_gear: SpurGear,
    material: Material,
    structure: RingStructure,
    angle,
    *,
    rigid_rim: bool = False,
    rigid_sleeve: bool = False,
    scale: Array | None = None,
) -> Array:
    """Deflection along the line of action per unit mesh force, $1/K_{fr}$ (m/N).

    **Arguments:**

    - `ring_gear` (internal `SpurGear`), `material`, `structure` (`RingStructure`), `angle` of the mesh point from a bolt (rad, any value: periodic with $2\\pi/n_b$).
    - `rigid_rim`, `rigid_sleeve` drop either part (solid model: that part's modulus
      times `RIGID_FACTOR`; the sleeve's includes its flange).
    - `scale`: solid model only, each element's modulus factor in place of the
      flags' (`element_scale`), as an array (see `solid_compliance`).

    The model is `structure.model`'s.
    """
    if structure.model == "solid":
        return solid_compliance(
            ring_gear, material, structure, angle, rigid_rim=rigid_rim, rigid_sleeve=rigid_sleeve, scale=scale
        )
    rim, sleeve = ring_sections(ring_gear, material, structure)
    g1, m02 = mesh_load_vectors(ring_gear, rim, sleeve)
    total = jnp.zeros_like(jnp.asarray(angle, dtype=g1.dtype))
    if not rigid_rim:
        c_rim = bolted_ring_compliance(rim, structure.n_bolts, angle)
        total = total + jnp.einsum("i,...ij,j->...", g1, c_rim, g1)
    if not rigid_sleeve:
        c_sl = bolted_ring_compliance(sleeve, structure.n_bolts, angle)
        total = total + m02**2 * c_sl[..., 2, 2]
    return total


@functools.cache
def section_mesh() -> solid.SectionMesh:
    """The solid model's section mesh (static topology, `SECTION_ELEMENTS`)."""
    return solid.section_mesh(*SECTION_ELEMENTS)


def section_geometry(ring_gear: SpurGear, structure: RingStructure) -> solid.SectionGeometry:
    """Breakpoints of the solid model's section (m): see `jaxgear/_ring/solid.py`'s sketch."""
    r_o = ring_gear.rim_radius
    t = structure.sleeve_thickness
    r_b = r_o + structure.bolt_offset
    half = 0.5 * structure.bolt_patch
    b, h = ring_gear.face_width, structure.sleeve_height
    r = jnp.stack(
        jnp.broadcast_arrays(
            ring_gear.root_radius, r_o - t, r_o, r_b - half, r_b + half, r_o + structure.flange_width
        )
    )
    z = jnp.stack(jnp.broadcast_arrays(jnp.zeros_like(b), b, b + h, b + h + structure.flange_thickness))
    return solid.SectionGeometry(r, z)


def root_point_load(ring_gear: SpurGear) -> Array:
    """Unit mesh force on the ring at its root point: $(F_r, F_t, M)$ per N (-, -, m).

    Contact at the pitch point A, off the tooth centre line by the tooth's
    half-thickness angle; force along the line of action (paper Fig. 6);
    moment about the root point $(r_f, 0)$ of the tooth's frame.
    """
    alpha_a = ring_gear.pressure_angle
    r_a = ring_gear.pitch_radius
    beta_a = ring_gear.half_tooth_angle(alpha_a)
    a_x, a_y = r_a * jnp.cos(beta_a), r_a * jnp.sin(beta_a)
    f_r = jnp.sin(alpha_a + beta_a)
    f_t = -jnp.cos(alpha_a + beta_a)
    return jnp.stack([f_r, f_t, (a_x - ring_gear.root_radius) * f_t - a_y * f_r])


def element_scale(rigid_rim: bool, rigid_sleeve: bool) -> np.ndarray:
    """Each section element's modulus factor: 1, or `RIGID_FACTOR` for a part made rigid."""
    region = section_mesh().region
    rigid = (region == solid.RIM) & rigid_rim | (region != solid.RIM) & rigid_sleeve
    return np.where(rigid, RIGID_FACTOR, 1.0)


def solid_problem(
    ring_gear: SpurGear,
    material: Material,
    structure: RingStructure,
    *,
    rigid_rim=False,
    rigid_sleeve=False,
    scale: Array | None = None,
) -> solid.SolidProblem:
    """The solid model's problem for the unit mesh force (`solid.solve_harmonics`, `solid.harmonic_gram`).

    `scale`, each element's modulus factor, if given, replaces `element_scale(rigid_rim, rigid_sleeve)`.
    """
    if scale is None:
        scale = jnp.asarray(element_scale(rigid_rim, rigid_sleeve))
    return solid.SolidProblem(
        section_mesh(),
        section_geometry(ring_gear, structure),
        material.youngs_modulus,
        material.poisson_ratio,
        root_point_load(ring_gear),
        jnp.pi / ring_gear.n_teeth,
        structure.n_harmonics,
        scale,
    )


def bolt_half_angle(ring_gear: SpurGear, structure: RingStructure) -> Array:
    """Half the angle a bolt patch spans on the bolt circle (rad)."""
    return 0.5 * structure.bolt_patch / (ring_gear.rim_radius + structure.bolt_offset)


def solid_compliance(
    ring_gear: SpurGear,
    material: Material,
    structure: RingStructure,
    angle,
    *,
    rigid_rim: bool = False,
    rigid_sleeve: bool = False,
    scale: Array | None = None,
) -> Array:
    """$1/K_{fr}$ of the solid model (m/N) at each mesh-point `angle` from a bolt (rad, any shape).

    `scale`, each element's modulus factor, if given, replaces the rigid flags'
    (`element_scale`): as an array it lets one compiled program serve every
    combination of them but both.
    """
    angle = jnp.asarray(angle, dtype=jnp.result_type(float))
    if rigid_rim and rigid_sleeve:
        return jnp.zeros_like(angle)
    problem = solid_problem(
        ring_gear, material, structure, rigid_rim=rigid_rim, rigid_sleeve=rigid_sleeve, scale=scale
    )
    g = solid.harmonic_gram(problem)
    beta = bolt_half_angle(ring_gear, structure)
    flex = solid.bolt_flexibility(g, structure.n_bolts, beta)
    flat = jnp.ravel(angle)
    c = jax.vmap(lambda a: solid.bolted(g, flex, a, structure.n_bolts, beta).compliance)(flat)
    return c.reshape(angle.shape)
