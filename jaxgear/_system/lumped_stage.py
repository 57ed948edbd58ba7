"""A planetary stage with constant mesh stiffnesses (Lin & Parker 1999), for modes and checks."""

import equinox as eqx

from .._core.checks import as_float
from .._core.custom_types import Array
from .._core.schema import FINITE, NONNEGATIVE, check_fields, declare
from .members import StageDynamics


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
