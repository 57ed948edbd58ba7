"""How the steady state is found: method objects, passed as `method=` (diffrax's pattern).

`AbstractMethod` is the interface; its final implementations are
`jaxgear.Transient` (`transient.py`: march from the static deflection, then
the window) and `jaxgear.Periodic` (`periodic.py`: the periodic orbit by
shooting with the monodromy matrix). `SolveSettings` carries what both need.
"""

import abc
import dataclasses
from typing import Literal, NamedTuple

import diffrax
import equinox as eqx

from .._core.checks import require_int
from .._system.stiffness import StiffnessTables
from .._system.system import PlanetarySystem
from .simulation import Simulation
from .steps import steps_per_period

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


#: Saved points per mesh period by default (the steps per mesh period: `steps.py`'s rule).
DEFAULT_SAVES_PER_PERIOD = 64


class AbstractMethod(eqx.Module):
    """A way of finding the stage's steady-state window (abstract: use `Transient` or `Periodic`).

    Every method carries how it integrates: `steps_per_period`,
    `saves_per_period`, `solver`, `adjoint`, `tooth_separation` (see
    `Periodic`).
    """

    steps_per_period: eqx.AbstractVar[int | None]
    saves_per_period: eqx.AbstractVar[int]
    solver: eqx.AbstractVar[diffrax.AbstractSolver | None]
    adjoint: eqx.AbstractVar[diffrax.AbstractAdjoint | AdjointName | None]
    tooth_separation: eqx.AbstractVar[bool]

    @abc.abstractmethod
    def solve(
        self, system: PlanetarySystem, settings: SolveSettings, tables: StiffnessTables | None = None
    ) -> Simulation:
        """The steady-state window of `system` under `settings`.

        `tables`: `system`'s `StiffnessTables` where the caller has them
        (default: computed here, in their own programs).
        """
        raise NotImplementedError


def check_integration(method: AbstractMethod) -> None:
    """ValueError naming the field of `method` that is not a valid integration setting."""
    name = type(method).__name__
    if method.steps_per_period is not None:
        require_int(f"{name}.steps_per_period", method.steps_per_period, 1)
    require_int(f"{name}.saves_per_period", method.saves_per_period, 1)
    if method.solver is not None and not isinstance(method.solver, diffrax.AbstractSolver):
        raise ValueError(f"{name}.solver={method.solver!r} is invalid: it must be a diffrax solver or None.")
    if method.adjoint is not None:
        to_adjoint(method.adjoint)
    if not isinstance(method.tooth_separation, bool):
        raise ValueError(
            f"{name}.tooth_separation={method.tooth_separation!r} is invalid: it must be a bool."
        )


def with_adjoint(method: AbstractMethod, adjoint, *, override: bool = True) -> AbstractMethod:
    """`method` differentiating by `adjoint`; with `override=False` only where it names none itself."""
    if not override and method.adjoint is not None:
        return method
    return dataclasses.replace(method, adjoint=adjoint)


def with_steps(method: AbstractMethod, system: PlanetarySystem) -> AbstractMethod:
    """`method` with its steps per mesh period fixed: its own, or the stage's by `steps.py`'s rule.

    The rule reads the concrete `system` (its fastest mode and mesh period); a traced one gets
    the rule's minimum, so an entry point fixes the count from the concrete design first.
    """
    if method.steps_per_period is not None:
        return method
    return dataclasses.replace(method, steps_per_period=steps_per_period(system))


def to_adjoint(adjoint: diffrax.AbstractAdjoint | AdjointName | None) -> diffrax.AbstractAdjoint:
    """A diffrax adjoint from `"reverse"` (default), `"forward"` or an adjoint; ValueError otherwise."""
    if adjoint is None or adjoint == "reverse":
        return diffrax.RecursiveCheckpointAdjoint()
    if adjoint == "forward":
        return diffrax.ForwardMode()
    if isinstance(adjoint, diffrax.AbstractAdjoint):
        return adjoint
    raise ValueError(f"adjoint={adjoint!r} is invalid: it must be 'reverse', 'forward' or a diffrax adjoint.")
