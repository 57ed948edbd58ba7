"""Periodic steady state by shooting with the monodromy matrix (DESIGN.md §2.6).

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
   mesh forces for exact means. The maps pass is run in `MARCH_SPLITS`
   consecutive solves, so the orbit is known at those cuts too, and this
   march runs on the quarter segments side by side, each on its own steps in
   step-index time: a quarter of the sequential steps (this pass costs
   per-step overhead, not arithmetic; on the paper's stage the march without
   its saves went from 10.2 to 7.4 ms, 2-core CPU). Each piece's end must
   meet the next one's start: their largest relative gap (`SEGMENT_TOL`) is
   checked.

The eigenvalues of $\\Phi$ are the Floquet multipliers: the orbit is
parametrically stable when all lie inside the unit circle. Inside jit the
spectral radius is estimated by repeated squaring (no LAPACK call in the
solve's XLA program, see `_linalg`); `Simulation.floquet_multipliers()`
gives all of them eagerly. A solve whose radius is not below 1 has status 3.

With tooth separation on, the map is not affine: Newton shooting on
$P(y) - y = 0$, its Jacobian the variational (monodromy) matrix of the
nonlinear field at the current iterate, started from the contact-kept orbit.
"""

from collections.abc import Callable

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
MARCH_SPLITS = 4  # sub-segments per segment in the orbit's march (when the steps divide)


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

    The march of the orbit (pass 3 of the module docstring) cuts every
    segment into `splits` sub-segments of `steps / splits` steps, all side by
    side in step-index time (`sub`, `sub_steps`): a quarter of the sequential
    steps, each on a 4x wider state.
    """

    grid: jax.Array  # (steps + 1,): the segment's step grid, local mesh periods
    model: PlanetaryModel | None
    offsets: jax.Array  # (segments,): each segment's start, mesh periods
    k: jax.Array | None  # (splits, steps / splits x stages, 2P, segments, 1), or None without the table
    forcing: jax.Array | None
    sub_steps: jax.Array  # (steps / splits, splits x segments, 1): each sub-segment's step lengths
    splits: int = eqx.field(static=True)

    def __init__(self, model, window, steps_per_period, solver):
        dtype = model.mass.dtype
        # One step grid for all segments: the mesh jumps repeat every period,
        # and the bolt passings of every segment are folded onto it.
        kinks = jnp.mod(bolt_passings(model, window), SEGMENT_PERIODS)
        self.grid = grid = time_grid(model, SEGMENT_PERIODS, steps_per_period, kinks=kinks)
        self.offsets = offsets = jnp.arange(window, dtype=dtype) * SEGMENT_PERIODS
        steps = grid.shape[0] - 1
        tabulate = isinstance(solver, (StagedTsit5, diffrax.Tsit5))
        self.splits = q = MARCH_SPLITS if tabulate and steps % MARCH_SPLITS == 0 else 1
        m = steps // q
        # Sub-segment s = i * window + p is the i-th 1/splits of segment p;
        # the table's rows are (step in the sub-segment, stage).
        h = (grid[1:] - grid[:-1]).reshape(q, m)
        self.sub_steps = jnp.repeat(h.T, window, axis=1)[..., None]
        if tabulate:
            c = jnp.asarray(_TSIT5_STAGES, dtype=dtype)
            times = grid[:-1].reshape(q, m)[:, :, None] + c * h[:, :, None]  # (splits, m, stages)
            k, f = jax.vmap(lambda t: _mesh_inputs(model, t, offsets))(jnp.ravel(times))
            self.k, self.forcing = (a.reshape((q, m * c.shape[0]) + a.shape[1:]) for a in (k, f))
            self.model = None
        else:
            self.k = self.forcing = None
            self.model = model

    def __call__(self, t, split=0):
        """The inputs of every segment at local time `t`, inside the `split`-th sub-segment (static)."""
        if self.k is None:
            return _mesh_inputs(self.model, t, self.offsets)
        m = self.sub_steps.shape[0]
        g = self.grid[split * m:(split + 1) * m + 1]
        j = jnp.clip(jnp.searchsorted(g, t, side="right", method="compare_all") - 1, 0, m - 1)
        frac = (t - g[j]) / (g[j + 1] - g[j])
        row = self._row(j, frac)
        return self.k[split, row], self.forcing[split, row]

    def _row(self, j, frac):
        c = jnp.asarray(_TSIT5_STAGES, dtype=self.grid.dtype)
        return j * c.shape[0] + jnp.argmin(jnp.abs(frac - c))

    def sub(self, tau):
        """The inputs of every sub-segment at step-index time `tau` (step j + fraction), (2P, splits x W, 1)."""
        m = self.sub_steps.shape[0]
        j = jnp.clip(jnp.floor(tau).astype(jnp.int32), 0, m - 1)
        frac = tau - j
        if self.k is None:  # one split: tau maps to one local time for all
            return _mesh_inputs(self.model, self.grid[j] + frac * (self.grid[j + 1] - self.grid[j]), self.offsets)
        row = self._row(j, frac)
        # (splits, 2P, W, 1) -> (2P, splits x W, 1)
        return tuple(jnp.moveaxis(a[:, row], 0, 1).reshape(a.shape[2], -1, 1) for a in (self.k, self.forcing))

    def save_positions(self, ts):
        """For local times `ts` (in one segment): the sub-segment holding each and its step-index time there."""
        m = self.sub_steps.shape[0]
        g = self.grid
        split = jnp.searchsorted(g[m:-1:m], ts, side="right")
        j = jnp.clip(jnp.searchsorted(g, ts, side="right") - 1, 0, g.shape[0] - 2)
        tau = (j - split * m) + (ts - g[j]) / (g[j + 1] - g[j])
        return split, jnp.clip(tau, 0.0, float(m))


class _SubSegmentTerm(diffrax.AbstractTerm):
    # The march's field in step-index time tau: d/dtau = h_s(step) d/dt, with
    # h_s the step length of sub-segment s. The factor is the control (the
    # field itself is d/dt, continuous in tau, so Tsit5's FSAL stays valid).
    vector_field: Callable
    sub_steps: jax.Array  # (steps, sub-segments, 1)

    def vf(self, t, y, args):
        return self.vector_field(t, y, args)

    def contr(self, t0, t1, **kwargs):
        j = jnp.clip(jnp.round(t0).astype(jnp.int32), 0, self.sub_steps.shape[0] - 1)
        return (t1 - t0) * self.sub_steps[j]

    def prod(self, vf, control):
        return jax.tree_util.tree_map(lambda v: v * control, vf)


def _segment_solve(field, z0, grid, solver, adjoint):
    # One solve over `grid`, all segments side by side, saving only the end
    # (no dense output kept: on the maps' large state, keeping it cost a fifth
    # of the solve).
    return diffrax.diffeqsolve(
        diffrax.ODETerm(field), solver, grid[0], grid[-1], None, z0, saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=diffrax.StepTo(grid), max_steps=grid.shape[0], adjoint=adjoint, throw=False,
    )


def _segment_maps(model, blocks, inputs, solver, adjoint):
    """Every segment's affine map from its start to each of its `inputs.splits` cut points.

    Returns `(maps, results, num_steps)`: `maps` (splits, rows 2·dof,
    segments, 2·dof + 1), homogeneous columns then the forced one; the last
    is the one-period map. Parallel in time: the `window` one-period segments
    are integrated side by side, as the middle axis of the state, from the
    identity, in `splits` consecutive solves (each saves only its end). With
    the planet symmetry (`_symmetry`) each invariant block is integrated in
    its own coordinates, and a 2-D pair only on half its basis (the other
    half is $J$ of it); without it there is one block, the whole space.
    """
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
    z = (tuple(x for x, _ in z0), tuple(v for _, v in z0))
    if isinstance(solver, StagedTsit5):
        solver = SecondOrderTsit5()

    def field(t, z, split):
        k, forcing = inputs(t, split)
        dv = tuple(blk(k, forcing, x, v, g)[1] for (blk, _, _), x, v, g in zip(parts, *z, forced))
        return z[1], dv

    m = (inputs.grid.shape[0] - 1) // inputs.splits
    maps, results, num_steps = [], [], 0
    for i in range(inputs.splits):
        sol = _segment_solve(lambda t, z, args, i=i: field(t, z, i), z, inputs.grid[i * m:(i + 1) * m + 1],
                             solver, adjoint)
        z = jax.tree_util.tree_map(lambda a: a[-1], sol.ys)
        maps.append(_full_maps(model, blocks, parts, z))
        results.append(sol.result)
        num_steps = num_steps + sol.stats["num_steps"]
    return jnp.stack(maps), results, num_steps


def _full_maps(model, blocks, parts, z):
    # The blocks' columns (positions, velocities) -> affine maps of the whole
    # state, (rows 2·dof, segments, 2·dof + 1).
    n = model.layout.size
    dtype = model.mass.dtype
    maps = 0.0
    for (q, paired), (_, d, _), x_end, v_end in zip(blocks, parts, *z):
        end = jnp.concatenate([x_end, v_end])  # (2d, segments, cols)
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
    return maps


def _segment_march(model, starts, inputs, ts, solver, adjoint):
    """March the orbit over every sub-segment from its start, side by side, with the force integrals.

    `starts` (splits x segments, 2·dof), sub-segment `i * segments + p` the
    i-th part of segment p; `ts` local save times in a segment. All
    sub-segments are integrated in step-index time (`_SubSegmentTerm`), each
    on its own steps of the grid. Returns `(ys (segments x saves, 2·dof),
    force integrals (2P,), ends (splits x segments, 2·dof), result, steps)`.
    """
    n = model.layout.size
    n_p = model.layout.n_planets
    dtype = model.mass.dtype
    window = inputs.offsets.shape[0]
    m = inputs.sub_steps.shape[0]
    blk = _Block(model, jnp.eye(n, dtype=dtype))
    one = jnp.ones(1, dtype=dtype)

    def field(tau, z, args):
        k, forcing = inputs.sub(tau)
        return blk(k, forcing, z[0], z[1], one, integrals=True)

    subs = starts.shape[0]
    z0 = (starts[:, :n].T[:, :, None], starts[:, n:].T[:, :, None], jnp.zeros((2 * n_p, subs, 1), dtype=dtype))
    # Each save from its own sub-segment: every sub-segment is saved at the
    # step-index times of all the saves (sorted), and the right ones picked.
    split, tau = inputs.save_positions(ts)
    order = jnp.argsort(tau)
    taus = jnp.arange(m + 1, dtype=dtype)
    sol = diffrax.diffeqsolve(
        _SubSegmentTerm(field, inputs.sub_steps), solver, 0.0, float(m), None, z0,
        saveat=diffrax.SaveAt(ts=jnp.concatenate([tau[order], jnp.array([float(m)], dtype=dtype)])),
        stepsize_controller=diffrax.StepTo(taus), max_steps=m + 1, adjoint=adjoint, throw=False,
    )
    rank = jnp.argsort(order)  # save i is the rank[i]-th saved
    cols = (split[:, None] * window + jnp.arange(window)[None, :])[:, None, :]  # (saves, 1, segments)
    y = jnp.concatenate([jnp.take_along_axis(a[rank, ..., 0], cols, axis=2) for a in sol.ys[:2]], axis=1)
    ys = jnp.moveaxis(y, 2, 0).reshape(-1, 2 * n)  # (segments x saves, 2 dof)
    xe, ve, ie = (a[-1, ..., 0] for a in sol.ys)
    return ys, jnp.sum(ie, axis=1), jnp.concatenate([xe, ve]).T, sol.result, sol.stats["num_steps"]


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
    cuts, results, num_steps = _segment_maps(model, blocks, inputs, solver, adjoint)
    maps = cuts[-1]
    phi, c = _compose(maps)
    eye = jnp.eye(2 * n, dtype=dtype)
    y_star = solve(eye - phi, c)
    result = results[0]
    for r in results[1:]:
        result = diffrax.RESULTS.where(result == diffrax.RESULTS.successful, r, result)

    if not tooth_separation:
        # The orbit at every segment's start, then at every cut inside it.
        starts = _segment_starts(maps, y_star)  # (segments, 2 dof)
        inner = jnp.einsum("kisj,sj->ksi", cuts[:-1, :, :, :-1], starts) + jnp.moveaxis(cuts[:-1, :, :, -1], 1, 2)
        subs = jnp.concatenate([starts[None], inner]).reshape(-1, 2 * n)  # sub-segment i * window + p
        local = (jnp.arange(SEGMENT_PERIODS * saves_per_period, dtype=dtype) + 0.5) / saves_per_period
        ys, integrals, ends, march_result, march_steps = _segment_march(model, subs, inputs, local, solver, adjoint)
        # Each sub-segment must end where the next starts (the last on the first).
        following = np.arange(subs.shape[0]) + window
        following[-window:] = np.roll(np.arange(window), -1)
        defect = jnp.max(jnp.abs(ends - subs[following])) / jnp.maximum(jnp.max(jnp.abs(subs)), 1e-300)
        result = diffrax.RESULTS.where(result == diffrax.RESULTS.successful, march_result, result)
        num_steps = num_steps + march_steps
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
