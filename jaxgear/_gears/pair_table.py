"""A mesh's rigid-rim stiffness over its cycle, from a Chebyshev interpolant of one tooth pair's.

The energy-method stiffness of one tooth pair (`mesh.pair_stiffness`) is a
smooth function of the contact point's position $s \\in [0, L]$ on the path
(the contact point stays on both involutes), so a Chebyshev interpolant of
degree `PAIR_DEGREE` = 24 on $[0, L]$ reproduces it to rounding: on the
paper's stage 1.7e-14 (sun mesh) and 2.5e-14 (ring mesh) relative, against
the direct evaluation at 1001 points (degree 20: 2.3e-12; 16: 4.8e-10).
The mesh stiffness at phase $\\varphi$ is then the sum over the pairs in
contact, $\\sum_k [\\varphi < \\varepsilon - k]\\,k_{pair}((\\varphi + k)\\,p_b)$,
as in `mesh.rigid_mesh_stiffness_at`.

The interpolant is what every cycle of the dynamics evaluates (the ODE's
right-hand side), and the one quantity of the mesh stiffness that does not
depend on the ring structure, the operating point or the errors: it is
computed once per design and passed on (`jaxgear._system.stiffness.pair_table_of`),
so the energy-method integrals are compiled once per process, not once per
program that needs the mesh stiffness.
"""

import equinox as eqx
import jax
import jax.numpy as jnp

from .._core.chebyshev import Chebyshev, chebyshev_fit
from .._core.custom_types import MeshName, Scalar
from .material import Material
from .mesh import MAX_PAIRS, pair_stiffness
from .planetary import PlanetaryGears, mesh_geometry
from .tooth import ToothModel

PAIR_DEGREE = 24  # Chebyshev degree of the single-pair stiffness along the path


class PairTable(eqx.Module):
    """One mesh's rigid-rim stiffness (N/m, or as `scaled`) as a function of the mesh phase.

    **Fields:** `pair`, the Chebyshev interpolant of one pair's stiffness
    over the path position $s$ (m); `base_pitch` $p_b$ (m); `contact_ratio`
    $\\varepsilon$. Called with a phase (any shape, taken modulo 1): the sum
    over the pairs in contact, right-continuous at the jumps.
    """

    pair: Chebyshev
    base_pitch: Scalar
    contact_ratio: Scalar

    def __call__(self, phase):
        phase = jnp.mod(phase, 1.0)[..., None]
        k = jnp.arange(MAX_PAIRS, dtype=phase.dtype)
        active = phase < self.contact_ratio - k
        s = (phase + k) * self.base_pitch
        s = jnp.where(active, s, 0.5 * self.pair.upper)  # NaN-safe masked evaluation
        terms = jnp.where(active, self.pair(s), 0.0)
        # Summed by slices, not a reduction: elementwise, so XLA fuses it with the rest.
        total = terms[..., 0]
        for i in range(1, MAX_PAIRS):
            total = total + terms[..., i]
        return total

    def scaled(self, factor) -> "PairTable":
        """The same table with the stiffness multiplied by `factor` (e.g. to nondimensional units)."""
        return PairTable(self.pair.scaled(factor), self.base_pitch, self.contact_ratio)


def pair_table(
    gears: PlanetaryGears,
    material: Material,
    mesh: MeshName,
    order: int = 16,
    model: ToothModel = ToothModel(),
) -> PairTable:
    """The `PairTable` of the `"sun"` or `"ring"` mesh (pure; `order` and `model` static).

    One pair's energy-method stiffness at the `PAIR_DEGREE` + 1 Chebyshev
    points of the path, with `order`-point Gauss–Legendre per profile
    segment and the `model` tooth (`jaxgear.ToothModel`).
    """
    geo = mesh_geometry(gears, mesh)
    f = jax.vmap(lambda s: pair_stiffness(gears, material, mesh, s, order, model))
    return PairTable(chebyshev_fit(f, 0.0, geo.length, PAIR_DEGREE), geo.base_pitch, geo.contact_ratio)
