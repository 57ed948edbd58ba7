"""Isotropic linear-elastic material."""

import equinox as eqx

from .._core.checks import as_float
from .._core.custom_types import Array, Scalar
from .._core.schema import POSITIVE, between, check_fields, declare


class Material(eqx.Module):
    """Isotropic linear-elastic material.

    **Arguments:**

    - `youngs_modulus`: $E$ (Pa).
    - `poisson_ratio`: $\\nu$ (-), in $(-1, 0.5)$.
    - `density`: $\\rho$ (kg/m³).
    """

    youngs_modulus: Array = eqx.field(
        converter=as_float, metadata=declare("modulus", POSITIVE, "Young's modulus E")
    )
    poisson_ratio: Array = eqx.field(
        converter=as_float,
        metadata=declare("one", between(-1.0, 0.5, "it must lie in (-1, 0.5)"), "Poisson's ratio nu"),
    )
    density: Array = eqx.field(
        converter=as_float, default=7850.0, metadata=declare("density", POSITIVE, "density rho")
    )

    def __check_init__(self):
        check_fields(self)

    @property
    def shear_modulus(self) -> Scalar:
        """$G = E / (2(1+\\nu))$ (Pa)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


def steel() -> Material:
    """Through-hardened gear steel: $E$ = 206 GPa, $\\nu$ = 0.3, $\\rho$ = 7850 kg/m³."""
    return Material(youngs_modulus=206e9, poisson_ratio=0.3, density=7850.0)
