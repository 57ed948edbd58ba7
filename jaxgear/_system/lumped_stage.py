"""A planetary stage with constant mesh stiffnesses (Lin & Parker 1999), for modes and checks."""

import equinox as eqx

from .._core.checks import as_float, require_nonnegative
from .._core.custom_types import Array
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
    sun_mesh_stiffness: Array = eqx.field(converter=as_float)
    ring_mesh_stiffness: Array = eqx.field(converter=as_float)
    sun_pressure_angle: Array = eqx.field(converter=as_float)
    ring_pressure_angle: Array = eqx.field(converter=as_float)
    n_planets: int = eqx.field(static=True)
    carrier_speed: Array = eqx.field(converter=as_float, default=0.0)

    def __check_init__(self):
        require_nonnegative("sun_mesh_stiffness", self.sun_mesh_stiffness)
        require_nonnegative("ring_mesh_stiffness", self.ring_mesh_stiffness)
