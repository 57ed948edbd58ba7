"""The flexible ring's support: the thin-walled sleeve, its bolted flange, and the model that deflects it.

The ring gear is held to the housing by `n_bolts` equally spaced bolts
through a thin-walled sleeve of the rim's outer radius (paper §III.B, Fig. 5).
`RingStructure` holds the sleeve's and the flange's dimensions and the ring
model (`jaxgear/_ring/models.py`) that turns a mesh force into the
deflection along the line of action, $1/K_{fr}$.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._core.checks import as_float, concrete_values, require_int
from .._core.custom_types import Array
from .._core.schema import POSITIVE, check_fields, declare
from .._gears.gear import SpurGear
from .models import AbstractRingModel, SolidRingModel, ring_model


class RingStructure(eqx.Module):
    """The flexible ring's support: sleeve and bolts (paper Table I, §III.B).

    **Arguments:**

    - `sleeve_thickness`: wall thickness $t$ (m).
    - `sleeve_height`: axial height $H$ (m); Table I gives 66 mm.
    - `n_bolts`: number of equally spaced bolts $n_b \\ge 2$ (static).
    - `shear_coefficient`: Timoshenko $\\kappa$ of both rings (-), paper model only.
    - `flange_thickness`: axial thickness $t_f$ of the sleeve's bolted flange (m); default 12 mm.
    - `bolt_offset`: bolt-circle radius minus the rim's outer radius, $r_b - R_o$ (m);
      default 11.125 mm (the paper stage's 0.64 m bolt circle).
    - `flange_width`: flange outer radius minus $R_o$ (m); default 26.125 mm.
    - `bolt_patch`: side of the square each bolt holds on the flange's far face (m);
      default 14 mm (an M12 bolt head). The paper gives none of the four flange values.
    - `model`: an `AbstractRingModel`, or its name: `SolidRingModel()` (default, `"solid"`),
      the rim, sleeve and flange as one elastic solid of revolution with discrete bolts
      (within 2.7 % of the 3-D finite-element reference, `docs/validation.md` anchor G), or
      `PaperRingModel()` (`"paper"`), the paper's two in-plane rings (§III.B; 0.04-3x the
      reference's stiffness for t = 3...18 mm). Its fields (the solid model's
      `n_harmonics`) are static.

    The rim's thickness follows from the ring gear: `ring.rim_radius` minus
    its root radius.
    """

    sleeve_thickness: Array = eqx.field(
        converter=as_float, metadata=declare("length", POSITIVE, "wall thickness t of the thin-walled sleeve")
    )
    sleeve_height: Array = eqx.field(
        converter=as_float, metadata=declare("length", POSITIVE, "axial height H of the sleeve")
    )
    n_bolts: int = eqx.field(static=True)
    shear_coefficient: Array = eqx.field(
        converter=as_float,
        default=5.0 / 6.0,
        metadata=declare("one", POSITIVE, "Timoshenko shear coefficient kappa (paper ring model)"),
    )
    flange_thickness: Array = eqx.field(
        converter=as_float,
        default=12e-3,
        metadata=declare("length", POSITIVE, "axial thickness of the sleeve's bolted flange"),
    )
    bolt_offset: Array = eqx.field(
        converter=as_float,
        default=11.125e-3,
        metadata=declare("length", POSITIVE, "bolt-circle radius minus the rim's outer radius"),
    )
    flange_width: Array = eqx.field(
        converter=as_float,
        default=26.125e-3,
        metadata=declare("length", POSITIVE, "flange outer radius minus the rim's outer radius"),
    )
    bolt_patch: Array = eqx.field(
        converter=as_float,
        default=14e-3,
        metadata=declare("length", POSITIVE, "side of the square each bolt holds on the flange"),
    )
    model: AbstractRingModel = eqx.field(converter=ring_model, default=SolidRingModel())

    def __check_init__(self):
        check_fields(self)
        require_int("n_bolts", self.n_bolts, 2)
        patch, offset, width = (
            concrete_values(x) for x in (self.bolt_patch, self.bolt_offset, self.flange_width)
        )
        if patch is not None and offset is not None and width is not None:
            if np.any(offset <= 0.5 * patch) or np.any(offset + 0.5 * patch >= width):
                raise ValueError(
                    f"bolt_offset={float(np.max(offset)):.6g} m is invalid: the bolt patch "
                    f"(bolt_patch={float(np.max(patch)):.6g} m) must lie on the flange, "
                    "bolt_patch/2 < bolt_offset < flange_width - bolt_patch/2 "
                    f"(flange_width={float(np.max(width)):.6g} m)."
                )


def check_sleeve_fits(ring_gear: SpurGear, structure: RingStructure) -> None:
    """ValueError unless $0 < t \\le h_r$: the sleeve is a wall of the rim's outer cylinder.

    A thickness equal to $h_r$ up to rounding (a few float64 ulps) is $h_r$: a sleeve as thick as
    the rim is allowed, however the two were computed.
    """
    t = concrete_values(structure.sleeve_thickness)
    h = concrete_values(ring_gear.rim_radius - ring_gear.root_radius)
    if t is None or h is None:
        return
    if np.any((t > h) & ~np.isclose(t, h, rtol=8 * np.finfo(float).eps, atol=0.0)):
        raise ValueError(
            f"sleeve_thickness={float(t):.6g} m is invalid: it must not exceed the rim thickness "
            f"h_r = rim_radius - root_radius = {float(h):.6g} m (the sleeve shares the rim's outer "
            "radius)."
        )


def sleeve_fits_traced(ring_gear: SpurGear, structure: RingStructure) -> RingStructure:
    """`structure`, its sleeve thickness under `eqx.error_if` of `check_sleeve_fits`'s rule (for traced values)."""
    t = structure.sleeve_thickness
    h = ring_gear.rim_radius - ring_gear.root_radius
    bad = jnp.any(t > h * (1.0 + 8 * jnp.finfo(jnp.result_type(t)).eps))
    t = eqx.error_if(
        t,
        bad,
        "sleeve_thickness is invalid: it must not exceed the rim thickness h_r = rim_radius - root_radius "
        "(a traced value broke it).",
    )
    return eqx.tree_at(lambda r: r.sleeve_thickness, structure, t)
