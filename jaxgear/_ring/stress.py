"""Peak stresses of the flexible ring's solid model under one mesh force.

The solid of revolution of `jaxgear/_ring/solid.py` is solved for the mesh
force with its discrete bolts; the stress field is summed over the harmonics
on a grid of $4N$ angles and, in every section element, a 5 x 5 grid of
points that includes its edges (the wall's surfaces, where bending stress
peaks). The peaks follow the 3-D reference's rules (`jaxgear.fe.ring_stress`):
the section's re-entrant corners (rim–sleeve, sleeve–flange) are stress
singularities of the sharp-cornered solid, so the sleeve's peak is over
$B + t \\le z \\le B + H - t$ and the rim's outside the $2t \\times t$ corner
next to the sleeve — the nominal ("hot-spot") stresses that a fillet's
concentration factor multiplies; under the load patch the rim's inner half
is left out (there the patch's local, contact-like stress would mask the
rim's bending stress).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._core.custom_types import Array
from .._gears.gear import SpurGear
from .._gears.material import Material
from . import solid
from .structure import (
    RingStructure,
    bolt_half_angle,
    section_geometry,
    section_mesh,
    solid_harmonics,
)

SAMPLE_POINTS = solid.local_points(np.linspace(-1.0, 1.0, 5))


class RingStress(eqx.Module):
    """Peak von Mises stresses of the ring structure under one mesh force.

    **Fields:** `sleeve`, `rim` (Pa); `sleeve_at`, `rim_at` (3,): where, as
    $(r, \\theta, z)$ (m, rad from bolt 0, m from the rim's free face);
    `force`, the mesh force (N); `angle`, the mesh point's angle from bolt 0 (rad);
    `sleeve_smooth`, `rim_smooth` (Pa): Kreisselmeier–Steinhauser aggregates of
    the same points at sharpness `KS_SHARPNESS` (relative), smooth where the
    peak moves between sampling points and above the peaks by at most
    $\\sigma \\log n / 500$ (for gradient-based design).
    """

    sleeve: Array
    rim: Array
    sleeve_at: Array
    rim_at: Array
    force: Array
    angle: Array
    sleeve_smooth: Array
    rim_smooth: Array


#: Sharpness of the smooth peak (Kreisselmeier–Steinhauser aggregate, relative to the peak).
KS_SHARPNESS = 500.0


def _peak(vm: Array, mask: Array, r: Array, theta: Array, z: Array) -> tuple[Array, Array, Array]:
    v = jnp.where(mask, vm, -jnp.inf).ravel()
    k = jnp.argmax(v)
    where = jnp.stack([jnp.broadcast_to(x, vm.shape).ravel()[k] for x in (r, theta, z)])
    peak = vm.ravel()[k]
    # KS(v) = m + (m/rho) log sum exp(rho (v - m)/m), m the peak held fixed: smooth where the
    # peak moves from one sampling point to another, >= the peak by at most m log(n)/rho.
    m = jax.lax.stop_gradient(peak)
    w = jnp.where(mask, KS_SHARPNESS * (vm - m) / m, -jnp.inf).ravel()
    smooth = m + m / KS_SHARPNESS * jax.scipy.special.logsumexp(w)
    return peak, where, smooth


def solid_stress(
    ring_gear: SpurGear, material: Material, structure: RingStructure, angle, force
) -> RingStress:
    """Peak sleeve and rim von Mises stresses (Pa) of the solid model under mesh force `force` (N) at `angle` (rad from a bolt).

    Linear in `force`; differentiable in every float of the ring (the peak's
    location is the argmax over the sampling grid, so the derivative is that
    point's).
    """
    angle = jnp.asarray(angle, dtype=jnp.result_type(float))
    mesh, geom = section_mesh(), section_geometry(ring_gear, structure)
    h = solid_harmonics(ring_gear, material, structure)
    beta = bolt_half_angle(ring_gear, structure)
    b = solid.bolted(h, solid.bolt_flexibility(h, structure.n_bolts, beta), angle, structure.n_bolts, beta)
    u = solid.displacement(h, b, angle, structure.n_bolts, beta)
    n_theta = 4 * structure.n_harmonics
    psi = 2 * jnp.pi * jnp.arange(n_theta) / n_theta - jnp.pi  # from the mesh point
    d = solid.elasticity(material.youngs_modulus, material.poisson_ratio)
    vm = solid.von_mises(solid.stresses(mesh, geom, d, u, SAMPLE_POINTS, psi)) * force  # (theta, el, p)
    f = solid.element_fields(mesh, geom, SAMPLE_POINTS)
    r, z = f.r[None], f.z[None]
    region = jnp.asarray(mesh.region)[None, :, None]
    t, ro, rf = structure.sleeve_thickness, ring_gear.rim_radius, ring_gear.root_radius
    bw, hs = ring_gear.face_width, structure.sleeve_height
    p = psi[:, None, None]
    sleeve_mask = (region == solid.SLEEVE) & (z >= bw + t) & (z <= bw + hs - t)
    corner = (r >= ro - 2 * t) & (z >= bw - t)
    half_rim = 0.5 * (ro - rf)
    near_patch = (jnp.abs(p) * r <= jnp.pi / ring_gear.n_teeth * rf + half_rim) & (r < rf + half_rim)
    rim_mask = (region == solid.RIM) & ~corner & ~near_patch
    theta = jnp.mod(p + angle, 2 * jnp.pi)  # from bolt 0
    s_val, s_at, s_smooth = _peak(vm, sleeve_mask, r, theta, z)
    r_val, r_at, r_smooth = _peak(vm, rim_mask, r, theta, z)
    return RingStress(
        s_val, r_val, s_at, r_at, jnp.asarray(force, dtype=s_val.dtype), angle, s_smooth, r_smooth
    )
