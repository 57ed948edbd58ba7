"""Isotropic linear-elastic material."""

import equinox as eqx

from .._core.checks import as_float, require, require_positive
from .._core.custom_types import Array, Scalar


class Material(eqx.Module):
    """Isotropic linear-elastic material.

    **Arguments:**

    - `youngs_modulus`: $E$ (Pa).
    - `poisson_ratio`: $\\nu$ (-), in $(-1, 0.5)$.
    - `density`: $\\rho$ (kg/m³).
    """

    youngs_modulus: Array = eqx.field(converter=as_float)
    poisson_ratio: Array = eqx.field(converter=as_float)
    density: Array = eqx.field(converter=as_float, default=7850.0)

    def __check_init__(self):
        require_positive("youngs_modulus", self.youngs_modulus)
        require(
            "poisson_ratio", self.poisson_ratio, lambda a: (a > -1) & (a < 0.5), "it must lie in (-1, 0.5)"
        )
        require_positive("density", self.density)

    @property
    def shear_modulus(self) -> Scalar:
        """$G = E / (2(1+\\nu))$ (Pa)."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


def steel() -> Material:
    """Through-hardened gear steel: $E$ = 206 GPa, $\\nu$ = 0.3, $\\rho$ = 7850 kg/m³."""
    return Material(youngs_modulus=206e9, poisson_ratio=0.3, density=7850.0)
