"""How the steady state is found: method objects, passed as `method=` (diffrax's pattern).

`AbstractMethod` is the interface; its final implementations are
`jaxgear.Transient` (`transient.py`: march from the static deflection, then
the window) and `jaxgear.Periodic` (`periodic.py`: the periodic orbit by
shooting with the monodromy matrix). `SolveSettings` carries what both need.
"""

import abc
from typing import Literal, NamedTuple

import diffrax
import equinox as eqx

from .._system.stiffness import StiffnessTables
from .._system.system import PlanetarySystem
from .simulation import Simulation

AdjointName = Literal["reverse", "forward"]


class SolveSettings(NamedTuple):
    """What every method needs besides the system (all static).

    **Fields:** `window`, the steady-state window (mesh periods, whole
    fundamental periods); `fundamental`, the fundamental period (mesh
    periods); `saves_per_period`, `steps_per_period`; `solver` (diffrax);
    `tooth_separation`, `rigid_ring`; `adjoint` (diffrax); `throw`.
    """

    window: int
    fundamental: int
    saves_per_period: int
    steps_per_period: int
    solver: diffrax.AbstractSolver
    tooth_separation: bool
    rigid_ring: bool
    adjoint: diffrax.AbstractAdjoint
    throw: bool


class AbstractMethod(eqx.Module):
    """A way of finding the stage's steady-state window (abstract: use `Transient` or `Periodic`)."""

    @abc.abstractmethod
    def solve(
        self, system: PlanetarySystem, settings: SolveSettings, tables: StiffnessTables | None = None
    ) -> Simulation:
        """The steady-state window of `system` under `settings`.

        `tables`: `system`'s `StiffnessTables` where the caller has them
        (default: computed here, in their own programs).
        """
        raise NotImplementedError


def to_adjoint(adjoint: diffrax.AbstractAdjoint | AdjointName | None) -> diffrax.AbstractAdjoint:
    """A diffrax adjoint from `"reverse"` (default), `"forward"` or an adjoint; ValueError otherwise."""
    if adjoint is None or adjoint == "reverse":
        return diffrax.RecursiveCheckpointAdjoint()
    if adjoint == "forward":
        return diffrax.ForwardMode()
    if isinstance(adjoint, diffrax.AbstractAdjoint):
        return adjoint
    raise ValueError(f"adjoint={adjoint!r} is invalid: it must be 'reverse', 'forward' or a diffrax adjoint.")
