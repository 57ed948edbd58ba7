"""`simulate`: the steady-state window of a stage, by the method asked for (default the periodic orbit)."""

import math
from typing import Literal, NamedTuple

from .._system.system import PlanetarySystem
from .grid import fundamental_period
from .methods import AbstractMethod, SolveSettings, to_adjoint, with_adjoint, with_steps
from .periodic import Periodic
from .runge_kutta import StagedTsit5
from .simulation import Simulation
from .transient import Transient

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


class SolveOptions(NamedTuple):
    """How an entry point solves each design's load sharing: `load_sharing`'s keywords, checked
    once and carried as one static, hashable value (equal options: one compiled program).

    **Fields:** `method` (an `AbstractMethod`; its steps per mesh period fixed from the
    concrete design by `solve_options`); `periods`; `rigid_ring`; `fundamental` (mesh
    periods; None: read from the system solved, which must then be concrete).
    """

    method: AbstractMethod
    periods: int | None = None
    rigid_ring: bool = False
    fundamental: int | None = None

    def keywords(self) -> dict:
        """The options as `load_sharing`'s keyword arguments."""
        return self._asdict()

    def with_adjoint(self, adjoint, *, override: bool = True) -> "SolveOptions":
        """The options with the method differentiating by `adjoint`; with `override=False` a
        method that names its own adjoint keeps it (an entry point's preferred default)."""
        return self._replace(method=with_adjoint(self.method, adjoint, override=override))

    def with_fundamental(self, system: PlanetarySystem) -> "SolveOptions":
        """The options with `fundamental` read from the concrete `system` where not given (so
        that programs tracing the design keep it)."""
        if self.fundamental is not None:
            return self
        return self._replace(fundamental=fundamental_period(system))


def solve_options(
    method: AbstractMethod | MethodName | None,
    periods: int | None,
    rigid_ring: bool,
    system: PlanetarySystem | None = None,
) -> SolveOptions:
    """An entry point's `SolveOptions` (the method checked now, not at the first solve).

    With the concrete `system`, the method's steps per mesh period are fixed from it
    (`methods.with_steps`): the entry point's programs, which trace the design, keep them.
    """
    checked = to_method(method)
    if system is not None:
        checked = with_steps(checked, system)
    return SolveOptions(checked, periods, rigid_ring)


def simulate(
    system: PlanetarySystem,
    *,
    method: AbstractMethod | MethodName | None = None,
    periods: int | None = None,
    rigid_ring: bool = False,
    fundamental: int | None = None,
    throw: bool = False,
) -> Simulation:
    """The stage's steady-state window: the periodic orbit (default) or a transient march.

    **Arguments:**

    - `system`: a `PlanetarySystem`.
    - `method`: how the window is found, and how it is integrated (its
      `steps_per_period`, `saves_per_period`, `solver`, `adjoint`,
      `tooth_separation`): `jaxgear.Periodic(...)` (default, also
      `"periodic"`: the periodic orbit directly, by shooting with the
      monodromy matrix over the window, no transient; it marches the
      transient instead where the window is longer than
      `Periodic.max_segments`) or `jaxgear.Transient(periods=...)` (also
      `"transient"`: march from the static deflection through `periods` mesh
      periods, then the window). Both give the same window to the
      integrator's accuracy once the transient has died.
    - `periods`: length of the steady-state window in mesh periods; default
      one fundamental period (`fundamental_period(system)`); rounded up to
      whole fundamental periods.
    - `rigid_ring`: ring without its structural compliance.
    - `fundamental`: the fundamental period in mesh periods; default
      `fundamental_period(system)`. Give it when `system` is traced (inside
      `jit` / `vmap` over the system), where the sun's run-out cannot be read
      and the default would assume it non-zero.
    - `throw`: raise on failure instead of returning a `status` other than
      `STATUS.successful`.

    **Returns:** a `Simulation`.

    **Raises:** `ValueError` for an unknown `method` (or a method's invalid setting).
    """
    options = SolveOptions(to_method(method), periods, rigid_ring, fundamental)
    method, settings = solve_plan(system, options, throw)
    return method.solve(system, settings)


def solve_plan(
    system: PlanetarySystem, options: SolveOptions, throw: bool = False
) -> tuple[AbstractMethod, SolveSettings]:
    """The method object and the `SolveSettings` of `options` for `system` (as `simulate` plans them).

    **Raises:** `ValueError` for an unknown method (or a method's invalid setting).
    """
    method = to_method(options.method)
    fundamental, periods = options.fundamental, options.periods
    tf = fundamental_period(system) if fundamental is None else int(fundamental)
    window = tf * max(1, math.ceil((periods or tf) / tf))
    steps = with_steps(method, system).steps_per_period
    assert steps is not None  # fixed by with_steps
    settings = SolveSettings(
        window=window,
        fundamental=tf,
        saves_per_period=method.saves_per_period,
        steps_per_period=steps,
        # Tsit5 with its stages unrolled (see `runge_kutta.py`): the same numbers as
        # diffrax.Tsit5, faster on the CPU, most of all on the periodic solve's large states.
        solver=method.solver if method.solver is not None else StagedTsit5(),
        tooth_separation=method.tooth_separation,
        rigid_ring=options.rigid_ring,
        adjoint=to_adjoint(method.adjoint),
        throw=throw,
    )
    return method, settings
