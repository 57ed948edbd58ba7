"""`PlanetarySystem`: the one parameter set every system-level jaxgear function takes.

`PlanetarySystem` is the one object every jaxgear function takes. Its
continuous values are float leaves (traced, differentiable, vmappable);
tooth counts, planet and bolt counts and the quadrature order are static.
"""

import equinox as eqx

from .._core.checks import as_float
from .._core.custom_types import Array
from .._core.schema import FINITE, check_fields, declare
from .._gears.material import Material
from .._gears.planetary import PlanetaryGears
from .._gears.tooth import ToothModel
from .._ring.structure import RingStructure, check_sleeve_fits
from .errors import ErrorModel, check_errors_fit
from .members import OperatingPoint, StageDynamics


class PlanetarySystem(eqx.Module):
    """A planetary stage with a flexible (sleeve-supported) ring gear.

    **Arguments:**

    - `gears`: the `PlanetaryGears` (sun, planet, ring, number of planets).
    - `material`: the gears' and ring's `Material`.
    - `ring_structure`: the `RingStructure` (sleeve and bolts).
    - `dynamics`: the `StageDynamics` (masses, supports, damping).
    - `operating`: the `OperatingPoint` (input speed and torque).
    - `errors`: the `ErrorModel`.
    - `bolt_phase`: angle of planet 1 from bolt 0 at time 0 (rad).
    - `quadrature_order`: Gauss–Legendre points per tooth segment (static).
    - `tooth_model`: how the teeth are modelled (`ToothModel`: the involute or
      the generated profile, plane stress or strain; static).
    """

    gears: PlanetaryGears
    material: Material
    ring_structure: RingStructure
    dynamics: StageDynamics
    operating: OperatingPoint
    errors: ErrorModel
    bolt_phase: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare("angle", FINITE, "angle of planet 1 from bolt 0 at t = 0"),
    )
    quadrature_order: int = eqx.field(static=True, default=16)
    tooth_model: ToothModel = ToothModel()

    def __check_init__(self):
        check_sleeve_fits(self.gears.ring, self.ring_structure)
        if self.ring_structure.n_bolts > self.gears.ring.n_teeth:
            raise ValueError(
                f"n_bolts={self.ring_structure.n_bolts} is invalid: at most one bolt per ring tooth "
                f"(z_r = {self.gears.ring.n_teeth})."
            )
        check_errors_fit(self.errors, self.gears.n_planets)
        check_fields(self)
        if not isinstance(self.quadrature_order, int) or self.quadrature_order < 2:
            raise ValueError(
                f"quadrature_order={self.quadrature_order!r} is invalid: it must be an int >= 2."
            )

    @property
    def n_planets(self) -> int:
        """Number of planets $N$ (static)."""
        return self.gears.n_planets
