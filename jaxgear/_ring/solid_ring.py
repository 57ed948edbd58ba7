"""The solid ring model's problem from a ring gear and its structure (`jaxgear/_ring/solid.py` solves it).

The rim, the sleeve and its bolted flange as one elastic solid of revolution
(the section's breakpoints from the gear and the structure), loaded by one
unit mesh force at the ring tooth's root point, held by discrete bolts.
"""

import functools
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
import numpy as np

from .._core.custom_types import Array
from .._gears.gear import SpurGear
from .._gears.material import Material
from . import solid
from .pitch_point import pitch_point_force

if TYPE_CHECKING:
    from .structure import RingStructure

# The solid model's section mesh (elements across the rim below the sleeve wall, along the rim,
# along the sleeve); with the default 96 harmonics K_fr is 1.5-2.7 % above the 3-D reference
# and 1.4-1.9 % above this model on a 4x finer mesh with 256 harmonics, for t = 3...18 mm, at
# 0.3 of the cost of a (2, 4, 8) mesh with 128 harmonics (within 1.9 %); docs/validation.md, G.
SECTION_ELEMENTS = (1, 3, 6)
RIGID_FACTOR = 1e4  # a "rigid" part of the solid model: its modulus times this


@functools.cache
def section_mesh() -> solid.SectionMesh:
    """The solid model's section mesh (static topology, `SECTION_ELEMENTS`)."""
    return solid.section_mesh(*SECTION_ELEMENTS)


def section_geometry(ring_gear: SpurGear, structure: "RingStructure") -> solid.SectionGeometry:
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
    a_x, a_y, f_r, f_t = pitch_point_force(ring_gear)
    return jnp.stack([f_r, f_t, (a_x - ring_gear.root_radius) * f_t - a_y * f_r])


def element_scale(rigid_rim: bool, rigid_sleeve: bool) -> np.ndarray:
    """Each section element's modulus factor: 1, or `RIGID_FACTOR` for a part made rigid."""
    region = section_mesh().region
    rigid = (region == solid.RIM) & rigid_rim | (region != solid.RIM) & rigid_sleeve
    return np.where(rigid, RIGID_FACTOR, 1.0)


def solid_problem(
    ring_gear: SpurGear, material: Material, structure: "RingStructure", n_harmonics: int, scale
) -> solid.SolidProblem:
    """The solid model's problem for the unit mesh force (`solid.solve_harmonics`, `solid.harmonic_gram`).

    `n_harmonics` (static), `scale`: each section element's modulus factor (`element_scale`).
    """
    return solid.SolidProblem(
        section_mesh(),
        section_geometry(ring_gear, structure),
        material.youngs_modulus,
        material.poisson_ratio,
        root_point_load(ring_gear),
        jnp.pi / ring_gear.n_teeth,
        n_harmonics,
        jnp.asarray(scale),
    )


def bolt_half_angle(ring_gear: SpurGear, structure: "RingStructure") -> Array:
    """Half the angle a bolt patch spans on the bolt circle (rad)."""
    return 0.5 * structure.bolt_patch / (ring_gear.rim_radius + structure.bolt_offset)


def solid_compliance(
    ring_gear: SpurGear,
    material: Material,
    structure: "RingStructure",
    angle,
    n_harmonics: int,
    scale,
    interpolate: bool = True,
) -> Array:
    """$1/K_{fr}$ of the solid model (m/N) at each mesh-point `angle` from a bolt (rad, any shape).

    `n_harmonics` (static); `scale`, each element's modulus factor (`element_scale`): as an
    array it lets one compiled program serve every rigid part but the whole ring;
    `interpolate=False`: every harmonic solved (`solid.harmonic_points`).
    """
    angle = jnp.asarray(angle, dtype=jnp.result_type(float))
    g = solid.harmonic_gram(solid_problem(ring_gear, material, structure, n_harmonics, scale), interpolate)
    beta = bolt_half_angle(ring_gear, structure)
    flex = solid.bolt_flexibility(g, structure.n_bolts, beta)
    flat = jnp.ravel(angle)
    c = jax.vmap(lambda a: solid.bolted(g, flex, a, structure.n_bolts, beta).compliance)(flat)
    return c.reshape(angle.shape)
