"""The periodic solve's first pass: every one-period segment's affine map, side by side.

See `segment_maps`; `compose` and `segment_starts` turn the maps into the
window map and the orbit's state at every segment start.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp

from .periodic_inputs import mesh_damping
from .runge_kutta import SecondOrderTsit5, StagedTsit5


class Block(eqx.Module):
    """One invariant subspace's share of the contact-kept field (see the comments below)."""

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
    # sums that make dv inside every stage sum, which is slower).
    mesh: jax.Array  # (2P, d): b Q, the mesh rows
    dv_rows: jax.Array  # (d, 2d + 2P + 1): the matrix above
    all_rows: jax.Array  # (d + 2P, 2d + 2P + 1): those, then F's: [0, c b Q, I, 0] (for the force integrals)

    def __init__(self, model, basis):
        q = jnp.asarray(basis, dtype=model.mass.dtype)
        d = q.shape[1]
        qm = q.T / model.mass[None, :]  # Q^T M^-1
        b = jnp.concatenate([model.b_sun, model.b_ring])
        c = mesh_damping(model)
        n_m = b.shape[0]
        self.mesh = b @ q
        dv = jnp.concatenate(
            [
                -qm @ model.k_lin @ q,
                -qm @ (model.c_lin + (b.T * c) @ b) @ q,
                -qm @ b.T,
                (qm @ model.f_const)[:, None],
            ],
            axis=1,
        )
        force = jnp.concatenate(
            [
                jnp.zeros((n_m, d), dtype=q.dtype),
                c[:, None] * self.mesh,
                jnp.eye(n_m, dtype=q.dtype),
                jnp.zeros((n_m, 1), dtype=q.dtype),
            ],
            axis=1,
        )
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


def segment_solve(field, z0, grid, solver, adjoint):
    # One solve over `grid`, all segments side by side, saving only the end
    # (no dense output kept: on the maps' large state, keeping it cost a fifth
    # of the solve).
    return diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        solver,
        grid[0],
        grid[-1],
        None,
        z0,
        saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=diffrax.StepTo(grid),
        max_steps=grid.shape[0],
        adjoint=adjoint,
        throw=False,
    )


def segment_maps(model, blocks, inputs, solver, adjoint):
    """Every segment's affine map from its start to each of its `inputs.splits` cut points.

    Returns `(maps, result, num_steps)`: `maps` (splits, rows 2·dof,
    segments, 2·dof + 1), homogeneous columns then the forced one; the last
    is the one-period map; `result`, the first unsuccessful solve's (diffrax). Parallel in time: the `window` one-period segments
    are integrated side by side, as the middle axis of the state, from the
    identity, in `splits` consecutive solves (each saves only its end). With
    the planet symmetry (`symmetry.py`) each invariant block is integrated in
    its own coordinates, and a 2-D pair only on half its basis (the other
    half is $J$ of it); without it there is one block, the whole space.
    """
    dtype = model.mass.dtype
    window = inputs.offsets.shape[0]
    parts = [(Block(model, q), q.shape[1], paired) for q, paired in blocks]
    z0, forced = [], []
    for _, d, paired in parts:
        h = d // 2 if paired else d
        # Columns: x_b = e_i (i < h), then v_b = e_i (i < h), then the forced one.
        cols = jnp.zeros((2 * d, 2 * h + 1), dtype=dtype)
        cols = (
            cols.at[jnp.arange(h), jnp.arange(h)].set(1.0).at[d + jnp.arange(h), h + jnp.arange(h)].set(1.0)
        )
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

    def one_split(carry, i):
        # The i-th of the consecutive solves, as one scanned body: one copy of the
        # solver loop in the compiled program instead of one per split.
        z, result, steps = carry
        grid = jax.lax.dynamic_slice_in_dim(inputs.grid, i * m, m + 1)
        sol = segment_solve(lambda t, z, args: field(t, z, i), z, grid, solver, adjoint)
        assert sol.ys is not None
        z = jax.tree_util.tree_map(lambda a: a[-1], sol.ys)
        result = diffrax.RESULTS.where(result == diffrax.RESULTS.successful, sol.result, result)
        return (z, result, steps + sol.stats["num_steps"]), full_maps(model, blocks, parts, z)

    init = (z, diffrax.RESULTS.successful, jnp.zeros((), dtype=jnp.int32))
    (_, result, num_steps), maps = jax.lax.scan(one_split, init, jnp.arange(inputs.splits))
    return maps, result, num_steps


def full_maps(model, blocks, parts, z):
    # The blocks' columns (positions, velocities) -> affine maps of the whole
    # state, (rows 2·dof, segments, 2·dof + 1).
    n = model.layout.size
    dtype = model.mass.dtype
    maps = []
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
        maps.append(jnp.moveaxis(jnp.concatenate([phi, c[:, :, None]], axis=-1), 0, 1))
    total = maps[0]
    for m in maps[1:]:  # the blocks' shares add up to the whole state's map
        total = total + m
    return total


def compose(maps):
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


def segment_starts(maps, y0):
    """States at the start of every segment, from the orbit's initial state `y0`: (segments, 2·dof)."""
    n2 = y0.shape[0]

    def step(y, m):
        return m[:n2, :n2] @ y + m[:n2, -1], y

    _, ys = jax.lax.scan(step, y0, jnp.moveaxis(maps, 1, 0))
    return ys
