"""The ring structure's models: how a mesh force on the ring's teeth deflects the ring.

Each model is an `eqx.Module` behind `AbstractRingModel` (abstract/final: the
two below are final), chosen on `RingStructure(model=...)`:

- `SolidRingModel` (the default): the rim, the sleeve and its bolted flange
  as one elastic solid of revolution over circumferential Fourier harmonics,
  with discrete bolts (`jaxgear/_ring/solid.py`; within 2.7 % of the 3-D
  finite-element reference, `docs/validation.md` anchor G).
- `PaperRingModel`: the paper's two curved Timoshenko rings (Zhao et al. 2019
  §III.B, `jaxgear/_ring/curved_rings.py`; 0.04-3x the reference's stiffness
  for t = 3...18 mm).

The names `"solid"` and `"paper"` (a design file's `model` key) select them.
"""

import abc
from typing import TYPE_CHECKING, ClassVar

import equinox as eqx
import jax.numpy as jnp

from .._core.checks import require_int
from .._core.custom_types import Array
from .._gears.gear import SpurGear
from .._gears.material import Material
from .curved_rings import curved_rings_compliance
from .solid_ring import element_scale, solid_compliance

if TYPE_CHECKING:
    from .structure import RingStructure


class AbstractRingModel(eqx.Module):
    """A model of the ring structure's compliance along the line of action.

    **Methods:** `parts(rigid_rim, rigid_sleeve)`, what `compliance` takes to
    make either part rigid; `compliance(ring_gear, material, structure, angle, parts)`,
    $1/K_{fr}$ (m/N) at each mesh-point `angle` from a bolt (rad, any shape).
    """

    name: ClassVar[str]  # the model's name in design files and `RingStructure(model=...)`

    @abc.abstractmethod
    def parts(self, rigid_rim: bool, rigid_sleeve: bool):
        """Which parts are elastic, in the form `compliance` takes (an array is an input of a compiled program, anything else static)."""

    @abc.abstractmethod
    def compliance(
        self, ring_gear: SpurGear, material: Material, structure: "RingStructure", angle, parts
    ) -> Array:
        """$1/K_{fr}$ (m/N) at each mesh-point `angle` from a bolt (rad), `parts` from `parts`."""


class SolidRingModel(AbstractRingModel):
    """The rim, sleeve and flange as one elastic solid of revolution (`jaxgear/_ring/solid.py`).

    **Arguments:** `n_harmonics` (static): circumferential Fourier harmonics,
    $\\ge 8$; default 96 (the convergence study: `docs/validation.md`, G).
    A rigid part is that part's modulus times `RIGID_FACTOR`; the sleeve's includes its flange.
    """

    n_harmonics: int = eqx.field(static=True, default=96)
    name: ClassVar[str] = "solid"

    def __check_init__(self):
        require_int("n_harmonics", self.n_harmonics, 8)

    def parts(self, rigid_rim: bool, rigid_sleeve: bool):
        # The element factors as an array: one compiled program for every rigid part but the
        # whole ring (None: both rigid, no compliance).
        if rigid_rim and rigid_sleeve:
            return None
        return jnp.asarray(element_scale(rigid_rim, rigid_sleeve))

    def compliance(self, ring_gear, material, structure, angle, parts) -> Array:
        if parts is None:
            return jnp.zeros_like(jnp.asarray(angle, dtype=jnp.result_type(float)))
        return solid_compliance(ring_gear, material, structure, angle, self.n_harmonics, parts)


class PaperRingModel(AbstractRingModel):
    """The paper's two curved rings, superposed (Zhao et al. 2019 §III.B; `jaxgear/_ring/curved_rings.py`)."""

    name: ClassVar[str] = "paper"

    def parts(self, rigid_rim: bool, rigid_sleeve: bool):
        return (bool(rigid_rim), bool(rigid_sleeve))

    def compliance(self, ring_gear, material, structure, angle, parts) -> Array:
        return curved_rings_compliance(ring_gear, material, structure, angle, *parts)


#: The ring models by name (a design file's `model`).
RING_MODELS: dict[str, type[AbstractRingModel]] = {"solid": SolidRingModel, "paper": PaperRingModel}


def ring_model(model: "AbstractRingModel | str", n_harmonics: int | None = None) -> AbstractRingModel:
    """A ring model from itself or its name (`RING_MODELS`); `n_harmonics` for the solid model only."""
    if isinstance(model, AbstractRingModel):
        if n_harmonics is not None and getattr(model, "n_harmonics", None) != n_harmonics:
            raise ValueError(f"n_harmonics={n_harmonics!r} is invalid: the model {model!r} fixes its own")
        return model
    if not isinstance(model, str) or model not in RING_MODELS:
        raise ValueError(
            f"model={model!r} is invalid: it must be one of {tuple(RING_MODELS)} or an AbstractRingModel."
        )
    if n_harmonics is None:
        return RING_MODELS[model]()
    if model != "solid":
        raise ValueError(
            f"n_harmonics={n_harmonics!r} is invalid: only the solid ring model takes harmonics (model={model!r})."
        )
    return SolidRingModel(n_harmonics=n_harmonics)
