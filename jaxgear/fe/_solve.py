"""Linear-elastic solve of the ring structure under one mesh force (scikit-fem).

Quadratic (serendipity) hexahedra on the structured mesh (`jaxgear.fe.ring_mesh`). The mesh force of one ring–planet
tooth pair acts on the root surface under the loaded tooth (one tooth pitch
wide, over the face width) as a traction with the force's resultant and its
moment about the root point: the radial pressure varies linearly across the
patch. The ring teeth themselves are rigid here (their compliance is the
energy method's), as in the package's beam model.

The line-of-action deflection is the work-conjugate one,
$\\delta = f^\\top u / F$, with $f$ the nodal load vector of the mesh force
$F$: the compliance is $f^\\top K^{-1} f / F^2$.
"""

import dataclasses

import numpy as np
import pymetis
import scipy.sparse
import scipy.sparse.linalg
import skfem
from skfem.models.elasticity import lame_parameters

from ._geometry import RingGeometry, angle_offset
from ._mesh import Resolution, RingMesh, ring_mesh

# Serendipity quadratic hexahedra: quadratic along every edge, so one element
# through the sleeve wall carries its bending without locking, with about half
# the unknowns of the triquadratic `ElementHex2` (within 1.5 % on K_fr at the
# coarsest mesh, t = 6 mm).
ELEMENT = skfem.ElementHexS2


def tooth_load(g: RingGeometry, pitch_radius: float, pressure_angle: float, half_tooth_angle: float):
    """Unit mesh force on the ring at its root point: $(F_r, F_t, M)$ per newton (-, -, m).

    The contact point A at the pitch radius, off the tooth centre line by the
    tooth's half-thickness angle; force along the line of action (paper Fig. 6),
    moment about the root point $(r_f, 0)$ of the tooth's frame.
    """
    a_x = pitch_radius * np.cos(half_tooth_angle)
    a_y = pitch_radius * np.sin(half_tooth_angle)
    f_r = np.sin(pressure_angle + half_tooth_angle)
    f_t = -np.cos(pressure_angle + half_tooth_angle)
    m = (a_x - g.root_radius) * f_t - a_y * f_r
    return f_r, f_t, m


@dataclasses.dataclass(frozen=True)
class RingSolution:
    """One FE solve: the mesh, its basis, and a displacement per load case.

    - `displacement`, `load`: shape `(n_dofs, n_angles)`: the solution and the
      nodal load vector of each mesh force at `ring.load_angles`.
    - `compliance`: line-of-action deflection per unit mesh force at each angle (m/N).
    """

    geometry: RingGeometry
    ring: RingMesh
    basis: skfem.Basis
    displacement: np.ndarray
    load: np.ndarray
    force: float
    compliance: np.ndarray
    n_dofs: int

    @property
    def stiffness(self) -> np.ndarray:
        """Line-of-action stiffness $K_{fr}$ at each angle (N/m)."""
        return 1.0 / self.compliance


def elasticity_matrix(mesh, basis: skfem.Basis, lam: float, mu: float, chunk: int = 512):
    """The isotropic linear-elastic stiffness matrix on `basis` (a vector basis of `ELEMENT`).

    The same matrix as `skfem.asm(linear_elasticity(lam, mu), basis)` (to 6e-16),
    built from the scalar element's gradients by `numpy.einsum` over element
    chunks: the generic form assembly evaluates the form once per pair of local
    basis functions (60 x 60 here): 6.1 s against 0.85 s on a 1170-element mesh.
    """
    scalar = skfem.Basis(mesh, ELEMENT(), quadrature=basis.quadrature)
    grads = np.stack([np.asarray(scalar.basis[i][0].grad) for i in range(len(scalar.basis))])  # (n, 3, el, q)
    dx = scalar.dx  # (el, q)
    n = grads.shape[0]
    dofs = basis.element_dofs  # (3n, el): local vector dof 3i + c is scalar dof i, component c
    rows, cols, vals = [], [], []
    eye = np.eye(3)
    for start in range(0, dx.shape[0], chunk):
        sl = slice(start, start + chunk)
        g = grads[:, :, sl]
        w = dx[sl]
        # K[e, i, a, j, b] = sum_q w (lam g_ia g_jb + mu g_ib g_ja + mu delta_ab g_ic g_jc)
        gw = g * w[None, None]
        k = lam * np.einsum("iaeq,jbeq->eiajb", gw, g, optimize=True)
        k += mu * np.einsum("ibeq,jaeq->eiajb", gw, g, optimize=True)
        k += mu * np.einsum("iceq,jceq,ab->eiajb", gw, g, eye, optimize=True)
        k = k.reshape(-1, 3 * n, 3 * n)
        d = dofs[:, sl].T  # (el, 3n)
        rows.append(np.repeat(d, 3 * n, axis=1).ravel())
        cols.append(np.tile(d, (1, 3 * n)).ravel())
        vals.append(k.ravel())
    size = basis.N
    return scipy.sparse.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size)
    ).tocsr()


def factorise(a):
    """Sparse LU of the (SPD) condensed stiffness matrix; returns a solve function.

    A METIS nested-dissection order (`pymetis`, in the `fe` extra) with SuperLU
    in symmetric mode: on the 93k-unknown mesh 9.6 s, against 21.6 s with
    SuperLU's own symmetric minimum-degree order and some ten times that with
    its default column order.
    """
    a = scipy.sparse.csr_matrix(a)
    graph = (a - scipy.sparse.diags(a.diagonal())).tocsr()
    graph.eliminate_zeros()
    perm, _ = pymetis.nested_dissection(
        adjacency=pymetis.CSRAdjacency(adj_starts=graph.indptr, adjacent=graph.indices)  # pyright: ignore[reportArgumentType]
    )
    p = np.asarray(perm)
    lu = scipy.sparse.linalg.splu(
        a[p][:, p].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )

    def solve(b):
        x = np.empty_like(b)
        x[p] = lu.solve(np.ascontiguousarray(b[p]))
        return x

    return solve


def _held_dofs(g: RingGeometry, rm: RingMesh, basis: skfem.Basis) -> np.ndarray:
    f = g.flange
    z3 = g.face_width + g.sleeve_height + f.thickness
    x = basis.doflocs
    r = np.hypot(x[0], x[1])
    th = np.arctan2(x[1], x[0])
    on_face = np.abs(x[2] - z3) < 1e-9
    if f.clamped:
        held = on_face
    else:
        span = 2 * np.pi / g.n_bolts
        dth = np.mod(th + 0.5 * span, span) - 0.5 * span  # angle from the nearest bolt
        half = 0.5 * f.bolt_patch
        tol = 1e-9
        held = (
            on_face & (np.abs(r - f.bolt_radius) <= half + tol) & (np.abs(dth * f.bolt_radius) <= half + tol)
        )
    return np.nonzero(held)[0]


def solve_ring(
    g: RingGeometry,
    angles,
    unit_load,
    *,
    force: float = 1.0,
    resolution: Resolution = Resolution(),
) -> RingSolution:
    """Solve the ring structure for a mesh force `force` (N) at each of `angles` (rad from bolt 0).

    `unit_load` is `(F_r, F_t, M)` per newton at the root point (`tooth_load`).
    All angles share one mesh (a load patch at each) and one factorisation.
    """
    rm = ring_mesh(g, angles, resolution)
    element = skfem.ElementVector(ELEMENT())
    basis = skfem.Basis(rm.mesh, element, intorder=4)
    lam, mu = lame_parameters(g.youngs_modulus, g.poisson_ratio)
    stiffness = elasticity_matrix(rm.mesh, basis, lam, mu)

    rf = g.root_radius
    comps = basis.split_indices()  # dof indices of the x, y, z components

    def patch_load(angle):
        # Three nodal load vectors on the patch -- radial pressure, tangential
        # shear, radial pressure varying linearly across the patch -- combined
        # so that their discrete resultant is exactly the mesh force and its
        # moment about the root point (the faceted surface would otherwise
        # miss them by ~1e-4).
        def on_patch(x):
            th = np.arctan2(x[1], x[0])
            # Facet midpoints of the faceted cylinder lie a chord's sag inside r_f.
            near_root = np.abs(np.hypot(x[0], x[1]) - rf) < 0.25 * rm.radial_size
            return near_root & (np.abs(angle_offset(th, angle)) <= rm.load_half_angle + 1e-9)

        fbasis = skfem.FacetBasis(rm.mesh, element, facets=rm.mesh.facets_satisfying(on_patch), intorder=4)

        def shape_load(kind):
            @skfem.LinearForm
            def traction(v, w):
                th = np.arctan2(w.x[1], w.x[0])
                s = rf * angle_offset(th, angle) / (rm.load_half_angle * rf)
                if kind == 0:
                    tx, ty = np.cos(th), np.sin(th)
                elif kind == 1:
                    tx, ty = -np.sin(th), np.cos(th)
                else:
                    tx, ty = s * np.cos(th), s * np.sin(th)
                return tx * v[0] + ty * v[1]

            return skfem.asm(traction, fbasis)

        shapes = np.stack([shape_load(k) for k in range(3)], axis=1)  # (dofs, 3)
        er = np.array([np.cos(angle), np.sin(angle)])
        et = np.array([-np.sin(angle), np.cos(angle)])
        root = rf * er
        x = basis.doflocs
        modes = np.zeros((basis.N, 3))  # unit e_r translation, e_t translation, rotation about the root point
        for c in range(2):
            modes[comps[c], 0] = er[c]
            modes[comps[c], 1] = et[c]
        modes[comps[0], 2] = -(x[1, comps[0]] - root[1])
        modes[comps[1], 2] = x[0, comps[1]] - root[0]
        resultants = modes.T @ shapes  # (F_r, F_t, M) of each shape
        target = force * np.asarray(unit_load, dtype=float)
        return shapes @ np.linalg.solve(resultants, target)

    loads = np.stack([patch_load(a) for a in rm.load_angles], axis=1)
    held = _held_dofs(g, rm, basis)
    free = np.setdiff1d(np.arange(basis.N), held)
    solve = factorise(stiffness[free][:, free])
    u = np.zeros_like(loads)
    u[free] = solve(loads[free])
    compliance = np.einsum("ij,ij->j", loads, u) / force**2
    return RingSolution(g, rm, basis, u, loads, force, compliance, int(free.size))


def sampling_basis(sol: RingSolution, per_axis: int = 3) -> skfem.Basis:
    """A basis of the solution's mesh whose "quadrature" points are a tensor grid of `per_axis`
    points per reference axis, faces included (the wall's surfaces, where bending stress peaks)."""
    x = np.linspace(0.0, 1.0, per_axis)
    pts = np.array(np.meshgrid(x, x, x, indexing="ij")).reshape(3, -1)
    return skfem.Basis(
        sol.ring.mesh, sol.basis.elem, quadrature=(pts, np.full(pts.shape[1], 1.0 / pts.shape[1]))
    )


def von_mises(sol: RingSolution, case: int = 0, basis: skfem.Basis | None = None) -> np.ndarray:
    """Von Mises stress of load case `case` at the points of `basis` (default: the solve's quadrature points) (Pa), shape (elements, points)."""
    g = sol.geometry
    lam, mu = lame_parameters(g.youngs_modulus, g.poisson_ratio)
    basis = sol.basis if basis is None else basis
    grad = np.asarray(basis.interpolate(sol.displacement[:, case]).grad)  # type: ignore[attr-defined]  # (3, 3, elements, points)
    eps = 0.5 * (grad + np.swapaxes(grad, 0, 1))
    tr = eps[0, 0] + eps[1, 1] + eps[2, 2]
    stress = 2.0 * mu * eps + lam * tr * np.eye(3)[:, :, None, None]
    dev = (
        stress - np.eye(3)[:, :, None, None] * (stress[0, 0] + stress[1, 1] + stress[2, 2])[None, None] / 3.0
    )
    return np.sqrt(1.5 * np.einsum("ij...,ij...->...", dev, dev))
