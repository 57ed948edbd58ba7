"""The compliance budget of a planet's load path: which compliance a planet-specific error meets.

A planet-specific error (a pin-hole position error, a tooth-thickness error,
a mesh error on one planet) is taken up by the deflections along that
planet's load path. Quasi-statically, with the planet free to rotate (its
torque balance makes its sun- and ring-mesh forces equal, $F$), the path is
a chain of series compliances, each referred to the sum of the two meshes'
deflections along their lines of action per unit mesh force $F$ (m/N):

- sun-mesh teeth: $1/k_{sp}$ (cycle-mean energy-method stiffness);
- ring-mesh teeth: $1/k_{rp}$ (cycle-mean, rigid ring);
- ring structure: $1/K_{fr}$ (mid-span between bolts);
- planet bearing: $4\\cos^2\\alpha / k_p$: the bearing carries $2F$
  tangentially, and a tangential move $x$ of the planet centre changes the
  two mesh deflections together by $2x\\cos\\alpha$;
- floating sun: $1/k_{s}$ of the sun's support (the sun-mesh force moves
  the sun along the line of action);
- carrier: $4\\cos^2\\alpha / k_{c}$ of the carrier's support (it carries the
  bearing's $2F$).

A planet-specific error $e$ along the line of action changes that planet's
mesh force by about $e / \\sum c$; a compliance's share $c / \\sum c$ says how
much of that sum, and so of the load-sharing benefit of a softer part, it
controls: where the planet bearing holds most of it, a thinner sleeve cannot
help much. This is a single-path view: the other planets' paths, in parallel
through the floating members, are not in it (the dynamic model has them).
"""

import math
from typing import NamedTuple

import jax.numpy as jnp

from .._core.custom_types import Array
from .._core.program import program
from .._gears.pair_table import PairTable
from .stiffness import ring_structural_stiffness, stiffness_tables, table_mean
from .system import PlanetarySystem

BUDGET_PARTS = (
    "sun_mesh_teeth",
    "ring_mesh_teeth",
    "ring_structure",
    "planet_bearing",
    "sun_support",
    "carrier_support",
)


class ComplianceBudget(NamedTuple):
    """Series compliances of a planet's load path (m/N, per unit mesh force) and their shares.

    Fields in `BUDGET_PARTS` order: `compliance` and `share` arrays of shape
    `(6,)` (shares sum to 1), `parts` their names, `total` the sum (m/N).
    """

    compliance: Array
    share: Array
    total: Array
    parts: tuple[str, ...] = BUDGET_PARTS

    def as_dict(self) -> dict[str, float]:
        """`{part: share}` as floats."""
        return {p: float(s) for p, s in zip(self.parts, self.share)}


def compliance_budget(system: PlanetarySystem) -> ComplianceBudget:
    """The compliances along a planet's load path and their shares (see the module docstring).

    **Arguments:**

    - `system`: a `PlanetarySystem` (may be traced: jittable and differentiable).

    **Returns:** a `ComplianceBudget`; `jaxgear.ring_structural_stiffness` at
    mid-span gives its ring-structure part.
    """
    # The pair tables and the ring solve in their own compiled programs (shared with every
    # other caller), the rest one more (op by op: ~150 small ones, compiled anew in every process).
    tables = stiffness_tables(system, rigid_ring=True)
    k_fr = ring_structural_stiffness(system, math.pi / system.ring_structure.n_bolts)
    return _budget(system, tables.sun, tables.ring, k_fr)


@program
def _budget(system: PlanetarySystem, sun: PairTable, ring: PairTable, k_fr) -> ComplianceBudget:
    d, g, order = system.dynamics, system.gears, system.quadrature_order
    cos2 = jnp.cos(g.operating_pressure_angle) ** 2
    compliance = jnp.stack(
        [
            1.0 / table_mean(g, "sun", sun, None, order),
            1.0 / table_mean(g, "ring", ring, None, order),
            1.0 / k_fr,
            4.0 * cos2 / d.planet.bearing_stiffness,
            1.0 / d.sun.support_stiffness,
            4.0 * cos2 / d.carrier.support_stiffness,
        ]
    )
    total = jnp.sum(compliance)
    return ComplianceBudget(compliance, compliance / total, total)
