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
rim's bending stress). Besides the grid, the field is read on the edges of
those regions (the lines $z = B + t$, $z = B + H - t$ in the sleeve; the
corner's $z = B - t$ and $r = R_o - 2t$ and the patch's $r = r_f + h_r/2$ in
the rim, 5 points along each per element): the edges move with $t$, and on
the grid alone the peak jumped where a grid point crossed one (39.05 to
33.72 MPa between t = 5.38 and 5.62 mm, paper preset; continuous now).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._core.custom_types import Array
from .._gears.gear import SpurGear
from .._gears.material import Material
from . import solid
from .models import SolidRingModel
from .solid_ring import bolt_half_angle, element_scale, solid_problem
from .structure import RingStructure

SAMPLE_POINTS = solid.local_points(np.linspace(-1.0, 1.0, 5))
LINE_POINTS = np.linspace(-1.0, 1.0, 5)  # along each nominal-stress edge, per element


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
    # KS(v) = m + (m/rho) log sum exp(rho (v - m)/m), m the peak: smooth where the peak moves
    # from one sampling point to another (a kink there of relative size ~log(n)/rho), >= the
    # peak by at most m log(n)/rho. m is differentiated too (held fixed, the derivative missed
    # its share, 2e-5 relative where several points are close to the peak, as on the edges).
    m = peak
    w = jnp.where(mask, KS_SHARPNESS * (vm - m) / m, -jnp.inf).ravel()
    smooth = m + m / KS_SHARPNESS * jax.scipy.special.logsumexp(w)
    return peak, where, smooth


def _solid_model(structure: RingStructure) -> SolidRingModel:
    # The stresses are the solid model's: its harmonics, or the default's under another model.
    return structure.model if isinstance(structure.model, SolidRingModel) else SolidRingModel()


def _solved(ring_gear: SpurGear, material: Material, structure: RingStructure, angle):
    # The section mesh and geometry, the displacement's harmonics under a unit mesh force at
    # `angle` (with the bolts) and the elasticity matrix.
    problem = solid_problem(
        ring_gear, material, structure, _solid_model(structure).n_harmonics, element_scale(False, False)
    )
    mesh, geom = problem.mesh, problem.geom
    h = solid.solve_harmonics(problem)
    beta = bolt_half_angle(ring_gear, structure)
    g = solid.gram_of(h)
    b = solid.bolted(g, solid.bolt_flexibility(g, structure.n_bolts, beta), angle, structure.n_bolts, beta)
    u = solid.displacement(h, b, angle, structure.n_bolts, beta)
    return mesh, geom, u, solid.elasticity(material.youngs_modulus, material.poisson_ratio)


def solid_stress_at(
    ring_gear: SpurGear, material: Material, structure: RingStructure, angle, force, points
) -> Array:
    """Von Mises stress (Pa) of the solid model at `points` (k, 3): $(r, \\theta, z)$ (m, rad from bolt 0, m).

    The field itself, at any point of the section (a point on an element edge is
    read in the first element that holds it, a point just outside the section,
    such as one on a faceted mesh's chord, at the nearest element's edge): for
    comparing with a reference at its own read-out points (`jaxgear.fe.ring_stress`).
    """
    angle = jnp.asarray(angle, dtype=jnp.result_type(float))
    mesh, geom, u, d = _solved(ring_gear, material, structure, angle)
    r0, r1, z0, z1 = solid.element_bounds(mesh, geom)
    every = np.arange(len(mesh.cells))

    def one(point):
        r, theta, z = point[0], point[1], point[2]
        off = jnp.maximum(jnp.maximum(r0 - r, r - r1), 0.0) + jnp.maximum(jnp.maximum(z0 - z, z - z1), 0.0)
        xi = jnp.clip((2 * r - r0 - r1) / (r1 - r0), -1.0, 1.0)[:, None]
        eta = jnp.clip((2 * z - z0 - z1) / (z1 - z0), -1.0, 1.0)[:, None]
        f = solid.local_fields(mesh, geom, every, xi, eta)
        psi = jnp.reshape(theta - angle, (1,))  # from the mesh point
        vm = solid.von_mises(solid.field_stresses(mesh, every, f, d, u, psi))  # (1, elements, 1)
        return vm[0, jnp.argmin(off), 0] * force

    return jax.vmap(one)(jnp.asarray(points, dtype=angle.dtype))


def _joined(sets):
    # The sample sets (vm (theta, n), r, z (1, n), mask) side by side, the masks (theta, n).
    vm, r, z, mask = zip(*sets)
    mask = [jnp.broadcast_to(m, v.shape) for m, v in zip(mask, vm)]
    return [jnp.concatenate(parts, axis=1) for parts in (vm, r, z, mask)]


def solid_stress(
    ring_gear: SpurGear, material: Material, structure: RingStructure, angle, force
) -> RingStress:
    """Peak sleeve and rim von Mises stresses (Pa) of the solid model under mesh force `force` (N) at `angle` (rad from a bolt).

    Linear in `force`; differentiable in every float of the ring (the peak's
    location is the argmax over the sampling grid, so the derivative is that
    point's).
    """
    angle = jnp.asarray(angle, dtype=jnp.result_type(float))
    mesh, geom, u, d = _solved(ring_gear, material, structure, angle)
    n_theta = 4 * _solid_model(structure).n_harmonics
    psi = 2 * jnp.pi * jnp.arange(n_theta) / n_theta - jnp.pi  # from the mesh point
    t, ro, rf = structure.sleeve_thickness, ring_gear.rim_radius, ring_gear.root_radius
    bw, hs = ring_gear.face_width, structure.sleeve_height
    half_rim = 0.5 * (ro - rf)
    p = psi[:, None]
    sleeve_el = np.flatnonzero(mesh.region == solid.SLEEVE)
    rim_el = np.flatnonzero(mesh.region == solid.RIM)

    def sampled(elements, f):
        # Von Mises stress (theta, points) at the fields' points, with their r, z (1, points).
        vm = solid.von_mises(solid.field_stresses(mesh, elements, f, d, u, psi)) * force
        return vm.reshape(n_theta, -1), f.r.reshape(1, -1), f.z.reshape(1, -1)

    def near_patch(r):
        return (jnp.abs(p) * r <= jnp.pi / ring_gear.n_teeth * rf + half_rim) & (r < rf + half_rim)

    def corner(r, z):
        return (r >= ro - 2 * t) & (z >= bw - t)

    grid = solid.element_fields(mesh, geom, SAMPLE_POINTS)

    def on(elements, axis, at):
        # `sampled` on a line, and whether each point is a sample at all (the line crosses its element).
        f, inside = solid.line_fields(mesh, geom, elements, axis, at, LINE_POINTS)
        return *sampled(elements, f), jnp.broadcast_to(inside[:, None], f.r.shape).reshape(1, -1)

    # The sleeve: its grid points inside [B + t, B + H - t], and the two edges themselves.
    vm_g, r_g, z_g = sampled(sleeve_el, solid.ElementFields(*(a[sleeve_el] for a in grid)))
    sets = [(vm_g, r_g, z_g, (z_g >= bw + t) & (z_g <= bw + hs - t))]
    for at in (bw + t, bw + hs - t):
        vm_l, r_l, z_l, ok = on(sleeve_el, 1, at)
        sets.append((vm_l, r_l, z_l, ok & (bw + t <= bw + hs - t)))
    sleeve = _joined(sets)
    # The rim: its grid points outside the corner and the patch's inner half, and the edges
    # of those (the corner's two, the patch's radial one), each kept to the other's rule.
    vm_g, r_g, z_g = sampled(rim_el, solid.ElementFields(*(a[rim_el] for a in grid)))
    sets = [(vm_g, r_g, z_g, ~corner(r_g, z_g) & ~near_patch(r_g))]
    for axis, at, rule in (
        (1, bw - t, lambda r, z: ~near_patch(r)),
        (0, ro - 2 * t, lambda r, z: ~near_patch(r)),
        (0, rf + half_rim, lambda r, z: ~corner(r, z)),
    ):
        vm_l, r_l, z_l, ok = on(rim_el, axis, at)
        sets.append((vm_l, r_l, z_l, ok & rule(r_l, z_l)))
    rim = _joined(sets)
    theta = jnp.mod(p + angle, 2 * jnp.pi)  # from bolt 0
    s_val, s_at, s_smooth = _peak(sleeve[0], sleeve[3], sleeve[1], theta, sleeve[2])
    r_val, r_at, r_smooth = _peak(rim[0], rim[3], rim[1], theta, rim[2])
    return RingStress(
        s_val, r_val, s_at, r_at, jnp.asarray(force, dtype=s_val.dtype), angle, s_smooth, r_smooth
    )
