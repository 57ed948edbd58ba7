"""Periodic steady state by shooting with the monodromy matrix (DESIGN.md §2.6).

With the teeth in contact the model is linear with periodic coefficients,
$y' = A(\\tau)\\,y + g(\\tau)$, both of period $T$ = the fundamental period of
the excitation (`fundamental_period`: mesh phasing, bolt passing, run-out).
The map over one period is affine, $y(T) = \\Phi\\,y(0) + c$, so the periodic
orbit is one linear solve, $(I - \\Phi)\\,y^* = c$, with no transient to
march through.

How it is computed (parallel in time: two diffrax solves over one mesh
period each, on one period's jump-aligned step grid; the mesh jumps repeat
every period and the bolt passings of all segments are folded onto it):

1. The window is cut into its $T$ one-period segments, and every segment's
   affine map $(\\Phi_j, c_j)$ is integrated from the identity, all segments
   side by side as one state (a middle axis), so each product with a
   constant matrix is one GEMM over all of them. With the planets' cyclic
   symmetry (`_symmetry`: planets in phase and the same bolts behind each,
   as in the paper's stage) the homogeneous dynamics split into invariant
   blocks, each integrated in its own coordinates, and a 2-D block only on
   half its basis ($\\Phi J u = J \\Phi u$): 23 columns in blocks of 10 and
   24 states instead of 35 columns of 34. The forcing (errors) need not be
   symmetric. The field's time-only inputs (mesh stiffness, errors) are
   tabulated at the grid's stage times up front (`_SegmentInputs`), and with
   `StagedTsit5` the maps are integrated in its second-order (Nyström) form,
   the same method (`_rk.SecondOrderTsit5`).
2. $\\Phi = \\Phi_T\\cdots\\Phi_1$, $c$ likewise; $y^* = (I - \\Phi)^{-1} c$ and
   the orbit's state at every segment start follow.
3. Every segment is marched again from its start state (a vector per
   segment, side by side), saving the window's states and integrating the
   mesh forces for exact means. Each segment's end must meet the next
   segment's start: their largest relative gap (`SEGMENT_TOL`) is checked.

The eigenvalues of $\\Phi$ are the Floquet multipliers: the orbit is
parametrically stable when all lie inside the unit circle. Inside jit the
spectral radius is estimated by repeated squaring (no LAPACK call in the
solve's XLA program, see `_linalg`); `Simulation.floquet_multipliers()`
gives all of them eagerly. A solve whose radius is not below 1 has status 3.

With tooth separation on, the map is not affine: Newton shooting on
$P(y) - y = 0$, its Jacobian the variational (monodromy) matrix of the
nonlinear field at the current iterate, started from the contact-kept orbit.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ._linalg import solve
from ._model import PlanetaryModel
from ._rk import SecondOrderTsit5, StagedTsit5
from ._solve import Simulation, bolt_passings, time_grid, window_simulation
from ._symmetry import cyclic_symmetric, symmetry_blocks

NEWTON_ITERATIONS = 8
NEWTON_TOL = 1e-12  # relative size of the shooting defect
SEGMENT_PERIODS = 1  # length of the segments integrated side by side (mesh periods)
SEGMENT_TOL = 1e-8  # largest relative gap between a marched segment's end and the next start


def spectral_radius(a, squarings: int = 12):
    """$\\rho(A) \\approx \\|A^{2^m}\\|^{1/2^m}$ by `squarings` = m normalised squarings (pure jnp).

    Relative error of order $\\log(\\kappa)/2^m$, with $\\kappa$ the eigenvector
    condition number: $10^{-3}$-ish for m = 12, enough to tell stable from
    unstable away from the boundary.
    """
    a = jax.lax.stop_gradient(a)
    nrm = jnp.linalg.norm(a)
    b = a / nrm
    log_s = jnp.log(nrm)
    for _ in range(squarings):
        b = b @ b
        nrm = jnp.linalg.norm(b)
        b = b / jnp.where(nrm > 0, nrm, 1.0)
        log_s = 2 * log_s + jnp.log(nrm)
    return jnp.exp(log_s / 2**squarings)


class _Block(eqx.Module):
    # One invariant subspace's share of the contact-kept field, for segments at
    # whole-period offsets, in the block's coordinates (basis Q: x = Q x_b):
    #   dv = f g - K x - C v - B^T M^-1 F,  F = k (b x + e g) + c (b v + e' g)
    # (g = 1 on the forced column, 0 on the homogeneous ones). The mesh
    # damping c is constant, so it is folded into C; only k (b x) changes in
    # time. The matrices are divided by the masses up front. A call is two
    # GEMMs over all segments and columns: b x, then
    #   dv = [-K  -C  -B^T M^-1  f] [x; v; k b x + (k e + c e') g; g],
    # so dv is one GEMM's output and the Runge–Kutta stage sums read one
    # materialised array per stage (XLA on the CPU otherwise re-evaluates the
    # sums that make dv inside every stage sum: measured 10-20 % slower).
    mesh: jax.Array  # (2P, d): b Q, the mesh rows
    dv_rows: jax.Array  # (d, 2d + 2P + 1): the matrix above
    all_rows: jax.Array  # (d + 2P, 2d + 2P + 1): those, then F's: [0, c b Q, I, 0] (for the force integrals)

    def __init__(self, model, basis):
        q = jnp.asarray(basis, dtype=model.mass.dtype)
        d = q.shape[1]
        qm = q.T / model.mass[None, :]  # Q^T M^-1
        b = jnp.concatenate([model.b_sun, model.b_ring])
        c = _mesh_damping(model)
        n_m = b.shape[0]
        self.mesh = b @ q
        dv = jnp.concatenate([-qm @ model.k_lin @ q, -qm @ (model.c_lin + (b.T * c) @ b) @ q, -qm @ b.T,
                              (qm @ model.f_const)[:, None]], axis=1)
        force = jnp.concatenate([jnp.zeros((n_m, d), dtype=q.dtype), c[:, None] * self.mesh,
                                 jnp.eye(n_m, dtype=q.dtype), jnp.zeros((n_m, 1), dtype=q.dtype)], axis=1)
        self.dv_rows = dv
        self.all_rows = jnp.concatenate([dv, force])

    def __call__(self, k, forcing, x, v, forced, integrals=False):
        # x, v (d, segments, columns); k, forcing (2P, segments, 1), with
        # forcing = k e + c e' (the errors' share of F, forced column only);
        # forced (columns,). Returns (dx, dv), and the mesh forces F if `integrals`.
        d = x.shape[0]
        ones = jnp.broadcast_to(forced, x.shape[1:])[None]
        operand = jnp.concatenate([x, v, k * jnp.tensordot(self.mesh, x, 1) + forcing * forced, ones])
        if not integrals:
            return v, jnp.tensordot(self.dv_rows, operand, 1)
        out = jnp.tensordot(self.all_rows, operand, 1)
        return v, out[:d], out[d:]


def _mesh_damping(model):
    # The mesh damping coefficients, sun meshes then ring meshes: (2P,).
    return jnp.concatenate([jnp.broadcast_to(model.c_sun, model.gamma_sun.shape),
                            jnp.broadcast_to(model.c_ring, model.gamma_ring.shape)])


def _mesh_inputs(model, t, offsets):
    # Mesh stiffness k and the errors' share of the mesh force, k e + c e', of
    # every segment at local time t (scalar), as (2P, segments, 1).
    k_s, k_r = model.stiffness(t, offsets)
    e_s, de_s, e_r, de_r = model.excitation(t, offsets)

    def lead(*parts):
        return jnp.concatenate([jnp.broadcast_to(a, offsets.shape + a.shape[-1:]).T for a in parts])[..., None]

    k = lead(k_s, k_r)
    return k, k * lead(e_s, e_r) + _mesh_damping(model)[:, None, None] * lead(de_s, de_r)


# Where Tsit5 evaluates the field in a step [t0, t0 + h], as fractions of h
# (its c, and 0 for the first step; c = 1 twice: FSAL).
_TSIT5_STAGES = np.unique(np.concatenate([[0.0], np.asarray(diffrax.Tsit5.tableau.c, dtype=float)]))


class _SegmentInputs(eqx.Module):
    """The time-dependent inputs of the segments' field, `t -> (k, k e + c e')`, each (2P, segments, 1).

    They depend on time only, not on the state. Evaluated inside the solve,
    XLA on the CPU fused them into their consumer, a product with the (2P,
    segments, columns) mesh deflections, and so re-evaluated the sines and
    interpolants once per column: the maps solve took 54 ms, against 41 ms
    with constant inputs (paper stage, 2-core CPU). With a Tsit5 solver
    (`StagedTsit5`, `diffrax.Tsit5`) the field is only ever called at a
    step's stage times, which the grid fixes, so they are all evaluated up
    front in one vectorised call (`steps x 6` times) and the field looks its
    time up: step by the grid, stage by the nearest of Tsit5's fractions.
    The values are the same numbers as evaluating at those times, and so
    are their derivatives with respect to the model. Another solver
    evaluates them directly.
    """

    grid: jax.Array  # (steps + 1,): the segment's step grid, local mesh periods
    model: PlanetaryModel | None
    offsets: jax.Array  # (segments,): each segment's start, mesh periods
    k: jax.Array | None  # (steps x stages, 2P, segments, 1), or None without the table
    forcing: jax.Array | None

    def __init__(self, model, window, steps_per_period, solver):
        dtype = model.mass.dtype
        # One step grid for all segments: the mesh jumps repeat every period,
        # and the bolt passings of every segment are folded onto it.
        kinks = jnp.mod(bolt_passings(model, window), SEGMENT_PERIODS)
        self.grid = time_grid(model, SEGMENT_PERIODS, steps_per_period, kinks=kinks)
        self.offsets = offsets = jnp.arange(window, dtype=dtype) * SEGMENT_PERIODS
        if isinstance(solver, (StagedTsit5, diffrax.Tsit5)):
            c = jnp.asarray(_TSIT5_STAGES, dtype=dtype)
            times = self.grid[:-1, None] + c * (self.grid[1:] - self.grid[:-1])[:, None]
            self.k, self.forcing = jax.vmap(lambda t: _mesh_inputs(model, t, offsets))(jnp.ravel(times))
            self.model = None
        else:
            self.k = self.forcing = None
            self.model = model

    def __call__(self, t):
        if self.k is None:
            return _mesh_inputs(self.model, t, self.offsets)
        n = self.grid.shape[0] - 1
        j = jnp.clip(jnp.searchsorted(self.grid, t, side="right", method="compare_all") - 1, 0, n - 1)
        frac = (t - self.grid[j]) / (self.grid[j + 1] - self.grid[j])
        c = jnp.asarray(_TSIT5_STAGES, dtype=self.grid.dtype)
        row = j * c.shape[0] + jnp.argmin(jnp.abs(frac - c))
        return self.k[row], self.forcing[row]


def _segment_solve(field, z0, inputs, ts, solver, adjoint):
    # One solve over a segment's length, all segments side by side on
    # `inputs.grid`. Saves at `ts` (local) and the end, or only the end (no
    # dense output kept: on the maps' large state, keeping it cost a fifth of
    # the solve).
    grid = inputs.grid
    if ts is None:
        saveat = diffrax.SaveAt(t1=True)
    else:
        saveat = diffrax.SaveAt(ts=jnp.concatenate([ts, jnp.array([float(SEGMENT_PERIODS)], dtype=ts.dtype)]))
    return diffrax.diffeqsolve(
        diffrax.ODETerm(field), solver, 0.0, float(SEGMENT_PERIODS), None, z0, saveat=saveat,
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )


def _segment_maps(model, blocks, inputs, solver, adjoint):
    """Every segment's affine map `(rows 2·dof, segments, 2·dof + 1)` (homogeneous columns, then forced).

    Parallel in time: the `window` one-period segments are integrated side by
    side, as the middle axis of the state, from the identity. With the planet
    symmetry (`_symmetry`) each invariant block is integrated in its own
    coordinates, and a 2-D pair only on half its basis (the other half is
    $J$ of it); without it there is one block, the whole space.
    """
    n = model.layout.size
    dtype = model.mass.dtype
    window = inputs.offsets.shape[0]
    parts = [(_Block(model, q), q.shape[1], paired) for q, paired in blocks]
    z0, forced = [], []
    for _, d, paired in parts:
        h = d // 2 if paired else d
        # Columns: x_b = e_i (i < h), then v_b = e_i (i < h), then the forced one.
        cols = jnp.zeros((2 * d, 2 * h + 1), dtype=dtype)
        cols = cols.at[jnp.arange(h), jnp.arange(h)].set(1.0).at[d + jnp.arange(h), h + jnp.arange(h)].set(1.0)
        full = jnp.broadcast_to(cols[:, None, :], (2 * d, window, 2 * h + 1))
        z0.append((full[:d], full[d:]))
        forced.append(jnp.zeros(2 * h + 1, dtype=dtype).at[-1].set(1.0))
    # The state as (positions, velocities) of all blocks: with StagedTsit5
    # (the default) the maps are integrated by its second-order form, the
    # same method (see `SecondOrderTsit5`).
    z0 = (tuple(x for x, _ in z0), tuple(v for _, v in z0))
    if isinstance(solver, StagedTsit5):
        solver = SecondOrderTsit5()

    def field(t, z, args):
        k, forcing = inputs(t)
        dv = tuple(blk(k, forcing, x, v, g)[1] for (blk, _, _), x, v, g in zip(parts, *z, forced))
        return z[1], dv

    sol = _segment_solve(field, z0, inputs, None, solver, adjoint)
    maps = jnp.zeros((2 * n, window, 2 * n + 1), dtype=dtype)
    for (q, paired), (_, d, _), x_end, v_end in zip(blocks, parts, *sol.ys):
        end = jnp.concatenate([x_end[-1], v_end[-1]])  # (2d, segments, cols)
        homog = end[:, :, :-1]
        if paired:
            h = d // 2

            def turn(a, h=h, d=d):  # J on the block's (x, v) coordinates: [a; b] -> [-b; a] per half
                x, v = a[:d], a[d:]
                return jnp.concatenate([-x[h:], x[:h], -v[h:], v[:h]])

            hx, hv = homog[:, :, :h], homog[:, :, h:]
            homog = jnp.concatenate([hx, turn(hx), hv, turn(hv)], axis=-1)
        t_b = jnp.zeros((2 * n, 2 * d), dtype=dtype)
        qq = jnp.asarray(q, dtype=dtype)
        t_b = t_b.at[:n, :d].set(qq).at[n:, d:].set(qq)  # state basis of the block
        phi = jnp.einsum("ia,asb,jb->sij", t_b, homog, t_b)
        c = jnp.einsum("ia,as->si", t_b, end[:, :, -1])
        maps = maps + jnp.moveaxis(jnp.concatenate([phi, c[:, :, None]], axis=-1), 0, 1)
    return maps, sol


def _segment_march(model, starts, inputs, ts, solver, adjoint):
    # Each segment from its start state, side by side, with the force integrals:
    # the window's saved states and exact force means (a vector per segment).
    n = model.layout.size
    n_p = model.layout.n_planets
    dtype = model.mass.dtype
    window = inputs.offsets.shape[0]
    blk = _Block(model, jnp.eye(n, dtype=dtype))
    one = jnp.ones(1, dtype=dtype)

    def field(t, z, args):
        k, forcing = inputs(t)
        return blk(k, forcing, z[0], z[1], one, integrals=True)

    z0 = (starts[:, :n].T[:, :, None], starts[:, n:].T[:, :, None], jnp.zeros((2 * n_p, window, 1), dtype=dtype))
    return _segment_solve(field, z0, inputs, ts, solver, adjoint)


def _compose(maps):
    """Window map and segment start states from the segment maps.

    `maps` (rows, segments, 2·dof + 1): each segment's affine map, homogeneous
    columns then the forced one. Returns the window's `(Phi, c)`.
    """
    n2 = maps.shape[-1] - 1

    def step(carry, m):
        phi, c = carry
        a, b = m[:n2, :n2], m[:n2, -1]
        return (a @ phi, a @ c + b), None

    init = (jnp.eye(n2, dtype=maps.dtype), jnp.zeros(n2, dtype=maps.dtype))
    (phi, c), _ = jax.lax.scan(step, init, jnp.moveaxis(maps, 1, 0))
    return phi, c


def _segment_starts(maps, y0):
    """States at the start of every segment, from the orbit's initial state `y0`: (segments, 2·dof)."""
    n2 = y0.shape[0]

    def step(y, m):
        return m[:n2, :n2] @ y + m[:n2, -1], y

    _, ys = jax.lax.scan(step, y0, jnp.moveaxis(maps, 1, 0))
    return ys


def _vector_map(model, y, window, steps_per_period, solver, adjoint):
    # Nonlinear one-window map (tooth separation), for Newton shooting.
    grid = time_grid(model, window, steps_per_period)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field), solver, 0.0, float(window), None, y,
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )
    return sol.ys[-1]


def _window_march(model, y, window, ts, steps_per_period, solver, adjoint):
    # March one window from y, with the force integrals, saving at ts.
    n = model.layout.size
    n_p = model.layout.n_planets

    def field(t, z, args):
        dy, f_s, f_r = model.field_and_forces(t, z[: 2 * n])
        return jnp.concatenate([dy, f_s, f_r])

    grid = time_grid(model, window, steps_per_period)
    z0 = jnp.concatenate([y, jnp.zeros(2 * n_p, dtype=y.dtype)])
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field), solver, 0.0, float(window), None, z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([ts, jnp.array([float(window)], dtype=y.dtype)])),
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )
    return sol


@eqx.filter_jit
def _periodic(system, window, saves_per_period, steps_per_period, solver, tooth_separation, rigid_ring,
              adjoint, throw) -> Simulation:
    model = PlanetaryModel(system, rigid_ring=rigid_ring, tooth_separation=tooth_separation)
    n = model.layout.size
    dtype = model.mass.dtype
    ts = (jnp.arange(window * saves_per_period, dtype=dtype) + 0.5) / saves_per_period

    blocks = symmetry_blocks(model.layout) if cyclic_symmetric(system) else [(np.eye(n), False)]
    inputs = _SegmentInputs(model, window, steps_per_period, solver)
    maps, sol = _segment_maps(model, blocks, inputs, solver, adjoint)
    phi, c = _compose(maps)
    eye = jnp.eye(2 * n, dtype=dtype)
    y_star = solve(eye - phi, c)
    result, num_steps = sol.result, sol.stats["num_steps"]

    if not tooth_separation:
        starts = _segment_starts(maps, y_star)
        local = (jnp.arange(SEGMENT_PERIODS * saves_per_period, dtype=dtype) + 0.5) / saves_per_period
        march = _segment_march(model, starts, inputs, local, solver, adjoint)
        zs = jnp.concatenate(march.ys, axis=1)[..., 0]  # (saves + 1, rows, segments)
        ys = jnp.moveaxis(zs[:-1, : 2 * n], 2, 0).reshape(-1, 2 * n)
        integrals = jnp.sum(zs[-1, 2 * n:], axis=1)
        # Each segment must end where the next starts (the last on the first).
        ends = zs[-1, : 2 * n].T
        defect = jnp.max(jnp.abs(ends - jnp.roll(starts, -1, axis=0))) / jnp.maximum(jnp.max(jnp.abs(starts)), 1e-300)
        result = diffrax.RESULTS.where(result == diffrax.RESULTS.successful, march.result, result)
        num_steps = num_steps + march.stats["num_steps"]
    else:
        # Newton shooting from the contact-kept orbit; Jacobian by forward mode
        # through the solve (diffrax.ForwardMode), solved without LAPACK.
        fwd = diffrax.ForwardMode()

        def p_map(y):
            return _vector_map(model, y, window, steps_per_period, solver, fwd)

        def newton(_, y):
            r = p_map(y) - y
            jac = jax.jacfwd(p_map)(y)
            return y - solve(jac - eye, r)

        y_star = jax.lax.fori_loop(0, NEWTON_ITERATIONS, newton, y_star)
        defect = jnp.linalg.norm(p_map(y_star) - y_star) / jnp.maximum(jnp.linalg.norm(y_star), 1e-300)
        march = _window_march(model, y_star, window, ts, steps_per_period, solver, adjoint)
        ys = march.ys[:-1, : 2 * n]
        integrals = march.ys[-1, 2 * n:]
        result, num_steps = march.result, num_steps + march.stats["num_steps"]
        phi = jax.jacfwd(p_map)(y_star)

    radius = spectral_radius(phi)
    finite = jnp.all(jnp.isfinite(ys)) & jnp.all(jnp.isfinite(phi))
    joined = defect < (1e3 * NEWTON_TOL if tooth_separation else SEGMENT_TOL)
    status = jnp.where(result != diffrax.RESULTS.successful, 1,
                       jnp.where(~finite, 2, jnp.where(radius >= 1.0, 3, jnp.where(joined, 0, 2))))
    if throw:
        ys = eqx.error_if(ys, status != 0, "simulate(method='periodic'): the periodic solve failed "
                          "(non-finite state, unconverged shooting or a Floquet multiplier >= 1).")
    return window_simulation(model, ts, ys, integrals, 0.0, float(window), transient_periods=0,
                             num_steps=num_steps, result=result, status=status, monodromy=phi,
                             floquet_radius=radius, method="periodic")
