"""A planetary stage with constant mesh stiffnesses (Lin & Parker 1999), for modes and checks; a stage's own at its meshes' cycle-mean stiffness (`lumped_stage`)."""

import math

import equinox as eqx

from .._core.checks import as_float
from .._core.custom_types import Array
from .._core.program import program
from .._core.schema import FINITE, NONNEGATIVE, check_fields, declare
from .kinematics import carrier_speed
from .members import StageDynamics
from .stiffness import ring_structural_stiffness, stiffness_tables, table_mean
from .system import PlanetarySystem


class LumpedStage(eqx.Module):
    """A planetary stage with constant mesh stiffnesses (for modes and checks).

    **Arguments:**

    - `dynamics` (`StageDynamics`).
    - `sun_mesh_stiffness`, `ring_mesh_stiffness` (N/m).
    - `sun_pressure_angle`, `ring_pressure_angle` (rad).
    - `n_planets` (static).
    - `carrier_speed` $\\Omega_c$ (rad/s).
    """

    dynamics: StageDynamics
    sun_mesh_stiffness: Array = eqx.field(
        converter=as_float, metadata=declare("stiffness", NONNEGATIVE, "sun-planet mesh stiffness")
    )
    ring_mesh_stiffness: Array = eqx.field(
        converter=as_float, metadata=declare("stiffness", NONNEGATIVE, "ring-planet mesh stiffness")
    )
    sun_pressure_angle: Array = eqx.field(
        converter=as_float, metadata=declare("angle", FINITE, "sun mesh operating pressure angle")
    )
    ring_pressure_angle: Array = eqx.field(
        converter=as_float, metadata=declare("angle", FINITE, "ring mesh operating pressure angle")
    )
    n_planets: int = eqx.field(static=True)
    carrier_speed: Array = eqx.field(
        converter=as_float, default=0.0, metadata=declare("speed", FINITE, "carrier speed Omega_c")
    )

    def __check_init__(self):
        check_fields(self)


def lumped_stage(
    system: PlanetarySystem, *, rigid_ring: bool = False, carrier_at_rest: bool = True
) -> LumpedStage:
    """The system with its meshes at their cycle-mean stiffness (ring mesh mid-way between bolts)."""
    # The pair tables and the ring solve are their own compiled programs (shared with every
    # other caller), the means one more (op by op they took ~2 s).
    tables = stiffness_tables(system, rigid_ring=True)
    k_fr = None if rigid_ring else ring_structural_stiffness(system, math.pi / system.ring_structure.n_bolts)
    return _lumped_stage(system, tables.sun, tables.ring, k_fr, carrier_at_rest)


@program
def _lumped_stage(system, sun, ring, k_fr, carrier_at_rest) -> LumpedStage:
    g, order = system.gears, system.quadrature_order
    return LumpedStage(
        system.dynamics,
        table_mean(g, "sun", sun, None, order),
        table_mean(g, "ring", ring, k_fr, order),
        g.operating_pressure_angle,
        g.operating_pressure_angle,
        system.n_planets,
        0.0 if carrier_at_rest else carrier_speed(system),
    )
