"""The ring structure as an elastic solid of revolution over circumferential Fourier harmonics.

The rim, the sleeve and its flange form a solid of revolution; its cross
section in the $(r, z)$ half-plane is (the geometry of `jaxgear.fe`)::

        z
        ^      bolt strip (held: u = 0)
  z_3 --+            . . .
        |     +------=====---+  flange: axial thickness t_f, radii R_o - t ... R_o + w_f
  z_2 --+     |  +-----------+
        |     |  |  sleeve: wall t (radii R_o - t ... R_o), length H
  z_1 --+  +--+  |
        |  |rim  |  rim: root circle r_f ... R_o, face width B; the mesh force
  0   --+  +-----+  acts on r = r_f under the loaded tooth (one tooth pitch wide)
        +--+--+--+--+-------> r
          r_f    R_o   r_b = R_o + d_b

    z_1 = B,  z_2 = B + H,  z_3 = B + H + t_f

Every displacement field is a Fourier series in $\\theta$; for an
axisymmetric structure each harmonic $n$ decouples (the semi-analytical
finite-element method: E. L. Wilson, "Structural analysis of axisymmetric
solids", AIAA J. 3(12), 1965; Zienkiewicz & Taylor, *The Finite Element
Method*, Vol. 1, "axisymmetric solids under non-symmetric load"). For the
symmetric set $u_r = U\\cos n\\theta$, $u_\\theta = V\\sin n\\theta$,
$u_z = W\\cos n\\theta$ the strains are

$$\\varepsilon_{rr} = U_{,r},\\ \\varepsilon_{\\theta\\theta} = (U + nV)/r,\\ \\varepsilon_{zz} = W_{,z},\\
\\gamma_{rz} = U_{,z} + W_{,r},\\ \\gamma_{r\\theta} = V_{,r} - (V + nU)/r,\\ \\gamma_{\\theta z} = V_{,z} - nW/r$$

times $\\cos n\\theta$ (the first four) and $\\sin n\\theta$ (the last two);
the antisymmetric set ($\\sin$, $-\\cos$, $\\sin$) has the same stiffness.
The section is meshed with biquadratic (9-node) quadrilaterals, one through
the sleeve wall (quadratic across it, so its bending does not lock); per
harmonic $K_n = w_n (K_0 + n K_1 + n^2 K_2)$ with $w_0 = 2\\pi$,
$w_{n \\ge 1} = \\pi$, a solve of a few hundred unknowns, the harmonics
batched in groups (a block-banded Cholesky in plain jnp, the nodes numbered
along the section's path for a narrow band: no LAPACK custom call, see
`jaxgear/_core/linalg.py`).

The bolts are discrete: each holds the patch mean of the flange's bolt
strip (width `bolt_patch`) at zero over its own arc, with the bolt forces as
Lagrange multipliers and the six rigid-body modes (harmonics 0 and 1) as
unknowns closed by equilibrium (`bolted`); the bolt flexibility matrix
depends on the bolts' angle differences only, so one inverse of it serves
every mesh-point angle, and with the bolts equally spaced it is block-circulant:
a discrete Fourier transform over the bolts splits it into one 9 x 9 block per
wavenumber (`bolt_flexibility`). The mesh force is a traction on
the root surface over one tooth pitch and the face width, with the force's
resultant and its moment about the root point (radial pressure linear across
the patch), as in the 3-D reference; the line-of-action compliance is the
work-conjugate $f^\\top K^{-1} f / F^2$.
The compliance and the bolt flexibility need only the work-conjugate
products $B^\\top K_n^{-1} B$ of each harmonic's right-hand sides
(`harmonic_gram`, no displacement fields); the stresses keep the fields
(`solve_harmonics`, `gram_of`).

The right-hand sides are fixed vectors (the root-surface load's radial and
tangential patterns, the bolt-strip dofs) times each harmonic's patch
coefficients, so the products need $\\hat G(\\nu) = F^\\top (K_0 + \\nu K_1 +
\\nu^2 K_2)^{-1} F$ only: a rational function of $\\nu$, smooth on the real
axis, whose poles lie near $\\nu = 0, \\pm 1$ (the rigid-body modes) and off the
real axis. `harmonic_gram` solves the harmonics $0 \\dots$ `EXACT_HARMONICS`
exactly and, above, interpolates $\\nu \\hat G(\\nu)$ in $\\log\\nu$ through
`TAIL_NODES` Chebyshev points up to $N$ (`harmonic_points`): 36 solves
instead of 97 for the default 96 harmonics, the compliance within 1e-11 of
every harmonic solved (`tests/test_ring_solid.py`; docs/validation.md, G).
"""

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import reverse_cuthill_mckee

from .._core.custom_types import Array, ScalarLike
from .._core.linalg import (
    band_of,
    banded_spd_gram,
    banded_spd_solve,
    grouped_vmap,
)
from .._core.linalg import solve as small_solve

# Gauss–Legendre, 3 points on [-1, 1]: exact for the biquadratic element's stiffness on a rectangle
# up to the 1/r factor, which is smooth across an element.
_GAUSS_X = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
_GAUSS_W = np.array([5.0, 8.0, 5.0]) / 9.0

RIM, SLEEVE, FLANGE = 0, 1, 2


class SectionMesh(NamedTuple):
    """Static topology of the section mesh (NumPy; depends on element counts only).

    - `r_counts`, `z_counts`: elements in each radial / axial interval.
    - `cells`: (elements, 2) radial and axial cell index of each element.
    - `region`: (elements,) `RIM`, `SLEEVE` or `FLANGE`.
    - `nodes`: (elements, 9) compact node numbers, local order `3 a + b` for radial `a`, axial `b`.
    - `node_grid`: (nodes, 2) index of each node on the (2 nr + 1) x (2 nz + 1) node grid.
    - `strip`: the 3 nodes across the bolt strip on the far face (radii $r_b - p/2, r_b, r_b + p/2$).
    - `load_nodes`, `load_weights`: nodes on the root surface r = r_f and their consistent
      weights of a uniform traction along z (sum: 1, in units of B).
    - `bandwidth`: the stiffness matrices' half-bandwidth (dofs; nodes in the order of `_path_order`
      or of reverse Cuthill-McKee, whichever is narrower).
    """

    r_counts: tuple[int, ...]
    z_counts: tuple[int, ...]
    cells: np.ndarray
    region: np.ndarray
    nodes: np.ndarray
    node_grid: np.ndarray
    strip: np.ndarray
    load_nodes: np.ndarray
    load_weights: np.ndarray
    bandwidth: int


def section_mesh(rim_radial: int, rim_axial: int, sleeve_axial: int) -> SectionMesh:
    """The section mesh's topology for the given element counts.

    Radial intervals: $[r_f, R_o - t]$ (`rim_radial` elements), the sleeve
    wall $[R_o - t, R_o]$ (1), the flange inside, across and outside the
    bolt strip (1 each). Axial: the rim $[0, B]$ (`rim_axial`), the sleeve
    (`sleeve_axial`), the flange (1).
    """
    r_counts = (rim_radial, 1, 1, 1, 1)
    z_counts = (rim_axial, sleeve_axial, 1)
    r_band = np.repeat(np.arange(5), r_counts)
    z_band = np.repeat(np.arange(3), z_counts)
    cells, region = [], []
    for i, rb in enumerate(r_band):
        for j, zb in enumerate(z_band):
            if zb == 0 and rb <= 1:
                kind = RIM
            elif zb == 1 and rb == 1:
                kind = SLEEVE
            elif zb == 2 and rb >= 1:
                kind = FLANGE
            else:
                continue
            cells.append((i, j))
            region.append(kind)
    cells = np.array(cells)
    nzn = 2 * len(z_band) + 1
    nrn = 2 * len(r_band) + 1
    grid_ids = np.array([[2 * i + a, 2 * j + b] for i, j in cells for a in range(3) for b in range(3)])
    flat = grid_ids[:, 1] * nrn + grid_ids[:, 0]
    used, compact = np.unique(flat, return_inverse=True)
    nodes = compact.reshape(len(cells), 9)
    node_grid = np.stack([used % nrn, used // nrn], axis=1)
    # The bolt strip: the far face's three nodes across radial interval 3 (at r_b - p/2, r_b, r_b + p/2).
    strip_lo = 2 * sum(r_counts[:3])
    strip = np.array([int(np.searchsorted(used, (nzn - 1) * nrn + strip_lo + a)) for a in range(3)])
    # Root surface: radial node 0 over the rim's axial nodes; Simpson weights per element.
    load_nodes, load_weights = [], []
    for j in range(rim_axial):
        for b, w in zip(range(3), (1.0, 4.0, 1.0)):
            load_nodes.append(int(np.searchsorted(used, (2 * j + b) * nrn)))
            load_weights.append(w / (6.0 * rim_axial))
    nodes_arr = np.array(load_nodes)
    weights = np.zeros(len(used))
    np.add.at(weights, nodes_arr, load_weights)
    keep = np.unique(nodes_arr)
    # Renumber for a narrow band, which the banded Cholesky's cost goes with squared: along
    # the section's path (the rim and sleeve row by row, the flange column by column) or by
    # reverse Cuthill-McKee, whichever is narrower. Default mesh: half-bandwidth 38 dofs along
    # the path, 50 by reverse Cuthill-McKee, 62 numbered along r, then z.
    flange_row, sleeve_column = 2 * (rim_axial + sleeve_axial), 2 * rim_radial
    orders = (_path_order(node_grid, flange_row, sleeve_column), _band_order(nodes, len(used)))
    bandwidth, best = min((_bandwidth(nodes, o), k) for k, o in enumerate(orders))
    order = orders[best]
    new_id = np.empty_like(order)
    new_id[order] = np.arange(len(order))
    nodes = new_id[nodes]
    return SectionMesh(
        r_counts,
        z_counts,
        cells,
        np.array(region),
        nodes,
        node_grid[order],
        new_id[strip],
        new_id[keep],
        weights[keep],
        bandwidth,
    )


def _bandwidth(nodes: np.ndarray, order: np.ndarray) -> int:
    """Half-bandwidth (dofs, 3 per node) of the elements' `nodes` renumbered by `order`."""
    new_id = np.empty_like(order)
    new_id[order] = np.arange(len(order))
    spread = new_id[nodes].max(axis=1) - new_id[nodes].min(axis=1)
    return int(3 * np.max(spread) + 2)


def _path_order(node_grid: np.ndarray, flange_row: int, sleeve_column: int) -> np.ndarray:
    """Nodes along the section's path: rows of constant z up the rim and sleeve, then the
    flange (node rows from `flange_row` up) by columns of constant r from the sleeve's inner
    face (`sleeve_column`) out; `node_grid` is each node's (r, z) grid index."""
    r, z = node_grid[:, 0], node_grid[:, 1]
    flange = z >= flange_row
    along = np.where(flange, flange_row + r - sleeve_column, z)
    across = np.where(flange, z, r)
    return np.lexsort((across, along))


def _band_order(nodes: np.ndarray, n_nodes: int) -> np.ndarray:
    """Node order of small bandwidth: reverse Cuthill-McKee on the elements' node graph (SciPy)."""
    rows = np.repeat(nodes, nodes.shape[1], axis=1).ravel()
    cols = np.tile(nodes, (1, nodes.shape[1])).ravel()
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n_nodes, n_nodes)).tocsr()
    return np.asarray(reverse_cuthill_mckee(graph, symmetric_mode=True))


def _graded(breaks: Array, counts: tuple[int, ...]) -> Array:
    """Node coordinates (2 n + 1 per interval of n elements, shared ends) through `breaks`."""
    pieces = [breaks[:1]]
    for k, n in enumerate(counts):
        s = jnp.arange(1, 2 * n + 1) / (2 * n)
        pieces.append(breaks[k] + s * (breaks[k + 1] - breaks[k]))
    return jnp.concatenate(pieces)


class SectionGeometry(NamedTuple):
    """The section's breakpoints (m): radial $r_f, R_o - t, R_o, r_b \\mp p/2, R_{fo}$; axial $0, B, B+H, z_3$."""

    r_breaks: Array
    z_breaks: Array


def _shape_1d(x, xp=np):
    # Quadratic Lagrange shapes at local -1, 0, 1 and their derivatives at `x`: NumPy for the
    # static sampling points, `xp=jnp` for traced ones (`local_fields`).
    x = np.asarray(x, dtype=float) if xp is np else x
    return xp.stack([0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)], -1), xp.stack(
        [x - 0.5, -2.0 * x, x + 0.5], -1
    )


def local_points(xs, weights=None) -> tuple[np.ndarray, np.ndarray]:
    """Tensor grid of local points $(\\xi, \\eta)$ over `xs` and its weights: (p, 2), (p,)."""
    xs = np.asarray(xs, dtype=float)
    w = np.ones_like(xs) if weights is None else np.asarray(weights, dtype=float)
    pts = np.array([(a, b) for a in xs for b in xs])
    return pts, np.array([wa * wb for wa in w for wb in w])


GAUSS = local_points(_GAUSS_X, _GAUSS_W)


class ElementFields(NamedTuple):
    """Per element and local point: radius, axial position, shapes, derivatives, volume weight (without $w_n$)."""

    r: Array  # (el, p)
    z: Array
    n: Array  # (el, p, 9)
    dn_dr: Array
    dn_dz: Array
    weight: Array  # (el, p): point weight x Jacobian x r


def node_coordinates(mesh: SectionMesh, geom: SectionGeometry) -> tuple[Array, Array]:
    """Radius and axial position of every node (m)."""
    rn = _graded(geom.r_breaks, mesh.r_counts)[mesh.node_grid[:, 0]]
    zn = _graded(geom.z_breaks, mesh.z_counts)[mesh.node_grid[:, 1]]
    return rn, zn


def element_bounds(mesh: SectionMesh, geom: SectionGeometry) -> tuple[Array, Array, Array, Array]:
    """Every element's radial and axial extent (m): `r0, r1, z0, z1`, each (elements,)."""
    rn = _graded(geom.r_breaks, mesh.r_counts)
    zn = _graded(geom.z_breaks, mesh.z_counts)
    i, j = mesh.cells[:, 0], mesh.cells[:, 1]
    return rn[2 * i], rn[2 * i + 2], zn[2 * j], zn[2 * j + 2]


def element_fields(mesh: SectionMesh, geom: SectionGeometry, points=GAUSS) -> ElementFields:
    """Shape data of every element at the local `points` (the elements are axis-aligned rectangles)."""
    pts, pw = points
    lx, dlx = _shape_1d(pts[:, 0])  # (p, 3)
    lz, dlz = _shape_1d(pts[:, 1])
    shape = np.einsum("pa,pb->pab", lx, lz).reshape(-1, 9)
    d_xi = np.einsum("pa,pb->pab", dlx, lz).reshape(-1, 9)
    d_eta = np.einsum("pa,pb->pab", lx, dlz).reshape(-1, 9)
    r0, r1, z0, z1 = element_bounds(mesh, geom)
    hr, hz = 0.5 * (r1 - r0), 0.5 * (z1 - z0)
    r = 0.5 * (r0 + r1)[:, None] + hr[:, None] * pts[None, :, 0]
    z = 0.5 * (z0 + z1)[:, None] + hz[:, None] * pts[None, :, 1]
    n = jnp.broadcast_to(jnp.asarray(shape, dtype=r.dtype), (len(mesh.cells), *shape.shape))
    dn_dr = jnp.asarray(d_xi)[None] / hr[:, None, None]
    dn_dz = jnp.asarray(d_eta)[None] / hz[:, None, None]
    weight = jnp.asarray(pw)[None] * (hr * hz)[:, None] * r
    return ElementFields(r, z, n, dn_dr, dn_dz, weight)


def line_fields(
    mesh: SectionMesh, geom: SectionGeometry, elements: np.ndarray, axis: int, at, xs
) -> tuple[ElementFields, Array]:
    """Shape data on the line r = `at` (`axis` 0) or z = `at` (`axis` 1) through `elements`.

    In each element the line's local coordinate (clipped to the element) and,
    along it, the local points `xs` (static); `at` may be traced (the sleeve's
    nominal-stress edges move with its thickness). Returns the fields (weights
    zero: not for integration) and, per element, whether the line crosses it.
    """
    r0, r1, z0, z1 = (b[elements] for b in element_bounds(mesh, geom))
    lo, hi = (r0, r1) if axis == 0 else (z0, z1)
    inside = (lo <= at) & (at <= hi)
    fixed = jnp.clip((at - 0.5 * (lo + hi)) / (0.5 * (hi - lo)), -1.0, 1.0)  # (e,)
    along = jnp.broadcast_to(jnp.asarray(xs, dtype=fixed.dtype), (len(elements), len(xs)))
    fixed = jnp.broadcast_to(fixed[:, None], along.shape)
    xi, eta = (fixed, along) if axis == 0 else (along, fixed)
    return local_fields(mesh, geom, elements, xi, eta), inside


def local_fields(mesh: SectionMesh, geom: SectionGeometry, elements: np.ndarray, xi, eta) -> ElementFields:
    """Shape data of `elements` at local points `xi`, `eta` (elements, points), which may be traced."""
    r0, r1, z0, z1 = (b[elements] for b in element_bounds(mesh, geom))
    lx, dlx = _shape_1d(xi, jnp)  # (e, p, 3)
    lz, dlz = _shape_1d(eta, jnp)
    hr, hz = 0.5 * (r1 - r0), 0.5 * (z1 - z0)
    n = jnp.einsum("epa,epb->epab", lx, lz).reshape(*xi.shape, 9)
    dn_dr = jnp.einsum("epa,epb->epab", dlx, lz).reshape(*xi.shape, 9) / hr[:, None, None]
    dn_dz = jnp.einsum("epa,epb->epab", lx, dlz).reshape(*xi.shape, 9) / hz[:, None, None]
    r = 0.5 * (r0 + r1)[:, None] + hr[:, None] * xi
    z = 0.5 * (z0 + z1)[:, None] + hz[:, None] * eta
    return ElementFields(r, z, n, dn_dr, dn_dz, jnp.zeros_like(r))


def strain_operators(f: ElementFields) -> tuple[Array, Array]:
    """$B = B_0 + n B_1$ at each Gauss point: (el, gp, 6, 27) each, strains (rr, tt, zz, rz, rt, tz), dofs (U, V, W) per node."""
    z = jnp.zeros_like(f.n)
    n_r = f.n / f.r[..., None]

    def rows(*cols):  # each row: per-node (U, V, W) coefficients -> (el, gp, 27)
        return jnp.stack(cols, axis=-1).reshape(*f.n.shape[:2], 27)

    b0 = jnp.stack(
        [
            rows(f.dn_dr, z, z),
            rows(n_r, z, z),
            rows(z, z, f.dn_dz),
            rows(f.dn_dz, z, f.dn_dr),
            rows(z, f.dn_dr - n_r, z),
            rows(z, f.dn_dz, z),
        ],
        axis=-2,
    )
    b1 = jnp.stack(
        [rows(z, z, z), rows(z, n_r, z), rows(z, z, z), rows(z, z, z), rows(-n_r, z, z), rows(z, z, -n_r)],
        axis=-2,
    )
    return b0, b1


def elasticity(youngs_modulus, poisson_ratio) -> Array:
    """Isotropic $D$ (6 x 6, Pa) for strains (rr, tt, zz, rz, rt, tz) with engineering shears."""
    lam = youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio))
    mu = 0.5 * youngs_modulus / (1 + poisson_ratio)
    normal = lam * jnp.ones((3, 3)) + 2 * mu * jnp.eye(3)
    return jnp.block([[normal, jnp.zeros((3, 3))], [jnp.zeros((3, 3)), mu * jnp.eye(3)]])


def stiffness_parts(
    mesh: SectionMesh, f: ElementFields, d: Array, scale: Array
) -> tuple[Array, Array, Array]:
    """Global $K_0, K_1, K_2$ (dense, all dofs) with $K_n/w_n = K_0 + n K_1 + n^2 K_2$.

    `scale` (elements,) multiplies each element's modulus (1, or large for a rigid part).
    """
    b0, b1 = strain_operators(f)
    w = (f.weight * scale[:, None])[..., None, None]
    db0, db1 = d @ b0, d @ b1
    t = lambda x: jnp.swapaxes(x, -1, -2)  # noqa: E731
    k0 = jnp.sum(w * (t(b0) @ db0), axis=1)
    k1 = jnp.sum(w * (t(b0) @ db1 + t(b1) @ db0), axis=1)
    k2 = jnp.sum(w * (t(b1) @ db1), axis=1)
    dofs = (3 * mesh.nodes[:, :, None] + np.arange(3)).reshape(len(mesh.cells), 27)
    size = 3 * len(mesh.node_grid)
    rows = np.repeat(dofs, 27, axis=1).ravel()
    cols = np.tile(dofs, (1, 27)).ravel()

    def assemble(ke):
        return jnp.zeros((size, size), ke.dtype).at[rows, cols].add(ke.ravel())

    return assemble(k0), assemble(k1), assemble(k2)


def harmonic_weights(n_harmonics: int, dtype) -> Array:
    """$w_n$: $2\\pi$ for $n = 0$, $\\pi$ above."""
    return jnp.where(jnp.arange(n_harmonics + 1) == 0, 2 * jnp.pi, jnp.pi).astype(dtype)


def patch_coefficients(n_harmonics: int, half_angle, amplitudes) -> tuple[Array, Array, Array]:
    """Fourier coefficients of the patch traction about the load point, per unit $B r_f$.

    `amplitudes` = $(P_0, P_1, Q_0)$: radial pressure $P_0 + P_1\\psi/\\varphi$ and
    tangential shear $Q_0$ on $|\\psi| \\le \\varphi$ (Pa per unit). Returns the
    radial cosine and sine coefficients and the tangential cosine coefficients
    ($p = a_0 + \\sum a_n\\cos n\\psi + b_n \\sin n\\psi$), each (N + 1,).
    """
    p0, p1, q0 = amplitudes
    n = jnp.arange(n_harmonics + 1)
    phi = half_angle
    safe = jnp.maximum(n, 1)
    even = jnp.where(n == 0, phi / jnp.pi, 2 * jnp.sin(safe * phi) / (safe * jnp.pi))
    odd = jnp.where(
        n == 0, 0.0, 2 / (phi * jnp.pi) * (jnp.sin(safe * phi) / safe**2 - phi * jnp.cos(safe * phi) / safe)
    )
    return p0 * even, p1 * odd, q0 * even


def patch_amplitudes(unit_load: Array, root_radius, half_angle, face_width) -> Array:
    """$(P_0, P_1, Q_0)$ whose patch traction has resultant $(F_r, F_t)$ and moment $M$ about the root point."""
    phi, rf, b = half_angle, root_radius, face_width
    s, c = jnp.sin(phi), jnp.cos(phi)
    odd = 2 / phi * (s - phi * c)
    a = b * rf * jnp.array([[2 * s, 0.0, 0.0], [0.0, odd, 2 * s], [0.0, -rf * odd, rf * (2 * phi - 2 * s)]])
    return small_solve(a, unit_load)


class Harmonics(NamedTuple):
    """The bolt-free part of the solve, shared by every bolt angle: per harmonic $n = 0 \\dots N$.

    - `load`: (N + 1, 2, dofs), the unit mesh force's generalised loads (symmetric, antisymmetric set).
    - `u_load`: (N + 1, 2, dofs), their response on the statically determinate support.
    - `u_strip`: (N + 1, dofs, 9), the response to a unit load on each bolt-strip dof.
    - `modes`: (6, dofs), the rigid-body modes, living in harmonic `MODE_HARMONIC` and set `MODE_SET`.
    """

    load: Array
    u_load: Array
    u_strip: Array
    modes: Array
    strip_dofs: np.ndarray


MODE_HARMONIC = np.array([0, 0, 1, 1, 1, 1])
MODE_SET = np.array([0, 0, 0, 0, 1, 1])


def rigid_modes(mesh: SectionMesh, geom: SectionGeometry) -> Array:
    """The six rigid-body modes as harmonic amplitudes (6, dofs): axial translation and rotation
    about the axis ($n = 0$), then translation along and across the load point's radius and
    the two tilts ($n = 1$, symmetric and antisymmetric set)."""
    rn, zn = node_coordinates(mesh, geom)
    zeros, ones = jnp.zeros_like(rn), jnp.ones_like(rn)

    def per_node(u, v, w):
        return jnp.stack([u, v, w], axis=1).ravel()

    translation, tilt = per_node(ones, -ones, zeros), per_node(zn, -zn, -rn)
    return jnp.stack(
        [per_node(zeros, zeros, ones), per_node(zeros, rn, zeros), translation, tilt, translation, tilt]
    )


class SolidProblem(NamedTuple):
    """The solid model's inputs for one unit mesh force: what `solve_harmonics` and `harmonic_gram` solve.

    - `mesh`, `geom`: the section mesh (static) and its breakpoints (m).
    - `youngs_modulus` (Pa), `poisson_ratio` (-).
    - `unit_load`: $(F_r, F_t, M)$ per N at the root point.
    - `half_angle`: of the load patch (rad).
    - `n_harmonics`: $N$ (static).
    - `scale`: each element's modulus factor.
    """

    mesh: SectionMesh
    geom: SectionGeometry
    youngs_modulus: ScalarLike
    poisson_ratio: ScalarLike
    unit_load: Array
    half_angle: ScalarLike
    n_harmonics: int
    scale: Array


#: Harmonics $0 \dots$ this solved exactly by `harmonic_gram`; the tail above is interpolated.
EXACT_HARMONICS = 12
#: Chebyshev points in $\log\nu$ on [`EXACT_HARMONICS`, 96] through which the tail is
#: interpolated; above 96 harmonics as many per unit of $\log\nu$ as on [12, 96].
# The compliance's largest error against every harmonic solved (96 harmonics; paper stage at
# t = 3, 6, 18 mm and a 20 mm sleeve, elastic and with a rigid rim): 4e-12 with (12, 24),
# 7e-10 with (12, 20), 3e-9 with (12, 16); in 1/nu instead of log nu, (12, 20) gave 1e-9.
# 24 points at every N gave 5.6e-10 at N = 256; 24 per log(96/12) there, 6e-13. Fewer than 24
# below 96 (the same density) gave 1.8e-10 at N = 40, 24 points 1.3e-12.
TAIL_NODES = 24
_TAIL_REFERENCE = 96  # the harmonic count TAIL_NODES was measured at (the default's)


def harmonic_points(n_harmonics: int, interpolate: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The harmonic numbers $\\nu_k$ `harmonic_gram` solves at and the matrix $P$ that gives every harmonic from them.

    $\\hat G(n) = \\sum_k P_{nk} \\hat G(\\nu_k)$ for $n = 0 \\dots N$: the identity
    where every harmonic is solved (`interpolate=False`, or $N$ too small for the
    tail to save a solve); else the exact harmonics $0 \\dots$ `EXACT_HARMONICS`
    and Chebyshev points (second kind) in $x = \\log\\nu$ on $[n_0, N]$ (`TAIL_NODES`
    up to N = 96, as many per unit of $\\log\\nu$ above), $P$ the barycentric
    interpolation of $\\nu\\hat G(\\nu)$ (which tends to a constant) divided by $n$.
    Static (NumPy): (points,), (N + 1, points).
    """
    n0 = EXACT_HARMONICS
    every = np.arange(n_harmonics + 1, dtype=float)
    if not interpolate or n_harmonics <= n0:
        return every, np.eye(n_harmonics + 1)
    m = max(
        TAIL_NODES, math.ceil(TAIL_NODES * math.log(n_harmonics / n0) / math.log(_TAIL_REFERENCE / n0) - 1e-9)
    )
    if n_harmonics - n0 + 1 <= m:  # the tail would take as many solves as it has harmonics
        return every, np.eye(n_harmonics + 1)
    j = np.arange(m)
    lo, hi = math.log(n0), math.log(n_harmonics)
    x_nodes = 0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * j[::-1] / (m - 1))  # ascending, ends exact
    nu_tail = np.exp(x_nodes)
    nu_tail[0], nu_tail[-1] = n0, n_harmonics
    weights = np.where((j == 0) | (j == m - 1), 0.5, 1.0) * (-1.0) ** j
    n = every[n0 + 1 :]
    d = np.log(n)[:, None] - x_nodes[None, :]
    hit = np.abs(d) < 1e-13
    c = np.where(hit.any(axis=1, keepdims=True), hit.astype(float), weights / np.where(hit, 1.0, d))
    c = c / c.sum(axis=1, keepdims=True) * nu_tail[None, :] / n[:, None]
    points = np.concatenate([every[:n0], nu_tail])
    matrix = np.zeros((n_harmonics + 1, len(points)))
    matrix[: n0 + 1, : n0 + 1] = np.eye(n0 + 1)
    matrix[n0 + 1 :, n0:] = c
    return points, matrix


def _harmonic_systems(problem: SolidProblem):
    """The harmonics' systems: `(loads, system, inputs, strip_dofs, basis, coef)`.

    `system(n, w, rhs, hold)`, for one harmonic's entries of `inputs`, is its
    supported stiffness band (dofs, p + 1) and right-hand sides (dofs, 11:
    the two sets' mesh loads, then a unit load on each bolt-strip dof);
    `loads` (N + 1, 2, dofs). The bands are formed inside each group of
    `grouped_vmap` (not all N + 1 at once: 11 MB for the default mesh).
    `system` also takes a real `n` with `w` = 1 and the load's two patterns
    `basis` (2, dofs) as `rhs`: `loads[n]` is `coef[n]` (N + 1, 2 patterns, 2 sets) of them.
    """
    mesh, geom, youngs_modulus, poisson_ratio, unit_load, half_angle, n_harmonics, scale = problem
    f = element_fields(mesh, geom)
    d = elasticity(youngs_modulus, poisson_ratio)
    k0, k1, k2 = stiffness_parts(mesh, f, d, scale)
    dtype = k0.dtype
    rf, b = geom.r_breaks[0], geom.z_breaks[1]
    amps = patch_amplitudes(unit_load, rf, half_angle, b)
    a_n, b_n, d_n = patch_coefficients(n_harmonics, half_angle, amps)
    wn = harmonic_weights(n_harmonics, dtype)
    size = k0.shape[0]
    ends = jnp.asarray(mesh.load_weights) * b * rf  # consistent nodal area per unit traction
    u_dofs, v_dofs = 3 * mesh.load_nodes, 3 * mesh.load_nodes + 1
    n = jnp.arange(n_harmonics + 1)
    zero = n == 0

    # The load's two spatial patterns on the root surface (radial, tangential) and each harmonic's
    # coefficients of them: coef[n, pattern, set]. Symmetric set (cos, sin, cos): radial cosine
    # load; at n = 0 it also carries the torsion (u_theta = V, the mean tangential shear).
    # Antisymmetric set (sin, -cos, sin): radial sine load and the tangential cosine load (with
    # the set's minus sign).
    basis = jnp.zeros((2, size), dtype).at[0, u_dofs].set(ends).at[1, v_dofs].set(ends)
    coef = jnp.stack(
        [
            jnp.stack([wn * a_n, wn * b_n], axis=-1),
            jnp.stack([jnp.where(zero, wn * d_n, 0.0), jnp.where(zero, 0.0, -wn * d_n)], axis=-1),
        ],
        axis=1,
    )  # (N+1, 2, 2)
    loads = jnp.einsum("nbs,bd->nsd", coef, basis)  # (N+1, 2, dofs)

    strip_dofs = (3 * mesh.strip[:, None] + np.arange(3)).ravel()  # (9,): node-major, (U, V, W)
    mid = 3 * int(mesh.strip[1])
    held = np.zeros((n_harmonics + 1, size), bool)
    held[0, [mid + 2, mid + 1]] = True
    held[1, [mid, mid + 2]] = True
    unit_strip = jnp.zeros((size, 9), dtype).at[strip_dofs, jnp.arange(9)].set(1.0)

    # The band by columns (band[j, r] = K[j + r, j]): per harmonic O(dofs x bandwidth), not dofs^2.
    b0, b1, b2 = (band_of(k, mesh.bandwidth) for k in (k0, k1, k2))
    band_rows = jnp.minimum(jnp.arange(size)[:, None] + jnp.arange(mesh.bandwidth + 1)[None, :], size - 1)
    diagonal = jnp.arange(mesh.bandwidth + 1) == 0

    def one(nn, w, rhs_load, hold):
        band = w * (b0 + nn * b1 + nn**2 * b2)
        cut = hold[:, None] | hold[band_rows]
        band = jnp.where(cut, 0.0, band) + (hold[:, None] & diagonal).astype(dtype)
        rhs = jnp.where(hold[:, None], 0.0, jnp.concatenate([rhs_load.T, unit_strip], axis=1))
        return band, rhs  # (dofs, p + 1), (dofs, 11)

    return loads, one, (n.astype(dtype), wn, loads, jnp.asarray(held)), strip_dofs, basis, coef


def solve_harmonics(problem: SolidProblem) -> Harmonics:
    """Every harmonic's response to one unit mesh force at $\\theta = 0$ and to unit bolt-strip loads.

    The harmonics 0 and 1 hold the six rigid-body modes; there a statically
    determinate support (the middle strip node's $W, V$ at $n = 0$, its
    $U, W$ at $n = 1$) makes the harmonic solvable. `bolted` adds the
    rigid-body amplitudes as unknowns with the equilibrium of all loads as
    their equations, so the support carries nothing and the result is exact.
    """
    loads, system, inputs, strip_dofs, _, _ = _harmonic_systems(problem)
    x = grouped_vmap(lambda *a: banded_spd_solve(*system(*a)), *inputs)
    return Harmonics(
        loads,
        jnp.swapaxes(x[:, :, :2], 1, 2),
        x[:, :, 2:],
        rigid_modes(problem.mesh, problem.geom),
        strip_dofs,
    )


class HarmonicGram(NamedTuple):
    """What the bolted ring's compliance needs of the harmonic solves: their work-conjugate products.

    Per harmonic $n = 0 \\dots N$, with $u$ the responses of `Harmonics`:

    - `load_work`: (N + 1, 2), each set's mesh load times its response (m/N).
    - `strip_load`: (N + 1, 2, 9), the mesh loads' response at the bolt-strip dofs.
    - `strip_strip`: (N + 1, 9, 9), the strip dofs' response to unit loads on them.
    - `load_modes`: (6,), the mesh loads' work on the rigid-body modes (`Harmonics.modes`).
    - `strip_modes`: (6, 9), the rigid-body modes at the strip dofs.
    """

    load_work: Array
    strip_load: Array
    strip_strip: Array
    load_modes: Array
    strip_modes: Array


def _gram(loads, modes, strip_dofs, load_work, strip_load, strip_strip) -> HarmonicGram:
    load_modes = jnp.einsum("kd,kd->k", loads[MODE_HARMONIC, MODE_SET], modes)
    return HarmonicGram(load_work, strip_load, strip_strip, load_modes, modes[:, strip_dofs])


def harmonic_gram(problem: SolidProblem, interpolate: bool = True) -> HarmonicGram:
    """`gram_of(solve_harmonics(...))`, computed without the displacement fields.

    Each harmonic's $B^\\top K_n^{-1} B$ for its 11 right-hand sides $B$, from
    $\\hat G(\\nu) = F^\\top (K_0 + \\nu K_1 + \\nu^2 K_2)^{-1} F$ of the load's two
    patterns and the 9 bolt-strip dofs $F$ at the points of `harmonic_points`
    (`jaxgear._core.linalg.banded_spd_gram`: the forward substitution fused
    into the Cholesky sweep, no back substitution), then $B = F\\,C_n$ with the
    harmonic's patch coefficients $C_n$ and $K_n = w_n(\\dots)$:
    $B^\\top K_n^{-1} B = C_n^\\top \\hat G(n) C_n / w_n$. The compliance and the
    bolt flexibility need nothing else. `interpolate=False`: every harmonic solved.
    """
    loads, system, inputs, strip_dofs, basis, coef = _harmonic_systems(problem)
    points, interp = harmonic_points(problem.n_harmonics, interpolate)
    dtype, k = basis.dtype, len(points)
    # Only the harmonics 0 and 1 (the first two points) hold support dofs.
    held = jnp.zeros((k, basis.shape[1]), bool).at[:2].set(inputs[3][:2])
    rhs = jnp.broadcast_to(basis, (k, *basis.shape))
    g_hat = grouped_vmap(
        lambda *a: banded_spd_gram(*system(*a)), jnp.asarray(points, dtype), jnp.ones(k, dtype), rhs, held
    )  # (points, 11, 11)
    g_hat = jnp.einsum("nk,kij->nij", jnp.asarray(interp, dtype), g_hat)  # (N + 1, 11, 11)
    wn = inputs[1][:, None, None]
    load_load = jnp.einsum("nbs,nbc,nct->nst", coef, g_hat[:, :2, :2], coef) / wn
    strip_load = jnp.einsum("nbs,nbj->nsj", coef, g_hat[:, :2, 2:]) / wn
    load_work = jnp.stack([load_load[:, 0, 0], load_load[:, 1, 1]], axis=1)
    return _gram(
        loads,
        rigid_modes(problem.mesh, problem.geom),
        strip_dofs,
        load_work,
        strip_load,
        g_hat[:, 2:, 2:] / wn,
    )


def gram_of(h: Harmonics) -> HarmonicGram:
    """The `HarmonicGram` of the full solve `h` (the stress path, which keeps the fields)."""
    sd = h.strip_dofs
    return _gram(
        h.load, h.modes, sd, jnp.sum(h.load * h.u_load, axis=-1), h.u_load[:, :, sd], h.u_strip[:, sd, :]
    )


def _bolt_operators(n_harmonics: int, bolt_angles: Array, half_angle) -> Array:
    """Generalised-load operators of a patch force at each bolt: (N + 1, 2 sets, n_b, 9 strip dofs).

    A force $\\rho$ spread over $|\\theta - \\theta_j| \\le \\beta$ loads harmonic
    $n$ by $\\rho\\,s_n(\\cos n\\theta_j, \\sin n\\theta_j)$ with
    $s_n = \\sin(n\\beta)/(n\\beta)$; the patch average of the displacement is
    the same operator's transpose. Components (r, theta, z): symmetric set
    $(c, s, c)$ (at $n = 0$: $(1, 1, 1)$, theta being the torsion),
    antisymmetric $(s, -c, s)$ (0 at $n = 0$).
    """
    n = jnp.arange(n_harmonics + 1)[:, None]
    x = n * half_angle
    zero = n == 0
    sinc = jnp.where(zero, 1.0, jnp.sin(x) / jnp.where(zero, 1.0, x))
    c = sinc * jnp.cos(n * bolt_angles[None, :])
    s = sinc * jnp.sin(n * bolt_angles[None, :])
    sym = jnp.stack([c, jnp.where(zero, 1.0, s), c], axis=-1)
    anti = jnp.where(zero[..., None], 0.0, jnp.stack([s, -c, s], axis=-1))
    return jnp.tile(jnp.stack([sym, anti], axis=1), 3)  # node-major strip dofs


class Bolted(NamedTuple):
    """The bolted ring under the unit mesh force at one bolt angle.

    - `compliance`: work-conjugate line-of-action deflection per unit force (m/N).
    - `bolt_forces`: (n_b, 3, 3), each bolt's force on the flange, strip node (inner,
      middle, outer) x (r, theta, z), per unit mesh force (-).
    - `rigid`: (6,) rigid-body amplitudes of the determinate solution (m/N, rad/N).
    """

    compliance: Array
    bolt_forces: Array
    rigid: Array


class BoltFlexibility(NamedTuple):
    """$H$ in the bolts' discrete Fourier basis (`bolt_flexibility`).

    - `inverse`: (n_b, 9, 9) complex, $\\hat H_k^{-1}$ for $k = 0 \\dots n_b - 1$.
    - `dft`: (n_b, n_b) complex, $e^{-2\\pi i k j/n_b}$.
    """

    inverse: Array
    dft: Array

    def solve(self, b: Array) -> Array:
        """$H^{-1} b$ for `b` (9 n_b, k): the transform, one 9 x 9 product per wavenumber, the inverse transform."""
        n_bolts = self.dft.shape[0]
        b_hat = jnp.einsum("kj,jac->kac", self.dft, b.reshape(n_bolts, 9, -1))
        x_hat = jnp.einsum("kab,kbc->kac", self.inverse, b_hat)
        x = jnp.einsum("kj,kac->jac", jnp.conj(self.dft), x_hat) / n_bolts
        return jnp.real(x).reshape(b.shape)


def bolt_flexibility(g: HarmonicGram, n_bolts: int, bolt_half_angle) -> BoltFlexibility:
    """$H$, inverted: the patch-mean strip displacement at each bolt per unit force at each bolt, (9 n_b)^2.

    It depends on the bolts' angle differences only, so one inverse serves every mesh-point
    angle; and, the bolts being equally spaced, $H$ is block-circulant,
    $H_{ji} = H_{(j - i) \\bmod n_b}$ (9 x 9 blocks): the discrete Fourier transform over
    the bolts turns it into $n_b$ Hermitian blocks $\\hat H_k = \\sum_d H_d e^{-2\\pi i k d/n_b}$,
    each inverted on its own (9 unknowns, not $9 n_b$).
    """
    n_harmonics = g.load_work.shape[0] - 1
    ops = _bolt_operators(n_harmonics, 2 * jnp.pi * jnp.arange(n_bolts) / n_bolts, bolt_half_angle)
    column = jnp.einsum("nsja,nab,nsb->jab", ops, g.strip_strip, ops[:, :, 0])  # H_d = H[d, 0]
    phase = 2 * np.pi * np.outer(np.arange(n_bolts), np.arange(n_bolts)) / n_bolts
    dft = jax.lax.complex(jnp.asarray(np.cos(phase), column.dtype), jnp.asarray(-np.sin(phase), column.dtype))
    blocks = jnp.einsum("kd,dab->kab", dft, column)
    eye = jnp.eye(9, dtype=blocks.dtype)
    return BoltFlexibility(jax.vmap(lambda h: small_solve(h, eye))(blocks), dft)


def bolted(g: HarmonicGram, flexibility: BoltFlexibility, angle, n_bolts: int, bolt_half_angle) -> Bolted:
    """Hold each bolt patch's mean strip displacement at zero, the bolts at $2\\pi j/n_b$ - `angle`.

    `flexibility` is `bolt_flexibility(g, n_bolts, bolt_half_angle)`. The bolt
    forces are Lagrange multipliers; with the six rigid-body amplitudes
    $\\alpha$ and the equilibrium of all loads they solve
    $\\begin{pmatrix} H & \\Phi \\\\ \\Phi^\\top & 0 \\end{pmatrix}\\binom{\\rho}{\\alpha} = -\\binom{\\bar u_L}{r_L}$,
    by the Schur complement ($H$ is positive definite).
    """
    n_harmonics = g.load_work.shape[0] - 1
    ops = _bolt_operators(n_harmonics, 2 * jnp.pi * jnp.arange(n_bolts) / n_bolts - angle, bolt_half_angle)
    u_bar = jnp.einsum("nsja,nsa->ja", ops, g.strip_load)  # (n_b, 9)
    phi = jnp.stack(
        [(ops[m, s_] * g.strip_modes[k]).ravel() for k, (m, s_) in enumerate(zip(MODE_HARMONIC, MODE_SET))],
        axis=1,
    )  # (9 n_b, 6)
    r_load = g.load_modes
    # H is SPD: eliminate rho, then the 6 x 6 Schur complement gives alpha.
    x = flexibility.solve(jnp.concatenate([u_bar.reshape(-1, 1), phi], axis=1))
    h_u, h_phi = x[:, 0], x[:, 1:]
    alpha = small_solve(phi.T @ h_phi, r_load - phi.T @ h_u)
    rho = (-(h_u + h_phi @ alpha)).reshape(n_bolts, 9)
    comp = jnp.sum(g.load_work) + jnp.sum(u_bar * rho) + r_load @ alpha
    return Bolted(comp, rho.reshape(n_bolts, 3, 3), alpha)


def displacement(h: Harmonics, b: Bolted, angle, n_bolts: int, bolt_half_angle) -> Array:
    """The harmonic amplitudes of the displacement, (N + 1, 2, dofs) (m per N of mesh force)."""
    n_harmonics = h.load.shape[0] - 1
    ops = _bolt_operators(n_harmonics, 2 * jnp.pi * jnp.arange(n_bolts) / n_bolts - angle, bolt_half_angle)
    strip_load = jnp.einsum("nsja,ja->nsa", ops, b.bolt_forces.reshape(n_bolts, 9))
    u = h.u_load + jnp.einsum("nda,nsa->nsd", h.u_strip, strip_load)
    return jnp.asarray(u).at[MODE_HARMONIC, MODE_SET].add(b.rigid[:, None] * h.modes)


def stresses(mesh: SectionMesh, geom: SectionGeometry, d: Array, u: Array, points, theta: Array) -> Array:
    """Stress (rr, tt, zz, rz, rt, tz) at the local `points` of every element and each `theta` (Pa per N).

    Shape (theta, elements, points, 6). The symmetric set's first four
    components go with $\\cos n\\theta$, its shears with $\\sin n\\theta$; the
    antisymmetric set's with $\\sin n\\theta$ and $-\\cos n\\theta$.
    """
    return field_stresses(mesh, np.arange(len(mesh.cells)), element_fields(mesh, geom, points), d, u, theta)


def field_stresses(
    mesh: SectionMesh, elements: np.ndarray, f: ElementFields, d: Array, u: Array, theta: Array
) -> Array:
    """`stresses` at the points of `f`, shape data of `elements` (`element_fields`, `line_fields`)."""
    b0, b1 = strain_operators(f)
    dofs = (3 * mesh.nodes[elements, :, None] + np.arange(3)).reshape(len(elements), 27)
    ue = u[:, :, dofs]  # (N+1, 2, el, 27)
    n = jnp.arange(u.shape[0], dtype=u.dtype)
    strain = jnp.einsum("epij,nsej->nsepi", b0, ue) + n[:, None, None, None, None] * jnp.einsum(
        "epij,nsej->nsepi", b1, ue
    )
    stress = jnp.einsum("ij,nsepj->nsepi", d, strain)
    c = jnp.cos(n[:, None] * theta[None, :])  # (N+1, theta)
    s = jnp.sin(n[:, None] * theta[None, :])
    normal = jnp.arange(6) < 4
    sym = (
        jnp.einsum("nt,nepi->tepi", c, stress[:, 0]) * normal
        + jnp.einsum("nt,nepi->tepi", s, stress[:, 0]) * ~normal
    )
    anti = (
        jnp.einsum("nt,nepi->tepi", s, stress[:, 1]) * normal
        - jnp.einsum("nt,nepi->tepi", c, stress[:, 1]) * ~normal
    )
    # At n = 0 the symmetric set's shears are the torsion's (u_theta = V): constant in theta.
    torsion = stress[0, 0] * ~normal
    return sym + anti + torsion[None]


def von_mises(stress: Array) -> Array:
    """Von Mises stress of components (rr, tt, zz, rz, rt, tz) on the last axis (Pa)."""
    sr, st, sz, trz, trt, ttz = (stress[..., i] for i in range(6))
    return jnp.sqrt(
        0.5 * ((sr - st) ** 2 + (st - sz) ** 2 + (sz - sr) ** 2) + 3.0 * (trz**2 + trt**2 + ttz**2)
    )
