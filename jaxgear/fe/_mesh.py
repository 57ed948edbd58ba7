"""Structured hexahedral mesh of the ring structure (see the sketch in `jaxgear.fe`).

The cross-section $(r, z)$ is a tensor grid through every edge of the rim,
sleeve and flange and of the bolt patches; cells outside the L-shaped section
are dropped; the section is swept around the axis on a circumferential grid
through every bolt patch's and the load patch's edges, fine within one bolt
pitch of the load and coarse elsewhere, closed at $2\\pi$.
"""

import dataclasses

import numpy as np
import skfem

from ._geometry import RingGeometry, graded

RIM, SLEEVE, FLANGE = 0, 1, 2
# Local vertex offsets (r, theta, z) of skfem's hexahedron (its `init_tensor` order).
_OFFSETS = np.array([(0, 0, 0), (0, 1, 0), (1, 0, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1)])


@dataclasses.dataclass(frozen=True)
class Resolution:
    """Element counts and sizes of the mesh; `refined(f)` scales every count by `f` (rounded up).

    **Arguments:**

    - `wall`: elements through the sleeve wall and the flange.
    - `rim_radial`: elements across the rim below the sleeve wall.
    - `rim_axial`: elements along the rim's face width.
    - `sleeve_axial`: elements along the sleeve.
    - `fine_size`: circumferential element size within one bolt pitch of the load (m, at $R_o$).
    - `far_size`: circumferential element size elsewhere (m, at $R_o$).
    """

    wall: int = 1
    rim_radial: int = 1
    rim_axial: int = 3
    sleeve_axial: int = 6
    fine_size: float = 10e-3
    far_size: float = 40e-3

    def refined(self, factor: float) -> "Resolution":
        def up(n):
            return max(1, int(np.ceil(n * factor - 1e-9)))

        return Resolution(
            wall=up(self.wall),
            rim_radial=up(self.rim_radial),
            rim_axial=up(self.rim_axial),
            sleeve_axial=up(self.sleeve_axial),
            fine_size=self.fine_size / factor,
            far_size=self.far_size / factor,
        )


@dataclasses.dataclass(frozen=True)
class RingMesh:
    """A `skfem.MeshHex` of the ring structure with its regions and grids."""

    mesh: skfem.MeshHex
    region: np.ndarray  # per element: RIM, SLEEVE or FLANGE
    theta: np.ndarray  # circumferential nodes, [theta_0, theta_0 + 2 pi)
    load_angles: np.ndarray  # the centres of the load patches (rad from bolt 0)
    load_half_angle: float
    radial_size: float  # the smallest radial element size (m)


def _circumferential(g: RingGeometry, angles: np.ndarray, res: Resolution) -> tuple[np.ndarray, float]:
    span = 2 * np.pi / g.n_bolts
    start = 0.5 * (angles.min() + angles.max()) - np.pi
    half_load = np.pi / g.n_teeth  # one tooth pitch wide
    bolts = span * np.arange(g.n_bolts)
    bolts = start + np.mod(bolts - start, 2 * np.pi)
    half_bolt = 0.5 * g.flange.bolt_patch / g.flange.bolt_radius
    fine_lo, fine_hi = angles.min() - span, angles.max() + span
    breaks = [start, start + 2 * np.pi, fine_lo, fine_hi]
    for a in angles:
        breaks += [a - half_load, a + half_load]
    for b in bolts:
        breaks += [b - half_bolt, b + half_bolt]
    breaks = np.unique(np.clip(breaks, start, start + 2 * np.pi))
    nodes = [breaks[:1]]
    for a, b in zip(breaks[:-1], breaks[1:]):
        mid = 0.5 * (a + b)
        size = res.fine_size if fine_lo - 1e-12 <= mid <= fine_hi + 1e-12 else res.far_size
        nodes.append(graded([a, b], size / g.outer_radius)[1:])
    theta = np.concatenate(nodes)
    return theta[:-1], half_load  # drop 2 pi: the grid is periodic


def ring_mesh(g: RingGeometry, angles, res: Resolution = Resolution()) -> RingMesh:
    """The structured mesh with a load patch at each of `angles` (rad from bolt 0, within one bolt pitch)."""
    angles = np.atleast_1d(np.asarray(angles, dtype=float))
    span = 2 * np.pi / g.n_bolts
    if angles.min() < -span or angles.max() > 2 * span or np.ptp(angles) > span:
        raise ValueError(
            f"angles={angles.tolist()!r} are invalid: they must lie within one bolt pitch ({span:.6g} rad)."
        )
    half = np.pi / g.n_teeth
    if angles.size > 1 and np.diff(np.sort(angles)).min() < 2 * half:
        raise ValueError(
            f"angles={angles.tolist()!r} are invalid: load patches (one tooth pitch wide) must not overlap."
        )
    f = g.flange
    t, ro, rf = g.sleeve_thickness, g.outer_radius, g.root_radius
    r_nodes = np.concatenate(
        [
            np.linspace(rf, ro - t, res.rim_radial + 1),
            np.linspace(ro - t, ro, res.wall + 1)[1:],
            graded(
                [ro, f.bolt_radius - 0.5 * f.bolt_patch, f.bolt_radius + 0.5 * f.bolt_patch, f.outer_radius],
                f.bolt_patch,
            )[1:],
        ]
    )
    z1, z2 = g.face_width, g.face_width + g.sleeve_height
    z3 = z2 + f.thickness
    z_nodes = np.concatenate(
        [
            np.linspace(0.0, z1, res.rim_axial + 1),
            np.linspace(z1, z2, res.sleeve_axial + 1)[1:],
            np.linspace(z2, z3, res.wall + 1)[1:],
        ]
    )
    theta, half_load = _circumferential(g, angles, res)
    nt, nz = len(theta), len(z_nodes)
    rc = 0.5 * (r_nodes[1:] + r_nodes[:-1])
    zc = 0.5 * (z_nodes[1:] + z_nodes[:-1])
    R, Z = np.meshgrid(rc, zc, indexing="ij")
    region = np.full(R.shape, -1)
    region[(R < ro) & (Z < z1)] = RIM
    region[(R > ro - t) & (R < ro) & (Z > z1) & (Z < z2)] = SLEEVE
    region[(R > ro - t) & (Z > z2)] = FLANGE
    ci, ck = np.nonzero(region >= 0)
    cj = np.arange(nt)
    # Cells (i, j, k) for every active section cell and every circumferential cell.
    i = np.repeat(ci, nt)
    k = np.repeat(ck, nt)
    j = np.tile(cj, len(ci))
    corners = np.stack([((i + di) * nt + np.mod(j + dj, nt)) * nz + (k + dk) for di, dj, dk in _OFFSETS])
    used, t_local = np.unique(corners, return_inverse=True)
    t_local = t_local.reshape(corners.shape)
    ii, rem = np.divmod(used, nt * nz)
    jj, kk = np.divmod(rem, nz)
    r, th, z = r_nodes[ii], theta[jj], z_nodes[kk]
    p = np.stack([r * np.cos(th), r * np.sin(th), z])
    mesh = skfem.MeshHex(p, t_local.astype(np.int64))
    return RingMesh(
        mesh, region[ci, ck].repeat(nt), theta, angles, float(half_load), float(np.diff(r_nodes).min())
    )
