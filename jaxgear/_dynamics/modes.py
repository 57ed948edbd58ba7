"""Natural frequencies and mode kinds of the planetary stage (Lin & Parker 1999).

Undamped, $K\\phi = \\omega^2 M\\phi$ with the cycle-mean mesh stiffnesses and
(by default) the carrier at rest; gyroscopic coupling is left out.
Lin & Parker (1999, J. Vib. Acoust. 121:316) proved that, for $N \\ge 3$
equally spaced identical planets, every mode is

- rotational: central members rotate only (six, each simple),
- translational: central members translate only (six degenerate pairs),
- planet: central members at rest (three frequencies of multiplicity $N-3$),

which `modes` reads off the shapes (`"mixed"` if none applies).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._core.custom_types import Array
from .._core.program import program
from .._system.lumped_stage import LumpedStage, lumped_stage
from .._system.system import PlanetarySystem
from .matrices import stage_layout, stage_matrices


class Modes(eqx.Module):
    """Natural modes.

    **Fields:** `frequencies` (ndof,), Hz, ascending; `kinds`, a tuple of
    `"rotational"`, `"translational"`, `"planet"`, `"mixed"`; `shapes`
    (ndof, ndof), mass-normalised, column $i$ for frequency $i$; `names`,
    the coordinate of each row.
    """

    frequencies: Array
    shapes: Array
    kinds: tuple[str, ...] = eqx.field(static=True)
    names: tuple[str, ...] = eqx.field(static=True)


def classify(shapes, masses, names, tol: float = 1e-8) -> tuple[str, ...]:
    """Kind of each mode from its share of kinetic energy in central translations and rotations."""
    shapes, masses = np.asarray(shapes), np.asarray(masses)
    energy = masses[:, None] * shapes**2
    energy = energy / energy.sum(axis=0, keepdims=True)
    central = [i for i, n in enumerate(names) if n[-1] in "crs" and n[1] == "_"]
    trans = [i for i in central if names[i][0] in "xy"]
    rot = [i for i in central if names[i][0] == "u"]
    kinds = []
    for j in range(shapes.shape[1]):
        et, er = energy[trans, j].sum(), energy[rot, j].sum()
        if et < tol and er < tol:
            kinds.append("planet")
        elif et < tol:
            kinds.append("rotational")
        elif er < tol:
            kinds.append("translational")
        else:
            kinds.append("mixed")
    return tuple(kinds)


def lumped_modes(stage: LumpedStage) -> Modes:
    """Modes of a `LumpedStage` (constant mesh stiffnesses)."""
    frequencies, shapes, m = _eigen(stage)
    names = stage_layout(stage).names
    return Modes(frequencies=frequencies, shapes=shapes, kinds=classify(shapes, m, names), names=names)


#: `lumped_stage`: the shared stiffness tables and ring solve, then one compiled program
#: for the means (not hundreds of eager operations).
mean_stage = lumped_stage


@program
def _eigen(stage: LumpedStage):
    m, k = stage_matrices(stage)
    s = 1.0 / jnp.sqrt(m)
    lam, v = jnp.linalg.eigh(s[:, None] * k * s[None, :])
    lam = jnp.where(lam > 0, lam, 0.0)  # rigid-body modes: round-off to 0 Hz
    return jnp.sqrt(lam) / (2 * jnp.pi), s[:, None] * v, m


def modes(system: PlanetarySystem | LumpedStage) -> Modes:
    """Natural frequencies (Hz), kinds and shapes.

    **Arguments:**

    - a `LumpedStage` (e.g. `lin_parker_1999()`) or a `PlanetarySystem`, whose meshes are taken at their cycle-mean stiffness (ring mesh mid-way between bolts, flexible ring included) with the carrier at rest.
    """
    if isinstance(system, LumpedStage):
        return lumped_modes(system)
    return lumped_modes(mean_stage(system))
