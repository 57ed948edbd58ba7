"""Manufacturing and assembly errors of a planetary stage, per planet and per mesh."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._core.checks import as_float
from .._core.custom_types import Array
from .._core.schema import FINITE, NONNEGATIVE, check_fields, declare, field_specs


class ErrorModel(eqx.Module):
    """Manufacturing and assembly errors (metres and radians), per planet and per mesh.

    **Arguments:**

    - `sun_mesh_error`, `ring_mesh_error`: amplitudes $E$ of each mesh's
      comprehensive (transmission) error,
      $e_n(t) = \\sum_h E_{nh}\\sin(2\\pi h\\varphi_n(t) + \\beta_{nh})$, at
      harmonics $h = 1, 2, \\dots$ of the mesh frequency, with planet $n$'s
      own mesh phase $\\varphi_n$ (m). A scalar is the first harmonic, the
      same for every planet; shape `(n_planets,)` the first harmonic per
      planet; shape `(n_planets, harmonics)` (or `(1, harmonics)`) every
      harmonic per planet. Positive: the mesh closes earlier.
    - `sun_mesh_error_phase`, `ring_mesh_error_phase`: $\\beta$ (rad),
      broadcast against their amplitudes.
    - `pin_radial`, `pin_tangential`: each planet's carrier pin-hole position
      error, radial and tangential (along the carrier's rotation), shape
      `(n_planets,)` (m).
    - `sun_eccentricity`, `sun_eccentricity_phase`: run-out of the sun (m),
      rotating with the sun: once per sun turn relative to the carrier
      ($z_s$ mesh periods); the phase is the run-out's angle from the
      carrier's x axis at $t = 0$ (rad).
    - `planet_eccentricity`, `planet_eccentricity_phase`: run-out of each
      planet (m; scalar or `(n_planets,)`), rotating with the planet: once per
      planet turn relative to the carrier ($z_p$ mesh periods); phase from the
      planet's radial direction at $t = 0$ (rad).
    - `ring_eccentricity`, `ring_eccentricity_phase`: run-out of the ring's
      toothing on its fixed axis (m): in the carrier frame once per carrier
      turn ($z_r$ mesh periods); phase from the carrier's x axis at $t = 0$.
    - `carrier_eccentricity`, `carrier_eccentricity_phase`: offset of the
      pin circle's centre from the carrier's axis (m): fixed in the carrier
      frame, so it acts as a pin-hole error common to every pin; phase from
      the carrier's x axis.
    - `tooth_thickness_error`: each planet's tooth-thickness deviation on its
      pitch circle (m; scalar or `(n_planets,)`; positive thicker). Each
      flank stands out by half of it along the pitch circle, so both of the
      planet's meshes close earlier by $\\Delta s\\cos\\alpha / 2$.

    Every one enters the Lin & Parker (1999) equations as a displacement of
    the member's teeth or pins (`jaxgear/_dynamics/model.py`): the mesh
    errors at mesh frequency, run-outs once per member turn in the carrier
    frame, the carrier's and the tooth thickness statically. Defaults: zero.
    """

    sun_mesh_error: Array = eqx.field(
        converter=as_float,
        metadata=declare(
            "small_length", NONNEGATIVE, "sun-mesh comprehensive error amplitude", shape="table"
        ),
    )
    ring_mesh_error: Array = eqx.field(
        converter=as_float,
        metadata=declare(
            "small_length", NONNEGATIVE, "ring-mesh comprehensive error amplitude", shape="table"
        ),
    )
    sun_mesh_error_phase: Array = eqx.field(
        converter=as_float,
        metadata=declare(
            "angle", FINITE, "sun-mesh error phase, broadcast against its amplitude", shape="table"
        ),
    )
    ring_mesh_error_phase: Array = eqx.field(
        converter=as_float,
        metadata=declare(
            "angle", FINITE, "ring-mesh error phase, broadcast against its amplitude", shape="table"
        ),
    )
    pin_radial: Array = eqx.field(
        converter=as_float,
        metadata=declare("small_length", FINITE, "pin-hole position error, radial", shape="pins"),
    )
    pin_tangential: Array = eqx.field(
        converter=as_float,
        metadata=declare("small_length", FINITE, "pin-hole position error, tangential", shape="pins"),
    )
    sun_eccentricity: Array = eqx.field(
        converter=as_float, default=0.0, metadata=declare("small_length", NONNEGATIVE, "sun run-out")
    )
    sun_eccentricity_phase: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare("angle", FINITE, "sun run-out's angle from the carrier's x axis at t = 0"),
    )
    planet_eccentricity: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare("small_length", NONNEGATIVE, "planet run-out", shape="planets"),
    )
    planet_eccentricity_phase: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare(
            "angle", FINITE, "planet run-out's angle from the planet's radial direction", shape="planets"
        ),
    )
    ring_eccentricity: Array = eqx.field(
        converter=as_float, default=0.0, metadata=declare("small_length", NONNEGATIVE, "ring run-out")
    )
    ring_eccentricity_phase: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare("angle", FINITE, "ring run-out's angle from the carrier's x axis at t = 0"),
    )
    carrier_eccentricity: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare("small_length", NONNEGATIVE, "offset of the pin circle from the carrier axis"),
    )
    carrier_eccentricity_phase: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare("angle", FINITE, "that offset's angle from the carrier's x axis"),
    )
    tooth_thickness_error: Array = eqx.field(
        converter=as_float,
        default=0.0,
        metadata=declare(
            "small_length", FINITE, "planet tooth-thickness deviation (+ thicker)", shape="planets"
        ),
    )

    def __check_init__(self):
        check_fields(self)
        if jnp.ndim(self.pin_radial) != 1 or jnp.shape(self.pin_radial) != jnp.shape(self.pin_tangential):
            raise ValueError(
                f"pin_radial (shape {jnp.shape(self.pin_radial)}) and pin_tangential (shape "
                f"{jnp.shape(self.pin_tangential)}) are invalid: both must have shape (n_planets,)."
            )
        for name in SCALARS:
            if jnp.ndim(getattr(self, name)) != 0:
                raise ValueError(
                    f"{name} has shape {jnp.shape(getattr(self, name))}, which is invalid: it must be a scalar."
                )
        for name in PER_PLANET:
            if jnp.ndim(getattr(self, name)) > 1:
                raise ValueError(
                    f"{name} has shape {jnp.shape(getattr(self, name))}, which is invalid: it must be a "
                    "scalar or (n_planets,)."
                )
        for mesh in ("sun", "ring"):
            amp, phase = f"{mesh}_mesh_error", f"{mesh}_mesh_error_phase"
            for name in (amp, phase):
                if jnp.ndim(getattr(self, name)) > 2:
                    raise ValueError(
                        f"{name} has shape {jnp.shape(getattr(self, name))}, which is invalid: it must be a "
                        "scalar, (n_planets,) or (n_planets, harmonics)."
                    )
            try:
                np.broadcast_shapes(table_shape(getattr(self, amp)), table_shape(getattr(self, phase)))
            except ValueError:
                raise ValueError(
                    f"{phase} (shape {jnp.shape(getattr(self, phase))}) is invalid: it must broadcast against "
                    f"{amp} (shape {jnp.shape(getattr(self, amp))})."
                ) from None

    @staticmethod
    def none(n_planets: int) -> "ErrorModel":
        """No errors at all."""
        z = np.zeros(n_planets)
        return ErrorModel(0.0, 0.0, 0.0, 0.0, z, z)


_SPECS = field_specs(ErrorModel)
#: Fields that hold one value for all planets or one per planet (`(n_planets,)`).
PER_PLANET = tuple(n for n, sp in _SPECS.items() if sp.shape == "planets")
#: Fields that hold exactly one value per planet (`(n_planets,)`): the pin-hole errors.
PINS = tuple(n for n, sp in _SPECS.items() if sp.shape == "pins")
#: Mesh-error fields: scalar, (n_planets,) or (n_planets, harmonics).
MESH_ERRORS = tuple(n for n, sp in _SPECS.items() if sp.shape == "table")
#: Fields with one value for the stage.
SCALARS = tuple(n for n, sp in _SPECS.items() if sp.shape == "scalar")
#: Amplitudes (nonnegative; a tolerance study samples them as |nominal + deviation|).
AMPLITUDES = tuple(n for n, sp in _SPECS.items() if sp.rule.text == NONNEGATIVE.text)


def table_shape(value) -> tuple[int, ...]:
    """A mesh-error field's shape as (planets, harmonics): scalar (1, 1), (P,) -> (P, 1)."""
    shape = jnp.shape(value)
    return {0: (1, 1), 1: (*shape, 1)}.get(len(shape), shape)


def mesh_error_table(amplitude, phase, n_planets: int) -> tuple[Array, Array]:
    """A mesh error's amplitudes and phases as `(n_planets, harmonics)` arrays (m, rad)."""
    shape = np.broadcast_shapes(table_shape(amplitude), table_shape(phase))
    shape = (n_planets, shape[1])
    a = jnp.broadcast_to(jnp.reshape(amplitude, table_shape(amplitude)), shape)
    b = jnp.broadcast_to(jnp.reshape(phase, table_shape(phase)), shape)
    return a, b


def per_planet(value, n_planets: int) -> Array:
    """A scalar-or-per-planet field as `(n_planets,)`."""
    return jnp.broadcast_to(value, (n_planets,))


def check_errors_fit(errors: ErrorModel, n_planets: int) -> None:
    """ValueError unless every per-planet field fits `n_planets` planets."""
    if jnp.shape(errors.pin_radial) != (n_planets,):
        raise ValueError(
            f"pin_radial has shape {jnp.shape(errors.pin_radial)}, which is invalid: it must be "
            f"(n_planets,) = ({n_planets},)."
        )
    for name in PER_PLANET:
        shape = jnp.shape(getattr(errors, name))
        if shape not in ((), (n_planets,)):
            raise ValueError(
                f"{name} has shape {shape}, which is invalid: it must be a scalar or (n_planets,) = ({n_planets},)."
            )
    for name in MESH_ERRORS:
        rows = table_shape(getattr(errors, name))[0]
        if rows not in (1, n_planets):
            raise ValueError(
                f"{name} has shape {jnp.shape(getattr(errors, name))}, which is invalid: its first axis "
                f"must be 1 or n_planets = {n_planets}."
            )
