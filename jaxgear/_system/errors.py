"""Manufacturing and assembly errors of a planetary stage."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._core.checks import as_float, require_finite, require_nonnegative
from .._core.custom_types import Array


class ErrorModel(eqx.Module):
    """Manufacturing and assembly errors (all in metres and radians).

    **Arguments:**

    - `sun_mesh_error`, `ring_mesh_error`: amplitudes $E$ of each mesh's
      comprehensive (transmission) error, $e(t) = E\\sin(2\\pi\\varphi(t) + \\beta)$,
      at mesh frequency with each planet's own mesh phase $\\varphi$ (m).
    - `sun_mesh_error_phase`, `ring_mesh_error_phase`: $\\beta$ (rad).
    - `pin_radial`, `pin_tangential`: each planet's carrier pin-hole position
      error, radial and tangential, shape `(n_planets,)` (m).
    - `sun_eccentricity`: run-out of the sun, rotating with the sun (m);
      `sun_eccentricity_phase` (rad).
    """

    sun_mesh_error: Array = eqx.field(converter=as_float)
    ring_mesh_error: Array = eqx.field(converter=as_float)
    sun_mesh_error_phase: Array = eqx.field(converter=as_float)
    ring_mesh_error_phase: Array = eqx.field(converter=as_float)
    pin_radial: Array = eqx.field(converter=as_float)
    pin_tangential: Array = eqx.field(converter=as_float)
    sun_eccentricity: Array = eqx.field(converter=as_float, default=0.0)
    sun_eccentricity_phase: Array = eqx.field(converter=as_float, default=0.0)

    def __check_init__(self):
        require_nonnegative("sun_mesh_error", self.sun_mesh_error)
        require_nonnegative("ring_mesh_error", self.ring_mesh_error)
        require_nonnegative("sun_eccentricity", self.sun_eccentricity)
        for name in (
            "sun_mesh_error_phase",
            "ring_mesh_error_phase",
            "pin_radial",
            "pin_tangential",
            "sun_eccentricity_phase",
        ):
            require_finite(name, getattr(self, name))
        if jnp.ndim(self.pin_radial) != 1 or jnp.shape(self.pin_radial) != jnp.shape(self.pin_tangential):
            raise ValueError(
                f"pin_radial (shape {jnp.shape(self.pin_radial)}) and pin_tangential (shape "
                f"{jnp.shape(self.pin_tangential)}) are invalid: both must have shape (n_planets,)."
            )

    @staticmethod
    def none(n_planets: int) -> "ErrorModel":
        """No errors at all."""
        z = np.zeros(n_planets)
        return ErrorModel(0.0, 0.0, 0.0, 0.0, z, z)


def check_errors_fit(errors: ErrorModel, n_planets: int) -> None:
    """ValueError unless the per-planet errors have shape `(n_planets,)`."""
    if jnp.shape(errors.pin_radial) != (n_planets,):
        raise ValueError(
            f"pin_radial has shape {jnp.shape(errors.pin_radial)}, which is invalid: it must be "
            f"(n_planets,) = ({n_planets},)."
        )
