"""Mesh stiffness of a planetary system over the mesh cycle, rigid or flexible ring.

The sun–planet mesh is the energy-method stiffness of its tooth pairs. The
ring–planet mesh adds the flexible ring's structural compliance in series
with the whole mesh (the rim carries the sum of the pair forces):

$$k_{rp}(\\varphi, \\theta) = \\Big(\\frac{1}{\\sum_k k_{pair}(s_k(\\varphi))} + \\frac{1}{K_{fr}(\\theta)}\\Big)^{-1}$$

with $\\varphi$ the mesh phase and $\\theta$ the mesh point's angle from a bolt.
"""

import equinox as eqx
import jax.numpy as jnp

from .._core.custom_types import Array, MeshName, Scalar
from .._gears.contact import check_mesh_name
from .._gears.mesh import cycle_mean, pair_positions, rigid_mesh_stiffness_at
from .._gears.planetary import mesh_geometry
from .._ring.structure import ring_structural_compliance
from .system import PlanetarySystem


def ring_structural_stiffness(
    system: PlanetarySystem, angle, *, rigid_rim: bool = False, rigid_sleeve: bool = False
):
    """The flexible ring's stiffness along the line of action, $K_{fr}$ (N/m).

    **Arguments:**

    - `system`, a `PlanetarySystem`.
    - `angle` of the mesh point from a bolt (rad; periodic with $2\\pi/n_b$; any shape).
    - `rigid_rim`, `rigid_sleeve`: make that part rigid (both: infinite).

    Paper §III.B: $K_{fr} = F/(\\delta_r + \\delta_t)$. One compiled program per
    angle shape and flags, shared by every caller (the stiffness tables, the
    sleeve study, the budget): the angle is always an array, never a static float.
    """
    return _ring_structural_stiffness(
        system, jnp.asarray(angle, dtype=jnp.result_type(float)), rigid_rim, rigid_sleeve
    )


@eqx.filter_jit
def _ring_structural_stiffness(system, angle, rigid_rim, rigid_sleeve):
    c = ring_structural_compliance(
        system.gears.ring,
        system.material,
        system.ring_structure,
        angle,
        rigid_rim=rigid_rim,
        rigid_sleeve=rigid_sleeve,
    )
    return 1.0 / c


def _structural_stiffness(system, mesh, bolt_angle, rigid_ring, rigid_rim, rigid_sleeve):
    """$K_{fr}$ at `bolt_angle`, or None where the mesh has no ring compliance."""
    if mesh == "sun" or rigid_ring or (rigid_rim and rigid_sleeve):
        return None
    return ring_structural_stiffness(system, bolt_angle, rigid_rim=rigid_rim, rigid_sleeve=rigid_sleeve)


def _in_series(k, k_fr):
    return k if k_fr is None else 1.0 / (1.0 / k + 1.0 / k_fr)


def mesh_stiffness_at(
    system: PlanetarySystem,
    mesh: MeshName,
    phase,
    bolt_angle=0.0,
    *,
    rigid_ring: bool = False,
    rigid_rim: bool = False,
    rigid_sleeve: bool = False,
):
    """Mesh stiffness (N/m) at mesh `phase` — the pure evaluator used inside jitted code.

    **Arguments:**

    - `system`: a `PlanetarySystem`.
    - `mesh`: `"sun"` or `"ring"`.
    - `phase`: fraction of a mesh cycle (any real; taken modulo 1; any shape).
      Phase 0 is the instant a new pair enters contact; a pair leaves at
      $\\varepsilon - 1$. The stiffness is right-continuous at both jumps.
    - `bolt_angle`: angle of the mesh point from a bolt (rad), broadcast with
      `phase`; ring mesh only.
    - `rigid_ring`: ignore the ring's structural compliance (the limit of a
      rigid rim and a rigid sleeve); `rigid_rim`, `rigid_sleeve`: only one part.
    """
    check_mesh_name(mesh)
    k = rigid_mesh_stiffness_at(
        system.gears, system.material, mesh, phase, system.quadrature_order, system.tooth_model
    )
    # K_fr depends on the bolt angle only: evaluate it once per angle, not per phase.
    return _in_series(k, _structural_stiffness(system, mesh, bolt_angle, rigid_ring, rigid_rim, rigid_sleeve))


def mean_mesh_stiffness(
    system: PlanetarySystem,
    mesh: MeshName,
    bolt_angle=0.0,
    *,
    rigid_ring: bool = False,
    rigid_rim: bool = False,
    rigid_sleeve: bool = False,
    order: int | None = None,
) -> Scalar:
    """Mean over one mesh cycle (N/m), exact to quadrature precision.

    The cycle is split at the jump $\\varphi = \\varepsilon - \\lfloor\\varepsilon\\rfloor$;
    each smooth piece is integrated by Gauss–Legendre (`order` points,
    default `system.quadrature_order`).
    """
    check_mesh_name(mesh)
    k_fr = _structural_stiffness(system, mesh, bolt_angle, rigid_ring, rigid_rim, rigid_sleeve)
    return _cycle_mean_in_series(system, mesh, k_fr, order)


def _cycle_mean_in_series(system, mesh, k_fr, order=None):
    # One ring solve (k_fr) for both pieces of the cycle, not one per piece.
    gears, material, q = system.gears, system.material, system.quadrature_order
    return cycle_mean(
        gears,
        mesh,
        lambda ph: _in_series(
            rigid_mesh_stiffness_at(gears, material, mesh, ph, q, system.tooth_model), k_fr
        ),
        q if order is None else order,
    )


class MeshStiffness(eqx.Module):
    """Mesh stiffness sampled over one mesh cycle.

    **Fields:** `phase` (n,) in [0, 1); `stiffness` (n,) in N/m;
    `pairs_in_contact` (n,), tooth pairs in contact; `contact_ratio`; `jump_phases` (2,), where pairs enter (0) and leave
    ($\\varepsilon - \\lfloor\\varepsilon\\rfloor$); `mean`, the exact cycle mean
    (N/m); `mesh`, `"sun"` or `"ring"`; `bolt_angle` (rad); `rigid_ring`.
    """

    phase: Array
    stiffness: Array
    pairs_in_contact: Array
    contact_ratio: Scalar
    jump_phases: Array
    mean: Scalar
    bolt_angle: Scalar
    mesh: str = eqx.field(static=True)
    rigid_ring: bool = eqx.field(static=True)

    @property
    def minimum(self) -> Scalar:
        return jnp.min(self.stiffness)

    @property
    def maximum(self) -> Scalar:
        return jnp.max(self.stiffness)


def mesh_stiffness(
    system: PlanetarySystem, mesh: MeshName, n: int = 400, bolt_angle=0.0, *, rigid_ring: bool = False
) -> MeshStiffness:
    """Time-varying mesh stiffness of the `"sun"` or `"ring"` mesh over one cycle.

    **Arguments:**

    - `system`.
    - `mesh`.
    - `n` grid points in [0, 1) (static).
    - `bolt_angle` of the ring mesh point from a bolt (rad).
    - `rigid_ring`.

    **Returns:** a `MeshStiffness` (compiled once per mesh, `n` and flag).
    """
    check_mesh_name(mesh)
    bolt_angle = jnp.asarray(bolt_angle, dtype=jnp.result_type(float))
    # The ring solve is its own compiled program, shared with every other caller.
    k_fr = _structural_stiffness(system, mesh, bolt_angle, rigid_ring, False, False)
    return _mesh_stiffness(system, mesh, n, bolt_angle, k_fr, rigid_ring)


@eqx.filter_jit
def _mesh_stiffness(system, mesh, n, bolt_angle, k_fr, rigid_ring) -> MeshStiffness:
    phase = jnp.arange(n) / n
    k = _in_series(
        rigid_mesh_stiffness_at(
            system.gears, system.material, mesh, phase, system.quadrature_order, system.tooth_model
        ),
        k_fr,
    )
    geo = mesh_geometry(system.gears, mesh)
    return MeshStiffness(
        phase=phase,
        stiffness=k,
        pairs_in_contact=jnp.sum(pair_positions(system.gears, mesh, phase)[1], axis=-1),
        contact_ratio=geo.contact_ratio,
        jump_phases=jnp.stack([jnp.zeros_like(geo.length), geo.double_contact_fraction]),
        mean=_cycle_mean_in_series(system, mesh, k_fr),
        bolt_angle=jnp.asarray(bolt_angle, dtype=k.dtype),
        mesh=mesh,
        rigid_ring=rigid_ring,
    )


class SleeveStudy(eqx.Module):
    """Ring–planet mesh stiffness against sleeve thickness (the paper's Fig. 7).

    **Fields:** `thickness` (m,), m; `phase` (n,); `stiffness` (m, n), N/m,
    ring–planet mesh stiffness over one cycle at `bolt_angle`;
    `mean` (m,), cycle means; `k_fr` (m,), the ring's structural stiffness;
    `rigid_mean`, the rigid-ring cycle mean; `rim_only_mean`, the cycle mean
    with a rigid sleeve and the flexible rim.
    """

    thickness: Array
    phase: Array
    stiffness: Array
    mean: Array
    k_fr: Array
    rigid_mean: Scalar
    rim_only_mean: Scalar
    bolt_angle: Scalar


def _with_sleeve_thickness(system: PlanetarySystem, t) -> PlanetarySystem:
    return eqx.tree_at(lambda s: s.ring_structure.sleeve_thickness, system, jnp.asarray(t))


def sleeve_study(
    system: PlanetarySystem,
    thicknesses=(3e-3, 6e-3, 9e-3, 12e-3, 15e-3, 18e-3),
    n: int = 200,
    bolt_angle=None,
) -> SleeveStudy:
    """Ring–planet mesh stiffness for several sleeve thicknesses (paper Fig. 7, t = 3…18 mm).

    `bolt_angle` defaults to mid-span between two bolts ($\\pi/n_b$).
    """
    thicknesses = jnp.asarray(thicknesses, dtype=jnp.result_type(float))
    if bolt_angle is None:
        bolt_angle = jnp.pi / system.ring_structure.n_bolts
    phase = jnp.arange(n) / n

    bolt_angle = jnp.asarray(bolt_angle, dtype=thicknesses.dtype)
    # One compiled evaluation per thickness (t is a float leaf: no recompiles), the
    # ring solve (shared with every other caller) apart from the tooth-pair part.
    systems = [_with_sleeve_thickness(system, t) for t in thicknesses]
    kfr = jnp.stack([ring_structural_stiffness(st, bolt_angle) for st in systems])
    rows = [_sleeve_row(st, phase, k) for st, k in zip(systems, kfr)]
    k, mean = (jnp.stack(v) for v in zip(*rows))
    rigid_mean, rim_only_mean = _sleeve_limits(
        system, ring_structural_stiffness(system, bolt_angle, rigid_sleeve=True)
    )
    return SleeveStudy(
        thickness=thicknesses,
        phase=phase,
        stiffness=k,
        mean=mean,
        k_fr=kfr,
        rigid_mean=rigid_mean,
        rim_only_mean=rim_only_mean,
        bolt_angle=jnp.asarray(bolt_angle),
    )


@eqx.filter_jit
def _sleeve_row(system, phase, k_fr):
    rigid = rigid_mesh_stiffness_at(
        system.gears, system.material, "ring", phase, system.quadrature_order, system.tooth_model
    )
    return _in_series(rigid, k_fr), _cycle_mean_in_series(system, "ring", k_fr)


@eqx.filter_jit
def _sleeve_limits(system, k_fr_rigid_sleeve):
    # Cycle means of the ring mesh with a rigid ring and with a rigid sleeve.
    return (
        _cycle_mean_in_series(system, "ring", None),
        _cycle_mean_in_series(system, "ring", k_fr_rigid_sleeve),
    )
