"""`simulate`: the steady-state window of a stage, by the method asked for (default the periodic orbit)."""

import inspect
import math
from typing import Literal

import diffrax

from .._system.system import PlanetarySystem
from .grid import fundamental_period
from .methods import AbstractMethod, AdjointName, SolveSettings, to_adjoint
from .periodic import Periodic
from .runge_kutta import StagedTsit5
from .simulation import Simulation
from .transient import Transient

DEFAULT_STEPS_PER_PERIOD = 128
MethodName = Literal["transient", "periodic"]


def to_method(method: AbstractMethod | MethodName | None) -> AbstractMethod:
    """A method object from a method, `"periodic"` (default, `Periodic()`) or `"transient"` (`Transient()`)."""
    if method is None or method == "periodic":
        return Periodic()
    if method == "transient":
        return Transient()
    if isinstance(method, AbstractMethod):
        return method
    raise ValueError(
        f"method={method!r} is invalid: it must be 'transient' or 'periodic', or a jaxgear.Transient / "
        "jaxgear.Periodic object."
    )


def simulate(
    system: PlanetarySystem,
    *,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    saves_per_period: int = 64,
    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
    solver: diffrax.AbstractSolver | None = None,
    tooth_separation: bool = False,
    rigid_ring: bool = False,
    adjoint: diffrax.AbstractAdjoint | AdjointName | None = None,
    fundamental: int | None = None,
    throw: bool = False,
) -> Simulation:
    """The stage's steady-state window: the periodic orbit (default) or a transient march.

    **Arguments:**

    - `system`: a `PlanetarySystem`.
    - `method`: `jaxgear.Periodic()` (default, also `"periodic"`: the periodic
      orbit directly, by shooting with the monodromy matrix over the window,
      no transient; it marches the transient instead where the window is
      longer than `Periodic.max_segments`) or `jaxgear.Transient(periods=...)`
      (also `"transient"`: march from the static deflection through
      `periods` mesh periods, then the window). Both give the same window to
      the integrator's accuracy once the transient has died.
    - `periods`: length of the steady-state window in mesh periods; default
      one fundamental period (`fundamental_period(system)`); rounded up to
      whole fundamental periods.
    - `saves_per_period`: grid points per mesh period in the window.
    - `steps_per_period`: solver steps per mesh period, on a grid that holds
      every stiffness jump (`time_grid`): the integrator never steps across a
      jump, so it keeps its order (a uniform grid that ignores the jumps stalls
      near 1e-3 error whatever the step).
    - `solver`: a diffrax solver (default `jaxgear.StagedTsit5()`: Tsit5,
      5th order, with its stages unrolled; the same numbers as
      `diffrax.Tsit5()` to rounding, and faster on the CPU).
    - `tooth_separation`: mesh forces never tensile (nonlinear).
    - `rigid_ring`: ring without its structural compliance.
    - `adjoint`: how to differentiate through the solves: `"reverse"`
      (default, `diffrax.RecursiveCheckpointAdjoint`, for `jax.grad`),
      `"forward"` (`diffrax.ForwardMode`, for `jax.jvp` / `jax.jacfwd`, far
      cheaper with few parameters) or a diffrax adjoint.
    - `fundamental`: the fundamental period in mesh periods; default
      `fundamental_period(system)`. Give it when `system` is traced (inside
      `jit` / `vmap` over the system), where the sun's run-out cannot be read
      and the default would assume it non-zero.
    - `throw`: raise on failure instead of returning a `status` other than
      `STATUS.successful`.

    **Returns:** a `Simulation`.

    **Raises:** `ValueError` for an unknown `method` or `adjoint`.
    """
    method, settings = _plan(dict(locals()))
    return method.solve(system, settings)


def solve_plan(system: PlanetarySystem, **simulate_kwargs) -> tuple[AbstractMethod, SolveSettings]:
    """`simulate`'s method object and `SolveSettings` from its keywords (same names, same defaults).

    **Raises:** `TypeError` for a keyword `simulate` does not take; as `simulate` otherwise.
    """
    bound = inspect.signature(simulate).bind(system, **simulate_kwargs)
    bound.apply_defaults()
    return _plan(bound.arguments)


def _plan(a: dict) -> tuple[AbstractMethod, SolveSettings]:
    # `simulate`'s arguments, every one by its name.
    method = to_method(a["method"])
    fundamental, periods, solver = a["fundamental"], a["periods"], a["solver"]
    tf = fundamental_period(a["system"]) if fundamental is None else int(fundamental)
    window = tf * max(1, math.ceil((periods or tf) / tf))
    settings = SolveSettings(
        window=window,
        fundamental=tf,
        saves_per_period=a["saves_per_period"],
        steps_per_period=a["steps_per_period"],
        # Tsit5 with its stages unrolled (see `runge_kutta.py`): the same numbers as
        # diffrax.Tsit5, faster on the CPU, most of all on the periodic solve's large states.
        solver=solver if solver is not None else StagedTsit5(),
        tooth_separation=a["tooth_separation"],
        rigid_ring=a["rigid_ring"],
        adjoint=to_adjoint(a["adjoint"]),
        throw=a["throw"],
    )
    return method, settings
