"""Periodic steady state by shooting with the monodromy matrix (`jaxgear.Periodic`).

With the teeth in contact the model is linear with periodic coefficients,
$y' = A(\\tau)\\,y + g(\\tau)$, both of period $T$ = the fundamental period of
the excitation (`fundamental_period`: mesh phasing, bolt passing, run-out).
The map over one period is affine, $y(T) = \\Phi\\,y(0) + c$, so the periodic
orbit is one linear solve, $(I - \\Phi)\\,y^* = c$, with no transient to
march through.

How it is computed (parallel in time: diffrax solves over one mesh period,
all segments side by side, on one period's jump-aligned step grid; the mesh
jumps repeat every period and the bolt passings of all segments are folded
onto it):

1. The window is cut into its $T$ one-period segments, and every segment's
   affine map $(\\Phi_j, c_j)$ is integrated from the identity, all segments
   side by side as one state (a middle axis), so each product with a
   constant matrix is one GEMM over all of them. With the planets' cyclic
   symmetry (`symmetry.py`: planets in phase and the same bolts behind each,
   as in the paper's stage) the homogeneous dynamics split into invariant
   blocks, each integrated in its own coordinates, and a 2-D block only on
   half its basis ($\\Phi J u = J \\Phi u$): 23 columns in blocks of 10 and
   24 states instead of 35 columns of 34. The forcing (errors) need not be
   symmetric. The field's time-only inputs (mesh stiffness, errors) are
   tabulated at the grid's stage times up front (`periodic_inputs.py`), and with
   `StagedTsit5` the maps are integrated in its second-order (Nyström) form,
   the same method (`runge_kutta.SecondOrderTsit5`; `periodic_maps.py`), in
   one solve over the period.
2. $\\Phi = \\Phi_T\\cdots\\Phi_1$, $c$ likewise; $y^* = (I - \\Phi)^{-1} c$ and
   the orbit's state at every segment start follow.
3. The orbit inside every segment is its maps applied to its start state
   (`periodic_orbit.py`: the field is linear): the maps pass saves every
   segment's columns at the window's save times and integrates their mesh
   forces, for exact means, so no second solve marches the orbit. Each
   segment's end must meet the next one's start, the last the first's
   (the closure of the linear solve): their largest relative gap
   (`SEGMENT_TOL`) is checked.

The eigenvalues of $\\Phi$ are the Floquet multipliers: the orbit is
parametrically stable when all lie inside the unit circle. Inside jit the
spectral radius is estimated by repeated squaring (no LAPACK call in the
solve's XLA program, see `jaxgear._core.linalg`); `Simulation.floquet_multipliers()`
gives all of them eagerly. A solve whose radius is not below 1 has status 3.

With tooth separation on, the map is not affine: Newton shooting on
$P(y) - y = 0$, its Jacobian the variational (monodromy) matrix of the
nonlinear field at the current iterate, started from the contact-kept orbit
(`periodic_newton.py`).

Where it does not apply: a window longer than `Periodic.max_segments` mesh
periods (a fundamental period that long comes from tooth and bolt counts
with no common factor, e.g. with sun run-out) would hold that many segments
side by side in memory; `Periodic` then marches the transient instead
(`Periodic.fallback`) and the result's `method` says `"transient"`.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._core.checks import require_int
from .._core.linalg import solve
from .._core.program import compile_ahead, program
from .._core.status import STATUS
from .._system.stiffness import StiffnessTables, stiffness_tables
from .._system.system import PlanetarySystem
from .methods import (
    DEFAULT_SAVES_PER_PERIOD,
    AbstractMethod,
    AdjointName,
    SolveSettings,
    check_integration,
)
from .model import PlanetaryModel
from .periodic_inputs import SegmentInputs
from .periodic_maps import compose, segment_maps
from .periodic_newton import NEWTON_TOL, newton_orbit
from .periodic_orbit import orbit_from_maps
from .simulation import Simulation, window_simulation
from .symmetry import cyclic_symmetric, symmetry_blocks
from .transient import Transient

SEGMENT_TOL = 1e-8  # largest relative gap between a segment's end and the next start


def spectral_radius(a, squarings: int = 20):
    """$\\rho(A) \\approx \\|A^{2^m}\\|^{1/2^m}$ by `squarings` = m normalised squarings (pure jnp).

    Relative error of order $\\log(\\kappa)/2^m$, with $\\kappa$ the eigenvector
    condition number: about $10^{-6}\\log\\kappa$ for m = 20 (with m = 12 it was
    1.1e-3 on a strongly non-normal unstable monodromy), enough to tell stable from
    unstable close to the boundary. The squarings are one loop: the program's size
    does not grow with m.
    """
    a = jax.lax.stop_gradient(a)
    nrm = jnp.linalg.norm(a)
    b = a / nrm

    def square(_, carry):
        b, log_s = carry
        b = b @ b
        nrm = jnp.linalg.norm(b)
        return b / jnp.where(nrm > 0, nrm, 1.0), 2 * log_s + jnp.log(nrm)

    _, log_s = jax.lax.fori_loop(0, squarings, square, (b, jnp.log(nrm)))
    return jnp.exp(log_s / 2**squarings)


class Periodic(AbstractMethod):
    """The periodic steady state directly: shooting with the monodromy matrix over the window.

    **Arguments:**

    - `max_segments`: the longest window (mesh periods) solved this way
      (static, default 1024); beyond it the one-period segments side by side
      would not fit in memory comfortably, and `fallback` is used.
    - `fallback`: the `Transient` used past `max_segments` (its `periods`;
      it integrates with this method's settings below).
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

    max_segments: int = eqx.field(static=True, default=1024)
    fallback: Transient = Transient()
    steps_per_period: int | None = eqx.field(static=True, default=None)
    saves_per_period: int = eqx.field(static=True, default=DEFAULT_SAVES_PER_PERIOD)
    solver: diffrax.AbstractSolver | None = eqx.field(static=True, default=None)
    adjoint: diffrax.AbstractAdjoint | AdjointName | None = eqx.field(static=True, default=None)
    tooth_separation: bool = eqx.field(static=True, default=False)

    def __check_init__(self):
        require_int("Periodic.max_segments", self.max_segments, 1)
        check_integration(self)

    def solve(
        self, system: PlanetarySystem, settings: SolveSettings, tables: StiffnessTables | None = None
    ) -> Simulation:
        if settings.window > self.max_segments:
            return self.fallback.solve(system, settings, tables)
        if tables is not None:
            return _periodic(system, settings, tables)
        # The stiffness tables in their own compiled programs, shared with every entry point;
        # on a first call all of them and the solve compile side by side.
        return compile_ahead(
            lambda: _periodic(system, settings, stiffness_tables(system, rigid_ring=settings.rigid_ring)),
            (system, settings),
        )


@program
def _periodic(system: PlanetarySystem, settings: SolveSettings, tables: StiffnessTables) -> Simulation:
    window, saves_per_period, steps_per_period = (
        settings.window,
        settings.saves_per_period,
        settings.steps_per_period,
    )
    solver, adjoint = settings.solver, settings.adjoint
    model = PlanetaryModel(
        system, rigid_ring=settings.rigid_ring, tooth_separation=settings.tooth_separation, tables=tables
    )
    n = model.layout.size
    dtype = model.mass.dtype
    ts = (jnp.arange(window * saves_per_period, dtype=dtype) + 0.5) / saves_per_period

    symmetric = cyclic_symmetric(system.gears, system.ring_structure.n_bolts)
    blocks = symmetry_blocks(model.layout) if symmetric else [(np.eye(n), False)]
    inputs = SegmentInputs(model, window, steps_per_period, solver)
    if not settings.tooth_separation:
        # The window's save times inside one segment (segments are one mesh period long).
        local_ts = (jnp.arange(saves_per_period, dtype=dtype) + 0.5) / saves_per_period
        maps, saved, result, num_steps = segment_maps(model, blocks, inputs, solver, adjoint, local_ts)
        assert saved is not None
    else:
        maps, saved, result, num_steps = segment_maps(model, blocks, inputs, solver, adjoint)
    phi, c = compose(maps)
    y_star = solve(jnp.eye(2 * n, dtype=dtype) - phi, c)

    if saved is not None:
        ys, integrals, defect = orbit_from_maps(model, blocks, maps, saved, y_star)
        # The join tolerance, or what the precision allows (float32: ~1e-4).
        joined = defect < max(SEGMENT_TOL, 1e3 * float(jnp.finfo(dtype).eps))
    else:
        ys, integrals, defect, phi, march_result, march_steps = newton_orbit(
            model, y_star, window, ts, steps_per_period, solver, adjoint
        )
        joined = defect < 1e3 * NEWTON_TOL
        result = diffrax.RESULTS.where(result == diffrax.RESULTS.successful, march_result, result)
        num_steps = num_steps + march_steps

    radius = spectral_radius(phi)
    finite = jnp.all(jnp.isfinite(ys)) & jnp.all(jnp.isfinite(phi))
    status = STATUS.where(
        result != diffrax.RESULTS.successful,
        STATUS.solver_failed,
        STATUS.where(
            ~finite,
            STATUS.nonfinite,
            STATUS.where(
                radius >= 1.0, STATUS.unstable, STATUS.where(joined, STATUS.successful, STATUS.not_closed)
            ),
        ),
    )
    if settings.throw:
        ys = eqx.error_if(
            ys,
            status != STATUS.successful,
            "simulate(method='periodic'): the periodic solve failed "
            "(non-finite state, unconverged shooting or a Floquet multiplier >= 1).",
        )
    return window_simulation(
        model,
        ts,
        ys,
        integrals,
        0.0,
        float(window),
        transient_periods=0,
        num_steps=num_steps,
        result=result,
        status=status,
        monodromy=phi,
        floquet_radius=radius,
        method="periodic",
    )
