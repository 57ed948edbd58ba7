"""The transient march: from the static deflection through the transient, then the window.

The run is `Transient.periods` mesh periods from the static deflection under
the mean stiffness (rounded up to whole fundamental periods), then a
steady-state window of whole fundamental periods of the excitation, on the
jump-aligned step grid (`grid.py`). Results are saved on a uniform grid in the
window (mid-points of `saves_per_period` cells per mesh period, so no sample
sits on a jump), and the exact time means of every mesh force over the window
are integrated alongside the state.
"""

import math

import diffrax
import equinox as eqx
import jax.numpy as jnp

from .._core.checks import require_int
from .._core.program import compile_ahead, program
from .._core.status import STATUS
from .._system.stiffness import StiffnessTables, stiffness_tables
from .._system.system import PlanetarySystem
from .grid import time_grid
from .methods import (
    DEFAULT_SAVES_PER_PERIOD,
    AbstractMethod,
    AdjointName,
    SolveSettings,
    check_integration,
)
from .model import PlanetaryModel
from .simulation import Simulation, window_simulation

DEFAULT_TRANSIENT_PERIODS = 200


class Transient(AbstractMethod):
    """March from the static deflection through `periods` mesh periods, then the window.

    **Arguments:**

    - `periods`, the mesh periods discarded before the window (static; rounded up to whole
      fundamental periods; default 200). The run starts from the static deflection under the
      mean stiffness; `Simulation.transient_decay` says how much of the slowest mode can be left.
    - `steps_per_period`: solver steps per mesh period, on a grid that holds
      every stiffness jump (`time_grid`): the integrator never steps across a jump, so it keeps
      its order. Default None: from the stage's fastest mode and the mesh period
      (`jaxgear/_dynamics/steps.py`: 128, or more where a slow stage's mesh period is long
      against its fastest mode).
    - `saves_per_period`: saved points per mesh period in the window (default 64).
    - `solver`: a diffrax solver (default None: `jaxgear.StagedTsit5()`, Tsit5 with its stages
      unrolled; the same numbers as `diffrax.Tsit5()` to rounding, faster on the CPU).
    - `adjoint`: how to differentiate through the solves: `"reverse"`
      (`diffrax.RecursiveCheckpointAdjoint`, for `jax.grad`), `"forward"` (`diffrax.ForwardMode`,
      for `jax.jvp` / `jax.jacfwd`, far cheaper with few parameters) or a diffrax adjoint;
      default None: reverse, unless the entry point (`sensitivity`, `optimise`, `calibrate`)
      picks forward mode.
    - `tooth_separation`: mesh forces never tensile (nonlinear; the periodic orbit is then
      found by Newton shooting).
    """

    periods: int = eqx.field(static=True, default=DEFAULT_TRANSIENT_PERIODS)
    steps_per_period: int | None = eqx.field(static=True, default=None)
    saves_per_period: int = eqx.field(static=True, default=DEFAULT_SAVES_PER_PERIOD)
    solver: diffrax.AbstractSolver | None = eqx.field(static=True, default=None)
    adjoint: diffrax.AbstractAdjoint | AdjointName | None = eqx.field(static=True, default=None)
    tooth_separation: bool = eqx.field(static=True, default=False)

    def __check_init__(self):
        require_int("Transient.periods", self.periods, 0)
        check_integration(self)

    def solve(
        self, system: PlanetarySystem, settings: SolveSettings, tables: StiffnessTables | None = None
    ) -> Simulation:
        t1 = settings.fundamental * math.ceil(self.periods / settings.fundamental)
        if tables is not None:
            return _transient(system, t1, settings, tables)
        # The stiffness tables in their own compiled programs, shared with every entry point;
        # on a first call all of them and the march compile side by side.
        return compile_ahead(
            lambda: _transient(
                system, t1, settings, stiffness_tables(system, rigid_ring=settings.rigid_ring)
            ),
            (system, t1, settings),
        )


@program
def _transient(
    system: PlanetarySystem, transient: int, settings: SolveSettings, tables: StiffnessTables
) -> Simulation:
    window, saves_per_period = settings.window, settings.saves_per_period
    model = PlanetaryModel(
        system, rigid_ring=settings.rigid_ring, tooth_separation=settings.tooth_separation, tables=tables
    )
    n = model.layout.size
    n_p = model.layout.n_planets
    t0, t_start = 0.0, float(transient)
    t1 = float(transient + window)

    def field(t, z, args):
        # Running integrals of the mesh forces; their difference between two
        # grid points (window start and end) is exact to the solver's order.
        dy, f_s, f_r = model.field_and_forces(t, z[: 2 * n])
        return jnp.concatenate([dy, f_s, f_r])

    z0 = jnp.concatenate([model.y0, jnp.zeros(2 * n_p, dtype=model.y0.dtype)])
    ts = t_start + (jnp.arange(window * saves_per_period) + 0.5) / saves_per_period
    grid = time_grid(model, transient + window, settings.steps_per_period)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        settings.solver,
        t0,
        t1,
        None,
        z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([jnp.array([t_start]), ts, jnp.array([t1])])),
        stepsize_controller=diffrax.StepTo(grid),
        max_steps=grid.shape[0],
        adjoint=settings.adjoint,
        throw=settings.throw,
    )
    zs = sol.ys
    assert zs is not None
    ys = zs[1:-1, : 2 * n]
    integrals = zs[-1, 2 * n :] - zs[0, 2 * n :]
    finite = jnp.all(jnp.isfinite(zs))
    status = STATUS.where(
        sol.result == diffrax.RESULTS.successful,
        STATUS.where(finite, STATUS.successful, STATUS.nonfinite),
        STATUS.solver_failed,
    )
    if settings.throw:
        ys = eqx.error_if(ys, ~finite, "simulate: the state became non-finite.")
    return window_simulation(
        model,
        ts,
        ys,
        integrals,
        t_start,
        t1,
        transient_periods=transient,
        num_steps=sol.stats["num_steps"],
        result=sol.result,
        status=status,
    )
