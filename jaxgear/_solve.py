"""Transient simulation through diffrax, with the stiffness jumps handed to the controller.

The mesh stiffness jumps where tooth pairs enter and leave contact; those
times are known from geometry and phasing and repeat every mesh period, so
the solver steps on a fixed grid that contains all of them (`time_grid`,
`diffrax.StepTo`): deterministic, vmappable, cheap to differentiate. (An
adaptive controller with `jump_ts` was tried first; on diffrax 0.7.2 it
occasionally never returned on these thousands of jump times.) The bolt
passings (kinks of the ring stiffness) are put on the grid too. The run is `transient_periods` mesh periods from the
static deflection, then a steady-state window of whole fundamental periods
of the excitation; results are saved on a uniform grid in the window
(mid-points of `saves_per_period` cells per mesh period, so no sample sits
on a jump), and the exact time means of every mesh force over the window are
integrated alongside the state.
"""

import fractions
import math

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._checks import concrete_values
from ._custom_types import Array
from ._model import PlanetaryModel
from ._rk import StagedTsit5

DEFAULT_TRANSIENT_PERIODS = 200
DEFAULT_STEPS_PER_PERIOD = 128
JUMP_GAP = 1e-9  # mesh periods


def fundamental_period(system) -> int:
    """Fundamental period of the excitation in mesh periods (an integer).

    Least common multiple of the mesh period (1), the bolt-passing period
    $z_r/n_b$ and, when the sun has run-out, the sun's turn relative to the
    carrier ($z_s$ mesh periods). Computed from integers only.
    """
    g = system.gears
    periods = [fractions.Fraction(1), fractions.Fraction(g.ring.n_teeth, system.ring_structure.n_bolts)]
    ecc = concrete_values(system.errors.sun_eccentricity)
    if ecc is None or float(ecc) != 0.0:
        periods.append(fractions.Fraction(g.sun.n_teeth))
    num = 1
    den = 0
    for p in periods:
        num = num * p.numerator // math.gcd(num, p.numerator)
        den = math.gcd(den, p.denominator)
    period = fractions.Fraction(num, den)
    return int(math.ceil(period)) if period.denominator == 1 else int(period.numerator)


class Simulation(eqx.Module):
    """Result of `simulate`.

    **Fields:**

    - `ts` (times,): vector-field time, mesh periods; `ys` (times, 2·dof):
      vector-field state $(x, dx/d\\tau)$ (nondimensional, see `PlanetaryModel`).
    - `time` (times,): seconds.
    - `mesh_forces_sun`, `mesh_forces_ring` (times, planets): N.
    - `mean_force_sun`, `mean_force_ring` (planets,): exact time means over the
      window (N).
    - `window` (2,): start and end of the steady-state window (mesh periods).
    - `min_deflection_sun`, `min_deflection_ring`: smallest mesh deflection
      seen on the grid (m); negative means the teeth separated.
    - `transient_decay()`: estimated amplitude left of the slowest mode after
      the transient, $e^{-\\sigma_{min} t}$ (modal damping estimate).
    - `num_steps`, `result` (diffrax), `status` (0 ok, 1 solver failure,
      2 non-finite state, 3 periodic orbit parametrically unstable), `model`.
    - `method`: `"transient"` or `"periodic"`; for periodic solves also
      `monodromy` (2·dof, 2·dof), the one-window map $\\Phi$, and
      `floquet_radius`, its spectral radius; `floquet_multipliers()` (eager).
    """

    ts: Array
    ys: Array
    time: Array
    mesh_forces_sun: Array
    mesh_forces_ring: Array
    mean_force_sun: Array
    mean_force_ring: Array
    window: Array
    min_deflection_sun: Array
    min_deflection_ring: Array
    num_steps: Array
    result: diffrax.RESULTS
    status: Array
    model: PlanetaryModel
    transient_periods: int = eqx.field(static=True)
    monodromy: Array | None = None
    floquet_radius: Array | None = None
    method: str = eqx.field(static=True, default="transient")

    def transient_decay(self) -> float:
        """Amplitude left of the slowest mode after the transient, $e^{-\\sigma_{min} t}$ (eager, numpy).

        0 for a periodic solve (no transient: the window starts on the periodic orbit).
        """
        if self.method == "periodic":
            return 0.0
        return float(np.exp(-slowest_decay_rate(self.model) * self.transient_periods))

    def floquet_multipliers(self) -> np.ndarray:
        """Eigenvalues of the one-window map (periodic solves only; eager numpy), by modulus, largest first."""
        if self.monodromy is None:
            raise ValueError("floquet_multipliers: this Simulation is a transient march; "
                             "run simulate(..., method='periodic') for the monodromy matrix.")
        mu = np.linalg.eigvals(np.asarray(self.monodromy))
        return mu[np.argsort(-np.abs(mu))]

    @property
    def contact_lost(self) -> Array:
        """True where a mesh deflection went negative (tooth separation) on the grid."""
        return (self.min_deflection_sun < 0) | (self.min_deflection_ring < 0)

    @property
    def message(self) -> str:
        s = int(self.status)
        if s == 2 and self.method == "periodic":
            return ("non-finite state, or a periodic orbit that does not close (segments that do not join, "
                    "or Newton shooting that did not converge)")
        if s == 3:
            return f"parametrically unstable: Floquet multiplier of modulus {float(self.floquet_radius):.4g} >= 1"
        return {0: "ok", 1: f"solver failed: {self.result}", 2: "non-finite state"}.get(s, "unknown")


def jump_phases(model: PlanetaryModel) -> Array:
    """Offsets in $[0, 1)$ of every stiffness jump within a mesh period (they repeat every period).

    Pairs enter contact at phase 0 and leave at $\\varepsilon - \\lfloor\\varepsilon\\rfloor$,
    for each planet's sun and ring mesh (phases $\\gamma_{sn}$, $\\gamma_{rn}$).
    """
    out = []
    for table, gamma in ((model.sun_table, model.gamma_sun), (model.ring_table, model.gamma_ring)):
        leave = table.contact_ratio - jnp.floor(table.contact_ratio)
        out += [jnp.mod(-gamma, 1.0), jnp.mod(leave - gamma, 1.0)]
    return jnp.concatenate(out)


def bolt_passings(model: PlanetaryModel, n_periods: int) -> Array:
    """Times (mesh periods) at which each planet passes a bolt, over `[-1 span, n_periods + 2 spans]`.

    The ring stiffness has a kink there (every $z_r/n_b$ mesh periods per planet).
    """
    dtype = model.gamma_sun.dtype
    per_span = model.bolt_span / model.bolt_rate
    j = jnp.arange(-1, n_periods + 2, dtype=dtype)[:, None]
    return jnp.ravel(j * per_span - model.bolt_angle0[None, :] / model.bolt_rate)


def time_grid(model: PlanetaryModel, n_periods: int, steps_per_period: int, kinks: Array | None = None) -> Array:
    """Step times over `n_periods` mesh periods that contain every stiffness jump and bolt passing.

    A uniform grid of `steps_per_period` points per period with the nearest
    point moved onto each event (never a period's first point, so whole
    periods stay on the grid). Strictly increasing while no two distinct
    events share a grid cell; coincident events (in-phase planets) are fine.
    `kinks`: the bolt-passing times to place (default `bolt_passings(model,
    n_periods)`); the periodic solve passes those of a whole window folded
    into one segment.
    """
    m = steps_per_period
    total = n_periods * m
    dtype = model.gamma_sun.dtype
    grid = jnp.arange(total + 1, dtype=dtype) / m
    k = jnp.arange(n_periods, dtype=dtype)[:, None]
    jumps = jnp.ravel(k + jump_phases(model)[None, :])
    kinks = bolt_passings(model, n_periods) if kinks is None else kinks

    def place(grid, times, offset, shift):
        idx = jnp.round(times * m).astype(jnp.int32) + offset
        keep = (idx > 0) & (idx < total) & (idx % m != 0)
        idx = jnp.where(keep, idx, 0)
        return grid.at[idx].set(jnp.where(keep, times + shift, grid[idx]))

    grid = place(grid, kinks, 0, 0.0)
    # A jump is straddled by two points JUMP_GAP apart: no step ends or starts
    # on the wrong side of it, so every step sees one smooth piece.
    grid = place(grid, jumps, 0, -JUMP_GAP)
    return place(grid, jumps, 1, JUMP_GAP)


def slowest_decay_rate(model: PlanetaryModel) -> float:
    """Smallest modal decay rate $\\sigma = \\phi^\\top C\\phi / (2\\phi^\\top M\\phi)$ per mesh period (numpy)."""
    k = np.asarray(model.mean_stiffness_matrix())
    b_s, b_r = np.asarray(model.b_sun), np.asarray(model.b_ring)
    c = (np.asarray(model.c_lin) + float(model.c_sun) * b_s.T @ b_s + float(model.c_ring) * b_r.T @ b_r)
    m = np.asarray(model.mass)
    s = 1.0 / np.sqrt(m)
    _, v = np.linalg.eigh(s[:, None] * k * s[None, :])
    phi = s[:, None] * v
    c_sym = 0.5 * (c + c.T)  # the gyroscopic part does no work
    sigma = np.einsum("im,ij,jm->m", phi, c_sym, phi) / (2.0 * np.einsum("im,i,im->m", phi, m, phi))
    return float(np.min(sigma))


def simulate(system, *, periods: int | None = None, transient_periods: int = DEFAULT_TRANSIENT_PERIODS,
             saves_per_period: int = 64, steps_per_period: int = DEFAULT_STEPS_PER_PERIOD,
             solver: diffrax.AbstractSolver | None = None, tooth_separation: bool = False,
             rigid_ring: bool = False, method: str = "transient",
             adjoint: diffrax.AbstractAdjoint | str | None = None, fundamental: int | None = None,
             throw: bool = False) -> Simulation:
    """March the stage through time and return its steady-state window.

    **Arguments:**

    - `system`: a `PlanetarySystem`.
    - `periods`: length of the steady-state window in mesh periods; default
      one fundamental period (`fundamental_period(system)`); rounded up to
      whole fundamental periods.
    - `transient_periods`: mesh periods discarded first, rounded up to whole
      fundamental periods. The run starts from the static deflection under the
      mean stiffness; `Simulation.transient_decay` says how much of the slowest
      mode can be left.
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
    - `method`: `"transient"` (march from the static deflection through
      `transient_periods`, then the window) or `"periodic"` (the periodic
      orbit directly, by shooting with the monodromy matrix over the window;
      `transient_periods` is ignored; see `jaxgear._periodic`). Both give the
      same window to the integrator's accuracy once the transient has died.
    - `adjoint`: how to differentiate through the solves: `"reverse"`
      (default, `diffrax.RecursiveCheckpointAdjoint`, for `jax.grad`),
      `"forward"` (`diffrax.ForwardMode`, for `jax.jvp` / `jax.jacfwd`, far
      cheaper with few parameters) or a diffrax adjoint.
    - `fundamental`: the fundamental period in mesh periods; default
      `fundamental_period(system)`. Give it when `system` is traced (inside
      `jit` / `vmap` over the system), where the sun's run-out cannot be read
      and the default would assume it non-zero.
    - `throw`: raise on failure instead of returning `status` != 0.
    """
    if method not in ("transient", "periodic"):
        raise ValueError(f"method={method!r} is invalid: it must be 'transient' or 'periodic'.")
    adjoint = _adjoint(adjoint)
    tf = fundamental_period(system) if fundamental is None else int(fundamental)
    window = tf * max(1, math.ceil((periods or tf) / tf))
    # Tsit5 with its stages unrolled (see `jaxgear._rk`): the same numbers as
    # diffrax.Tsit5, faster on the CPU, most of all on the periodic solve's
    # large states.
    solver = solver if solver is not None else StagedTsit5()
    if method == "periodic":
        from ._periodic import _periodic

        return _periodic(system, window, saves_per_period, steps_per_period, solver, tooth_separation,
                         rigid_ring, adjoint, throw)
    transient = tf * math.ceil(transient_periods / tf)
    return _simulate(system, transient, window, saves_per_period, steps_per_period,
                     solver, tooth_separation, rigid_ring, adjoint, throw)


def _adjoint(adjoint):
    if adjoint is None or adjoint == "reverse":
        return diffrax.RecursiveCheckpointAdjoint()
    if adjoint == "forward":
        return diffrax.ForwardMode()
    if isinstance(adjoint, diffrax.AbstractAdjoint):
        return adjoint
    raise ValueError(f"adjoint={adjoint!r} is invalid: it must be 'reverse', 'forward' or a diffrax adjoint.")


@eqx.filter_jit
def _simulate(system, transient, window, saves_per_period, steps_per_period, solver, tooth_separation,
              rigid_ring, adjoint, throw) -> Simulation:
    model = PlanetaryModel(system, rigid_ring=rigid_ring, tooth_separation=tooth_separation)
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
    grid = time_grid(model, transient + window, steps_per_period)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), solver, t0, t1, None, z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([jnp.array([t_start]), ts, jnp.array([t1])])),
        stepsize_controller=diffrax.StepTo(grid),
        max_steps=grid.shape[0], adjoint=adjoint, throw=throw,
    )
    zs = sol.ys
    ys = zs[1:-1, : 2 * n]
    integrals = zs[-1, 2 * n:] - zs[0, 2 * n:]
    finite = jnp.all(jnp.isfinite(zs))
    status = jnp.where(sol.result == diffrax.RESULTS.successful, jnp.where(finite, 0, 2), 1)
    if throw:
        ys = eqx.error_if(ys, ~finite, "simulate: the state became non-finite.")
    return window_simulation(model, ts, ys, integrals, t_start, t1, transient_periods=transient,
                             num_steps=sol.stats["num_steps"], result=sol.result, status=status)


def window_simulation(model, ts, ys, integrals, t_start, t1, **fields) -> Simulation:
    """A `Simulation` from window states `ys` at `ts` and the force integrals over [t_start, t1]."""
    n = model.layout.size
    n_p = model.layout.n_planets
    f_s, f_r, d_s, d_r = model._forces(ts, ys[..., :n], ys[..., n:])
    return Simulation(
        ts=ts,
        ys=ys,
        time=ts * model.time_scale,
        mesh_forces_sun=f_s * model.force_scale,
        mesh_forces_ring=f_r * model.force_scale,
        mean_force_sun=integrals[:n_p] / (t1 - t_start) * model.force_scale,
        mean_force_ring=integrals[n_p:] / (t1 - t_start) * model.force_scale,
        window=jnp.array([t_start, t1], dtype=ys.dtype),
        min_deflection_sun=jnp.min(d_s) * model.displacement_scale,
        min_deflection_ring=jnp.min(d_r) * model.displacement_scale,
        model=model,
        **fields,
    )


__all__ = ["Simulation", "fundamental_period", "jump_phases", "simulate", "time_grid"]
