"""Mesh stiffness of a planetary system over the mesh cycle, rigid or flexible ring.

The sun–planet mesh is the energy-method stiffness of its tooth pairs. The
ring–planet mesh adds the flexible ring's structural compliance in series
with the whole mesh (the rim carries the sum of the pair forces):

$$k_{rp}(\\varphi, \\theta) = \\Big(\\frac{1}{\\sum_k k_{pair}(s_k(\\varphi))} + \\frac{1}{K_{fr}(\\theta)}\\Big)^{-1}$$

with $\\varphi$ the mesh phase and $\\theta$ the mesh point's angle from a bolt.

The tooth pairs' part is read from the mesh's `PairTable` (a Chebyshev
interpolant of one pair's energy-method stiffness along the path, exact to
~1e-14), computed by `pair_table_of` in one compiled program per mesh and
design shape, and passed on to the programs that use it (the stiffness over
the cycle, its mean, the sleeve study, the compliance budget, the lumped
stage, the dynamics): the energy-method integrals are compiled once per
process, not once in each of those programs. Under a trace (jit, grad, vmap
of the caller's own) the table is computed inline, as any other function.
`mesh_stiffness_at` evaluates the energy method directly.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp

from .._core.chebyshev import Chebyshev, chebyshev_from_values, chebyshev_points
from .._core.checks import concrete_values
from .._core.custom_types import Array, MeshName, Scalar
from .._core.memo import memoised
from .._core.program import program
from .._gears.contact import check_mesh_name
from .._gears.material import Material
from .._gears.mesh import cycle_mean, pair_positions, rigid_mesh_stiffness_at
from .._gears.pair_table import PairTable, pair_table
from .._gears.planetary import mesh_geometry
from .ranges import sleeve_thicknesses
from .system import PlanetarySystem

RING_DEGREE = 24  # Chebyshev degree of K_fr over one bolt span (the dynamics' ring table)


def ring_structural_stiffness(
    system: PlanetarySystem, angle, *, rigid_rim: bool = False, rigid_sleeve: bool = False
):
    """The flexible ring's stiffness along the line of action, $K_{fr}$ (N/m).

    **Arguments:**

    - `system`, a `PlanetarySystem`.
    - `angle` of the mesh point from a bolt (rad; periodic with $2\\pi/n_b$; any shape).
    - `rigid_rim`, `rigid_sleeve`: make that part rigid (both: infinite).

    Paper §III.B: $K_{fr} = F/(\\delta_r + \\delta_t)$, of `system.ring_structure.model`.
    One compiled program per angle shape and ring model (and, for the paper's ring
    model, flags), shared by every caller (the stiffness tables, the sleeve study, the
    budget): the angle is always an array, never a static float; the solid model takes
    the flags as its elements' modulus factors, an input.
    """
    angle = jnp.asarray(angle, dtype=jnp.result_type(float))
    parts = system.ring_structure.model.parts(rigid_rim, rigid_sleeve)
    return _ring_stiffness_of(*_ring_inputs(system), angle, parts)


@memoised
def _ring_stiffness_of(ring, material, structure, angle, parts):
    # The ring's program, its result kept for the design (a repeated solve of one design does not
    # solve the ring again; `jaxgear/_core/memo.py`).
    return _ring_structural_stiffness(ring, material, structure, angle, parts)


def _elastic(material: Material) -> Material:
    # A stiffness reads the elastic constants only: its programs get the material with a fixed
    # density, so a design that changes the density alone shares their tables.
    return eqx.tree_at(lambda m: m.density, material, jnp.ones_like(material.density))


def _ring_inputs(system: PlanetarySystem) -> tuple:
    # All the ring's structural stiffness reads of a system.
    return (system.gears.ring, _elastic(system.material), system.ring_structure)


def _pair_inputs(system: PlanetarySystem) -> tuple:
    # All a mesh's pair table reads of a system.
    return (system.gears, _elastic(system.material), system.quadrature_order, system.tooth_model)


@program
def _ring_structural_stiffness(ring, material, structure, angle, parts):
    return 1.0 / structure.model.compliance(ring, material, structure, angle, parts)


def pair_table_of(system: PlanetarySystem, mesh: MeshName) -> PairTable:
    """The `"sun"` or `"ring"` mesh's `PairTable` of `system` (rigid rim, N/m).

    One compiled program per mesh, tooth counts, tooth model and quadrature
    order, shared by every caller; it reads the gears and the material only,
    so designs that differ elsewhere (ring structure, operating point,
    errors) reuse it.
    """
    check_mesh_name(mesh)
    gears, material, quadrature_order, tooth_model = _pair_inputs(system)
    return _pair_table(gears, material, mesh, quadrature_order, tooth_model)


_pair_table = program(pair_table)


class StiffnessTables(eqx.Module):
    """What the dynamics evaluates of the mesh stiffness, as interpolants (N/m).

    **Fields:** `sun`, `ring`: the meshes' `PairTable`s (rigid rim);
    `ring_flex`: the ring's structural stiffness $K_{fr}$ over one bolt span
    (`Chebyshev` in the angle from a bolt, degree `RING_DEGREE`), or None
    for a rigid ring.
    """

    sun: PairTable
    ring: PairTable
    ring_flex: Chebyshev | None


#: The tables of `StiffnessTables`, in order.
TABLE_PARTS = ("sun", "ring", "ring_flex")


def table_inputs(system: PlanetarySystem) -> dict[str, tuple]:
    """What each of `stiffness_tables`' tables reads of `system`, by name (`TABLE_PARTS`).

    The pair tables read the gears, the material, the quadrature order and the
    tooth model, the ring's table the ring gear, the material and the ring
    structure: the arguments of the programs that compute them
    (`pair_table_of`, `ring_structural_stiffness`), so nothing else of the
    system can reach a table. A design change that leaves a table's inputs alone leaves the table alone:
    `sweep` computes such a table once per chunk, not once per design.
    """
    return {"sun": _pair_inputs(system), "ring": _pair_inputs(system), "ring_flex": _ring_inputs(system)}


def stiffness_tables(system: PlanetarySystem, *, rigid_ring: bool = False) -> StiffnessTables:
    """`system`'s `StiffnessTables`: the pair tables (`pair_table_of`) and the ring's $K_{fr}$ fit.

    $K_{fr}$ is sampled at the Chebyshev points of one bolt span by the
    shared ring program (`ring_structural_stiffness`); mid-span is one of them.
    """
    if not rigid_ring:
        _check_ring_root(system)
    sun, ring = pair_table_of(system, "sun"), pair_table_of(system, "ring")
    if rigid_ring:
        return StiffnessTables(sun, ring, None)
    span = 2 * math.pi / system.ring_structure.n_bolts
    angles = chebyshev_points(0.0, span, RING_DEGREE)
    return StiffnessTables(sun, ring, _fit(ring_structural_stiffness(system, angles), span))


@program
def _fit(values, span):
    return chebyshev_from_values(values, 0.0, span)


def _check_ring_root(system: PlanetarySystem):
    # The ring's rim once: held at its outer radius under the tooth (ring_root="rim") or in the
    # ring's structure model, not both.
    if system.tooth_model.ring_root == "rim":
        raise ValueError(
            "tooth_model.ring_root='rim' is invalid with a flexible ring: it holds the ring's rim at its "
            "outer radius, and the ring's structure model carries the rim too (rule: use it with "
            "rigid_ring=True, or ring_root='structure' with the flexible ring)."
        )


def _structural_stiffness(system, mesh, bolt_angle, rigid_ring, rigid_rim, rigid_sleeve):
    """$K_{fr}$ at `bolt_angle`, or None where the mesh has no ring compliance."""
    if mesh == "sun" or rigid_ring or (rigid_rim and rigid_sleeve):
        return None
    _check_ring_root(system)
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
    default `system.quadrature_order`) over the mesh's `PairTable`.
    """
    check_mesh_name(mesh)
    k_fr = _structural_stiffness(system, mesh, bolt_angle, rigid_ring, rigid_rim, rigid_sleeve)
    table = pair_table_of(system, mesh)
    return table_mean(system.gears, mesh, table, k_fr, system.quadrature_order if order is None else order)


@program
def table_mean(gears, mesh: MeshName, table: PairTable, k_fr, order: int) -> Scalar:
    """Cycle mean (N/m) of the `table`'s mesh stiffness, in series with `k_fr` (N/m, or None).

    `order`-point Gauss–Legendre on each smooth piece (`jaxgear._gears.mesh.cycle_mean`);
    one ring solve (`k_fr`) serves both pieces.
    """
    return cycle_mean(gears, mesh, lambda ph: _in_series(table(ph), k_fr), order)


class MeshStiffness(eqx.Module):
    """Mesh stiffness sampled over one mesh cycle.

    **Fields:** `phase` (n,) in [0, 1); `stiffness` (n,) in N/m;
    `pairs_in_contact` (n,), tooth pairs in contact; `contact_ratio`; `jump_phases` (2,), where pairs enter (0) and leave
    ($\\varepsilon - \\lfloor\\varepsilon\\rfloor$); `mean`, the exact cycle mean
    (N/m); `mesh`, `"sun"` or `"ring"`; `bolt_angle` (rad); `rigid_ring`, `rigid_rim`,
    `rigid_sleeve`, the flags it was computed with.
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
    rigid_rim: bool = eqx.field(static=True, default=False)
    rigid_sleeve: bool = eqx.field(static=True, default=False)

    @property
    def minimum(self) -> Scalar:
        return jnp.min(self.stiffness)

    @property
    def maximum(self) -> Scalar:
        return jnp.max(self.stiffness)


def mesh_stiffness(
    system: PlanetarySystem,
    mesh: MeshName,
    n: int = 400,
    bolt_angle=0.0,
    *,
    rigid_ring: bool = False,
    rigid_rim: bool = False,
    rigid_sleeve: bool = False,
) -> MeshStiffness:
    """Time-varying mesh stiffness of the `"sun"` or `"ring"` mesh over one cycle.

    **Arguments:**

    - `system`.
    - `mesh`.
    - `n` grid points in [0, 1) (static).
    - `bolt_angle` of the ring mesh point from a bolt (rad).
    - `rigid_ring`: ignore the ring's structural compliance; `rigid_rim`, `rigid_sleeve`:
      only one part (as `mesh_stiffness_at` and `mean_mesh_stiffness`).

    **Returns:** a `MeshStiffness` (compiled once per mesh, `n` and flags).
    """
    check_mesh_name(mesh)
    bolt_angle = jnp.asarray(bolt_angle, dtype=jnp.result_type(float))
    # The tooth pairs' table and the ring solve are their own compiled programs, shared
    # with every other caller.
    k_fr = _structural_stiffness(system, mesh, bolt_angle, rigid_ring, rigid_rim, rigid_sleeve)
    table = pair_table_of(system, mesh)
    flags = (rigid_ring, rigid_rim, rigid_sleeve)
    return _mesh_stiffness(system.gears, mesh, n, bolt_angle, table, k_fr, flags, system.quadrature_order)


@program
def _mesh_stiffness(gears, mesh, n, bolt_angle, table, k_fr, flags, order) -> MeshStiffness:
    phase = jnp.arange(n) / n
    k = _in_series(table(phase), k_fr)
    geo = mesh_geometry(gears, mesh)
    return MeshStiffness(
        phase=phase,
        stiffness=k,
        pairs_in_contact=jnp.sum(pair_positions(gears, mesh, phase)[1], axis=-1),
        contact_ratio=geo.contact_ratio,
        jump_phases=jnp.stack([jnp.zeros_like(geo.length), geo.double_contact_fraction]),
        mean=table_mean(gears, mesh, table, k_fr, order),
        bolt_angle=jnp.asarray(bolt_angle, dtype=k.dtype),
        mesh=mesh,
        rigid_ring=flags[0],
        rigid_rim=flags[1],
        rigid_sleeve=flags[2],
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
    thicknesses=None,
    n: int = 200,
    bolt_angle=None,
) -> SleeveStudy:
    """Ring–planet mesh stiffness for several sleeve thicknesses (paper Fig. 7, t = 3…18 mm).

    `thicknesses` (m) default to the paper's 3, 6, ..., 18 mm, those up to the stage's rim
    thickness (`jaxgear/_system/ranges.py`); `bolt_angle` defaults to mid-span between two
    bolts ($\\pi/n_b$).
    """
    if thicknesses is None:
        thicknesses = sleeve_thicknesses(system)
    thicknesses = jnp.asarray(thicknesses, dtype=jnp.result_type(float))
    if bolt_angle is None:
        bolt_angle = jnp.pi / system.ring_structure.n_bolts
    bolt_angle = jnp.asarray(bolt_angle, dtype=thicknesses.dtype)
    # The ring solve per thickness (t is a float leaf: one program for all, shared with every
    # other caller), the tooth pairs' table once (it does not depend on t); the loop runs over
    # host values where it can (iterating a device array compiles a program of its own).
    host = concrete_values(thicknesses)
    values = thicknesses if host is None else host
    kfr = jnp.stack(
        [ring_structural_stiffness(_with_sleeve_thickness(system, t), bolt_angle) for t in values]
    )
    table = pair_table_of(system, "ring")
    rigid_sleeve = ring_structural_stiffness(system, bolt_angle, rigid_sleeve=True)
    phase, k, mean, rigid_mean, rim_only_mean = _sleeve_rows(
        system.gears, table, n, kfr, rigid_sleeve, system.quadrature_order
    )
    return SleeveStudy(
        thickness=thicknesses,
        phase=phase,
        stiffness=k,
        mean=mean,
        k_fr=kfr,
        rigid_mean=rigid_mean,
        rim_only_mean=rim_only_mean,
        bolt_angle=bolt_angle,
    )


@program
def _sleeve_rows(gears, table, n, kfr, k_fr_rigid_sleeve, order):
    # Every thickness's stiffness over the cycle and its mean, and the means with a rigid
    # ring and with a rigid sleeve (the flexible rim only).
    phase = jnp.arange(n) / n
    rigid = table(phase)
    k = 1.0 / (1.0 / rigid[None, :] + 1.0 / kfr[:, None])
    mean = jax.vmap(lambda k_fr: table_mean(gears, "ring", table, k_fr, order))(kfr)
    rigid_mean = table_mean(gears, "ring", table, None, order)
    rim_only_mean = table_mean(gears, "ring", table, k_fr_rigid_sleeve, order)
    return phase, k, mean, rigid_mean, rim_only_mean
