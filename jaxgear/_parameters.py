"""Dynamic parameter sets of a planetary stage: members, damping, operating point, errors.

Lumped-parameter model of Lin & Parker (1999, J. Vib. Acoust. 121:316) in the
carrier frame. Rotations are carried as $u = r\\theta$ (m): base radius for the
gears, centre distance for the carrier. So inertias enter as the
"rotational masses" $I/r^2$ (kg) and torsional stiffnesses in N/m.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._checks import as_float, require_finite, require_nonnegative, require_positive
from ._custom_types import Array


class CentralMember(eqx.Module):
    """Sun, ring or carrier: translations $x, y$ on supports, rotation $u$.

    **Arguments:** `mass` (kg); `rotational_mass` $I/r^2$ (kg);
    `support_stiffness`, the same in $x$ and $y$ (N/m);
    `torsional_stiffness` on $u$ (N/m).
    """

    mass: Array = eqx.field(converter=as_float)
    rotational_mass: Array = eqx.field(converter=as_float)
    support_stiffness: Array = eqx.field(converter=as_float)
    torsional_stiffness: Array = eqx.field(converter=as_float)

    def __check_init__(self):
        require_positive("mass", self.mass)
        require_positive("rotational_mass", self.rotational_mass)
        require_nonnegative("support_stiffness", self.support_stiffness)
        require_nonnegative("torsional_stiffness", self.torsional_stiffness)


class PlanetMember(eqx.Module):
    """A planet: radial $\\zeta$, tangential $\\eta$ and rotation $u$ on its carrier bearing.

    **Arguments:** `mass` (kg); `rotational_mass` $I/r_b^2$ (kg);
    `bearing_stiffness` $k_p$, isotropic (N/m).
    """

    mass: Array = eqx.field(converter=as_float)
    rotational_mass: Array = eqx.field(converter=as_float)
    bearing_stiffness: Array = eqx.field(converter=as_float)

    def __check_init__(self):
        require_positive("planet mass", self.mass)
        require_positive("planet rotational_mass", self.rotational_mass)
        require_nonnegative("bearing_stiffness", self.bearing_stiffness)


class StageDynamics(eqx.Module):
    """Inertia, supports and damping of the stage.

    **Arguments:**

    - `sun`, `ring`, `carrier`: `CentralMember`s; `planet`: `PlanetMember`.
    - `mesh_damping_ratio` $\\zeta_m$: each mesh has $c = 2\\zeta_m\\sqrt{\\bar k m_{eq}}$
      with its cycle-mean stiffness $\\bar k$ and the rotational masses in series.
    - `support_damping_ratio` $\\zeta_b$: every support and bearing spring $k$ on
      mass $m$ gets $c = 2\\zeta_b\\sqrt{k m}$.
    - `ring_rotation_held` (static): the ring's $u$ is removed (bolted ring);
      otherwise it rotates on `ring.torsional_stiffness`.
    """

    sun: CentralMember
    ring: CentralMember
    carrier: CentralMember
    planet: PlanetMember
    mesh_damping_ratio: Array = eqx.field(converter=as_float)
    support_damping_ratio: Array = eqx.field(converter=as_float)
    ring_rotation_held: bool = eqx.field(static=True, default=True)

    def __check_init__(self):
        require_nonnegative("mesh_damping_ratio", self.mesh_damping_ratio)
        require_nonnegative("support_damping_ratio", self.support_damping_ratio)


class OperatingPoint(eqx.Module):
    """Speed and torque.

    **Arguments:** `input_speed`, the sun's speed, ring fixed (rad/s);
    `input_torque` on the sun (N·m). The carrier carries the load torque
    $T_{in}(1 + z_r/z_s)$.
    """

    input_speed: Array = eqx.field(converter=as_float)
    input_torque: Array = eqx.field(converter=as_float)

    def __check_init__(self):
        require_positive("input_speed", self.input_speed)
        require_positive("input_torque", self.input_torque)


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
        for name in ("sun_mesh_error_phase", "ring_mesh_error_phase", "pin_radial", "pin_tangential",
                     "sun_eccentricity_phase"):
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
    if jnp.shape(errors.pin_radial) != (n_planets,):
        raise ValueError(
            f"pin_radial has shape {jnp.shape(errors.pin_radial)}, which is invalid: it must be "
            f"(n_planets,) = ({n_planets},)."
        )


__all__ = ["CentralMember", "ErrorModel", "OperatingPoint", "PlanetMember", "StageDynamics"]
