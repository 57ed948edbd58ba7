"""The paper's ring model: the toothed rim and the sleeve as two curved rings on bolts (paper §III.B).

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

from typing import TYPE_CHECKING

import jax.numpy as jnp

from .._core.custom_types import Array
from .._gears.gear import SpurGear
from .._gears.material import Material
from .beam import RingSection, bolted_ring_compliance
from .pitch_point import pitch_point_force

if TYPE_CHECKING:
    from .structure import RingStructure


def ring_sections(
    ring_gear: SpurGear, material: Material, structure: "RingStructure"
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
    a_x, a_y, f_r, f_t = pitch_point_force(ring_gear)
    m01 = (a_x - rim.radius) * f_t - a_y * f_r
    m02 = (a_x - sleeve.radius) * f_t - a_y * f_r
    return jnp.stack([f_r, f_t, m01]), m02


def curved_rings_compliance(
    ring_gear: SpurGear,
    material: Material,
    structure: "RingStructure",
    angle,
    rigid_rim: bool = False,
    rigid_sleeve: bool = False,
) -> Array:
    """$1/K_{fr} = \\delta_r/F + \\delta_t/F$ of the two curved rings (m/N) at each mesh-point `angle` from a bolt (rad).

    `rigid_rim`, `rigid_sleeve` drop that ring's term.
    """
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
